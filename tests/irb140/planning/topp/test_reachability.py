"""The discretised problem: stage projections against linprog."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.optimize import linprog

from irb140.planning.topp import reachability


@given(st.integers(0, 10_000))
@settings(max_examples=60, deadline=None)
def test_stage_projection_equals_linprog(seed):
    """The exact projection of a stage polygon on x (Newton on its concave boundary) against HiGHS."""
    rng = np.random.default_rng(seed)
    rows_n = int(rng.integers(3, 12))
    a = rng.normal(size=(1, rows_n))
    b = rng.normal(size=(1, rows_n))
    c = rng.uniform(0.1, 2.0, size=(1, rows_n))  # (0, 0) is inside: the polygon is not empty
    a, b, c = np.append(a, [[1.0, -1.0]], axis=1), np.append(b, [[0.0, 0.0]], axis=1), np.append(c, [[5.0, 5.0]], axis=1)
    rows = reachability.StageRows(np.array([0.0, 0.1]), a, b, c, np.ones_like(a), np.zeros_like(a), 1, 0, np.zeros_like(a))
    st_ = reachability.Passes.of(reachability.Structure(rows), rows.c)
    lp = [linprog([sign, 0.0], A_ub=np.column_stack([a[0], b[0]]), b_ub=c[0], bounds=[(0.0, None), (None, None)],
                  method="highs") for sign in (1.0, -1.0)]
    assert all(r.success for r in lp)
    assert st_.x_lo[0] == pytest.approx(lp[0].x[0], abs=1e-9)
    assert st_.x_hi[0] == pytest.approx(lp[1].x[0], rel=1e-9, abs=1e-9)


def _random_problem(seed: int, n: int = 12):
    """Random stages of ``a x + b u <= c`` with x >= 0, a velocity-like cap and 0 <= x_i+1 rows."""
    rng = np.random.default_rng(seed)
    rows_n = int(rng.integers(3, 10))
    a = rng.normal(size=(n, rows_n))
    b = rng.normal(size=(n, rows_n))
    b[:, 0] = 0.0  # a row on x alone (a bound of x, above or below)
    c = rng.uniform(0.1, 2.0, size=(n, rows_n))
    two_d = rng.uniform(0.05, 0.2, size=n)
    extra_a = np.column_stack([np.ones(n), -np.ones(n), -np.ones(n)])
    extra_b = np.column_stack([np.zeros(n), np.zeros(n), -two_d])  # x <= 5, x >= 0, x_i+1 >= 0
    extra_c = np.column_stack([np.full(n, 5.0), np.zeros(n), np.zeros(n)])
    a, b, c = np.hstack([a, extra_a]), np.hstack([b, extra_b]), np.hstack([c, extra_c])
    grid = np.concatenate([[0.0], np.cumsum(two_d / 2.0)])
    rows = reachability.StageRows(grid, a, b, c, np.ones_like(a), np.zeros_like(a), 1, 0, np.zeros_like(a))
    return rows, two_d, rng


@pytest.mark.skipif(reachability._kernel.KERNEL is None, reason="the compiled kernel is not built (or IRB140_PURE_PYTHON is set)")
@given(st.integers(0, 10_000))
@settings(max_examples=200, deadline=None)
def test_compiled_passes_equal_the_python_passes(seed):
    """The kernel's backward sets and forward pass against the Python passes on random stages:
    the same sets and profile to rounding, or the same stage found empty."""
    rows, two_d, rng = _random_problem(seed)
    end = sorted(rng.uniform(0.0, 1.0, size=2)) if rng.random() < 0.7 else (0.0, 0.0)
    passes = reachability.Passes.of(reachability.Structure(rows), rows.c)
    try:
        lo, hi = reachability.backward(passes, end, rows.grid)
    except reachability.InfeasibleError as err:
        with pytest.raises(reachability.InfeasibleError, match="no feasible profile from s") as got:
            reachability.compiled_backward(rows, end, rows.grid)
        assert str(got.value) == str(err)
        return
    lo_c, hi_c = reachability.compiled_backward(rows, end, rows.grid)
    np.testing.assert_allclose(lo_c, lo, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(hi_c, hi, rtol=1e-9, atol=1e-12)
    x0 = float(rng.uniform(lo[0], hi[0]))
    xs = reachability.forward(passes, 2.0 * np.diff(rows.grid), lo, hi, x0)
    np.testing.assert_allclose(reachability.compiled_forward(rows, two_d, lo, hi, x0), xs, rtol=1e-9, atol=1e-12)


@pytest.mark.skipif(reachability._kernel.KERNEL is None, reason="the compiled kernel is not built (or IRB140_PURE_PYTHON is set)")
def test_compiled_passes_refuse_malformed_arrays():
    rows, two_d, _ = _random_problem(1)
    lo, hi = np.empty(len(two_d) + 1), np.empty(len(two_d) + 1)
    kernel = reachability._kernel.KERNEL
    tol = reachability._KERNEL_TOLERANCES
    with pytest.raises(ValueError, match="backward: a, b, c must be"):
        kernel.backward(rows.a, rows.b, rows.c, two_d[:-1], 0.0, 0.0, tol, lo, hi)
    with pytest.raises(TypeError, match="contiguous float64"):
        kernel.backward(rows.a.astype(np.float32), rows.b, rows.c, two_d, 0.0, 0.0, tol, lo, hi)
    with pytest.raises(ValueError, match="tolerances must hold 8"):
        kernel.backward(rows.a, rows.b, rows.c, two_d, 0.0, 0.0, tol[:7], lo, hi)
    with pytest.raises(ValueError, match="forward: a, b, c must be"):
        kernel.forward(rows.a, rows.b, rows.c, two_d, lo[:-1], hi, 0.0, 1e-12, np.empty(len(two_d) + 1))

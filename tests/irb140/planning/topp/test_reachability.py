"""The discretised problem: the core's backward and forward passes against HiGHS's linear programs,
stage by stage."""

from __future__ import annotations

import highspy
import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from irb140.binding import core
from irb140.planning.topp import reachability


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


def _stage_set(a, b, c, two_d, lo_next, hi_next):
    """The controllable set of one stage by HiGHS: the x of (x, u) inside the stage's rows whose
    next x = x + two_d u lands in [lo_next, hi_next]; None where it is empty.

    HiGHS through its own interface (highspy), not scipy's linprog: the same solver, a sixth of the
    time a program (0.4 ms against 2.6 ms), and the test solves some 4,000."""
    rows = np.vstack([np.column_stack([a, b]), [1.0, two_d], [-1.0, -two_d]])
    rhs = np.concatenate([c, [hi_next, -lo_next]])
    lp = highspy.HighsLp()
    lp.num_col_, lp.num_row_ = 2, len(rhs)
    lp.col_lower_, lp.col_upper_ = np.array([0.0, -highspy.kHighsInf]), np.full(2, highspy.kHighsInf)
    lp.row_lower_, lp.row_upper_ = np.full(len(rhs), -highspy.kHighsInf), rhs
    lp.a_matrix_.format_ = highspy.MatrixFormat.kRowwise
    lp.a_matrix_.start_ = np.arange(0, 2 * len(rhs) + 1, 2, dtype=np.int32)
    lp.a_matrix_.index_ = np.tile(np.array([0, 1], dtype=np.int32), len(rhs))
    lp.a_matrix_.value_ = rows.ravel()
    ends = []
    for sign in (1.0, -1.0):  # the least x, then the largest
        lp.col_cost_ = np.array([sign, 0.0])
        solver = highspy.Highs()
        solver.setOptionValue("output_flag", False)
        solver.passModel(lp)
        solver.run()
        if solver.getModelStatus() != highspy.HighsModelStatus.kOptimal:
            return None
        ends.append(solver.getSolution().col_value[0])
    return ends[0], ends[1]


@given(st.integers(0, 10_000))
@settings(max_examples=200, deadline=None)
def test_backward_sets_are_the_linear_programs_stage_by_stage(seed):
    """Every controllable set against HiGHS on random stages, the sets chained back from the end;
    where the core finds a stage empty, the linear program of that stage is infeasible too."""
    rows, two_d, rng = _random_problem(seed)
    end = sorted(rng.uniform(0.0, 1.0, size=2)) if rng.random() < 0.7 else (0.0, 0.0)
    n = len(two_d)
    truth = [None] * (n + 1)
    truth[n] = tuple(end)
    empty_at = None
    for i in range(n - 1, -1, -1):
        got = _stage_set(rows.a[i], rows.b[i], rows.c[i], two_d[i], *truth[i + 1])
        if got is None:
            empty_at = i
            break
        truth[i] = got
    if empty_at is not None:
        with pytest.raises(reachability.InfeasibleError, match="no feasible profile from s"):
            reachability.backward(rows, end, rows.grid)
        return
    lo, hi = reachability.backward(rows, end, rows.grid)
    for i in range(n + 1):
        assert lo[i] == pytest.approx(truth[i][0], rel=1e-7, abs=1e-9), i
        assert hi[i] == pytest.approx(truth[i][1], rel=1e-7, abs=1e-9), i
    # The forward pass stays inside the sets and inside every stage's rows.
    x0 = float(rng.uniform(lo[0], hi[0]))
    xs = reachability.forward(rows, two_d, lo, hi, x0)
    assert xs[0] == x0
    for i in range(n):
        u = (xs[i + 1] - xs[i]) / two_d[i]
        assert np.all(rows.a[i] * xs[i] + rows.b[i] * u <= rows.c[i] + 1e-7 * (1.0 + np.abs(rows.c[i])))
        assert lo[i + 1] - 1e-9 <= xs[i + 1] <= hi[i + 1] + 1e-9


def test_the_passes_refuse_malformed_arrays():
    rows, two_d, _ = _random_problem(1)
    lo, hi = np.empty(len(two_d) + 1), np.empty(len(two_d) + 1)
    tol = reachability._TOLERANCES
    with pytest.raises(ValueError, match="backward: the arrays' shapes do not fit"):
        core.backward(rows.a, rows.b, rows.c, two_d[:-1], 0.0, 0.0, tol, lo, hi)
    with pytest.raises(TypeError, match="contiguous float64"):
        core.backward(rows.a.astype(np.float32), rows.b, rows.c, two_d, 0.0, 0.0, tol, lo, hi)
    with pytest.raises(ValueError, match="tolerances must hold 8"):
        core.backward(rows.a, rows.b, rows.c, two_d, 0.0, 0.0, tol[:7], lo, hi)
    with pytest.raises(ValueError, match="forward: the arrays' shapes do not fit"):
        core.forward(rows.a, rows.b, rows.c, two_d, lo[:-1], hi, 0.0, 1e-12, np.empty(len(two_d) + 1))


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1))
def test_rest_ends_held_reads_sdd_at_the_ends_of_its_shape(seed):
    """sdd(s) = u + w t + v (t^2 - D^2/12), t from -D/2 to D/2, u = (x1 - x0) / (2 D) (the shape of
    ``with_slopes``), evaluated at both ends; rest held where it cannot leave (reach) x = 0."""
    rng = np.random.default_rng(seed)
    n = int(rng.integers(1, 12))
    x = rng.uniform(0.0, 4.0, n + 1)
    x[rng.random(n + 1) < 0.4] = 0.0
    w, v = rng.normal(0.0, 30.0, n), rng.normal(0.0, 300.0, n)
    w[rng.random(n) < 0.2] = 0.0
    span = rng.uniform(0.01, 0.2, n)
    held, start, end = reachability.rest_ends_held(x, w, v, span)
    u = np.diff(x) / (2.0 * span)
    for t, got in ((-span / 2, start), (span / 2, end)):
        assert np.allclose(got, u + w * t + v * (t * t - span * span / 12.0), rtol=1e-12, atol=1e-9)
    at_start, at_end = x[:-1] == 0.0, x[1:] == 0.0
    expected = (at_start & at_end) | (at_start & (start <= 0.0)) | (at_end & (end >= 0.0))
    assert np.array_equal(held, expected)
    with pytest.raises(ValueError, match="rest_held"):
        core.rest_held(x[:-1], w, v, span, np.empty(n), np.empty(n), np.empty(n))


def _chain_time(grid, x):
    x = np.sqrt(np.maximum(x, 0.0))
    return float(np.sum(2.0 * np.diff(grid) / np.maximum(x[:-1] + x[1:], 1e-300)))


def _slsqp_chain(rows, x_start):
    """scipy's SLSQP on the first-order problem: the time ``sum 2 D / (sqrt x_i + sqrt x_i+1)``
    under every stage row ``a x_i + b (x_i+1 - x_i) / (2 D) <= c``, the ends of ``x_start`` held."""
    from scipy.optimize import minimize

    two_d = 2.0 * np.diff(rows.grid)
    ends = x_start[0], x_start[-1]

    def full(z):
        return np.concatenate([[ends[0]], z, [ends[1]]])

    def slack(z):
        x = full(z)
        u = np.diff(x) / two_d
        return (rows.c - rows.a * x[:-1, None] - rows.b * u[:, None]).ravel()

    res = minimize(
        lambda z: _chain_time(rows.grid, full(z)),
        x_start[1:-1],
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": slack}],
        bounds=[(1e-9, None)] * (len(x_start) - 2),
        options={"maxiter": 500, "ftol": 1e-14},
    )
    return full(res.x), slack(res.x).min()


@given(st.integers(0, 10_000))
@example(3778)  # a held end at the top of its set: the first interior margin left it outside
@settings(max_examples=60, deadline=None)
def test_the_chain_optimum_is_feasible_never_slower_than_greedy_and_as_fast_as_slsqp(seed):
    """On random stages (ends held at the greedy pass's): the core's interior-point optimum holds
    every row, is never slower than the greedy x, and SLSQP started from it finds nothing faster
    (nor does SLSQP from the greedy x)."""
    rows, two_d, rng = _random_problem(seed)
    end = float(rng.uniform(0.05, 1.0))
    try:
        lo, hi = reachability.backward(rows, (end, end), rows.grid)
    except reachability.InfeasibleError:
        return
    greedy = reachability.forward(rows, two_d, lo, hi, float(rng.uniform(lo[0], hi[0])))
    best = reachability.chain_optimum(rows, greedy)
    assert best[0] == greedy[0] and best[-1] == greedy[-1]
    u = np.diff(best) / two_d
    assert np.all(rows.a * best[:-1, None] + rows.b * u[:, None] <= rows.c + 1e-9)
    ours, greedy_time = _chain_time(rows.grid, best), _chain_time(rows.grid, greedy)
    assert ours <= greedy_time * (1 + 1e-12)
    for start in (best, greedy):
        other, worst = _slsqp_chain(rows, start)
        if worst >= -1e-9:  # a feasible point, whatever SLSQP's own verdict
            assert ours <= _chain_time(rows.grid, other) * (1 + 1e-7), (ours, _chain_time(rows.grid, other))

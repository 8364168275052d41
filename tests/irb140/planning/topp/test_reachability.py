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

"""Percentiles, success rate and the worst samples."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from irb140.study.statistics import percentiles, success_rate, worst


@given(st.lists(st.floats(-1e6, 1e6), min_size=1, max_size=200))
def test_percentiles_bracket_the_data_and_ignore_what_is_not_a_number(values):
    q = percentiles(values + [math.nan, None])
    assert q["count"] == len(values)
    assert q["min"] == min(values) <= q["p50"] <= q["p95"] <= q["max"] == max(values)
    assert q["p50"] == pytest.approx(np.median(values), rel=1e-12, abs=1e-9)


def test_empty_studies_have_no_percentiles_and_no_rate():
    assert percentiles([None, math.nan]) == {"p50": None, "p95": None, "max": None, "min": None, "count": 0}
    assert success_rate([]) is None
    assert success_rate([True, False, True, True]) == 0.75


def test_the_worst_are_the_failed_first_then_the_largest():
    rows = [
        {"sample": 0, "completed": True, "e": 1.0},
        {"sample": 1, "completed": False, "e": None},
        {"sample": 2, "completed": True, "e": 3.0},
        {"sample": 3, "completed": False, "e": 0.5},
    ]
    assert [r["sample"] for r in worst(rows, "e", 3)] == [1, 3, 2]

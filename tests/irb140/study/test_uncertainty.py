"""Uncertainty tables and their samples: validated, in range, the same for a seed in any order."""

from __future__ import annotations

import math

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.errors import StudyError
from irb140.model.parameters import COULOMB, VISCOUS
from irb140.study.uncertainty import DEFAULTS, draw, draw_all, parse_uncertainty


def test_defaults_fill_what_a_table_does_not_give():
    u = parse_uncertainty({"payload": [1.0, 2.0]})
    assert u.range("payload") == (1.0, 2.0)
    assert u.range("coulomb_scale") == tuple(DEFAULTS["coulomb_scale"])
    assert u.range("resolution") == (DEFAULTS["resolution"],) * 2  # a number is a fixed value


@pytest.mark.parametrize(
    "table, needle",
    [
        ({"payload": [2.0, 1.0]}, "low must not exceed high"),
        ({"payload": [-1.0, 1.0]}, "must be at least 0"),
        ({"mass_scale": 0.0}, "must be at least 1e-06"),
        ({"payload": [1.0]}, r"a range is two numbers"),
        ({"payload": "heavy"}, "expected a number or a range"),
        ({"noise_q": [0.0, math.inf]}, "must be finite"),
        ({"colour": 1}, "unknown knob"),
        ([], "must be a table"),
    ],
)
def test_bad_tables_name_the_knob(table, needle):
    with pytest.raises(StudyError, match=needle):
        parse_uncertainty(table)


def test_a_seed_gives_the_same_samples_in_any_order():
    u = parse_uncertainty(None)
    forward = draw_all(u, 7, 20)
    backward = [draw(u, 7, i) for i in reversed(range(20))][::-1]
    assert forward == backward
    assert draw(u, 8, 3) != forward[3]
    assert len({s.sensor_seed for s in forward}) == 20


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), index=st.integers(0, 10**6), lo=st.floats(0.5, 1.0), width=st.floats(0.0, 0.5))
def test_every_sample_lies_in_its_ranges(seed, index, lo, width):
    u = parse_uncertainty(
        {
            "coulomb_scale": [lo, lo + width],
            "payload": 3.0,
            "noise_q": [0.0, 0.0],
            "noise_qd": [0.0, 0.0],
            "resolution": 0.0,
        }
    )
    s = draw(u, seed, index)
    assert s.payload == 3.0 and not s.sensed
    for c, nominal in zip(s.coulomb, COULOMB):
        assert lo * nominal * (1 - 1e-12) <= c <= (lo + width) * nominal * (1 + 1e-12)
    for v, nominal in zip(s.viscous, VISCOUS):
        assert 0.7 * nominal * (1 - 1e-12) <= v <= 1.3 * nominal * (1 + 1e-12)
    assert all(0.9 <= m <= 1.1 for m in s.mass_scale)


def test_a_sample_as_overrides_of_the_plant_and_the_sensor():
    s = draw(parse_uncertainty(None), 1, 0)
    names = {(u, n) for u, n, _ in s.overrides()}
    assert {("plant", "payload"), ("plant", "mass_scale3"), ("plant", "coulomb2"), ("sensor", "seed")} <= names
    values = {(u, n): v for u, n, v in s.overrides()}
    assert float(values["plant", "payload"]) == s.payload  # written with repr: exact
    assert set(s.as_row()) >= {"sample", "payload_kg", "coulomb1_Nm", "noise_q_rad"}

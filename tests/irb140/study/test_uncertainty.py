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


#: The module's documented defaults, written out: knob -> (low, high).
DOCUMENTED = {
    "payload": (0.0, 6.0),
    "mass_scale": (0.9, 1.1),
    "inertia_scale": (0.9, 1.1),
    "coulomb_scale": (0.7, 1.3),
    "viscous_scale": (0.7, 1.3),
    "noise_q": (0.0, 1e-4),
    "noise_qd": (0.0, 1e-2),
    "resolution": (2 * math.pi / 2**20,) * 2,
}


def test_the_defaults_are_the_documented_ones():
    u = parse_uncertainty({})
    assert u.as_dict() == {k: list(v) for k, v in DOCUMENTED.items()}
    assert [k for k, _, _ in u.ranges] == list(DOCUMENTED)


def reference_sample(table, seed, index):
    """Sample ``index`` of ``seed`` derived here from the documented stream: one generator per
    sample, SeedSequence(seed, spawn_key=(index,)); uniforms in the order payload, mass (3),
    inertia, Coulomb (3), viscous (3), noise_q, noise_qd, resolution; then the sensor's seed."""
    import numpy as np

    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    ranges = {
        k: tuple(table.get(k, v)) if isinstance(table.get(k, v), (list, tuple)) else (table[k],) * 2
        for k, v in DOCUMENTED.items()
    }

    def u(name, n=1):
        lo, hi = ranges[name]
        return [float(x) for x in rng.uniform(lo, hi, size=n)]

    payload, mass, inertia = u("payload")[0], u("mass_scale", 3), u("inertia_scale")[0]
    coulomb = [c * s for c, s in zip(COULOMB, u("coulomb_scale", 3))]
    viscous = [c * s for c, s in zip(VISCOUS, u("viscous_scale", 3))]
    noise_q, noise_qd, resolution = u("noise_q")[0], u("noise_qd")[0], u("resolution")[0]
    return payload, mass, inertia, coulomb, viscous, noise_q, noise_qd, resolution, int(rng.integers(0, 2**31 - 1))


@pytest.mark.parametrize("table", [{}, {"payload": [1.0, 3.0], "coulomb_scale": 1.0, "noise_qd": [0.0, 0.5]}])
@pytest.mark.parametrize("seed, index", [(0, 0), (7, 3), (2014, 999)])
def test_a_sample_is_the_documented_stream_in_its_documented_order(table, seed, index):
    s = draw(parse_uncertainty(table), seed, index)
    got = (
        s.payload,
        list(s.mass_scale),
        s.inertia_scale,
        list(s.coulomb),
        list(s.viscous),
        s.noise_q,
        s.noise_qd,
        s.resolution,
        s.sensor_seed,
    )
    assert got == reference_sample(table, seed, index) and s.index == index


def test_an_uncertainty_and_its_samples_are_frozen():
    import dataclasses

    u = parse_uncertainty(None)
    with pytest.raises(dataclasses.FrozenInstanceError):
        u.ranges = ()
    with pytest.raises(dataclasses.FrozenInstanceError):
        draw(u, 1, 0).payload = 1.0


def test_neighbouring_seeds_share_no_sample():
    u = parse_uncertainty(None)
    a, b = draw_all(u, 7, 50), draw_all(u, 8, 50)
    assert not {s.payload for s in a} & {s.payload for s in b}
    assert len(draw_all(u, 7, 5)) == 5 and [s.index for s in draw_all(u, 7, 5)] == [0, 1, 2, 3, 4]


@pytest.mark.parametrize(
    "table",
    [{"mass_scale": 1e-6}, {"payload": 0.0}, {"coulomb_scale": [0.0, 0.0]}, {"payload": [2, 2]}, {"noise_q": 0}],
)
def test_the_edges_of_the_allowed_values_are_accepted(table):
    parse_uncertainty(table)


@pytest.mark.parametrize(
    "table, needle",
    [
        ({"mass_scale": 0.5e-6}, "mass_scale = 5e-07: must be at least 1e-06"),
        ({"viscous_scale": [-0.1, 1.0]}, "viscous_scale = [-0.1, 1.0]: must be at least 0"),
        ({"inertia_scale": 0.0}, "inertia_scale = 0.0: must be at least 1e-06"),
        ({"coulomb_scale": [-0.5, 1.0]}, "coulomb_scale = [-0.5, 1.0]: must be at least 0"),
        ({"noise_q": -1e-6}, "noise_q = -1e-06: must be at least 0"),
        ({"noise_qd": [-0.5, 0.0]}, "noise_qd = [-0.5, 0.0]: must be at least 0"),
        ({"resolution": -0.5}, "resolution = -0.5: must be at least 0"),
        ({"payload": True}, "payload = True: expected a number or a range"),
        ({"payload": [True, 2.0]}, "a range is two numbers"),
        ({"payload": [1.0, "2"]}, "a range is two numbers"),
        ({"payload": [1.0, 2.0, 3.0]}, "a range is two numbers"),
        ({"payload": math.nan}, "payload = nan: must be finite"),
        ({"payload": [-math.inf, 1.0]}, "must be finite"),
    ],
)
def test_bad_values_are_refused_naming_the_field_and_knob(table, needle):
    with pytest.raises(StudyError) as err:
        parse_uncertainty(table, field="study.uncertainty")
    assert str(err.value).startswith("study.uncertainty.") and needle in str(err.value)


def test_an_unknown_knob_is_refused_by_range_naming_the_knobs():
    with pytest.raises(StudyError, match=r"no knob 'colour' \(knobs: payload, mass_scale, inertia_scale"):
        parse_uncertainty(None).range("colour")


@pytest.mark.parametrize("sensor", [{}, {"noise_q": 1e-4}, {"noise_qd": 1e-3}, {"resolution": 1e-5}])
def test_a_sample_with_any_sensing_has_the_sensor_unit_and_without_none(sensor):
    quiet = {"noise_q": 0.0, "noise_qd": 0.0, "resolution": 0.0}
    s = draw(parse_uncertainty(quiet | sensor), 3, 1)
    assert s.sensed == bool(sensor)
    units = [u for u, _, _ in s.overrides()]
    assert ("sensor" in units) == bool(sensor)


def test_a_samples_overrides_and_row_hold_every_value_exactly():
    s = draw(parse_uncertainty({"noise_q": 1e-4}), 5, 2)
    values = {(u, n): v for u, n, v in s.overrides()}
    plant = {"payload": s.payload, "inertia_scale": s.inertia_scale}
    plant |= {f"mass_scale{i + 1}": v for i, v in enumerate(s.mass_scale)}
    plant |= {f"coulomb{i + 1}": v for i, v in enumerate(s.coulomb)}
    plant |= {f"viscous{i + 1}": v for i, v in enumerate(s.viscous)}
    sensor = {"resolution": s.resolution, "noise_q": s.noise_q, "noise_qd": s.noise_qd}
    assert set(values) == {("plant", k) for k in plant} | {("sensor", k) for k in [*sensor, "seed"]}
    assert all(float(values["plant", k]) == v for k, v in plant.items())
    assert all(float(values["sensor", k]) == v for k, v in sensor.items())
    assert int(values["sensor", "seed"]) == s.sensor_seed
    row = s.as_row()
    assert row == {
        "sample": 2, "payload_kg": s.payload, "inertia_scale": s.inertia_scale,
        **{f"mass_scale{i + 1}": v for i, v in enumerate(s.mass_scale)},
        **{f"coulomb{i + 1}_Nm": v for i, v in enumerate(s.coulomb)},
        **{f"viscous{i + 1}_Nms": v for i, v in enumerate(s.viscous)},
        "noise_q_rad": s.noise_q, "noise_qd_rad_s": s.noise_qd, "resolution_rad": s.resolution,
        "sensor_seed": s.sensor_seed,
    }  # fmt: skip

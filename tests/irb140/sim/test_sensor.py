"""The sensor: quantisation, seeded noise statistics, differenced velocity, delay."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.errors import IRB140Error
from irb140.sim.sensor import MAX_DELAY_STEPS, Sensor, SensorConfig, quantise

DT = 0.004
RES = 2 * math.pi / 2**20


@settings(max_examples=200, deadline=None)
@given(st.tuples(*(st.floats(-4.0, 4.0, allow_nan=False) for _ in range(3))))
def test_quantised_readings_are_whole_steps_within_half_a_step(q):
    reading = quantise(q, RES)
    for true, got in zip(q, reading):
        steps = got / RES
        assert abs(steps - round(steps)) < 1e-6
        assert abs(got - true) <= 0.5 * RES * (1 + 1e-9)


def test_the_ideal_sensor_passes_the_state_through():
    sensor = Sensor(SensorConfig(), DT)
    assert sensor.measure((0.1, 0.2, 0.3), (1.0, 2.0, 3.0)) == ((0.1, 0.2, 0.3), (1.0, 2.0, 3.0))
    assert SensorConfig().is_ideal and not SensorConfig(noise_q=1e-4).is_ideal


def test_noise_has_the_stated_standard_deviations_and_no_bias():
    n = 20000
    sensor = Sensor(SensorConfig(noise_q=1e-4, noise_qd=1e-2, seed=7), DT)
    q0, qd0 = np.array([0.3, -0.2, 0.1]), np.array([0.5, 0.0, -1.0])
    samples = [sensor.measure(q0, qd0) for _ in range(n)]
    dq = np.array([s[0] for s in samples]) - q0
    dqd = np.array([s[1] for s in samples]) - qd0
    # Mean within 4 standard errors of zero, standard deviation within 4 % (4 standard errors).
    assert np.all(np.abs(dq.mean(axis=0)) < 4 * 1e-4 / math.sqrt(n))
    assert np.all(np.abs(dqd.mean(axis=0)) < 4 * 1e-2 / math.sqrt(n))
    assert dq.std(axis=0) == pytest.approx([1e-4] * 3, rel=0.04)
    assert dqd.std(axis=0) == pytest.approx([1e-2] * 3, rel=0.04)
    # Independent joints and samples: no correlation between joints, nor from one sample to the next.
    assert abs(np.corrcoef(dq[:, 0], dq[:, 1])[0, 1]) < 0.04
    assert abs(np.corrcoef(dq[1:, 2], dq[:-1, 2])[0, 1]) < 0.04


def test_the_seed_makes_the_noise_reproducible():
    def run(seed):
        sensor = Sensor(SensorConfig(noise_q=1e-4, seed=seed), DT)
        return [sensor.measure((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[0] for _ in range(5)]

    assert run(3) == run(3) and run(3) != run(4)


def test_differenced_velocity_is_the_difference_of_the_measured_positions():
    sensor = Sensor(SensorConfig(resolution=RES, noise_q=1e-5, velocity="differenced", noise_qd=5.0, seed=2), DT)
    previous = None
    for k in range(20):
        q = (0.1 + 0.01 * k, -0.2 * math.sin(k), 0.3)
        qm, qdm = sensor.measure(q, (99.0, 99.0, 99.0))  # the true velocity is not used
        expected = (0.0, 0.0, 0.0) if previous is None else tuple((a - b) / DT for a, b in zip(qm, previous))
        assert qdm == pytest.approx(expected, rel=1e-12, abs=1e-12)
        previous = qm


def test_delay_returns_the_measurement_of_delay_steps_before():
    sensor = Sensor(SensorConfig(delay_steps=3), DT)
    outs = [sensor.measure((float(k), 0.0, 0.0), (0.0, 0.0, 0.0))[0][0] for k in range(8)]
    assert outs == [0.0, 0.0, 0.0, 0.0, 1.0, 2.0, 3.0, 4.0]


@pytest.mark.parametrize(
    "kwargs, needle",
    [
        ({"resolution": -1.0}, "resolution = -1.0"),
        ({"noise_q": math.nan}, "noise_q = nan"),
        ({"velocity": "guessed"}, "velocity = 'guessed'"),
        ({"delay_steps": -1}, "delay_steps = -1"),
        ({"delay_steps": 1.5}, "delay_steps = 1.5"),
        ({"seed": -3}, "seed = -3"),
        ({"seed": -1}, "seed = -1"),
        ({"seed": 2**64}, "seed = 18446744073709551616"),
        ({"seed": True}, "seed = True"),
        ({"seed": 1.0}, "seed = 1.0"),
        ({"noise_qd": "0.01"}, "noise_qd = '0.01'"),
        ({"noise_q": True}, "noise_q = True"),
        ({"resolution": math.inf}, "resolution = inf"),
        ({"delay_steps": MAX_DELAY_STEPS + 1}, f"delay_steps = {MAX_DELAY_STEPS + 1}"),
        ({"delay_steps": True}, "delay_steps = True"),
    ],
)
def test_bad_sensor_settings_are_refused_by_name(kwargs, needle):
    with pytest.raises(IRB140Error, match=needle.replace("(", r"\(").replace(".", r"\.")):
        SensorConfig(**kwargs)


def test_the_settings_edges_are_accepted():
    """The ranges as documented, their ends included: seeds 0 to 2^64 - 1, delays 0 to the most."""
    for kwargs in ({"seed": 0}, {"seed": 2**64 - 1}, {"delay_steps": 0}, {"delay_steps": MAX_DELAY_STEPS}):
        SensorConfig(**kwargs)
    assert SensorConfig(resolution=0, noise_q=0.0).resolution == 0  # zero is no quantisation, no noise


def test_the_default_seed_is_zero_and_a_config_is_frozen():
    import dataclasses

    a, b = Sensor(SensorConfig(noise_q=1e-3), DT), Sensor(SensorConfig(noise_q=1e-3, seed=0), DT)
    assert a.measure((0.0,) * 3, (0.0,) * 3) == b.measure((0.0,) * 3, (0.0,) * 3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        SensorConfig().seed = 3


def test_a_differenced_velocity_is_not_ideal():
    # With no noise and no quantisation the positions pass through, but the velocity is differenced.
    assert not SensorConfig(velocity="differenced").is_ideal
    assert not SensorConfig(noise_qd=0.01).is_ideal and not SensorConfig(delay_steps=1).is_ideal


@pytest.mark.parametrize("dt", [0.0, -0.5, math.inf, math.nan])
def test_a_sample_time_that_is_not_positive_and_finite_is_refused(dt):
    with pytest.raises(IRB140Error, match="sensor sample time must be positive"):
        Sensor(SensorConfig(), dt)


def _reference_normals(seed: int, count: int) -> list[float]:
    """The documented stream, written here from the algorithms' definitions: xoshiro256** seeded
    by splitmix64, uniforms from the top 53 bits, normals by Box-Muller in pairs (cos, sin)."""
    mask = 2**64 - 1

    def splitmix(x):
        x = (x + 0x9E3779B97F4A7C15) & mask
        z = x
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & mask
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & mask
        return x, z ^ (z >> 31)

    def rotl(v, k):
        return ((v << k) | (v >> (64 - k))) & mask

    x, s = seed, []
    for _ in range(4):
        x, out = splitmix(x)
        s.append(out)

    def following():
        result = (rotl((s[1] * 5) & mask, 7) * 9) & mask
        t = (s[1] << 17) & mask
        s[2] ^= s[0]
        s[3] ^= s[1]
        s[1] ^= s[2]
        s[0] ^= s[3]
        s[2] ^= t
        s[3] = rotl(s[3], 45)
        return (result >> 11) * 2.0**-53

    normals = []
    while len(normals) < count:
        u1, u2 = following(), following()
        radius, angle = math.sqrt(-2.0 * math.log(1.0 - u1)), 2.0 * math.pi * u2
        normals += [radius * math.cos(angle), radius * math.sin(angle)]
    return normals[:count]


@pytest.mark.parametrize("seed", [0, 1, 12345, 2**64 - 1])
def test_the_noise_is_the_documented_stream_in_its_documented_order(seed):
    """Each sample draws six normals: the first three go to q (joints 1-3), the next three to qd.
    A swap of the two draws, or of the joints, changes every noisy study: pinned here against a
    generator written from the algorithms' definitions."""
    sensor = Sensor(SensorConfig(noise_q=1.0, noise_qd=1.0, seed=seed), DT)
    expected = _reference_normals(seed, 18)
    for k in range(3):
        q, qd = sensor.measure((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
        assert q == pytest.approx(expected[6 * k : 6 * k + 3], abs=1e-15)
        assert qd == pytest.approx(expected[6 * k + 3 : 6 * k + 6], abs=1e-15)


def test_neighbouring_seeds_share_no_samples():
    """Seeds K and K + 1 (a study's neighbouring samples) give unrelated streams: no value in
    common, and no correlation between them."""
    n = 3000
    a = np.array(_reference_normals(41, n))
    b = np.array(_reference_normals(42, n))
    assert len(set(a.tolist()) & set(b.tolist())) == 0
    assert abs(np.corrcoef(a, b)[0, 1]) < 4.0 / math.sqrt(n)
    # and the sensor's own stream for seed 42 is that reference
    sensor = Sensor(SensorConfig(noise_q=1.0, seed=42), DT)
    assert sensor.measure((0.0, 0.0, 0.0), (0.0, 0.0, 0.0))[0] == pytest.approx(b[:3].tolist(), abs=1e-15)

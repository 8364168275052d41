"""The motion generator: reference on the path, wrap continuity, end and segment switching."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.control import motion
from irb140.planning.plans import plan
from irb140.scenario import load_scenario, loads_scenario

from tests.conftest import SCENARIOS


@pytest.fixture(scope="module")
def hc():
    planned = plan(load_scenario(SCENARIOS / "hc-f.toml"))
    return motion.segments_of(planned)


def test_reference_on_the_path_is_phi_and_its_derivatives(hc):
    seg = hc[0]
    state = motion.initial_state(hc)
    for s in np.linspace(-3.0, 3.0, 13):
        q = seg.joint_path.q(s)
        ref, state = motion.reference(hc, motion.GeneratorState(0, s - 0.01), q)
        assert ref.s == pytest.approx(s, abs=1e-12)
        assert np.allclose(ref.q, q, atol=1e-12)
        h, dh = seg.profile.evaluate(s)
        _, dq, ddq = seg.joint_path.evaluate(s)
        assert ref.sd == pytest.approx(h) and ref.sdd == pytest.approx(dh * h)
        assert np.allclose(ref.qd, np.array(dq) * h)
        assert np.allclose(ref.qdd, np.array(ddq) * h * h + np.array(dq) * dh * h)


def test_projection_stays_continuous_across_pi_and_raises_done(hc):
    seg = hc[0]
    before = seg.joint_path.q(3.14)
    ref, state = motion.reference(hc, motion.GeneratorState(0, 3.13), before)
    assert not ref.done
    past = seg.joint_path.q(-math.pi + 0.02)  # the same circle, just past +pi
    ref, state = motion.reference(hc, state, past)
    assert ref.s == pytest.approx(math.pi + 0.02) and ref.done
    assert np.allclose(ref.q, seg.joint_path.q(seg.s_end))  # the reference holds the end


def test_switching_carries_the_overshoot_into_the_next_segment():
    text = (SCENARIOS / "hc-r.toml").read_text().split("[[segments]]")[1]
    line = '[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "spline"\npoints = [[0.45, 1.0], [0.65, 1.0]]\n'
    scenario = loads_scenario("[[segments]]" + text + line)
    segs = motion.segments_of(plan(scenario))
    # A configuration 1 cm along the line, past the end of the circle.
    q = segs[1].joint_path.q(0.46)
    ref, state = motion.reference(segs, motion.GeneratorState(0, 3.1), q)
    assert ref.segment == 1 and state.segment == 1
    assert ref.s == pytest.approx(0.46) and not ref.done

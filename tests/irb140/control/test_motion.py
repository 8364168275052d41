"""The motion generator: reference on the path, wrap continuity, end and segment switching."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.control import motion
from irb140.planning.plans import plan
from irb140.scenario import load_scenario, loads_scenario
from tests.helpers import SCENARIOS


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


def _time_law(segments, k, s, lead):
    """Independent: ds/dt = max(h(s), creep) integrated by solve_ivp for ``lead`` seconds, into the
    next segments where it passes an end (at the end of the last one at most)."""
    from scipy.integrate import solve_ivp

    while True:
        seg = segments[k]

        def rate(_t, y, seg=seg):
            return [max(seg.profile.evaluate(min(float(y[0]), seg.s_end))[0], motion.CREEP_VELOCITY)]

        def at_end(_t, y, seg=seg):
            return y[0] - seg.s_end

        at_end.terminal = True
        sol = solve_ivp(rate, (0.0, lead), [s], events=at_end, rtol=1e-12, atol=1e-14)
        if sol.status == 0 or k == len(segments) - 1:
            return k, min(float(sol.y[0, -1]), seg.s_end)
        lead -= float(sol.t_events[0][0])
        k, s = k + 1, segments[k + 1].s_start


@pytest.mark.parametrize("lead_steps", [0, 2, 5])
def test_the_feed_forward_reference_is_the_time_law_ahead(hc, lead_steps):
    lead = (lead_steps + 0.5) * 0.004
    for s in np.linspace(-3.0, 3.0, 9):
        q = hc[0].joint_path.q(s)
        ref, _ = motion.reference(hc, motion.GeneratorState(0, s - 0.01), q, lead=lead)
        k, s_ahead = _time_law(hc, 0, ref.s_ref, lead)
        phi, dq, ddq = hc[k].joint_path.evaluate(s_ahead)
        h, dh = hc[k].profile.evaluate(s_ahead)
        assert np.allclose(ref.q_ff, phi, atol=2e-7)
        assert np.allclose(ref.qd_ff, np.array(dq) * h, atol=2e-5)
        assert np.allclose(ref.qdd_ff, np.array(ddq) * h * h + np.array(dq) * dh * h, atol=1e-2)
        assert ref.q == pytest.approx(q, abs=1e-12)  # the reference itself stays at the measurement


def test_the_feed_forward_reference_crosses_into_the_next_segment():
    planned = plan(load_scenario(SCENARIOS / "chapter6" / "hc-vc-boundary.toml"))
    segs = motion.segments_of(planned)
    lead = 5.5 * 0.004
    s = segs[0].s_end - 0.02  # about 4 ms before the end at the boundary velocity
    q = segs[0].joint_path.q(s)
    ref, _ = motion.reference(segs, motion.GeneratorState(0, s - 0.01), q, lead=lead)
    k, s_ahead = _time_law(segs, 0, ref.s_ref, lead)
    assert k == 1
    assert np.allclose(ref.q_ff, segs[1].joint_path.q(s_ahead), atol=1e-6)


def test_after_the_end_the_reference_holds_the_end_point_at_rest():
    planned = plan(load_scenario(SCENARIOS / "sl-s.toml"))
    segs = motion.segments_of(planned)
    end = segs[0].s_end
    q = segs[0].joint_path.q(end)
    ref, state = motion.reference(segs, motion.GeneratorState(0, end - 1e-3), q, 0.004, motion.PHASE_WINDOW, 0.002)
    ref, state = motion.reference(segs, state, q, 0.004, motion.PHASE_WINDOW, 0.002)
    assert ref.done
    assert np.allclose(ref.q, segs[0].joint_path.q(end), atol=1e-12) and ref.qd == (0.0, 0.0, 0.0)
    assert ref.qdd == (0.0, 0.0, 0.0) and ref.q_ff == ref.q and ref.qd_ff == (0.0, 0.0, 0.0)

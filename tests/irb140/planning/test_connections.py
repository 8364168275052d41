"""Connected segments: meeting, corner angles, transitions in scenarios, end velocities, switching."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.control import motion
from irb140.errors import ScenarioError
from irb140.planning.plans import plan
from irb140.planning.profiles import bound_curve
from irb140.scenario import ZERO_VELOCITY, loads_scenario
from tests.helpers import SCENARIOS

HC = '[[segments]]\npath = "hc"\n{extra}[segments.profile]\nmethod = "spline"\npoints = [[-3.14159, 0.001], [0.0, 5.0], [3.14159, 5.0]]\n'
SL = '[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "spline"\npoints = [[0.45, 1.0], [0.65, 0.001]]\n'
VC = '[[segments]]\npath = "vc"\n[segments.profile]\nmethod = "spline"\npoints = [[-3.141592653589793, 5.0], [3.14159, 0.001]]\n'


def test_segments_that_do_not_meet_are_rejected_with_the_gap():
    far_line = SL.replace(
        'path = "sl"',
        'path = { kind = "line", start = [0.5, 0.0, 0.3], end = [0.65, 0.0, 0.3], s_range = [0.45, 0.65] }',
    )
    with pytest.raises(
        ScenarioError,
        match=r"segments\[1\].path = 'line': does not start where segments\[0\] ends at .*: gap 0.05 m .*move segments\[1\].path",
    ):
        loads_scenario(HC.format(extra="") + far_line)


def test_corner_angles_are_reported():
    sc = loads_scenario(HC.format(extra="").replace("[3.14159, 5.0]", "[3.141592653589793, 5.0]") + VC)
    assert sc.connections[0].corner_angle < 1e-9  # hc -> vc is smooth
    sc = loads_scenario(HC.format(extra="") + SL)
    assert math.degrees(sc.connections[0].corner_angle) == pytest.approx(90.0, abs=1e-3)


def test_transition_is_inserted_and_trims_both_segments():
    from irb140.planning.plans import plan

    sc = plan(loads_scenario(HC.format(extra="[segments.transition]\nradius = 0.04\n") + SL)).scenario
    labels = [s.path_label for s in sc.segments]
    assert labels == ["hc", "transition", "sl"]
    hc, arc, sl = sc.segments
    assert hc.s_end < math.pi and sl.s_start > 0.45 and arc.transition.arc.radius == 0.04
    assert sc.connections[0].rounded and [s.path_label for s in sc.original] == ["hc", "sl"]
    # "continue": the arc keeps the tool speed the circle has where it leaves it.
    speed_in = hc.profile.evaluate(hc.s_end)[0] * hc.path.speed(hc.s_end)
    assert arc.profile.evaluate(0.5)[0] * arc.path.speed(0.5) == pytest.approx(speed_in)


@pytest.mark.parametrize(
    "extra, needle",
    [
        ("[segments.transition]\nradius = 0.5\n", r"0.5 m is too large for this corner: a radius must be below 0.1 m"),
        ("[segments.transition]\nradius = -0.01\n", "must be a positive number"),
        ("[segments.transition]\nspeed = 1.0\n", r"transition.radius = None: is required"),
        ("[segments.transition]\nradius = 0.04\nshape = 'round'\n", "unknown key"),
    ],
)
def test_bad_transitions(extra, needle):
    with pytest.raises(ScenarioError, match=needle):
        loads_scenario(HC.format(extra=extra) + SL)


def test_transition_where_the_connection_is_smooth_is_rejected():
    hc = HC.format(extra="[segments.transition]\nradius = 0.04\n").replace("[3.14159, 5.0]", "[3.141592653589793, 5.0]")
    with pytest.raises(ScenarioError, match="already smooth"):
        loads_scenario(hc + VC)


def test_end_velocities_zero_boundary_or_number(robot):
    text = SL.replace(
        "points = [[0.45, 1.0], [0.65, 0.001]]",
        'points = [[0.45, 1.0], [0.55, 1.2], [0.65, 1.0]]\nstart = "zero"\nend = "boundary"',
    )
    seg = loads_scenario(text).segments[0]
    assert seg.profile(0.45) == pytest.approx(ZERO_VELOCITY)
    from irb140.path.joint_path import JointPath

    expected = bound_curve(JointPath(robot.params, seg.path), [0.65], (3.4907, 3.4907, 4.5379)).sd_max[0]
    assert seg.profile(0.65) == pytest.approx(expected)
    seg = loads_scenario(text.replace('end = "boundary"', "end = 0.7")).segments[0]
    assert seg.profile(0.65) == pytest.approx(0.7)
    with pytest.raises(ScenarioError, match="'zero', 'boundary' or a positive number"):
        loads_scenario(text.replace('end = "boundary"', "end = -1.0"))


def test_reference_is_continuous_through_a_smooth_connection():
    text = HC.format(extra="").replace("[3.14159, 5.0]", "[3.141592653589793, 5.0]") + VC
    segs = motion.segments_of(plan(loads_scenario(text)))
    before = segs[0].joint_path.q(math.pi - 1e-9)
    ref_a, state = motion.reference(segs, motion.GeneratorState(0, math.pi - 1e-3), before)
    after = segs[1].joint_path.q(-math.pi + 1e-9)
    ref_b, _ = motion.reference(segs, state, after)
    assert ref_a.segment == 0 and ref_b.segment == 1
    assert np.allclose(ref_a.q, ref_b.q, atol=1e-8)
    assert np.allclose(ref_a.qd, ref_b.qd, atol=1e-6)  # same tool speed, same tangent


def test_switching_loses_and_repeats_no_sample(fmu_dir):
    """Through the master: every 4 ms sample once, in one segment, s continuing on the next path."""
    from irb140.cosim import SimOptions, simulate_plan

    text = (SCENARIOS / "chapter6" / "hc-sl-zero.toml").read_text()
    planned = plan(loads_scenario(text))
    sim = simulate_plan(text, planned, SimOptions(engine="direct"), fmu_dir)
    t, seg, s = sim.trace.time, sim.trace.segment, sim.trace.s
    assert np.array_equal(t, np.arange(len(t)) * 0.004)  # no sample lost or repeated
    switch = int(np.flatnonzero(np.diff(seg))[0]) + 1
    assert set(np.unique(seg)) == {0, 1} and np.all(seg[:switch] == 0) and np.all(seg[switch:] == 1)
    # The sample after the switch is on the line, just past its start (the overshoot carried over).
    assert s[switch - 1] < planned.segments[0].segment.s_end and 0.45 <= s[switch] < 0.46
    m = sim.metrics
    assert m.segment_periods[0] + m.segment_periods[1] == pytest.approx(m.period)
    assert m.segment_periods[0] == pytest.approx(planned.segments[0].period, rel=0.02)


def test_chapter7_corner_plans_at_every_radius_that_fits():
    """The thesis's hc -> sl corner in 5 mm steps up to the largest radius (0.1 m: the fillet
    touches the line at x = 0.65 - sqrt(0.04 - 0.4 r)), each the whole scenario planned."""
    import tomllib

    from irb140.planning.plans import plan
    from irb140.scenario import scenario_from_dict

    file = SCENARIOS / "chapter7" / "hc-sl-rt0.04.toml"
    base = tomllib.loads(file.read_text())
    for r in np.arange(0.005, 0.1, 0.005):
        base["segments"][0]["transition"]["radius"] = float(r)
        hc, arc, sl = plan(scenario_from_dict(base)).scenario.segments
        assert arc.transition.arc.radius == float(r)
        assert sl.s_start == pytest.approx(0.65 - math.sqrt(0.04 - 0.4 * r), abs=2e-6)
    base["segments"][0]["transition"]["radius"] = 0.1001
    with pytest.raises(ScenarioError, match=r"radius = 0.1001: .* a radius must be below 0.1 m"):
        scenario_from_dict(base)

"""Time-optimal profiles against independent truths: closed forms, linprog, dense checks, symmetry."""

from __future__ import annotations

import logging
import math
import re

import numpy as np
import pytest
from hypothesis import assume, example, given, settings
from hypothesis import strategies as st
from scipy.integrate import quad
from scipy.optimize import linprog

import irb140.planning.topp.optimal as optimal
from irb140.errors import InfeasibleError, ProfileError, ScenarioError
from irb140.path.joint_path import JointPath
from irb140.path.paths import CircleArc, Line, preset
from irb140.planning.profiles import bound_curve
from irb140.planning.topp.limit_ratios import constraint_ratios, joint_ratios
from irb140.planning.topp.optimal import OptimalProfile, PathLimits, solve
from irb140.planning.topp.reachability import stage_rows
from irb140.scenario import loads_scenario

QD = (3.4907, 3.4907, 4.5379)


def velocity_lower_bound(jp, s_range):
    """The velocity-only optimum's period: integral of 1 / sd_max(s) = max_j |phi_j'(s)| / qd_max_j.

    The integrand has kinks where the binding joint changes and where its phi' crosses zero; they
    are located (a dense scan, then root finding) and integrated between adaptively (quad alone,
    across a sharp kink, can miss its tolerance by 1e-5).
    """
    from scipy.optimize import brentq

    def terms(s):
        return np.abs(np.array(jp.evaluate(float(s))[1])) / np.array(QD)

    scan = np.linspace(*s_range, 4001)
    values = np.array([terms(x) for x in scan])
    binding = values.argmax(axis=1)
    signs = np.sign([jp.evaluate(float(x))[1][j] for x, j in zip(scan, binding)])
    kinks = []
    for k in np.flatnonzero((binding[1:] != binding[:-1]) | (signs[1:] != signs[:-1])):
        lo, hi = scan[k], scan[k + 1]
        i, j = binding[k], binding[k + 1]
        if i != j:  # where the two joints' terms cross
            kinks.append(brentq(lambda x: terms(x)[i] - terms(x)[j], lo, hi, xtol=1e-14))
        else:  # where the binding joint's phi' crosses zero
            kinks.append(brentq(lambda x: jp.evaluate(float(x))[1][i], lo, hi, xtol=1e-14))
    f = lambda s: terms(s).max()  # noqa: E731
    edges = [s_range[0], *sorted(kinks), s_range[1]]
    return sum(quad(f, a, b, limit=200, epsrel=1e-12)[0] for a, b in zip(edges[:-1], edges[1:]) if b > a)


@pytest.mark.parametrize(
    "path, s_range",
    [
        (preset("hc"), (-math.pi, math.pi)),
        (preset("vc"), (-math.pi, math.pi)),
        (preset("sl"), (0.45, 0.65)),
        (Line((0.4, -0.3, 0.5), (0.6, 0.3, 0.2)), None),  # our own paths
        (CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0)), None),
    ],
)
def test_velocity_only_boundary_ends_reach_the_closed_form(robot, path, s_range):
    s_range = s_range or path.s_range
    jp = JointPath(robot.params, path)
    prof = solve(jp, s_range, PathLimits(QD), "boundary", "boundary")  # the default grid
    lower = velocity_lower_bound(jp, s_range)
    assert lower <= prof.period() <= 1.005 * lower  # the goal: within 0.5 %
    # Pointwise the profile is the velocity bound itself (up to the safety margin).
    s = np.linspace(*s_range, 201)
    assert np.all(prof(s) <= bound_curve(jp, s, QD).sd_max * (1 + 1e-9))
    # (A piecewise-linear x passes under the sharp valleys of the bound, 3 % below it at s = +-0.2 on hc.)
    assert np.all(prof(s) >= bound_curve(jp, s, QD).sd_max * (1 - 4e-2))


LIMIT_SETS = [
    PathLimits(QD),
    PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)),
    PathLimits(QD, qdd_max=(80.0, 40.0, 80.0)),
    PathLimits(QD, tau_max=(200.0, 400.0, 100.0)),
    PathLimits(QD, qdd_max=(40.0, 40.0, 40.0), tau_max=(300.0, 600.0, 150.0)),
]


@pytest.mark.parametrize("limits", LIMIT_SETS)
@pytest.mark.parametrize("name", ["hc", "vc", "tilted arc"])
def test_limits_hold_everywhere_not_only_at_the_sub_samples(robot, name, limits):
    """The issue's check (10x the planning grid) and a grid 100x finer, offset from every sub-sample."""
    path = (
        CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0))
        if name == "tilted arc"
        else preset(name)
    )
    jp = JointPath(robot.params, path)
    n = 200
    ends = "boundary" if limits.qdd_max is None and limits.tau_max is None else "zero"
    prof = solve(jp, path.s_range, limits, ends, ends, intervals=n)
    fine = np.linspace(*path.s_range, 10 * n + 1)
    assert max(constraint_ratios(jp, prof, limits, fine).values()) <= 1.0 + 1e-6
    dense = np.linspace(*path.s_range, 100 * n + 1)
    dense = dense[:-1] + 0.37 * np.diff(dense)
    ratios = constraint_ratios(jp, prof, limits, dense)
    assert max(ratios.values()) <= 1.0 + 1e-6, ratios
    assert max(ratios.values()) > 0.999  # and it is at a limit somewhere


@pytest.mark.parametrize(
    "name, limits, n",
    [
        ("vc", PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)), 50),
        ("hc", PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=False), 50),
        ("hc", PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=False), 100),
    ],
)
def test_on_coarse_grids_the_limits_hold_between_the_dense_check_s_points(robot, name, limits, n):
    """The dense check models each limit between its points (a quadratic through three): on these
    coarse grids a limit peaked between the check's points, 1.6e-5 to 5.8e-5 above its bound on a
    grid 100x finer, when only the points were checked. Now it holds there, below 1."""
    jp = JointPath(robot.params, preset(name))
    prof = solve(jp, (-math.pi, math.pi), limits, intervals=n)
    dense = np.linspace(-math.pi, math.pi, 100 * n + 1)
    dense = np.concatenate([dense, dense[:-1] + 0.37 * np.diff(dense)])
    assert 0.999 < max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0


def test_without_the_between_sample_refinement_the_plan_is_refused(robot, monkeypatch):
    """The refinement is what keeps acceleration and torque limits between the sub-samples:
    switched off, with the dense check's re-plans (which would catch it), the acceleration limit
    on the horizontal circle would be exceeded between them, and the plan is refused, saying by
    how much (a plan never breaks a limit). (The velocity limit needs no refinement: its rows
    between sub-samples are exact.)"""
    import re

    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    dense = np.linspace(-math.pi, math.pi, 40001)
    monkeypatch.setattr(optimal, "REFINEMENTS", 0)
    monkeypatch.setattr(optimal, "DENSE_RETRIES", 0)
    with pytest.raises(
        ProfileError, match="above its true value between the sub-samples.*plan on more intervals"
    ) as err:
        solve(jp, (-math.pi, math.pi), limits, slope_passes=0)
    named = float(re.search(r"rises ([0-9.e+-]+) of it", str(err.value)).group(1))
    assert 1e-5 < named < 1e-2
    monkeypatch.undo()
    exact = solve(jp, (-math.pi, math.pi), limits, slope_passes=0)
    assert max(constraint_ratios(jp, exact, limits, dense).values()) <= 1.0 + 1e-6


@pytest.mark.parametrize("name, s_range", [("sl", (0.45, 0.65)), ("hc", (-math.pi, math.pi))])
def test_against_an_independent_linear_program_on_a_coarse_grid(robot, name, s_range):
    """linprog (HiGHS) on the same discretised constraints: our profile satisfies every row, and the
    LP's profile (it maximises sum x) is not faster by more than the issue's 0.5 %.

    With constraints imposed inside each interval the reachable set of a stage need not grow with
    its start velocity, so the greedy forward pass of reachability analysis can lose a little; our
    rows are also tightened where the limits would rise between sub-samples, the LP's are not."""
    jp = JointPath(robot.params, preset(name))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    n = 30
    prof = solve(jp, s_range, limits, "zero", "zero", intervals=n, slope_passes=0)  # the LP's discretisation
    grid = np.linspace(*s_range, n + 1)
    rows_ = stage_rows(jp, grid, optimal.DEFAULT_SUBDIVISIONS, limits)  # the rows before the refinement
    rows, rhs = [], []
    for i in range(n):
        two_d = 2.0 * (grid[i + 1] - grid[i])
        for ak, bk, ck in zip(rows_.a[i], rows_.b[i], rows_.c[i]):  # a x_i + b (x_{i+1} - x_i) / 2 Delta <= c
            row = np.zeros(n + 1)
            row[i] += ak - bk / two_d
            row[i + 1] += bk / two_d
            rows.append(row)
            rhs.append(ck)
    bounds = [(0.0, 0.0)] + [(0.0, None)] * (n - 1) + [(0.0, 0.0)]
    res = linprog(-np.ones(n + 1), A_ub=np.array(rows), b_ub=np.array(rhs), bounds=bounds, method="highs")
    assert res.success
    x = np.array(prof.x)
    scale = np.abs(np.array(rhs)).max()
    assert np.all(np.array(rows) @ x <= np.array(rhs) + 1e-9 * scale)
    lp_period = OptimalProfile(tuple(grid), tuple(res.x)).period()
    assert prof.period() <= lp_period * 1.005
    if name == "sl":  # here the LP's optimum is unique and is ours
        assert np.allclose(x, res.x, atol=1e-7 * max(res.x))


def test_symmetric_path_and_ends_give_a_symmetric_profile(robot):
    jp = JointPath(robot.params, preset("hc"))  # the horizontal circle is symmetric about s = 0
    prof = solve(jp, (-math.pi, math.pi), PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)), "zero", "zero")
    x = np.array(prof.x)
    # Symmetric to the discretisation: the forward pass accelerates greedily, the backward sets brake
    # (with sdd linear in s the accelerating and braking sides differ by up to 0.4 % at a few
    # gridpoints next to a switch, where the slopes are limited to zero).
    assert np.max(np.abs(x - x[::-1])) <= 5e-3 * x.max()
    first = solve(jp, (-math.pi, math.pi), PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)), "zero", "zero", slope_passes=0)
    assert np.max(np.abs(np.array(first.x) - np.array(first.x)[::-1])) <= 1e-3 * x.max()  # constant sdd
    assert prof.period(-math.pi, 0.0) == pytest.approx(prof.period(0.0, math.pi), rel=1e-4)


def test_infeasible_start_velocity_names_the_largest_feasible_value(robot):
    jp = JointPath(robot.params, preset("sl"))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    with pytest.raises(
        InfeasibleError, match=r"start velocity 1.6 is infeasible: .*largest value that can still be braked is 1\.58"
    ):
        solve(jp, (0.45, 0.65), limits, 1.6, "zero", intervals=200)
    short = (0.45, 0.47)  # 2 cm cannot brake 1.5 m/s at 20 rad/s^2
    with pytest.raises(InfeasibleError, match=r"start velocity 1.5 is infeasible: .*braked is 0\.\d+"):
        solve(jp, short, limits, 1.5, "zero", intervals=100)
    with pytest.raises(InfeasibleError, match="end velocity 9 is infeasible: the largest feasible value is 1.25"):
        solve(jp, (0.45, 0.65), PathLimits(QD), "zero", 9.0, intervals=200)
    # The value named is the largest feasible one of the final (refined) problem: just below it plans.
    circle = JointPath(robot.params, preset("hc"))
    with pytest.raises(InfeasibleError) as info:
        solve(circle, (-math.pi, math.pi), limits, 7.854, "zero")
    top = float(str(info.value).rsplit(" ", 1)[1].rstrip(")"))
    assert 4.0 < top < 7.854
    assert solve(circle, (-math.pi, math.pi), limits, top * (1 - 1e-6), "zero").x[0] == pytest.approx(top**2, rel=1e-5)
    with pytest.raises(InfeasibleError):
        solve(circle, (-math.pi, math.pi), limits, top * (1 + 1e-4), "zero")


def test_optimal_profiles_in_scenarios():
    text = """
[limits]
qdd_max = [20.0, 20.0, 20.0]
[[segments]]
path = "sl"
[segments.profile]
method = "optimal"
start = "zero"
end = "boundary"
intervals = 200
"""
    from irb140.planning.plans import plan

    seg = plan(loads_scenario(text)).scenario.segments[0]
    assert seg.profile.method == "optimal" and seg.profile(0.45) == 0.0 and seg.profile(0.65) > 1.0
    with pytest.raises(ScenarioError, match=r"limits.tau_max\[2\] = -1.0: must be positive"):
        loads_scenario(text.replace("qdd_max = [20.0, 20.0, 20.0]", "tau_max = [1.0, 1.0, -1.0]"))
    with pytest.raises(ScenarioError, match="start velocity 3 is infeasible"):
        plan(loads_scenario(text.replace('start = "zero"', "start = 3.0")))  # found as it plans
    with pytest.raises(ScenarioError, match="intervals = 5"):
        loads_scenario(text.replace("intervals = 200", "intervals = 5"))
    with pytest.raises(ScenarioError, match="subdivisions = 1: must be an integer from 2 to 100"):
        loads_scenario(text.replace("intervals = 200", "intervals = 200\nsubdivisions = 1"))


CHAIN = """
[limits]
qdd_max = [20.0, 20.0, 20.0]
[[segments]]
path = "hc"
[segments.profile]
method = "optimal"
start = "zero"
end = "{end}"
intervals = 200
[[segments]]
path = "{second}"
[segments.profile]
method = "optimal"
start = "{start}"
end = "zero"
intervals = 200
"""


def test_connected_optimal_segments_carry_the_largest_feasible_velocity(robot):
    from irb140.planning.plans import plan

    through = plan(loads_scenario(CHAIN.format(end="boundary", second="vc", start="boundary"))).scenario
    stop = plan(loads_scenario(CHAIN.format(end="zero", second="vc", start="zero"))).scenario
    a, b = through.segments
    # The smooth hc -> vc connection is crossed at speed, the tool speed continuous.
    v_a = a.profile(a.s_end) * a.path.speed(a.s_end)
    v_b = b.profile(b.s_start) * b.path.speed(b.s_start)
    assert v_a > 0.5 and v_b == pytest.approx(v_a, rel=1e-9)
    assert plan(through).period < plan(stop).period - 0.1
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    for seg in through.segments:
        jp = JointPath(robot.params, seg.path)
        fine = np.linspace(seg.s_start, seg.s_end, 2001)
        assert max(constraint_ratios(jp, seg.profile, limits, fine).values()) <= 1.0 + 1e-6
    # Into the 90-degree corner of the line, under acceleration limits, the arm must stop.
    corner = plan(loads_scenario(CHAIN.format(end="boundary", second="sl", start="boundary"))).scenario
    a, b = corner.segments
    assert a.profile(a.s_end) == 0.0 and b.profile(b.s_start) == 0.0


@given(
    st.floats(-1.0, 1.0),
    st.floats(0.4, 1.2),
    st.floats(-1.2, -0.3),  # a start configuration (rad)
    st.floats(-0.5, 0.5),
    st.floats(-0.3, 0.3),
    st.floats(-0.3, 0.3),  # its change to the end configuration
    st.floats(5.0, 100.0),
    st.sampled_from(["zero", "boundary"]),
    st.sampled_from(["zero", "boundary"]),
    st.booleans(),
)
@settings(max_examples=25, deadline=None)
def test_any_line_and_limits_give_a_profile_within_every_limit_everywhere(
    q1, q2, q3, d1, d2, d3, qdd, start, end, torque
):
    """A property over random straight lines in the workspace, acceleration limits, optional torque
    limits and end conditions: the profile never exceeds a limit on a grid 100x finer than its own,
    and is no faster than the velocity-only optimum (the closed form)."""
    from irb140 import IRB140
    from irb140.errors import PathError

    robot = IRB140()
    a, b = robot.fk((q1, q2, q3)), robot.fk((q1 + d1, q2 + d2, q3 + d3))
    assume(np.linalg.norm(np.subtract(b, a)) >= 0.05)
    line = Line(tuple(a), tuple(b))
    jp = JointPath(robot.params, line)
    try:
        jp.validate(*line.s_range, samples=201)
    except PathError:
        assume(False)  # leaves the workspace, crosses a limit or a singularity: not this test's subject
    limits = PathLimits(QD, qdd_max=(qdd,) * 3, tau_max=(400.0, 800.0, 200.0) if torque else None)
    prof = solve(jp, line.s_range, limits, start, end, intervals=100)
    dense = np.linspace(*line.s_range, 100 * 100 + 1)
    dense = dense[:-1] + 0.37 * np.diff(dense)
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0 + 1e-6
    assert prof.period() >= velocity_lower_bound(jp, line.s_range) * (1 - 1e-9)


@given(
    st.sampled_from(["hc", "vc", "sl"]),
    st.sampled_from([6, 8, 12, 16, 25, 40, 60, 100, 150]),
    st.floats(5.0, 80.0),
    st.one_of(st.none(), st.floats(0.3, 2.0)),
    st.booleans(),
    st.one_of(st.none(), st.tuples(st.floats(0.5, 2.5), st.floats(2.0, 20.0))),
)
@example("hc", 6, 21.0, 0.3046875, True, None)  # refused on 6 intervals, planned on 24
@settings(max_examples=20, deadline=None)
def test_any_grid_and_limits_give_a_plan_within_every_limit_and_no_slower_than_constant_sdd(
    name, n, qdd, torque, friction, tool
):
    """A property over the three paths, coarse to fine grids and random acceleration, torque (with
    or without friction) and tool limits: the default plan never exceeds a limit on a grid 100x
    finer than its own, nor does the first-order one, and the default is never the slower. A grid
    too coarse for a limit that changes steeply (hc on 6 intervals with torque limits near the
    arm's static needs) is refused, saying to plan on more intervals: four times as many plan."""
    from irb140 import IRB140

    robot = IRB140()
    rng = (0.45, 0.65) if name == "sl" else (-math.pi, math.pi)
    limits = PathLimits(
        QD,
        qdd_max=(qdd,) * 3,
        tau_max=None if torque is None else (300.0 * torque, 600.0 * torque, 150.0 * torque),
        friction=friction,
        tool_speed_max=None if tool is None else tool[0],
        tool_acceleration_max=None if tool is None else tool[1],
    )
    jp = JointPath(robot.params, preset(name))
    try:
        prof = solve(jp, rng, limits, "zero", "zero", intervals=n)
        first = solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0)
    except ProfileError as err:
        assert "plan on more intervals" in str(err) and not isinstance(err, InfeasibleError), err
        n *= 4
        prof = solve(jp, rng, limits, "zero", "zero", intervals=n)
        first = solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0)
    dense = np.linspace(*rng, 100 * n + 1)
    dense = np.concatenate([dense, dense[:-1] + 0.37 * np.diff(dense)])
    for plan in (prof, first):
        assert max(constraint_ratios(jp, plan, limits, dense).values()) <= 1.0
    assert prof.period() <= first.period() * (1.0 + 1e-12)


def test_the_refinement_cap_leaves_the_judgement_to_the_dense_check(robot, caplog, monkeypatch):
    """With no refinement the dense check's re-plans still bring every limit within its true value:
    the plan holds densely, and nothing is logged as a warning (a plan is within its limits or refused)."""
    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits((3.4907, 3.4907, 4.5379), qdd_max=(20.0, 20.0, 20.0))
    monkeypatch.setattr(optimal, "REFINEMENTS", 0)
    with caplog.at_level("WARNING", logger="irb140.planning.topp.optimal"):
        prof = optimal.solve(jp, (-3.14159, 3.14159), limits, start="zero", end="zero", slope_passes=0)
    assert not caplog.records
    dense = np.linspace(-3.14159, 3.14159, 40001)
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0 + 1e-9


# -- Tool-space limits -------------------------------------------------------------------------

LOOSE_JOINTS = (50.0, 50.0, 50.0)  # rad/s: the joints never bind, the tool does


@pytest.mark.parametrize("v_max, a_max", [(0.5, 5.0), (1.0, 5.0), (2.5, 20.0)])
def test_tool_limits_on_a_line_give_the_closed_form_trapezoid(robot, v_max, a_max):
    # On a straight line |p'| = 1 (s = x, m) and p'' = 0: the fastest motion from rest to rest
    # accelerates at a_max, cruises at v_max if it gets there, and brakes at a_max.
    line = preset("sl")
    length = 0.2
    peak = math.sqrt(a_max * length)
    exact = 2.0 * math.sqrt(length / a_max) if peak <= v_max else length / v_max + v_max / a_max
    limits = PathLimits(LOOSE_JOINTS, tool_speed_max=v_max, tool_acceleration_max=a_max)
    prof = solve(JointPath(robot.params, line), line.s_range, limits, start="zero", end="zero", intervals=400)
    assert exact <= prof.period() <= exact * (1 + 2e-3)
    s = np.linspace(*line.s_range, 40001)
    ratios = constraint_ratios(JointPath(robot.params, line), prof, limits, s)
    assert ratios["tool speed"] <= 1.0 and ratios["tool acceleration"] <= 1.0


@pytest.mark.parametrize(
    "qdd_max", [None, (20.0, 20.0, 20.0)], ids=["joint velocity", "joint velocity and acceleration"]
)
@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_the_data_sheet_tool_limits_hold_everywhere_and_are_reported_binding(robot, name, qdd_max):
    from irb140.planning.topp.limit_ratios import binding_constraints

    path = preset(name)
    s_range = (0.45, 0.65) if name == "sl" else (-3.14159, 3.14159)
    jp = JointPath(robot.params, path)
    limits = PathLimits(robot.params.qd_max, qdd_max, tool_speed_max=2.5, tool_acceleration_max=20.0)
    prof = solve(jp, s_range, limits, start="zero", end="zero")
    dense = np.linspace(*s_range, 100 * (len(prof.grid) - 1) + 1)
    ratios = constraint_ratios(jp, prof, limits, dense)
    assert max(ratios.values()) <= 1.0, ratios
    # The norm, not each axis: the tool's acceleration vector itself stays within 20 m/s^2.
    _, dp, ddp = path.derivatives_batch(dense)
    accel = dp * prof.acceleration(dense)[:, None] + ddp * (prof(dense) ** 2)[:, None]
    assert np.linalg.norm(accel, axis=1).max() <= 20.0
    if qdd_max is None:  # with the joints' accelerations free, the tool's binds
        assert "tool acceleration" in {run["constraint"] for run in binding_constraints(jp, prof, limits)}
        assert ratios["tool acceleration"] > 0.999
    # Stricter tool limits only slow the motion down.
    joint_only = solve(jp, s_range, PathLimits(robot.params.qd_max, qdd_max), start="zero", end="zero")
    assert prof.period() >= joint_only.period() * (1 - 1e-9)


def _slsqp_period(robot, path, s_range, n, qd_max, v_max, a_max):
    """scipy's SLSQP on our discretisation (x at the gridpoints, constant sdd per interval, every
    limit at the ends and the middle of each interval), with the tool acceleration's norm written
    as the nonlinear constraint it is, ``|p' u + p'' x(s)|^2 <= a^2``, and zero ends."""
    from scipy.optimize import minimize

    jp = JointPath(robot.params, path)
    grid = np.linspace(*s_range, n + 1)
    delta = grid[1] - grid[0]
    samples = [(i, f) for i in range(n) for f in (0.0, 0.5, 1.0)]
    s = np.array([grid[i] + f * delta for i, f in samples])
    _, dq, _ = jp.sample(s)
    _, dp, ddp = path.derivatives_batch(s)
    qd = np.asarray(qd_max)

    def x_and_u(z):
        x = np.concatenate([[0.0], z, [0.0]])
        u = np.diff(x) / (2.0 * delta)
        return x, np.array([x[i] + 2.0 * f * delta * u[i] for i, f in samples]), np.array([u[i] for i, _ in samples])

    def period(z):
        x = np.sqrt(np.maximum(x_and_u(z)[0], 0.0))
        return float(np.sum(2.0 * delta / np.maximum(x[:-1] + x[1:], 1e-12)))

    def constraints(z):
        _, xs, us = x_and_u(z)
        joint = (qd**2)[None, :] - dq**2 * xs[:, None]
        speed = v_max**2 - np.sum(dp**2, axis=1) * xs
        accel = a_max**2 - np.sum((dp * us[:, None] + ddp * xs[:, None]) ** 2, axis=1)
        # (x >= 0 at the samples follows from the bounds; at the two ends it is a row of zeros,
        # whose gradient is zero too: SLSQP's subproblem then fails on the rounding of its BLAS.)
        return np.concatenate([joint.ravel(), speed, accel])

    res = minimize(
        period,
        np.full(n - 1, 0.5),
        method="SLSQP",
        constraints=[{"type": "ineq", "fun": constraints}],
        bounds=[(1e-9, None)] * (n - 1),
        options={"maxiter": 1000, "ftol": 1e-12},
    )
    assert constraints(res.x).min() >= -1e-6  # a feasible point, whatever SLSQP's own verdict
    return res.fun


@pytest.mark.parametrize(
    "name, v_max, a_max", [("hc", 2.5, 20.0), ("hc", 1.0, 5.0), ("vc", 2.5, 20.0), ("sl", 1.0, 5.0)]
)
def test_tool_limits_against_an_independent_nonlinear_program_on_a_coarse_grid(robot, name, v_max, a_max):
    path = preset(name)
    s_range = (0.45, 0.65) if name == "sl" else (-3.0, 3.0)
    n = 16
    reference = _slsqp_period(robot, path, s_range, n, LOOSE_JOINTS, v_max, a_max)
    limits = PathLimits(LOOSE_JOINTS, tool_speed_max=v_max, tool_acceleration_max=a_max)
    jp = JointPath(robot.params, path)
    same = solve(jp, s_range, limits, start="zero", end="zero", intervals=n, slope_passes=0).period()
    # On the same discretisation (constant sdd per interval) ours also keeps the limits between
    # the samples and imposes the norm through an inscribed polygon (at most 0.38 % of the bound):
    # never faster than the exact program, within 0.2 %.
    assert reference * (1 - 1e-6) <= same <= reference * 1.002, (same, reference)
    # With sdd linear in s on each interval (the default) the profile is faster still.
    assert solve(jp, s_range, limits, start="zero", end="zero", intervals=n).period() <= same


def test_joint_and_tool_limits_against_the_nonlinear_program_where_the_greedy_pass_is_not_optimal(robot):
    # With rows at interior sub-samples a higher x_i can force a lower x_i+1: the greedy forward
    # pass planned this case 14 % above the exact program (issue 13); coarse grids now start from
    # the first-order problem's exact optimum (issue 29).
    path = preset("hc")
    reference = _slsqp_period(robot, path, (-3.0, 3.0), 16, robot.params.qd_max, 2.5, 1e3)
    limits = PathLimits(robot.params.qd_max, tool_speed_max=2.5)
    ours = solve(
        JointPath(robot.params, path), (-3.0, 3.0), limits, start="zero", end="zero", intervals=16, slope_passes=0
    ).period()
    # Ours also holds the limits between SLSQP's three samples per interval: never faster, and
    # within 0.5 % of it.
    assert reference * (1 - 1e-6) <= ours <= reference * 1.005, (ours, reference)


# -- Profiles whose path acceleration varies along each interval -------------------------------


def _curved_profile(start_at_rest: bool = True, curvature: bool = False, end_at_rest: bool = False) -> OptimalProfile:
    """sdd linear in s on each interval (``curvature``: of degree two, on the intervals at rest
    too, where sdd leaves and reaches rest)."""
    grid = np.linspace(0.0, 2.0, 9)
    x = np.array([0.0 if start_at_rest else 0.3, 0.8, 1.5, 2.0, 2.2, 2.1, 1.6, 0.9, 0.0 if end_at_rest else 0.25])
    w = np.array([3.0, -2.0, 1.5, -4.0, 0.0, 2.5, -1.0, 0.5])
    v = np.array([6.0, -9.0, 12.0, 0.0, -15.0, 8.0, 20.0, -7.0])
    return OptimalProfile(tuple(grid), tuple(x), w=tuple(w), v=tuple(v) if curvature else None)


def test_curvature_on_an_interval_at_rest_must_leave_and_reach_rest():
    """On an interval at rest at an end, curved sdd is allowed where the motion leaves rest
    (sdd > 0 there) or comes to rest (sdd < 0 there); not where it would stay, nor at rest at both ends."""
    grid = (0.0, 1.0, 2.0)
    OptimalProfile(grid, (0.0, 1.0, 0.5), v=(1.0, 0.0))  # sdd(0) = 0.5 + 1/6 > 0
    with pytest.raises(ProfileError, match=r"must leave or reach rest there \(interval 0: sdd -0.5 at its start"):
        OptimalProfile(grid, (0.0, 1.0, 0.5), v=(-6.0, 0.0))
    OptimalProfile(grid, (0.5, 1.0, 0.0), v=(0.0, -1.0))  # sdd(2) = -0.5 - 1/6 < 0
    with pytest.raises(ProfileError, match="interval 1"):
        OptimalProfile(grid, (0.5, 1.0, 0.0), v=(0.0, 6.0))
    # A slope alone obeys the same rule (x would dip below zero before the end, never reaching it).
    OptimalProfile(grid, (0.5, 1.0, 0.0), w=(0.0, 0.5))  # sdd(2) = -0.5 + 0.25 < 0
    with pytest.raises(ProfileError, match="interval 1"):
        OptimalProfile(grid, (0.5, 1.0, 0.0), w=(0.0, 2.0))  # sdd(2) = -0.5 + 1 > 0
    with pytest.raises(ProfileError, match="interval 0"):
        OptimalProfile(grid, (0.0, 0.0, 0.5), v=(1.0, 0.0))  # at rest at both ends


@pytest.mark.parametrize("curvature", [False, True], ids=["sdd linear", "sdd quadratic"])
def test_a_curved_profile_is_continuous_and_its_acceleration_is_half_the_slope_of_x(curvature):
    prof = _curved_profile(curvature=curvature)
    s = np.linspace(0.0, 2.0, 4001)[1:-1]
    x = prof(s) ** 2
    h = 1e-6
    slope = (prof(s + h) ** 2 - prof(s - h) ** 2) / (4 * h)  # d(sd^2)/ds / 2 = sdd
    inside = np.abs((s * 4.0) - np.round(s * 4.0)) > 1e-3  # away from the gridpoints (kinks of sdd)
    assert np.allclose(prof.acceleration(s)[inside], slope[inside], atol=1e-6)
    rate = (prof.acceleration(s + h) - prof.acceleration(s - h)) / (2 * h) * prof(s)  # d sdd / dt
    assert np.allclose(prof.jerk(s)[inside], rate[inside], atol=1e-5)
    assert np.allclose(prof(np.asarray(prof.grid)) ** 2, prof.x)  # through the gridpoints
    assert np.all(x >= 0.0)
    for v in s[::97]:
        h_, dh = prof.evaluate(float(v))
        assert h_ == pytest.approx(float(prof(v))) and dh * h_ == pytest.approx(float(prof.acceleration(v)), abs=1e-12)


@pytest.mark.parametrize("curvature", [False, True], ids=["sdd linear", "sdd quadratic"])
def test_a_curved_profile_period_matches_adaptive_quadrature(curvature):
    prof = _curved_profile(curvature=curvature)
    for lo, hi in ((0.0, 2.0), (0.1, 1.37), (0.6, 0.61), (1.0, 2.0)):
        exact = sum(
            quad(lambda s: 1.0 / float(prof(s)), a, b, epsabs=0.0, epsrel=1e-13, limit=200)[0]
            for a, b in zip(
                *(lambda p: (p[:-1], p[1:]))(np.unique(np.clip(np.concatenate([[lo, hi], prof.grid]), lo, hi)))
            )
        )
        assert prof.period(lo, hi) == pytest.approx(exact, rel=1e-10), (lo, hi)


@pytest.mark.parametrize("curvature", [False, True], ids=["sdd linear", "sdd quadratic"])
@pytest.mark.parametrize("at_rest", [True, False])
@pytest.mark.parametrize("end_at_rest", [False, True], ids=["moving end", "end at rest"])
def test_a_curved_profile_time_law_matches_the_ode(at_rest, curvature, end_at_rest):
    # s'' = sdd(s) from the start, integrated by scipy at tight tolerance, against advance(); the
    # intervals at rest curved too (the time law inverts their exact time there).
    from scipy.integrate import solve_ivp

    prof = _curved_profile(at_rest, curvature, end_at_rest)
    dt = 0.004
    s, t = prof.s_start, 0.0
    sol = solve_ivp(
        lambda _t, y: [y[1], float(prof.acceleration(y[0]))],
        (0.0, 2.5),
        [s, float(prof(s))],
        method="DOP853",
        rtol=1e-12,
        atol=1e-13,
        dense_output=True,
        max_step=1e-3,
    )
    for _ in range(1000):
        if s >= prof.s_end:
            break
        s, t = prof.advance(s, dt), t + dt
        # (Where the profile ends at rest the ODE's solution turns back there after the period.)
        if t < min(sol.t[-1], prof.period()) and sol.sol(t)[0] < prof.s_end - 1e-6:
            assert s == pytest.approx(sol.sol(t)[0], abs=2e-9), t
    # The time law arrives at the end at the profile's period.
    assert abs(t - prof.period()) <= dt + 1e-9


@pytest.mark.parametrize("name", ["hc", "vc"])
def test_the_default_plan_is_within_1e_4_of_the_converged_period_and_converges_fast(robot, name):
    # The converged period: Richardson extrapolation of the first-order discretisation (constant
    # sdd per interval, error ~ C / N) at 4000 and 8000 intervals (toppra agrees to 5e-6).
    jp = JointPath(robot.params, preset(name))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    rng = (-math.pi, math.pi)
    t4, t8 = (solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0).period() for n in (4000, 8000))
    converged = 2.0 * t8 - t4

    def error(n, passes=None):
        return solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=passes).period() / converged - 1.0

    first, second, third = error(200, 0), error(200, 1), error(200)
    assert 0.0 < second < first / 3.5  # sdd linear in s (van Leer's slopes): 4.2-4.5x smaller
    assert 0.0 < third < 1e-4  # switches on gridpoints, sdd along the binding limits: 4.4e-5 (hc), 1.9e-5 (vc)
    assert third / error(400) > 3.5  # first order would halve it, second order quarter it


def test_under_torque_limits_the_default_plan_is_within_1e_4_of_the_converged_period(robot):
    """hc under rigid-body torque limits (the case of benchmarks/topp_fair.py): the default grid's
    period within 1e-4 of the Richardson extrapolation of the first-order periods, every limit
    held on a grid a hundred times finer, and both better than the first-order plan's. 168 of the
    200 intervals ride a joint velocity limit there: the velocity rows between sub-samples must
    bound the shaped x by the bound curve, not by its tangents (that took the error to 2e-4)."""
    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=False)
    rng = (-math.pi, math.pi)
    t4, t8 = (solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0).period() for n in (4000, 8000))
    converged = 2.0 * t8 - t4
    prof = solve(jp, rng, limits, "zero", "zero")
    first = solve(jp, rng, limits, "zero", "zero", slope_passes=0)
    assert 0.0 < prof.period() / converged - 1.0 < 1e-4  # 7.5e-5
    assert prof.period() / converged - 1.0 < (first.period() / converged - 1.0) / 4.0  # first order: 5.4e-4
    dense = np.linspace(*rng, 100 * len(prof.grid) + 1)
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0


@pytest.mark.parametrize(
    "name, limits, n",
    [
        ("hc", PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)), 40),
        ("vc", PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)), 16),
        ("hc", PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=False), 50),
    ],
)
def test_on_coarse_grids_the_shaped_plan_is_never_slower_than_constant_sdd(robot, name, limits, n):
    """Where the binding limits change abruptly between coarse gridpoints (hc's zero-inertia
    point under torque limits), the shaped passes can plan slower than the first-order profile
    (by 0.9 % on hc under torque limits at 50 intervals, before the first-order plan was kept as a
    candidate); the default plan is the faster of the two, and holds every limit."""
    jp = JointPath(robot.params, preset(name))
    rng = (-math.pi, math.pi)
    prof = solve(jp, rng, limits, "zero", "zero", intervals=n)
    first = solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0)
    assert prof.period() <= first.period() * (1.0 + 1e-12)
    dense = np.linspace(*rng, 100 * n + 1)
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0


def test_where_the_last_shape_pass_fails_its_checks_the_pass_before_it_is_planned(robot):
    """hc at 60 intervals: the last pass's shapes exhaust the dense check's re-plans, and the plan
    fell back to the slope pass alone (period error 9.0e-3, against 4.3e-3 at 50 intervals). The
    pass before it is planned instead: the default plan is as short as three passes' (3.2e-3)."""
    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    rng = (-math.pi, math.pi)
    default = solve(jp, rng, limits, "zero", "zero", intervals=60)
    three = solve(jp, rng, limits, "zero", "zero", intervals=60, slope_passes=3)
    assert default.period() <= three.period() * (1.0 + 1e-12)
    assert default.period() < solve(jp, rng, limits, "zero", "zero", intervals=60, slope_passes=1).period() * (
        1.0 - 1e-3
    )


@pytest.mark.parametrize("name, n, passes", [("hc", 16, 0), ("vc", 8, 0), ("hc", 30, None)])
def test_first_order_plans_hold_every_limit_on_coarse_grids_too(robot, name, n, passes):
    """Constant sdd per interval, refined by the rows' three-point model of each limit, is exact
    only to third order in the sub-samples' spacing: on coarse grids a joint acceleration peaked
    between them above its bound (by 0.51 % on hc at 16 intervals, 0.26 % on vc at 8, and 0.074 %
    in hc's default plan at 30 intervals, where the shaped passes fell back on it). The first-order
    profile is checked densely like a shaped one, and holds every limit on a grid 100x finer."""
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    jp = JointPath(robot.params, preset(name))
    rng = (-math.pi, math.pi)
    prof = solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=passes)
    dense = np.linspace(*rng, 100 * n + 1)
    dense = np.concatenate([dense, dense[:-1] + 0.37 * np.diff(dense)])
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0


def test_on_a_very_coarse_grid_the_dense_check_takes_more_points_per_interval(robot):
    """vc under torque limits with friction on 12 intervals (0.52 rad each): with 17 points per
    interval, joint 1's velocity peaked between two of them, 1.7e-6 above its bound, where the
    quadratic through three points stayed below. The check now takes at least 800 points on the
    path, and the plan holds every limit on a grid 100x finer."""
    limits = PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=True)
    jp = JointPath(robot.params, preset("vc"))
    rng = (-math.pi, math.pi)
    prof = solve(jp, rng, limits, "zero", "zero", intervals=12)
    dense = np.linspace(*rng, 100 * 13 + 1)
    dense = np.concatenate([dense, dense[:-1] + 0.37 * np.diff(dense)])
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0
    assert optimal._check_points(12) * 12 >= optimal.CHECK_POINTS_TOTAL
    assert optimal._check_points(200) == optimal.SLOPE_CHECK_POINTS  # the default grid's check is unchanged


def test_a_velocity_limit_found_above_its_bound_densely_is_cut_enough_to_hold(robot, caplog, monkeypatch):
    """An arc passing near the base axis under torque limits with friction, from and to the
    boundary velocity, on 8 intervals: the profile comes to rest mid-path, and after it joint 1's
    velocity peaks between sub-samples where its bound curve dips. The dense check's re-plans cut
    every row of the stage by 1.5 times the excess of the limit's ratio; a velocity row bounds
    the square of the ratio, so that cut took only three quarters of the excess away each time,
    and four re-plans left it 2.7e-5 above its bound (with a warning). It now holds, silently."""
    from irb140.path.paths import circle_through

    arc = circle_through((0.2053, 0.1458, 1.136), (0.1604, 0.187, 1.1108), (0.1816, -0.0104, 1.1205))
    jp = JointPath(robot.params, arc)
    limits = PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=True)
    # The greedy pass's start (the exact first-order optimum does not rest mid-path, and holds too)
    exact = solve(jp, arc.s_range, limits, "boundary", "boundary", intervals=8)
    monkeypatch.setattr(optimal, "chain_optimum", lambda rows, x: x)
    with caplog.at_level(logging.WARNING):
        prof = solve(jp, arc.s_range, limits, "boundary", "boundary", intervals=8)
    assert "still rises" not in caplog.text
    assert min(prof.x) == 0.0  # at rest mid-path
    dense = np.linspace(*arc.s_range, 100 * 8 + 1)
    dense = np.concatenate([dense, dense[:-1] + 0.37 * np.diff(dense)])
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0
    assert max(constraint_ratios(jp, exact, limits, dense).values()) <= 1.0 and exact.period() <= prof.period()


def test_the_squared_rows_are_the_velocity_and_tool_speed_rows(robot):
    """StageRows.squared: the joint velocity rows, the tool speed row (its two unused columns are
    rows 0 <= 1, left so too) and the velocity rows between sub-samples; not the acceleration,
    torque or tool acceleration rows, nor x >= 0."""
    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(
        QD, qdd_max=(20.0,) * 3, tau_max=(300.0, 600.0, 150.0), tool_speed_max=2.5, tool_acceleration_max=20.0
    )
    rows = stage_rows(jp, np.linspace(-math.pi, math.pi, 11), 2, limits)
    families = rows.blocks // (3 * rows.samples)
    flags = rows.squared[: rows.blocks].reshape(families, rows.samples, 3)
    assert flags.shape[0] == 1 + 2 + 2 + 1 + 6  # velocity, q'' +-, tau +-, tool speed, 18 facets in 6 groups
    assert flags[0].all() and not flags[1:5].any() and flags[5].all() and not flags[6:].any()
    assert rows.squared[rows.blocks : -2].all() and not rows.squared[-2:].any()


AXIS_ARC = (
    (-0.0984, -0.1253, 1.1168),
    (-0.0052, -0.1986, 1.1212),
    (0.0009, 0.0024, 1.1381),
)  # ends 2.6 mm off the axis


@pytest.mark.parametrize(
    "n, reason",
    [
        (120, "the limits cannot be held between its sub-samples"),
        (200, "the profile comes to rest inside segment 0 at s = 4.37791 and never reaches its end"),
    ],
)
def test_a_plan_that_cannot_reach_the_end_on_its_grid_is_an_error_not_a_profile(robot, n, reason, monkeypatch):
    """An arc ending 2.6 mm from the base axis (the path validates: its manipulability stays
    above the threshold) under tool limits. Near the axis joint 1's velocity bound falls by two
    orders of magnitude over the last intervals, and x, linear on them, cannot follow it: the
    greedy pass takes x_i at its largest, which forces x_i+1 to rest. On 200 intervals the plan
    came to rest there for good (a period of 4.8e6 s, reported feasible); on 120 the rows
    tightened between sub-samples left no profile ("end velocity zero cannot be reached", which
    was not the reason). Both now fail with the reason and the remedy; 400 intervals plan."""
    from irb140.path.paths import circle_through

    arc = circle_through(*AXIS_ARC)
    jp = JointPath(robot.params, arc)
    jp.validate(*arc.s_range)
    limits = PathLimits(QD, tool_speed_max=0.5, tool_acceleration_max=2.0)
    # From the first-order problem's exact optimum (the planner's start) these grids plan and
    # hold every limit; the greedy pass's start shows the failures, which must be errors.
    exact = solve(jp, arc.s_range, limits, "zero", "zero", intervals=n)
    fine = np.linspace(*arc.s_range, 100 * n + 1)
    assert math.isfinite(exact.period()) and max(constraint_ratios(jp, exact, limits, fine).values()) <= 1.0
    monkeypatch.setattr(optimal, "chain_optimum", lambda rows, x: x)
    with pytest.raises(
        ProfileError, match=rf"{re.escape(reason)} on this grid of {n} intervals.*plan on more intervals"
    ):
        solve(jp, arc.s_range, limits, "zero", "zero", intervals=n)
    prof = solve(jp, arc.s_range, limits, "zero", "zero", intervals=400)
    assert math.isfinite(prof.period()) and min(prof.x[1:-1]) > 0.0
    dense = np.linspace(*arc.s_range, 100 * 400 + 1)
    assert max(constraint_ratios(jp, prof, limits, dense).values()) <= 1.0


def test_a_coarse_plan_that_stops_on_its_way_says_so(robot, caplog, monkeypatch):
    """hc under q'' <= 20 rad/s^2 on 8 intervals, constant sdd: the greedy pass passes through rest
    at an interior gridpoint (it goes on: the period is finite), which the optimum never does; a
    warning says where, and what to do. The first-order problem's exact optimum (what a plan
    without shape passes returns) does not stop, and is faster."""
    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(QD, qdd_max=(20.0,) * 3)
    exact = solve(jp, (-math.pi, math.pi), limits, intervals=8, slope_passes=0)
    assert min(exact.x[1:-1]) > 0.1 * max(exact.x)
    monkeypatch.setattr(optimal, "chain_optimum", lambda rows, x: x)  # the greedy pass's x
    with caplog.at_level(logging.WARNING):
        prof = solve(jp, (-math.pi, math.pi), limits, intervals=8, slope_passes=0)
    assert math.isfinite(prof.period()) and min(prof.x[1:-1]) <= optimal.STUCK * max(prof.x)  # 0 (4e-14 in numpy)
    assert "segment 0 comes to rest at s = " in caplog.text and "plan on more intervals" in caplog.text
    assert exact.period() < prof.period()


def test_the_dense_check_s_points_stay_in_their_interval_on_fine_grids():
    """The last point of each interval sits a hair inside it (sdd jumps at a gridpoint). On 4000
    intervals of sl, 1e-12 of an interval is below the floats' spacing: the point rounded onto the
    next gridpoint, took the next interval's sdd, and the check saw a 4 % excess that is not there."""
    grid = np.linspace(0.45, 0.65, 4001)
    points = optimal._dense_points(grid, optimal.SLOPE_CHECK_POINTS)
    owner = np.searchsorted(grid, points, side="right") - 1  # bisect_right's interval, as the profile finds it
    np.testing.assert_array_equal(owner, np.repeat(np.arange(4000), optimal.SLOPE_CHECK_POINTS + 1))


def test_stage_rows_on_a_non_uniform_grid_are_each_interval_s_own(robot):
    """A grid with moved gridpoints (switches.aligned_grid): every stage's rows are those of its
    interval planned alone (a one-interval grid, uniform); a grid that does not increase is refused."""
    jp = JointPath(robot.params, preset("sl"))
    limits = PathLimits((3.0, 3.0, 3.0), qdd_max=(20.0, 20.0, 20.0), tau_max=(300.0, 600.0, 150.0))
    grid = np.array([0.45, 0.5, 0.6, 0.65])
    rows = stage_rows(jp, grid, 3, limits)
    for i in range(3):
        alone = stage_rows(jp, grid[i : i + 2], 3, limits)
        width = rows.blocks  # (the velocity rows between samples depend only on the interval too)
        np.testing.assert_allclose(rows.a[i, :width], alone.a[0, :width], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rows.b[i], alone.b[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rows.c[i], alone.c[0], rtol=1e-12, atol=1e-14)
        np.testing.assert_allclose(rows.offset[i], alone.offset[0], rtol=1e-12, atol=1e-15)
    with pytest.raises(ProfileError, match="increasing grid"):
        stage_rows(jp, np.array([0.45, 0.6, 0.5, 0.65]), 2, limits)


def test_a_straight_line_from_rest_to_rest_is_planned_within_5e_7_at_the_default_grid(robot):
    """sl with q'' <= 20 rad/s^2 and zero ends: the default grid's period against the converged one
    (Richardson extrapolation of the first-order periods at 4000 and 8000 intervals). The end
    intervals' sdd slopes carry it (with zero slopes there the error was 1.6e-4), and the braking
    arc's last intervals, which no row of their own binds, follow that arc's limit (without, 2.4e-6).
    The reference itself is good to about 1e-7."""
    jp = JointPath(robot.params, preset("sl"))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    rng = (0.45, 0.65)
    t4, t8 = (solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0).period() for n in (4000, 8000))
    converged = 2.0 * t8 - t4
    profile = solve(jp, rng, limits, "zero", "zero")
    assert profile.w is not None  # the shaped passes were kept
    assert abs(profile.period() / converged - 1.0) <= 5e-7
    s = np.linspace(*rng, 100 * (len(profile.grid) - 1) + 1)
    assert max(constraint_ratios(jp, profile, limits, s).values()) <= 1.0


@pytest.mark.parametrize("name, rng", [("sl", (0.45, 0.65)), ("hc", (-math.pi, math.pi))])
def test_the_time_law_runs_forward_to_the_rest_end_at_the_planned_period(robot, name, rng):
    """The slope pass brakes to rest with sdd linear in s on the last interval: the closed-form
    time law (what the trajectory unit follows) must stop at the end, not turn back, and take
    the planned period to get there."""
    jp = JointPath(robot.params, preset(name))
    profile = solve(jp, rng, PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)), "zero", "zero")
    assert profile.w is not None and profile.w[-1] != 0.0
    dt, s, t = 0.004, profile.s_start, 0.0
    while s < profile.s_end and t < 2.0 * profile.period():
        nxt = profile.advance(s, dt)
        assert nxt >= s
        s, t = nxt, t + dt
    assert s == profile.s_end
    assert profile.period() <= t < profile.period() + dt


@pytest.mark.parametrize("name", ["hc", "vc", "tilted arc"])
def test_with_friction_the_plan_is_at_a_limit_almost_everywhere(robot, name):
    """Friction's torque is exact in the rows (the viscous term linearised at the solution, to a
    fixed point; Coulomb's sign exact but at reversals): under torque limits with friction a
    time-optimal plan is at some limit on every interval, within 1e-3 on at least 96 % of them
    (the rest are switches and Coulomb reversals, where the torque limit jumps). With the viscous
    torque at its largest (the safe side the rows had before issue 29) only 82-96 % were, some
    13-17 % below their limit."""
    path = (
        CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0))
        if name == "tilted arc"
        else preset(name)
    )
    jp = JointPath(robot.params, path)
    limits = PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=True)
    n = 200
    prof = solve(jp, path.s_range, limits, "zero", "zero", intervals=n)
    grid = np.asarray(prof.grid)
    inside = np.linspace(grid[:-1], grid[1:], 101)[1:-1].T.ravel()  # 99 points inside each interval
    ratios = joint_ratios(jp, prof, limits, inside)
    tightest = np.max([np.asarray(v).reshape(n, 99).max(axis=1) for v in ratios.values()], axis=0)
    assert tightest.max() <= 1.0 + 1e-6
    # (the lowest, 0.93-0.95 of a limit, are the switch intervals beside hc's Coulomb reversals)
    assert np.mean(tightest >= 0.999) >= 0.96 and tightest.min() >= 0.9, np.sort(tightest)[:8]

"""Jerk- and torque-rate-limited profiles against independent truths.

The classic seven-phase closed form where Phi is linear in s; scipy's SLSQP on a coarse grid with
the exact (non-convex) jerk constraint; dense checks of every limit; the time law against the
period; infeasible requests.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize

from irb140.errors import InfeasibleError, ProfileError, ScenarioError
from irb140.model.parameters import QD_MAX, RobotParameters
from irb140.path.joint_path import JointPath
from irb140.path.paths import CircleArc, preset
from irb140.planning.topp import jerk, jerk_program
from irb140.planning.topp.limit_ratios import constraint_ratios, joint_ratios
from irb140.planning.topp.optimal import PathLimits, solve
from irb140.scenario import loads_scenario as parse_scenario

#: A horizontal arc centred on joint 1's axis: q1 = s, q2 and q3 fixed (Phi' = (1, 0, 0)).
ARC = CircleArc(
    center=(0.0, 0.0, 0.5), radius=0.6, normal=(0.0, 0.0, 1.0), zero_direction=(1.0, 0.0, 0.0), s_range=(-2.5, 2.5)
)


@pytest.fixture(scope="module")
def arc() -> JointPath:
    return JointPath(RobotParameters(), ARC)


def test_the_seven_phase_period_is_its_jerk_signal_integrated_and_refuses_what_it_cannot_be():
    # Independent of the closed form's algebra: the jerk signal +j, 0, -j (reaching a, then v),
    # integrated twice on a fine grid; the cruise covers what the two (mirror) ramps leave.
    d, v, a, j = 5.0, 3.0, 20.0, 400.0
    dt = 1e-6
    t_jerk, t_const = a / j, v / a - a / j
    jerk_signal = np.concatenate(
        [np.full(round(t_jerk / dt), j), np.zeros(round(t_const / dt)), np.full(round(t_jerk / dt), -j)]
    )
    acc = np.cumsum(jerk_signal) * dt
    vel = np.cumsum(acc) * dt
    assert vel[-1] == pytest.approx(v, rel=1e-4) and acc[-1] == pytest.approx(0.0, abs=1e-6 * a)
    ramp_distance, ramp_time = float(np.sum(vel) * dt), len(jerk_signal) * dt
    integrated = 2.0 * ramp_time + (d - 2.0 * ramp_distance) / v
    assert jerk.seven_phase_period(d, v, a, j) == pytest.approx(integrated, rel=1e-5)
    # j -> infinity: the trapezoid d/v + v/a.
    assert jerk.seven_phase_period(d, v, a, 1e12) == pytest.approx(d / v + v / a, rel=1e-10)
    with pytest.raises(ValueError, match="never reached"):
        jerk.seven_phase_period(d, v, a, 100.0)
    with pytest.raises(ValueError, match="never cruises"):
        jerk.seven_phase_period(0.3, v, a, j)


def test_the_arc_moves_joint_1_alone(arc):
    _, dq, ddq, dddq = arc.sample3(np.linspace(-2.5, 2.5, 11))
    assert np.allclose(dq, [1.0, 0.0, 0.0], atol=1e-12)
    assert np.allclose(ddq, 0.0, atol=1e-12) and np.allclose(dddq, 0.0, atol=1e-12)


@pytest.mark.parametrize("j_max, gives_away", [(200.0, 2.5e-4), (1000.0, 1.5e-4)])
def test_the_seven_phase_closed_form_where_phi_is_linear(arc, j_max, gives_away):
    v, a = QD_MAX[0], 20.0
    exact = jerk.seven_phase_period(5.0, v, a, j_max)
    limits = PathLimits(QD_MAX, qdd_max=(a,) * 3, qddd_max=(j_max,) * 3)
    prof = jerk.solve(arc, ARC.s_range, limits)
    # Never faster than the optimum; the discretisation (and the 1e-4 planning margin) gives away
    # 1.6e-4 and 0.8e-4 on the default grid: 3.4e-4 and 2.0e-4 without the split at the switches,
    # 3.7e-3 with sdd linear in s on every interval.
    assert exact * (1.0 - 1e-6) <= prof.period() <= exact * (1.0 + gives_away)
    s = np.linspace(-2.5, 2.5, 50001)
    ratios = joint_ratios(arc, prof, limits, s)
    assert max(float(v.max()) for v in ratios.values()) <= 1.0
    assert ratios["jerk 1"].max() > 0.99  # the jerk limit binds
    # Zero ends: at rest and at zero path acceleration.
    assert prof(-2.5) == 0.0 and prof.acceleration(-2.5) == 0.0 and prof.acceleration(2.5) == 0.0


def test_the_seven_phase_closed_form_is_approached_as_the_grid_is_refined(arc):
    """The excess over the closed form falls with N (it rose, 3.7e-3 to 4.8e-3 from 100 to 800
    intervals, with sdd linear in s); under 2e-4 at 400 intervals."""
    v, a, j_max = QD_MAX[0], 20.0, 200.0
    exact = jerk.seven_phase_period(5.0, v, a, j_max)
    limits = PathLimits(QD_MAX, qdd_max=(a,) * 3, qddd_max=(j_max,) * 3)
    excess = [jerk.solve(arc, ARC.s_range, limits, intervals=n).period() / exact - 1.0 for n in (100, 200, 400)]
    assert all(0.0 < later < earlier for earlier, later in zip(excess, excess[1:])), excess
    assert excess[-1] <= 2e-4, excess


def test_slsqp_with_the_exact_jerk_constraint_on_a_coarse_grid_finds_nothing_faster(arc, monkeypatch):
    """The same discretisation (x and sdd at gridpoints, sdd linear in s: the planner's sequence
    of programs with its shapes and splits switched off), the exact constraint |sqrt(x) sdd'| <= j
    at the samples, solved by SLSQP from our solution and from a slow start."""
    n, m, v, a, j_max, ends = 12, 2, QD_MAX[0], 20.0, 100.0, 1.0
    limits = PathLimits(QD_MAX, qdd_max=(a,) * 3, qddd_max=(j_max,) * 3)
    shaped = jerk.solve(arc, ARC.s_range, limits, start=ends, end=ends, intervals=n, subdivisions=m)
    monkeypatch.setattr(jerk, "_shape", lambda profile, grid, rest: np.zeros(len(grid) - 1))
    monkeypatch.setattr(jerk, "_split_at_switches", lambda jp, profile, limits, grid, rest: grid)
    ours = jerk.solve(arc, ARC.s_range, limits, start=ends, end=ends, intervals=n, subdivisions=m)
    assert shaped.period() <= ours.period()  # shaped and split, never slower
    grid = np.linspace(*ARC.s_range, n + 1)
    assert np.allclose(ours.grid, grid)
    span = grid[1] - grid[0]
    theta = np.arange(m + 1) / m

    def unpack(z):
        return z[: n + 1], z[n + 1 :]

    def samples(z):
        x, u = unpack(z)
        xi, ui, uj = x[:-1, None], u[:-1, None], u[1:, None]
        d = theta[None, :] * span
        xs = xi + 2.0 * ui * d + (uj - ui) * d * d / span
        sdd = ui + (uj - ui) * theta[None, :]
        return xs, sdd, np.broadcast_to((uj - ui) / span, xs.shape)

    def period(z):
        x, _ = unpack(z)
        r = np.sqrt(np.maximum(x, 1e-12))
        return float(np.sum(2.0 * span / (r[:-1] + r[1:])))

    scale = 1e-3
    cons = [
        {"type": "eq", "fun": lambda z: np.diff(unpack(z)[0]) - span * (unpack(z)[1][:-1] + unpack(z)[1][1:])},
        {"type": "eq", "fun": lambda z: np.array([z[0] - ends**2, z[n] - ends**2])},
        {"type": "ineq", "fun": lambda z: (v**2 - samples(z)[0]).ravel()},
        {"type": "ineq", "fun": lambda z: (a - np.abs(samples(z)[1])).ravel()},
        {
            "type": "ineq",
            "fun": lambda z: scale * (j_max**2 - np.maximum(samples(z)[0], 0.0) * samples(z)[2] ** 2).ravel(),
        },
    ]
    ours_z = np.concatenate([np.asarray(ours.x), np.interp(grid, grid[:-1] + 0.5 * span, ours._u)])
    ours_period = ours.period()
    solved = 0
    for start in (ours_z, np.concatenate([np.full(n + 1, ends**2), np.zeros(n + 1)])):
        res = minimize(
            period,
            start,
            constraints=cons,
            method="SLSQP",
            bounds=[(0.0, None)] * (n + 1) + [(None, None)] * (n + 1),
            options={"maxiter": 500, "ftol": 1e-12},
        )
        feasible = all(
            np.all(c["fun"](res.x) >= -1e-7) if c["type"] == "ineq" else np.allclose(c["fun"](res.x), 0.0, atol=1e-7)
            for c in cons
        )
        if feasible:
            # The exact-constraint optimum of the same grid is at most 1 % faster than ours.
            assert period(res.x) >= ours_period * 0.99
            solved += 1
    assert solved >= 1  # the comparison was made
    # Our profile respects the exact constraint at the samples (its restriction is safe).
    xs, _, slope = samples(np.concatenate([np.asarray(ours.x), np.asarray(ours_z[n + 1 :])]))
    assert np.max(np.sqrt(np.maximum(xs, 0.0)) * np.abs(slope)) <= j_max * (1.0 + 1e-6)


@pytest.fixture(scope="module")
def hc_smooth():
    jp = JointPath(RobotParameters(), preset("hc"))
    limits = PathLimits(QD_MAX, qdd_max=(20.0,) * 3, qddd_max=(500.0,) * 3, taud_max=(1500.0, 1500.0, 500.0))
    return jp, limits, jerk.solve(jp, preset("hc").s_range, limits)


def test_every_limit_holds_densely_on_the_circle_with_jerk_and_torque_rate_limits(hc_smooth):
    jp, limits, prof = hc_smooth
    s = np.linspace(*preset("hc").s_range, 100 * (len(prof.grid) - 1) + 1)
    ratios = constraint_ratios(jp, prof, limits, s)
    assert set(ratios) >= {"velocity", "acceleration", "jerk", "torque rate"}
    assert max(ratios.values()) <= 1.0
    assert ratios["jerk"] > 0.999  # binding
    base = solve(jp, preset("hc").s_range, limits.second_order())
    assert prof.period() >= base.period()  # never faster than the jerk-free optimum


@pytest.mark.parametrize("start", ["zero", "boundary"])
def test_the_programs_period_of_an_iterate_is_its_profiles(start):
    # The planner times its iterates through the samples' linear map, not through a profile.
    jp, limits = JointPath(RobotParameters(), preset("sl")), PathLimits(QD_MAX, (20.0,) * 3, qddd_max=(500.0,) * 3)
    kept = []
    original = jerk_program.Program.solve

    def keep(self, *args):
        z = original(self, *args)
        kept.append((self, z))
        return z

    jerk_program.Program.solve = keep
    try:
        jerk.solve(jp, preset("sl").s_range, limits, start=start)
    finally:
        jerk_program.Program.solve = original
    for program, z in kept[:: max(1, len(kept) // 4)]:
        if z is not None:
            assert program.period(z) == pytest.approx(program.profile(z, limits).period(), rel=1e-12)


def test_the_profile_is_symmetric_on_the_symmetric_circle(hc_smooth):
    jp, limits, prof = hc_smooth
    s = np.linspace(0.05, 3.0, 40)
    assert np.allclose(prof(s), prof(-s), rtol=2e-3, atol=1e-3)


def test_the_time_law_follows_the_period_through_the_rest_ends(hc_smooth):
    _, _, prof = hc_smooth
    s, t, dt = prof.s_start, 0.0, 1e-3
    while s < prof.s_end and t < 10.0:
        s = prof.advance(s, dt)
        t += dt
    assert abs(t - prof.period()) <= dt
    # Inside the first (rest) interval: s - s0 = J t^3 / 6.
    g = prof.grid
    jerk0 = float(prof.jerk(g[0]))
    t_first = (6.0 * (g[1] - g[0]) / jerk0) ** (1.0 / 3.0)
    assert prof.advance(g[0], 0.5 * t_first) == pytest.approx(g[0] + jerk0 * (0.5 * t_first) ** 3 / 6.0, rel=1e-12)
    assert prof.period(g[0], g[1]) == pytest.approx(t_first, rel=1e-9)


def test_a_too_fast_end_velocity_is_refused_with_the_largest_feasible():
    # From rest under a 30 rad/s^3 jerk limit the short line cannot reach the jerk-free boundary velocity.
    limits = PathLimits(QD_MAX, qdd_max=(20.0,) * 3, qddd_max=(30.0,) * 3)
    path = JointPath(RobotParameters(), preset("sl"))
    with pytest.raises(
        InfeasibleError, match=r"end velocity 1 is infeasible .* the largest feasible is 0\.8"
    ) as refused:
        jerk.solve(path, preset("sl").s_range, limits, start="zero", end=1.0)
    largest = float(str(refused.value).rsplit(" ", 1)[-1])
    # "boundary" is the largest feasible end under the jerk limit (the refusal's number), below
    # the jerk-free one; a finer grid reaches a little higher (0.830, 0.833, 0.834 on 50-200).
    prof = jerk.solve(path, preset("sl").s_range, limits, start="zero", end="boundary")
    free = solve(path, preset("sl").s_range, limits.second_order(), start="zero", end="boundary")
    assert prof(prof.s_end) == pytest.approx(largest, rel=2e-3)
    assert 0.8 < prof(prof.s_end) < 0.85 < 1.25 < free(free.s_end)
    coarse = jerk.solve(path, preset("sl").s_range, limits, start="zero", end="boundary", intervals=50)
    assert coarse(coarse.s_end) < prof(prof.s_end)
    s = np.linspace(*preset("sl").s_range, 100 * (len(prof.grid) - 1) + 1)
    assert max(constraint_ratios(path, prof, limits, s).values()) <= 1.0


SCENARIO = """
[limits]
qdd_max = [20.0, 20.0, 20.0]
qddd_max = [500.0, 500.0, 500.0]
[[segments]]
path = "sl"
[segments.profile]
method = "optimal"
"""


def test_scenario_jerk_limits_plan_a_smooth_profile():
    from irb140.planning.plans import plan

    scenario = plan(parse_scenario(SCENARIO, "test")).scenario
    prof = scenario.segments[0].profile
    assert prof.rest_ends == (True, True)
    assert prof.limits.qddd_max == (500.0,) * 3


@pytest.mark.parametrize(
    "text, field",
    [
        (SCENARIO.replace("qddd_max = [500.0, 500.0, 500.0]", "qddd_max = [500.0, -1.0, 500.0]"), "limits.qddd_max[1]"),
        (SCENARIO.replace("qddd_max = [500.0, 500.0, 500.0]", "taud_max = [1, 2]"), "limits.taud_max"),
        (
            SCENARIO
            + '\n[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "optimal"\nstart = "boundary"\n'.replace(
                'path = "sl"', 'path = {kind = "line", start = [0.65, 0.0, 0.3], end = [0.65, 0.1, 0.3]}'
            ),
            "segments[0]",
        ),
    ],
)
def test_bad_smooth_limits_name_the_field(text, field):
    if "boundary" in text:
        text = text.replace(
            'method = "optimal"\n\n[[segments]]', 'method = "optimal"\nend = "boundary"\n\n[[segments]]', 1
        )
        assert 'end = "boundary"' in text
    from irb140.planning.plans import plan

    with pytest.raises(ScenarioError, match=field.replace("[", r"\[").replace("]", r"\]")):
        plan(parse_scenario(text, "test"))  # a chained jerk-limited end is refused as it plans


def test_rest_ends_need_zero_velocity_there():
    from irb140.errors import ProfileError
    from irb140.planning.topp.optimal import OptimalProfile

    with pytest.raises(ProfileError, match="rest_ends"):
        OptimalProfile((0.0, 1.0, 2.0), (1.0, 2.0, 0.0), rest_ends=(True, False))
    prof = OptimalProfile((0.0, 1.0, 2.0), (0.0, 3.0, 0.0), rest_ends=(True, True))
    assert math.isfinite(prof.period())


@pytest.mark.parametrize("friction", [True, False])
@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_jerk_and_torque_rate_limits_hold_with_friction_on_and_off(name, friction):
    """The torque rate's viscous term (beta_v qdd) is in the rows only with friction: both ways,
    every limit holds on a grid 100x finer than the plan's, and the jerk limit binds."""
    jp = JointPath(RobotParameters(), preset(name))
    limits = PathLimits(
        QD_MAX, qdd_max=(20.0,) * 3, qddd_max=(500.0,) * 3, taud_max=(1500.0, 1500.0, 500.0), friction=friction
    )
    prof = jerk.solve(jp, preset(name).s_range, limits)
    s = np.linspace(*preset(name).s_range, 100 * (len(prof.grid) - 1) + 1)
    ratios = constraint_ratios(jp, prof, limits, s)
    assert max(ratios.values()) <= 1.0, ratios
    assert ratios["jerk"] > 0.999


def test_a_limit_left_above_its_value_between_samples_is_an_error_never_a_warning(monkeypatch):
    """Without the re-solves that impose a limit where it peaks between the samples, the circle's
    jerk-limited plan would break a limit between them: the planner refuses it (naming the excess
    and the remedy) instead of returning it with a logged warning."""
    from irb140.errors import ProfileError

    jp = JointPath(RobotParameters(), preset("hc"))
    limits = PathLimits(QD_MAX, qdd_max=(20.0,) * 3, qddd_max=(500.0,) * 3, taud_max=(1500.0, 1500.0, 500.0))
    monkeypatch.setattr(jerk, "REFINEMENTS", 0)
    with pytest.raises(
        ProfileError, match=r"exceeds its true value by .* between the samples.*plan on more intervals"
    ) as err:
        jerk.solve(jp, preset("hc").s_range, limits)
    import re

    excess = float(re.search(r"by ([0-9.e+-]+) of it", str(err.value)).group(1))
    assert 0.0 < excess < 0.1  # the excess over the limit, a fraction of it (not the ratio)


# -- The planner's parts against their definitions ---------------------------------------------


@pytest.mark.parametrize("intervals", [25, 100])
def test_the_grid_is_graded_geometrically_from_a_rest_end_as_documented(intervals):
    """From a rest end: the first interval GRADING_SMALLEST of the equal interval D, each next one
    r = 1 + GRADING_SCALE / sqrt(N) times the last until the spacing reaches D; beyond, the equal
    grid's points. A moving end keeps the equal grid; a range graded at both ends is symmetric."""
    s_range = (-2.0, 3.0)
    equal = np.linspace(*s_range, intervals + 1)
    span = equal[1] - equal[0]
    assert np.array_equal(jerk._graded_grid(s_range, intervals, (False, False)), equal)
    grid = jerk._graded_grid(s_range, intervals, (True, False))
    d = np.diff(grid)
    r = 1.0 + jerk.GRADING_SCALE / math.sqrt(intervals)
    assert grid[0] == s_range[0] and grid[-1] == s_range[1]
    assert d[0] == pytest.approx(span * jerk.GRADING_SMALLEST, rel=1e-9)
    graded = np.flatnonzero(np.isclose(d[1:] / d[:-1], r, rtol=1e-9, atol=0.0))
    # gridpoints at D s r^k from the end: after the first interval (D s) one geometric run
    assert d[1] == pytest.approx(span * jerk.GRADING_SMALLEST * (r - 1.0), rel=1e-9)
    assert len(graded) >= 10 and np.array_equal(graded, 1 + np.arange(len(graded)))
    reach = span / (1.0 - 1.0 / r)
    assert np.all(d < span * (1 + 1e-9))  # the spacing never exceeds D
    tail = equal[equal - s_range[0] >= reach - 0.5 * span]
    assert np.all(np.isin(tail, grid)) and np.allclose(np.diff(grid[grid >= tail[0]]), span)
    both = jerk._graded_grid((-2.5, 2.5), intervals, (True, True))
    assert np.allclose(both, -both[::-1], atol=1e-12)
    mirrored = jerk._graded_grid((-2.5, 2.5), intervals, (False, True))
    assert np.allclose(mirrored, -jerk._graded_grid((-2.5, 2.5), intervals, (True, False))[::-1], atol=1e-12)


def test_a_short_range_is_graded_over_at_most_half_of_it():
    grid = jerk._graded_grid((0.0, 1.0), 4, (True, False))
    assert np.all(np.diff(grid) > 0.0) and grid[0] == 0.0 and grid[-1] == 1.0
    graded = grid[(grid > 0.0) & ~np.isin(grid, np.linspace(0.0, 1.0, 5))]
    assert graded.max() < 0.5


def test_the_time_weights_are_the_normalised_gradient_of_the_traversal_time():
    """-d/dx of sum 2 D_i / (sqrt(x_i) + sqrt(x_i+1)), by central differences, scaled to a largest of 1."""
    rng = np.random.default_rng(3)
    grid = np.cumsum(rng.uniform(0.05, 0.2, 12))
    x = rng.uniform(0.5, 4.0, 12)

    def traversal(x):
        return float(np.sum(2.0 * np.diff(grid) / (np.sqrt(x[:-1]) + np.sqrt(x[1:]))))

    h = 1e-6
    grad = np.array([-(traversal(x + h * e) - traversal(x - h * e)) / (2 * h) for e in np.eye(len(x))])
    assert np.allclose(jerk._time_weights(grid, x), grad / grad.max(), rtol=1e-6)


def test_the_peak_of_each_interval_is_the_vertex_of_a_smooth_maximum_else_the_largest_sample():
    theta = np.append(np.arange(16) / 16, 1.0)  # the check's points: 16 spacings, both ends
    cols = len(theta)
    vertex = 0.53  # between two points
    smooth = 0.9 - 1e-5 * (theta - vertex) ** 2  # a flat parabola: its three-point fit is exact
    kink = 0.9 - 0.5 * np.abs(theta - vertex)  # a corner: no vertex to fit
    rising = 0.5 + 0.3 * theta  # largest at the interval's end
    best, at = jerk._peaks(np.stack([smooth, kink, rising]))
    assert best[0] == pytest.approx(0.9, abs=1e-13) and at[0] == pytest.approx(vertex, abs=1e-9)
    k = int(np.argmax(kink))
    assert best[1] == kink[k] and at[1] == pytest.approx(k / (cols - 1))
    assert best[2] == rising[-1] and at[2] == 1.0


def test_the_largest_feasible_end_it_names_is_feasible_and_a_little_more_is_not():
    """From a moving start the refusal's number is the edge of what the planner can do: just below
    it plans, a little above it is refused (each a plan of its own, not the bisection's)."""
    limits = PathLimits(QD_MAX, qdd_max=(20.0,) * 3, qddd_max=(5.0,) * 3)
    path = JointPath(RobotParameters(), preset("sl"))
    # 1.2 is within the jerk-free planner's reach from 0.3 (1.25) but not under this jerk limit.
    with pytest.raises(InfeasibleError, match=r"end velocity 1\.2 is infeasible under the jerk") as refused:
        jerk.solve(path, preset("sl").s_range, limits, start=0.3, end=1.2, intervals=40)
    largest = float(str(refused.value).rsplit(" ", 1)[-1])
    assert 0.3 < largest < 1.2
    below = jerk.solve(path, preset("sl").s_range, limits, start=0.3, end=largest * (1 - 1e-3), intervals=40)
    assert below(below.s_end) == pytest.approx(largest * (1 - 1e-3), rel=1e-9)
    with pytest.raises(InfeasibleError):
        jerk.solve(path, preset("sl").s_range, limits, start=0.3, end=largest * 1.02, intervals=40)


def test_the_shape_of_an_interval_follows_the_ratio_of_its_ends_velocities():
    """kappa = (sd_i+1 - sd_i) / (sd_i + sd_i+1), zero at a rest end and where both ends rest,
    within +-SHAPE_MAX."""
    grid = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    sd = np.array([0.0, 0.0, 1.0, 3.0, 3.0, 0.01])

    def profile(s):
        return np.interp(s, grid, sd)

    kappa = jerk._shape(profile, grid, (False, False))
    expected = np.clip([0.0, 1.0, 0.5, 0.0, (0.01 - 3.0) / 3.01], -jerk.SHAPE_MAX, jerk.SHAPE_MAX)
    assert np.allclose(kappa, expected, rtol=1e-12, atol=0.0)
    rest = jerk._shape(profile, grid, (True, True))
    assert rest[0] == 0.0 and rest[-1] == 0.0 and np.array_equal(rest[1:-1], kappa[1:-1])


def test_a_grid_too_coarse_is_refused():
    limits = PathLimits(QD_MAX, qdd_max=(20.0,) * 3, qddd_max=(500.0,) * 3)
    path = JointPath(RobotParameters(), preset("sl"))
    for intervals, subdivisions in ((3, 2), (10, 0)):
        with pytest.raises(ProfileError, match="too coarse"):
            jerk.solve(path, preset("sl").s_range, limits, intervals=intervals, subdivisions=subdivisions)

"""Velocity profiles: Table 5.1, closed-form periods, bound curves and the bound check."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.errors import ProfileError
from irb140.model.parameters import QD_MAX
from irb140.path.joint_path import JointPath
from irb140.path.paths import preset
from irb140.planning.plans import plan
from irb140.planning.profiles import (
    SplineProfile,
    bound_curve,
    check_velocity_bounds,
    planned_period,
)
from irb140.reference import CASES, PATHS
from irb140.scenario import load_scenario
from tests.helpers import SCENARIOS


@pytest.mark.parametrize("path", PATHS)
@pytest.mark.parametrize("case", CASES)
def test_table_5_1_planned_periods(thesis, path, case):
    result = plan(load_scenario(SCENARIOS / f"{path}-{case}.toml"))
    assert result.period == pytest.approx(thesis.TABLE_5_1[path][case], rel=1e-6)


def test_constant_and_linear_profiles_have_closed_form_periods():
    const = SplineProfile((0.0, 0.5, 2.0), (4.0, 4.0, 4.0), "natural")
    assert planned_period(const) == pytest.approx(2.0 / 4.0, rel=1e-13)
    # pchip through collinear points is the line h = 1 + 2 s; T = ln(h(b)/h(a)) / 2.
    linear = SplineProfile((0.0, 1.0, 2.0), (1.0, 3.0, 5.0), "pchip")
    assert planned_period(linear) == pytest.approx(math.log(5.0) / 2.0, rel=1e-12)


def test_interpolants_follow_scipy_end_conditions():
    s, sd = (0.0, 0.4, 1.0, 1.6, 2.0), (1.0, 2.0, 1.5, 2.5, 1.0)
    natural = SplineProfile(s, sd, "natural")
    nak = SplineProfile(s, sd, "not-a-knot")
    pchip = SplineProfile(s, sd, "pchip")
    # Natural: zero second derivative at the ends; not-a-knot: continuous third derivative at s[1].
    assert abs(natural.poly(0.0, 2)) < 1e-12 and abs(natural.poly(2.0, 2)) < 1e-12
    assert nak.poly(0.4 - 1e-9, 3) == pytest.approx(nak.poly(0.4 + 1e-9, 3), rel=1e-6)
    # pchip never overshoots the data on a monotone interval.
    x = np.linspace(0.0, 0.4, 50)
    assert np.all(pchip(x) <= 2.0 + 1e-12)
    for prof in (natural, nak, pchip):
        assert np.allclose(prof(np.array(s)), sd)
        h, dh = prof.evaluate(0.77)
        assert h == pytest.approx(float(prof(0.77))) and dh == pytest.approx(float(prof.derivative(0.77)))


def test_points_not_strictly_increasing_are_rejected():
    with pytest.raises(ProfileError, match="strictly increasing in s: point 3"):
        SplineProfile((0.0, 1.0, 1.0), (1.0, 2.0, 1.0))


def test_profile_dipping_below_zero_is_rejected():
    with pytest.raises(ProfileError, match="<= 0 inside its range"):
        SplineProfile((0.0, 0.1, 0.2, 1.0), (0.001, 0.001, 5.0, 5.0), "natural")
    with pytest.raises(ProfileError, match="must be > 0"):
        SplineProfile((0.0, 1.0), (1.0, 0.0))


def test_bound_curve_is_the_minimum_over_joints(robot):
    jp = JointPath(robot.params, preset("hc"))
    s = np.linspace(-3.0, 3.0, 101)
    bc = bound_curve(jp, s, QD_MAX)
    _, dq, _ = jp.sample(s)
    for k in range(0, 101, 10):
        per = [QD_MAX[j] / abs(dq[k, j]) if dq[k, j] else math.inf for j in range(3)]
        assert bc.sd_max[k] == pytest.approx(min(per))
        assert bc.binding_joint[k] == int(np.argmin(per)) + 1


def test_thesis_spline_exceeds_the_true_horizontal_circle_bound(robot):
    """Erratum 1 consequence: the hc profile exceeds joint 3's bound on the true circle."""
    scenario = load_scenario(SCENARIOS / "hc-f.toml")
    seg = scenario.segments[0]
    jp = JointPath(robot.params, seg.path)
    check = check_velocity_bounds(jp, seg.profile, QD_MAX)
    # Independent brute force: the joint-3 speed along the profile on a very fine grid.
    s = np.linspace(seg.s_start, seg.s_end, 60001)
    _, dq, _ = jp.sample(s)
    qd3 = np.abs(dq[:, 2]) * seg.profile(s)
    brute = qd3.max() / QD_MAX[2]
    assert check.joint == 3
    assert check.max_ratio == pytest.approx(brute, rel=1e-6)
    assert check.max_ratio >= brute - 1e-12  # the refinement never underestimates the grid
    assert 1.08 < check.max_ratio < 1.09
    assert abs(abs(check.s) - abs(s[np.argmax(qd3)])) < 1e-3


def test_feasible_profile_reports_ratio_below_one(robot):
    scenario = load_scenario(SCENARIOS / "vc-s.toml")
    seg = scenario.segments[0]
    check = check_velocity_bounds(JointPath(robot.params, seg.path), seg.profile, QD_MAX)
    assert check.feasible and check.max_ratio < 1.0


SHIPPED = sorted(str(p.relative_to(SCENARIOS.parent)) for p in SCENARIOS.parent.rglob("*.toml"))


@pytest.mark.parametrize("name", SHIPPED)
def test_the_velocity_check_of_every_shipped_scenario_matches_brute_force(name):
    # Independent brute force on every shipped segment: |phi_i'(s)| h(s) / qd_max_i on 20001 points
    # and at an optimal profile's gridpoints (its kinks: a switch from speeding up to braking sits
    # on one, where the ratio peaks sharply; on pick-and-place's 8 cm lines the 20001 points alone
    # miss 1.9e-5 of it).
    from irb140.planning.plans import plan

    result = plan(load_scenario(SCENARIOS.parent / name))
    qd_max = np.asarray(result.scenario.limits.qd_max)
    for seg in result.segments:
        s = np.linspace(seg.segment.s_start, seg.segment.s_end, 20001)
        knots = np.asarray(getattr(seg.segment.profile, "grid", ()), dtype=float)
        s = np.union1d(s, knots[(knots >= s[0]) & (knots <= s[-1])])
        _, dq, _ = seg.joint_path.sample(s)
        ratios = np.abs(dq) * np.asarray(seg.segment.profile(s))[:, None] / qd_max
        brute = float(ratios.max())
        check = seg.bounds
        assert check.max_ratio >= brute - 1e-12, (name, check.max_ratio, brute)  # never under-reports
        assert check.max_ratio <= brute * (1 + 1e-5), (name, check.max_ratio, brute)  # the grid misses little
        assert check.joint == 1 + int(np.argmax(ratios.max(axis=0)))

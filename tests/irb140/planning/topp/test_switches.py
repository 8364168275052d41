"""Switches of the binding limit, gridpoints moved onto them, and sdd shaped along the binding limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import fixed_quad

from irb140.path.joint_path import JointPath
from irb140.path.paths import preset
from irb140.planning.topp.optimal import DEFAULT_INTERVALS, DEFAULT_SUBDIVISIONS, PathLimits, solve
from irb140.planning.topp.reachability import stage_rows, with_slopes
from irb140.planning.topp.switches import MIN_SPACING, aligned_grid, binding_shapes, switch_points
from irb140.tolerances import MARGIN

QD = (3.4907, 3.4907, 4.5379)
ACCEL = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))


@pytest.fixture(scope="module")
def torque_rows(robot):
    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(QD, qdd_max=(40.0, 40.0, 40.0), tau_max=(300.0, 600.0, 150.0))
    return stage_rows(jp, np.linspace(-math.pi, math.pi, 13), 3, limits)


@settings(max_examples=40, deadline=None)
@given(
    i=st.integers(0, 11),
    x0=st.floats(0.0, 30.0),
    u=st.floats(-40.0, 40.0),
    w=st.floats(-300.0, 300.0),
    v=st.floats(-3000.0, 3000.0),
)
def test_with_slopes_shifts_each_row_by_the_shape_at_its_sample(torque_rows, i, x0, u, w, v):
    """A row of the shifted stage, ``a x_i + b u <= c'``, is the original row at its sample with x(s)
    and sdd(s) of the shaped interval: ``a x(s) + q sdd(s) <= c``, x integrated by Gauss-Legendre
    quadrature (exact for the polynomial sdd)."""
    rows = torque_rows
    span = rows.grid[i + 1] - rows.grid[i]

    def sdd(d):
        t = d - 0.5 * span
        return u + w * t + v * (t * t - span * span / 12.0)

    assert fixed_quad(sdd, 0.0, span, n=5)[0] / span == pytest.approx(u, abs=1e-9)  # the mean stays u
    shifted = with_slopes(rows, np.full(len(rows.grid) - 1, w), np.full(len(rows.grid) - 1, v))
    d = rows.offset[i]
    x = np.array([x0 + 2.0 * fixed_quad(sdd, 0.0, dj, n=5)[0] for dj in d])
    q = rows.b[i] - 2.0 * d * rows.a[i]
    # A shaped interval's velocity rows between sub-samples bound x by the curve itself (shaped_c).
    base = rows.shaped_c(np.full(len(rows.grid) - 1, w), np.full(len(rows.grid) - 1, v))[i]
    direct = rows.a[i] * x + q * np.array([sdd(dj) for dj in d]) - base
    via_shift = rows.a[i] * x0 + rows.b[i] * u - shifted.c[i]
    np.testing.assert_allclose(via_shift, direct, atol=1e-9 * (1.0 + np.abs(direct).max()))


def test_shaped_rows_between_sub_samples_bound_x_by_the_velocity_curve_itself(robot):
    """Where x curves, each velocity row between two sub-samples holds at the joint's bound curve
    x <= (1 - MARGIN) qd_max^2 / phi'(s)^2 at its point, evaluated there from the path (the rows
    interpolate it from the sub-samples; on the default grid to far inside MARGIN), not at its
    tangents' intersection, which lies below it."""
    jp = JointPath(robot.params, preset("hc"))
    rows = stage_rows(jp, np.linspace(-math.pi, math.pi, DEFAULT_INTERVALS + 1), DEFAULT_SUBDIVISIONS, ACCEL)
    n, k = len(rows.grid) - 1, rows.samples
    cols = slice(rows.blocks, rows.blocks + 3 * (k - 1))
    shaped = rows.shaped_c(np.ones(n))[:, cols] * rows.scale[:, cols]
    tangent = rows.c[:, cols] * rows.scale[:, cols]
    valid = rows.a[:, cols] > 0.0
    assert valid.sum() >= 10 and np.array_equal(rows.shaped_c(np.zeros(n)), rows.c)  # unshaped: the tangents
    s = (rows.grid[:-1, None] + rows.offset[:, cols])[valid]
    joint = np.tile(np.arange(3), k - 1)[None, :].repeat(n, axis=0)[valid]
    _, dq, _ = jp.sample(s)
    curves = (1.0 - MARGIN) * np.asarray(QD) ** 2 / dq**2  # every joint's bound curve at s
    curve = curves[np.arange(len(s)), joint]
    binding = curve <= 1.01 * curves.min(axis=1)  # this joint's limit is the path's, or within 1 %
    assert binding.sum() >= 100
    rel, rel_tangent = shaped[valid][binding] / curve[binding] - 1.0, tangent[valid][binding] / curve[binding] - 1.0
    # On the safe side of the curve, within MARGIN everywhere (8e-6 where it curves most), and
    # typically 1e-8: the tangents' intersection lies 1e-4 below it (up to 3.6e-3).
    assert rel.max() <= 1e-9 and rel.min() >= -MARGIN
    assert np.median(np.abs(rel)) <= 1e-3 * np.median(np.abs(rel_tangent))
    assert rel_tangent.max() <= 1e-12


def test_aligned_grid_moves_the_nearest_interior_point_keeping_half_the_spacing():
    grid = np.linspace(0.0, 1.0, 11)
    moved = aligned_grid(grid, np.array([0.33, 0.71, 0.01, 0.999]))
    expected = grid.copy()
    expected[3], expected[7] = 0.33, 0.71  # 0.01 and 0.999: the ends never move
    np.testing.assert_array_equal(moved, expected)
    # Two neighbours moved towards each other: the second move would leave an interval of 0.04,
    # less than MIN_SPACING (0.5) of the spacing 0.1, and is not made.
    assert MIN_SPACING == 0.5
    close = aligned_grid(grid, np.array([0.33, 0.37]))
    assert close[3] == 0.33 and close[4] == grid[4]
    assert np.all(np.diff(close) >= MIN_SPACING * 0.1)


def _fine_kinks(robot, name: str) -> np.ndarray:
    """Where sdd of a fine first-order plan (6400 intervals, no shapes) peaks or dips sharply: the
    switches of its binding limit, to one fine interval."""
    from scipy.signal import find_peaks

    jp = JointPath(robot.params, preset(name))
    fine = solve(jp, (-math.pi, math.pi), ACCEL, intervals=6400, slope_passes=0)
    s = 0.5 * (np.asarray(fine.grid[:-1]) + np.asarray(fine.grid[1:]))
    a = fine.acceleration(s)
    idx = np.concatenate([find_peaks(a, prominence=5.0)[0], find_peaks(-a, prominence=5.0)[0]])
    return np.sort(s[idx])


@pytest.mark.parametrize("name", ["hc", "vc"])
def test_the_default_plan_puts_gridpoints_on_the_switches_of_a_fine_plan(robot, name):
    """hc and vc start by accelerating on joint 1's (joint 2's) limit, then sdd falls steeply
    along joint 3's: that kink, and its mirror where the arm brakes to rest, lie on gridpoints of
    the default plan, to two fine intervals (a sixteenth of the default grid's spacing; on the
    uniform grid the nearest gridpoint is a quarter of the spacing away)."""
    jp = JointPath(robot.params, preset(name))
    prof = solve(jp, (-math.pi, math.pi), ACCEL)
    grid = np.asarray(prof.grid)
    assert not np.allclose(np.diff(grid), np.diff(grid)[0])
    kinks = _fine_kinks(robot, name)
    first, last = kinks[0], kinks[-1]
    fine_step = 2.0 * math.pi / 6400
    for kink in (first, last):
        assert np.min(np.abs(grid - kink)) <= 2.0 * fine_step, kink
    # The path and its ends are symmetric: so are the first and the last moved gridpoint.
    uniform = np.linspace(-math.pi, math.pi, len(grid))
    moved = grid[np.abs(grid - uniform) > 1e-12]
    assert moved[0] == pytest.approx(-moved[-1], abs=2.0 * fine_step)


def test_the_switch_from_accelerating_to_braking_on_sl_is_where_a_fine_plan_turns(robot):
    """sl with q'' <= 20 rad/s^2 accelerates from rest and brakes to rest, one joint's limit at a
    time: one switch, from the accelerating arc to the braking one, where the two arcs' x meet;
    it lies within a fifth of the 40-interval spacing of where a 6400-interval plan's sdd changes
    sign."""
    jp = JointPath(robot.params, preset("sl"))
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    grid = np.linspace(0.45, 0.65, 41)
    rows = stage_rows(jp, grid, 2, limits)
    prof = solve(jp, (0.45, 0.65), limits, intervals=40, slope_passes=0)
    x = np.asarray(prof.x)
    (switch,) = switch_points(rows, x, np.zeros(40))
    fine = solve(jp, (0.45, 0.65), limits, intervals=6400, slope_passes=0)
    mid = 0.5 * (np.asarray(fine.grid[:-1]) + np.asarray(fine.grid[1:]))
    (turn,) = mid[np.nonzero(np.diff(np.sign(fine.acceleration(mid))))[0]]
    assert abs(switch - turn) <= 0.2 * (0.2 / 40)


def test_binding_shapes_follow_the_joint_acceleration_bound_at_the_sub_samples(robot):
    """On sl's accelerating arc, sdd is bounded by min_j (qdd_max_j - phi''_j x) / phi'_j (joint
    space, from the path's own derivatives): the shape's slope and curvature are that envelope's
    at each interval's three sub-samples."""
    jp = JointPath(robot.params, preset("sl"))
    rng = (0.45, 0.65)
    n = 40
    grid = np.linspace(*rng, n + 1)
    rows = stage_rows(jp, grid, 2, ACCEL)
    prof = solve(jp, rng, ACCEL, intervals=n, slope_passes=0)
    x = np.asarray(prof.x)
    w0 = np.zeros(n)
    w, v = binding_shapes(rows, x, w0, w0, np.full(n, np.nan))
    checked = 0
    for i in range(1, n // 4):  # accelerating from rest (the first interval is at rest: no curvature)
        span = grid[i + 1] - grid[i]
        d = np.array([0.0, 0.5, 1.0]) * span
        s = grid[i] + d
        _, dq, ddq = jp.sample(s)
        u = (x[i + 1] - x[i]) / (2.0 * span)
        xs = x[i] + 2.0 * u * d
        lim = 20.0 * (1.0 - MARGIN)
        with np.errstate(divide="ignore", invalid="ignore"):
            upper = np.where(dq > 0.0, (lim - ddq * xs[:, None]) / dq, (-lim - ddq * xs[:, None]) / dq)
        upper = np.where(np.abs(dq) > 1e-9, upper, np.inf)  # (sl keeps q1 constant)
        env = upper.min(axis=1)
        t = d - 0.5 * span
        c2, c1, _ = np.polyfit(t, env, 2)
        assert w[i] == pytest.approx(c1, rel=1e-6, abs=1e-6)
        assert v[i] == pytest.approx(c2, rel=1e-6, abs=1e-3)
        checked += 1
    assert checked >= 5


@settings(max_examples=200, deadline=None)
@given(
    z=st.lists(st.floats(-1.0, 1.0), min_size=3, max_size=3, unique=True),
    g=st.lists(st.floats(-10.0, 10.0), min_size=3, max_size=3),
)
def test_the_switch_quadratic_roots_equal_numpys(z, g):
    """The roots of the quadratic through three samples (where a switch is placed) against
    numpy's polyfit and roots (the companion matrix's eigenvalues)."""
    from irb140.binding import core

    z, g = np.array(z), np.array(g)
    if np.min(np.abs(np.diff(np.sort(z)))) < 1e-3:
        return  # nearly coincident samples: the fit itself is ill-conditioned
    coef = np.polyfit(z, g, 2)
    if abs(coef[0]) < 1e-6 * (1.0 + np.abs(coef).max()):
        return  # (nearly) a line: numpy's leading coefficient is rounding
    a, b, c = coef
    if abs(b * b - 4.0 * a * c) <= 1e-9 * (b * b + abs(4.0 * a * c)):
        return  # a (nearly) double root: real or complex by rounding
    expected = np.sort(np.roots(coef)[np.abs(np.roots(coef).imag) <= 1e-12].real)
    got = np.sort(core.quadratic_roots(tuple(z), tuple(g)))
    assert len(got) == len(expected)
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-7)

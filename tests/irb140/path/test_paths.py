"""Paths: thesis parameterisations, derivatives, projection."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.errors import PathError
from irb140.path.paths import CircleArc, Line, circle_through, default_zero_direction, preset


def test_presets_use_the_thesis_coordinates():
    s = 0.7
    hc, vc, sl = preset("hc"), preset("vc"), preset("sl")
    assert np.allclose(hc.point(s), [0.2 * math.cos(s) + 0.65, 0.2 * math.sin(s), 0.3])  # (4.16)
    assert np.allclose(vc.point(s), [0.45, 0.2 * math.sin(s), 0.2 * math.cos(s) + 0.5])  # (4.37)
    assert np.allclose(sl.point(0.5), [0.5, 0.0, 0.3])  # s = x
    # The vertical circle and the line start where the horizontal circle ends.
    assert np.allclose(hc.point(math.pi), vc.point(-math.pi))
    assert np.allclose(hc.point(math.pi), sl.point(0.45))


@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_derivatives_match_finite_differences(name):
    path, h = preset(name), 1e-6
    lo, hi = path.s_range
    for s in np.linspace(lo + 0.01, hi - 0.01, 17):
        _, dp, ddp = path.derivatives(s)
        fd1 = (np.array(path.point(s + h)) - np.array(path.point(s - h))) / (2 * h)
        fd2 = (np.array(path.point(s + h)) - 2 * np.array(path.point(s)) + np.array(path.point(s - h))) / h**2
        assert np.allclose(dp, fd1, atol=1e-8)
        assert np.allclose(ddp, fd2, atol=1e-3)


@given(st.floats(-3.0, 3.0), st.floats(-0.05, 0.05), st.floats(-0.05, 0.05))
@settings(max_examples=100, deadline=None)
def test_projection_recovers_the_coordinate_of_a_nearby_point(s, off_plane, off_radius):
    arc = CircleArc((0.5, 0.1, 0.4), 0.2, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (-math.pi, math.pi))
    p = np.array(arc.point(s))
    radial = (p - np.array(arc.center)) / arc.radius
    q = p + off_plane * np.array(arc.normal) + off_radius * radial
    assert arc.project(q, near=s) == pytest.approx(s, abs=1e-12)


def test_projection_is_continuous_across_the_wrap():
    hc = preset("hc")
    p = hc.point(math.pi + 0.01)  # just past +pi
    assert hc.project(p, near=math.pi - 0.01) == pytest.approx(math.pi + 0.01)
    assert hc.project(p) == pytest.approx(-math.pi + 0.01)


def test_line_projection_and_default_arc_length():
    line = Line((0.0, 0.0, 0.0), (0.3, 0.4, 0.0))
    assert line.s_range == (0.0, 0.5)
    assert line.project((0.3, 0.4, 1.0)) == pytest.approx(0.5)
    assert line.project((-0.3, -0.4, 0.0)) == pytest.approx(-0.5)  # not clamped


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(radius=-0.1), "radius"),
        (dict(normal=(0, 0, 0)), "normal must not be the zero vector"),
        (dict(zero_direction=(0, 0, 0)), "zero_direction must not be the zero vector"),
        (dict(zero_direction=(0, 0.001, 1)), "zero_direction .* parallel to normal"),
        (dict(s_range=(1.0, 0.0)), "increasing"),
    ],
)
def test_bad_circle_definitions(kwargs, match):
    base = dict(center=(0.6, 0, 0.3), radius=0.1, normal=(0, 0, 1), zero_direction=(1, 0, 0), s_range=(0, 1))
    base.update(kwargs)
    with pytest.raises(PathError, match=match):
        CircleArc(**base)


def test_circle_normal_and_zero_direction_are_normalised_as_written_by_hand():
    # The hand-written normal and a 6-decimal unit vector are both accepted.
    hand = CircleArc((0.6, 0.0, 0.3), 0.1, (0.3, -0.2, 0.93), (1.0, 0.0, 0.0), (0.0, 1.0))
    n = np.array([0.3, -0.2, 0.93]) / np.linalg.norm([0.3, -0.2, 0.93])
    assert np.allclose(hand.normal, n, atol=1e-15)
    u = np.array(hand.zero_direction)
    assert abs(np.linalg.norm(u) - 1.0) < 1e-15 and abs(u @ n) < 1e-15
    # u is x with its normal component removed (Gram-Schmidt), so it still points along +x.
    expected = np.array([1.0, 0.0, 0.0]) - n[0] * n
    assert np.allclose(u, expected / np.linalg.norm(expected), atol=1e-15)
    six = CircleArc((0.6, 0.0, 0.3), 0.1, (0.302499, -0.201666, 0.937748), None, (0.0, 1.0))
    assert abs(np.linalg.norm(six.normal) - 1.0) < 1e-15
    # Scaling the inputs does not change the circle.
    scaled = CircleArc((0.6, 0.0, 0.3), 0.1, (3.0, -2.0, 9.3), (5.0, 0.0, 0.0), (0.0, 1.0))
    assert np.allclose(scaled.point(0.4), hand.point(0.4), atol=1e-15)


def test_default_zero_direction_reproduces_the_presets():
    for name in ("hc", "vc"):
        p = preset(name)
        default = CircleArc(p.center, p.radius, p.normal, None, p.s_range)
        assert default == p


@given(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1))
@settings(max_examples=200, deadline=None)
def test_default_zero_direction_is_a_unit_vector_in_the_plane(x, y, z):
    if math.sqrt(x * x + y * y + z * z) < 1e-3:
        return
    n = np.array([x, y, z]) / math.sqrt(x * x + y * y + z * z)
    u = np.array(default_zero_direction((x, y, z)))
    assert abs(np.linalg.norm(u) - 1.0) < 1e-12 and abs(u @ n) < 1e-12
    # It is the world axis (z or x) that lies closer to the plane, projected onto it.
    axis = np.array([0.0, 0.0, 1.0]) if abs(n[2]) <= abs(n[0]) else np.array([1.0, 0.0, 0.0])
    assert u @ axis > 0.0 and np.linalg.norm(np.cross(u, axis - (axis @ n) * n)) < 1e-12


@given(
    st.floats(0.05, 0.3),
    st.floats(0.2, 2.0 * math.pi - 0.2),
    st.floats(0.05, 0.95),
    st.floats(-1, 1),
    st.floats(-1, 1),
    st.floats(0.2, 1),
)
@settings(max_examples=150, deadline=None)
def test_a_circle_through_three_points_passes_through_them_in_order(radius, sweep, via_at, nx, ny, nz):
    truth = CircleArc((0.55, 0.05, 0.4), radius, (nx, ny, nz), None, (0.3, 0.3 + sweep))
    a, b, c = (truth.point(0.3 + f * sweep) for f in (0.0, via_at, 1.0))
    arc = circle_through(a, b, c)
    assert arc.radius == pytest.approx(radius, rel=1e-9)
    assert np.allclose(arc.center, truth.center, atol=1e-9)
    assert np.allclose(arc.normal, truth.normal, atol=1e-9)  # same sense of turning
    assert arc.s_range[0] == 0.0 and arc.s_range[1] == pytest.approx(sweep, abs=1e-9)
    assert np.allclose(arc.point(0.0), a, atol=1e-12)
    assert np.allclose(arc.point(via_at * sweep), b, atol=1e-9)
    assert np.allclose(arc.point(arc.s_range[1]), c, atol=1e-9)


@pytest.mark.parametrize(
    "points",
    [((0.5, 0, 0.3), (0.55, 0, 0.3), (0.6, 0, 0.3)), ((0.5, 0, 0.3), (0.5, 0, 0.3), (0.6, 0.1, 0.3))],
    ids=["on one line", "coinciding"],
)
def test_three_points_on_a_line_are_refused(points):
    with pytest.raises(PathError, match="on one line or coincide"):
        circle_through(*points)


def test_unknown_preset():
    with pytest.raises(PathError, match="unknown path preset 'xx'"):
        preset("xx")


@pytest.mark.parametrize(
    "path",
    [
        preset("hc"),
        preset("vc"),
        preset("sl"),
        Line((0.4, -0.3, 0.5), (0.6, 0.3, 0.2)),
        CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0)),
    ],
)
def test_batch_derivatives_equal_the_scalar_ones(path):
    s = np.linspace(*path.s_range, 37)
    batch = path.derivatives_batch(s)
    scalar = [np.array(v) for v in zip(*(path.derivatives(float(x)) for x in s))]
    for b, one in zip(batch, scalar):
        assert b.shape == (37, 3)
        assert np.allclose(b, one, atol=1e-15, rtol=0)


@settings(max_examples=50, deadline=None)
@given(
    st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=20),
    st.floats(-20.0, 20.0),
)
def test_batch_projection_and_distance_equal_the_scalar_ones(points, near):
    from irb140.path.paths import distance_to, distance_to_batch

    pts = np.array(points) + np.array([0.5, 0.0, 0.4])
    for path in (preset("hc"), preset("vc"), preset("sl")):
        nears = near + np.arange(len(pts)) * 0.1
        batch = path.project_batch(pts, near=nears)
        for p, n, b in zip(pts, nears, batch):
            assert b == pytest.approx(path.project(tuple(p), near=float(n)), abs=1e-12)
        lo, hi = path.s_range
        dist = distance_to_batch(path, lo, hi, pts)
        for p, d in zip(pts, dist):
            assert d == pytest.approx(distance_to(path, lo, hi, tuple(p)), abs=1e-12)

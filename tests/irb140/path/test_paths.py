"""Paths: thesis parameterisations, derivatives, projection."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.errors import PathError
from irb140.path.paths import CircleArc, Line, preset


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
        (dict(normal=(0, 0, 2)), "unit vector"),
        (dict(zero_direction=(0, 0, 1)), "not normal"),
        (dict(s_range=(1.0, 0.0)), "increasing"),
    ],
)
def test_bad_circle_definitions(kwargs, match):
    base = dict(center=(0.6, 0, 0.3), radius=0.1, normal=(0, 0, 1), zero_direction=(1, 0, 0), s_range=(0, 1))
    base.update(kwargs)
    with pytest.raises(PathError, match=match):
        CircleArc(**base)


def test_unknown_preset():
    with pytest.raises(PathError, match="unknown path preset 'xx'"):
        preset("xx")


@pytest.mark.parametrize(
    "path",
    [preset("hc"), preset("vc"), preset("sl"), Line((0.4, -0.3, 0.5), (0.6, 0.3, 0.2)),
     CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0))],
)
def test_batch_derivatives_equal_the_scalar_ones(path):
    s = np.linspace(*path.s_range, 37)
    batch = path.derivatives_batch(s)
    scalar = [np.array(v) for v in zip(*(path.derivatives(float(x)) for x in s))]
    for b, one in zip(batch, scalar):
        assert b.shape == (37, 3)
        assert np.allclose(b, one, atol=1e-15, rtol=0)


@settings(max_examples=50, deadline=None)
@given(st.lists(st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)), min_size=1, max_size=20),
       st.floats(-20.0, 20.0))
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

"""Transition arcs: tangency, radius and deviation for many corners; rejected requests."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from irb140.errors import PathError
from irb140.path.paths import CircleArc, Line, preset
from irb140.path.transitions import corner_angle, largest_radius, round_corner, unit_tangent


def check_tangent_arc(a, a_range, b, b_range, tr, radius):
    arc = tr.arc
    end = arc.s_range[1]
    assert arc.radius == radius
    assert np.allclose(arc.point(0.0), a.point(tr.s_a), atol=1e-10)
    assert np.allclose(arc.point(end), b.point(tr.s_b), atol=1e-10)
    assert np.allclose(unit_tangent(arc, 0.0), unit_tangent(a, tr.s_a), atol=1e-9)
    assert np.allclose(unit_tangent(arc, end), unit_tangent(b, tr.s_b), atol=1e-9)
    # Every arc point is at distance r from the centre (it is a circle of that radius).
    pts = np.array([arc.point(s) for s in np.linspace(0, end, 11)])
    assert np.allclose(np.linalg.norm(pts - np.array(arc.center), axis=1), radius)
    assert a_range[0] < tr.s_a < a_range[1] and b_range[0] < tr.s_b < b_range[1]


@pytest.mark.parametrize("degrees", [0.5, 10.0, 45.0, 90.0, 135.0, 170.0])
def test_line_line_fillet_matches_the_closed_form(degrees):
    th = math.radians(degrees)
    a = Line((0.0, 0.0, 0.0), (1.0, 0.0, 0.0))
    b = Line((1.0, 0.0, 0.0), (1.0 + math.cos(th), math.sin(th), 0.0))
    r = 0.05
    tr = round_corner(a, (0.0, 1.0), b, (0.0, 1.0), r)
    check_tangent_arc(a, (0, 1), b, (0, 1), tr, r)
    interior = math.pi - th
    assert tr.arc.s_range[1] == pytest.approx(th)  # the arc turns by the corner angle
    assert tr.corner_angle == pytest.approx(th)
    assert 1.0 - tr.s_a == pytest.approx(r / math.tan(interior / 2))  # tangent length
    assert tr.max_deviation == pytest.approx(r / math.sin(interior / 2) - r, rel=1e-9)  # corner to arc


def test_the_thesis_corner_circle_into_its_radius():
    hc, sl = preset("hc"), preset("sl")
    for r in (0.03, 0.035, 0.04, 0.08):
        tr = round_corner(hc, (-3.14159, math.pi), sl, (0.45, 0.65), r)
        check_tangent_arc(hc, (-3.14159, math.pi), sl, (0.45, 0.65), tr, r)
        # Tangent to the line y = 0 from the inside: the centre is r above it, in the circle's plane.
        assert tr.arc.center[1] == pytest.approx(r) and tr.arc.center[2] == pytest.approx(0.3)
        # Tangent to the circle from the inside: centre at R - r from the circle's centre.
        assert math.dist(tr.arc.center, (0.65, 0.0, 0.3)) == pytest.approx(0.2 - r)


@pytest.mark.parametrize(
    "a, a_range, b, b_range",
    [
        # line -> arc, turning left into a circle tangent at an angle
        (
            Line((0.3, -0.2, 0.4), (0.5, 0.0, 0.4)),
            (0.0, math.hypot(0.2, 0.2)),
            CircleArc((0.6, 0.0, 0.4), 0.1, (0, 0, 1), (-1, 0, 0), (0.0, 3.0)),
            (0.0, 3.0),
        ),
        # arc -> arc with opposite senses of turning, meeting at a 60 degree corner
        (
            CircleArc((0.6, 0.0, 0.4), 0.1, (0, 0, 1), (1, 0, 0), (0.0, math.pi / 2)),
            (0.0, math.pi / 2),
            CircleArc(
                (0.6 + 0.15 * math.cos(math.radians(60)), 0.1 + 0.15 * math.sin(math.radians(60)), 0.4),
                0.15,
                (0, 0, -1),
                (-math.cos(math.radians(60)), -math.sin(math.radians(60)), 0.0),
                (0.0, 2.0),
            ),
            (0.0, 2.0),
        ),
    ],
)
def test_arcs_and_lines_in_any_combination(a, a_range, b, b_range):
    assert np.allclose(a.point(a_range[1]), b.point(b_range[0]), atol=1e-12)
    assert corner_angle(a, a_range[1], b, b_range[0]) > 0.1
    tr = round_corner(a, a_range, b, b_range, 0.02)
    check_tangent_arc(a, a_range, b, b_range, tr, 0.02)
    # Brute-force Hausdorff distance between the rounded and the original corner on dense samples.
    arc = np.array([tr.arc.point(s) for s in np.linspace(0, tr.arc.s_range[1], 3001)])
    original = np.array(
        [a.point(s) for s in np.linspace(*a_range, 6001)] + [b.point(s) for s in np.linspace(*b_range, 6001)]
    )
    cut = np.array(
        [a.point(s) for s in np.linspace(tr.s_a, a_range[1], 2001)]
        + [b.point(s) for s in np.linspace(b_range[0], tr.s_b, 2001)]
    )
    d1 = max(np.linalg.norm(original - x, axis=1).min() for x in arc[::10])
    d2 = max(np.linalg.norm(arc - x, axis=1).min() for x in cut[::10])
    assert tr.max_deviation == pytest.approx(max(d1, d2), abs=2e-5)


def test_smooth_connection_needs_no_transition():
    hc, vc = preset("hc"), preset("vc")
    assert corner_angle(hc, math.pi, vc, -math.pi) < 1e-12
    with pytest.raises(PathError, match="already smooth"):
        round_corner(hc, (-math.pi, math.pi), vc, (-math.pi, math.pi), 0.04)


def test_radius_too_large_for_the_segments_it_trims():
    a = Line((0.0, 0.0, 0.0), (0.1, 0.0, 0.0))
    b = Line((0.1, 0.0, 0.0), (0.1, 0.1, 0.0))
    with pytest.raises(PathError, match=r"0.2 m is too large for this corner: a radius must be below 0.1 m"):
        round_corner(a, (0.0, 0.1), b, (0.0, 0.1), 0.2)


def test_segments_that_do_not_meet_or_leave_the_plane():
    a = Line((0.0, 0.0, 0.0), (0.1, 0.0, 0.0))
    with pytest.raises(PathError, match="do not meet"):
        round_corner(a, (0.0, 0.1), Line((0.2, 0.0, 0.0), (0.2, 0.1, 0.0)), (0.0, 0.1), 0.01)
    out_of_plane = CircleArc((0.1, 0.05, 0.0), 0.05, (1, 0, 0), (0, -1, 0), (0.0, 1.0))  # in the y-z plane
    assert np.allclose(out_of_plane.point(0.0), a.point(0.1))
    with pytest.raises(PathError, match="not in the plane"):
        round_corner(a, (0.0, 0.1), out_of_plane, (0.0, 1.0), 0.01)


def test_every_radius_up_to_the_largest_rounds_the_thesis_corner():
    """hc into sl: the fillet's centre is r above the line and R - r from the circle's centre, so
    x_c = 0.65 - sqrt(0.04 - 0.4 r); it touches the line at x_c < 0.65: every r below 0.1 m fits."""
    hc, sl = preset("hc"), preset("sl")
    assert largest_radius(hc, (-math.pi, math.pi), sl, (0.45, 0.65)) == pytest.approx(0.1, abs=1e-9)
    for r in np.arange(0.005, 0.1, 0.005):
        tr = round_corner(hc, (-math.pi, math.pi), sl, (0.45, 0.65), float(r))
        check_tangent_arc(hc, (-math.pi, math.pi), sl, (0.45, 0.65), tr, float(r))
        assert tr.s_b == pytest.approx(0.65 - math.sqrt(0.04 - 0.4 * r), abs=1e-12)
    with pytest.raises(PathError, match=r"0.1001 m is too large for this corner: a radius must be below 0.1 m"):
        round_corner(hc, (-math.pi, math.pi), sl, (0.45, 0.65), 0.1001)


def segment(kind: str, incoming: bool, tangent: np.ndarray, p: np.ndarray, size: float, sense: int):
    """A line or arc (in the plane z = p_z) that ends (incoming) or starts at ``p`` with ``tangent``."""
    if kind == "line":
        if incoming:
            return Line(tuple(p - size * tangent), tuple(p)), (0.0, size)
        return Line(tuple(p), tuple(p + size * tangent)), (0.0, size)
    radius, span = size, 1.5
    n = np.array([0.0, 0.0, float(sense)])
    radial = np.cross(tangent, n)  # p - centre at p: the tangent is n x radial
    arc_range = (-span, 0.0) if incoming else (0.0, span)
    return CircleArc(tuple(p - radius * radial), radius, tuple(n), tuple(radial), arc_range), arc_range


@settings(max_examples=80, deadline=None)
@given(
    kinds=st.sampled_from([("line", "line"), ("line", "arc"), ("arc", "line"), ("arc", "arc")]),
    heading=st.floats(-math.pi, math.pi),
    turn=st.floats(0.1, 2.9),
    left=st.booleans(),
    sizes=st.tuples(st.floats(0.05, 0.4), st.floats(0.05, 0.4)),
    senses=st.tuples(st.sampled_from([-1, 1]), st.sampled_from([-1, 1])),
    fraction=st.floats(0.02, 0.98),
)
def test_fillets_in_closed_form_touch_both_curves_at_their_radius(kinds, heading, turn, left, sizes, senses, fraction):
    """Lines and arcs of either sense, corners of either hand: every radius below the largest gives
    an arc tangent to both (its centre at distance r from each curve, the tangents continuous);
    just above the largest is refused."""
    p = np.array([0.5, 0.1, 0.3])
    ta = np.array([math.cos(heading), math.sin(heading), 0.0])
    signed = turn if left else -turn
    tb = np.array([math.cos(heading + signed), math.sin(heading + signed), 0.0])
    a, a_range = segment(kinds[0], True, ta, p, sizes[0], senses[0])
    b, b_range = segment(kinds[1], False, tb, p, sizes[1], senses[1])
    assert np.allclose(a.point(a_range[1]), p) and np.allclose(b.point(b_range[0]), p)
    largest = largest_radius(a, a_range, b, b_range)
    assume(largest > 1e-4)
    r = fraction * largest
    tr = round_corner(a, a_range, b, b_range, r)
    check_tangent_arc(a, a_range, b, b_range, tr, r)
    centre = np.array(tr.arc.center)
    for path, rng, s in ((a, a_range, tr.s_a), (b, b_range, tr.s_b)):
        dense = np.array([path.point(x) for x in np.linspace(*rng, 4001)])
        assert np.linalg.norm(dense - centre, axis=1).min() >= r - 1e-9  # the curve never enters the fillet
        assert math.dist(path.point(s), centre) == pytest.approx(r, abs=1e-10)
    if largest < 1.0:
        with pytest.raises(PathError, match="too large for this corner"):
            round_corner(a, a_range, b, b_range, largest * (1.0 + 1e-6))

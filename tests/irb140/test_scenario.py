"""Scenario files: valid thesis cases and every kind of bad input."""

from __future__ import annotations

import math
import pathlib

import pytest

from irb140.errors import ScenarioError
from irb140.scenario import SHIPPED, load_scenario, loads_scenario

GOOD = """
name = "custom"
[limits]
qd_max = [3.0, 3.0, 4.0]
[[segments]]
path = "sl"
[segments.profile]
method = "spline"
interpolant = "pchip"
points = [[0.45, 0.5], [0.55, 1.0], [0.65, 0.5]]
"""


def test_good_scenario_and_full_path_definitions():
    sc = loads_scenario(GOOD)
    assert sc.name == "custom" and sc.limits.qd_max == (3.0, 3.0, 4.0)
    text = """
[[segments]]
elbow = "up"
[segments.path]
kind = "circle"
center = [0.65, 0.0, 0.3]
radius = 0.2
normal = [0.0, 0.0, 1.0]
zero_direction = [1.0, 0.0, 0.0]
s_range = [-3.14159, 3.14159]
[segments.profile]
method = "spline"
points = [[-3.14159, 1.0], [3.14159, 1.0]]
[[segments]]
[segments.path]
kind = "line"
start = [0.45, 0.0, 0.3]
end = [0.65, 0.0, 0.3]
[segments.profile]
method = "spline"
points = [[0.0, 1.0], [0.2, 1.0]]
"""
    sc = loads_scenario(text)
    assert [s.path_label for s in sc.segments] == ["circle", "line"]
    assert sc.segments[1].path.s_range == pytest.approx((0.0, 0.2))
    (conn,) = sc.connections
    assert conn.gap < 1e-6 and conn.corner_angle == pytest.approx(math.pi / 2, abs=1e-5) and not conn.rounded


def replace(old: str, new: str) -> str:
    assert old in GOOD
    return GOOD.replace(old, new)


BAD = [
    (replace('name = "custom"', 'name = "custom"\ncolour = "red"'), r"colour = 'red': unknown key"),
    (replace("method", "methd"), "methd"),
    (replace("qd_max = [3.0, 3.0, 4.0]", "qd_max = [3.0, -3.0, 4.0]"), r"limits.qd_max\[1\] = -3.0: must be positive"),
    (replace("qd_max = [3.0, 3.0, 4.0]", "qd_max = [3.0, 3.0]"), "limits.qd_max"),
    (replace("[0.55, 1.0]", "[0.40, 1.0]"), "strictly increasing"),
    (replace("[0.55, 1.0]", "[0.55, -1.0]"), "must be > 0"),
    (replace('path = "sl"', 'path = "zz"'), "unknown path preset"),
    (replace('interpolant = "pchip"', 'interpolant = "linear"'), "interpolant = 'linear'"),
    (
        replace('path = "sl"', 'path = { kind = "line", start = [0.5, 0.0, 0.3], end = [1.5, 0.0, 0.3] }').replace(
            "[[0.45, 0.5], [0.55, 1.0], [0.65, 0.5]]", "[[0.0, 0.5], [1.0, 0.5]]"
        ),
        r"segments\[0\].path = .*leaves the workspace at s = ",
    ),
    (
        replace('path = "sl"', 'path = { kind = "line", start = [0.45, 0.0, 0.3], end = [-0.1, 0.0, 0.3] }').replace(
            "[[0.45, 0.5], [0.55, 1.0], [0.65, 0.5]]", "[[0.0, 0.5], [0.55, 0.5]]"
        ),
        r"segments\[0\].path = .*crosses a joint limit: joint 3",
    ),
    (replace("[0.65, 0.5]]", "[0.75, 0.5]]"), "leaves the path range"),
    ("segments = []", "segments = \\[\\]: must be a non-empty list"),
    ("[[segments]\npath = 1", "not valid TOML"),
]


@pytest.mark.parametrize("text, match", BAD)
def test_bad_scenarios_name_the_field_and_the_value(text, match):
    with pytest.raises(ScenarioError, match=match):
        loads_scenario(text)


def test_missing_file(tmp_path: pathlib.Path):
    with pytest.raises(ScenarioError, match="file not found"):
        load_scenario(tmp_path / "nope.toml")


def _one_circle(path_table: str, points: str) -> str:
    return f"""
[[segments]]
[segments.path]
{path_table}
[segments.profile]
method = "spline"
points = {points}
"""


def test_a_circle_written_by_hand_is_normalised_and_defaults_its_zero_direction():
    sc = loads_scenario(
        _one_circle(
            'kind = "circle"\ncenter = [0.6, 0.0, 0.4]\nradius = 0.1\nnormal = [0.3, -0.2, 0.93]',
            "[[-1.0, 1.0], [1.0, 1.0]]",
        )
    )
    arc = sc.segments[0].path
    assert abs(math.hypot(*arc.normal) - 1.0) < 1e-15 and abs(math.hypot(*arc.zero_direction) - 1.0) < 1e-15
    assert abs(sum(a * b for a, b in zip(arc.normal, arc.zero_direction))) < 1e-15
    assert arc.s_range == pytest.approx((-math.pi, math.pi))


def test_a_circle_taught_by_three_points():
    sc = loads_scenario(
        _one_circle(
            'kind = "circle"\npoints = [[0.65, 0.0, 0.3], [0.6, 0.05, 0.3], [0.55, 0.0, 0.3]]',
            "[[0.0, 1.0], [3.14159, 1.0]]",
        )
    )
    arc = sc.segments[0].path
    assert arc.center == pytest.approx((0.6, 0.0, 0.3), abs=1e-12) and arc.radius == pytest.approx(0.05)
    assert arc.s_range == pytest.approx((0.0, math.pi))
    assert arc.point(math.pi / 2) == pytest.approx((0.6, 0.05, 0.3), abs=1e-12)


@pytest.mark.parametrize(
    "table, match",
    [
        (
            'kind = "circle"\ncenter = [0.6, 0.0, 0.4]\nradius = 0.1\nnormal = [0.0, 0.0, 0.0]',
            "normal must not be the zero vector",
        ),
        (
            'kind = "circle"\ncenter = [0.6, 0.0, 0.4]\nradius = 0.1\nnormal = [0.0, 0.0, 1.0]\nzero_direction = [0.0, 0.0, 2.0]',
            "zero_direction .* parallel to normal",
        ),
        ('kind = "circle"\npoints = [[0.5, 0.0, 0.3], [0.55, 0.0, 0.3], [0.6, 0.0, 0.3]]', "on one line"),
        (
            'kind = "circle"\npoints = [[0.5, 0.0, 0.3], [0.55, 0.0, 0.3]]',
            r"segments\[0\].path.points = .*three points",
        ),
        (
            'kind = "circle"\npoints = [[0.65, 0.0, 0.3], [0.6, 0.05, 0.3], [0.55, 0.0, 0.3]]\nradius = 0.2',
            r"segments\[0\].path.radius = 0.2: cannot be given with points",
        ),
        ('kind = "circle"\ncenter = [0.6, 0.0, 0.4]\nradius = 0.1', r"segments\[0\].path.normal .*required"),
    ],
    ids=["zero normal", "parallel zero direction", "collinear points", "two points", "points and radius", "no normal"],
)
def test_bad_circle_tables_name_the_field(table, match):
    with pytest.raises(ScenarioError, match=match):
        loads_scenario(_one_circle(table, "[[0.1, 1.0], [0.2, 1.0]]"))


def _join(first_end: float, second_start: float, second: str = "vc") -> str:
    return f"""
[[segments]]
path = "hc"
[segments.profile]
method = "spline"
points = [[-3.14159, 1.0], [{first_end!r}, 1.0]]
[[segments]]
path = "{second}"
[segments.profile]
method = "spline"
points = [[{second_start!r}, 1.0], [3.14159, 1.0]]
"""


def test_the_thesis_knots_join_its_circles():
    # hc ends at s = 3.14159 and vc starts at s = -3.14159: 1.06e-6 m apart, within the tolerance.
    (conn,) = loads_scenario(_join(3.14159, -3.14159)).connections
    assert conn.gap == pytest.approx(2 * 0.2 * math.sin(math.pi - 3.14159), rel=1e-6)


def test_a_gap_message_says_where_to_start_the_next_profile():
    with pytest.raises(ScenarioError) as err:
        loads_scenario(_join(3.14159, -3.1))
    message = str(err.value)
    assert "does not start where segments[0] ends at (0.45, 5.30718e-07, 0.3) m: gap 0.00832 m" in message
    s = float(message.split("profile at s = ")[1].split(" ")[0])
    assert s == pytest.approx(-math.pi, abs=1e-12)  # the start of vc's range, 5.3e-7 m from hc's end
    loads_scenario(_join(3.14159, s))  # following the advice joins the segments
    with pytest.raises(
        ScenarioError, match=r"move segments\[1\].path to pass through that point \(it passes 0.4 m away"
    ):
        loads_scenario(_join(0.0, -3.1))


def test_tool_limits_are_read_and_scaled_by_the_margin():
    sc = load_scenario(SHIPPED / "tool" / "hc-s.toml")
    assert sc.limits.tool_speed_max == 2.5 and sc.limits.tool_acceleration_max == 20.0
    planned = sc.limits.planned()
    assert planned.tool_speed_max == 2.5 and planned.tool_acceleration_max == 20.0
    text = GOOD.replace("qd_max = [3.0, 3.0, 4.0]", "qd_max = [3.0, 3.0, 4.0]\ntool_speed_max = 2.0\nmargin = 0.5")
    half = loads_scenario(text).limits.planned()
    assert half.tool_speed_max == 1.0 and half.tool_acceleration_max is None


@pytest.mark.parametrize(
    "line, match",
    [
        ("tool_speed_max = -1.0", r"limits.tool_speed_max = -1.0: must be positive \(m/s\)"),
        ("tool_acceleration_max = 0", r"limits.tool_acceleration_max = 0.0: must be positive \(m/s\^2\)"),
        ('tool_speed_max = "fast"', r"limits.tool_speed_max = 'fast': must be a finite number"),
        ("tool_acceleration_max = [20.0]", r"limits.tool_acceleration_max = \[20.0\]: must be a finite number"),
    ],
)
def test_bad_tool_limits_name_the_field(line, match):
    with pytest.raises(ScenarioError, match=match):
        loads_scenario(GOOD.replace("qd_max = [3.0, 3.0, 4.0]", f"qd_max = [3.0, 3.0, 4.0]\n{line}"))


def test_a_long_value_keeps_both_ends_in_the_message():
    path = "/tmp/" + "a-very-long-folder-name/" * 6 + "missing.toml"
    message = str(ScenarioError("scenario", path, "file not found"))
    assert len(message) < 120 and "missing.toml'" in message and "'/tmp/a-very" in message and "..." in message


def test_rounded_corners_inside_an_optimal_chain_are_planned_with_it():
    """The shipped pick-and-place chain: each corner between optimal segments joined "boundary"
    to "boundary" is rounded before planning and its arc planned in the chain, so the tool speed
    is continuous at both of its tangent points (a spline's arc keeps the incoming speed after
    planning instead: an optimal chain brought to rest at the corner would jump there), every
    limit holds, and the connections are reported as written (rounded, at right angles)."""
    import numpy as np

    from irb140.planning.plans import plan
    from irb140.planning.topp.limit_ratios import constraint_ratios

    written = load_scenario(SHIPPED / "optimal" / "pick-and-place.toml")
    assert len(written.segments) == 12 and not written.planned  # as written: lines, no profiles yet
    result = plan(written)
    scenario = result.scenario
    kinds = [seg.path_label for seg in scenario.segments]
    assert len(kinds) == 20 and kinds.count("transition") == 8 and scenario.planned
    segs = scenario.segments
    for a, b in zip(segs, segs[1:]):
        if "transition" not in (a.path_label, b.path_label):
            continue  # a reversal at the pick or place point: at rest there
        speed_a = float(a.profile(a.s_end)) * a.path.speed(a.s_end)
        speed_b = float(b.profile(b.s_start)) * b.path.speed(b.s_start)
        assert speed_a > 0.2 and speed_a == pytest.approx(speed_b, rel=1e-9)
        assert np.allclose(a.path.point(a.s_end), b.path.point(b.s_start), atol=1e-9)
    limits = scenario.limits.planned()
    for seg in result.segments:
        s = np.linspace(seg.segment.s_start, seg.segment.s_end, 2001)
        assert max(constraint_ratios(seg.joint_path, seg.segment.profile, limits, s).values()) <= 1.0 + 1e-9
    corners = [c for c in scenario.connections if c.rounded]
    assert len(scenario.connections) == 11 and len(corners) == 8
    assert all(c.corner_angle == pytest.approx(math.pi / 2) and c.gap < 1e-12 for c in corners)
    # The arcs keep the deviation of a 90-degree fillet, r (sqrt 2 - 1).
    arcs = [seg.transition for seg in segs if seg.transition is not None]
    assert all(tr.max_deviation == pytest.approx(0.02 * (math.sqrt(2.0) - 1.0), rel=1e-3) for tr in arcs)

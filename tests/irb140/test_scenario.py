"""Scenario files: valid thesis cases and every kind of bad input."""

from __future__ import annotations

import math
import pathlib

import pytest

from irb140.errors import ScenarioError
from irb140.scenario import load_scenario, loads_scenario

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
    (replace('path = "sl"', 'path = { kind = "line", start = [0.5, 0.0, 0.3], end = [1.5, 0.0, 0.3] }')
     .replace("[[0.45, 0.5], [0.55, 1.0], [0.65, 0.5]]", "[[0.0, 0.5], [1.0, 0.5]]"),
     r"segments\[0\].path = .*leaves the workspace at s = "),
    (replace('path = "sl"', 'path = { kind = "line", start = [0.45, 0.0, 0.3], end = [-0.1, 0.0, 0.3] }')
     .replace("[[0.45, 0.5], [0.55, 1.0], [0.65, 0.5]]", "[[0.0, 0.5], [0.55, 0.5]]"),
     r"segments\[0\].path = .*crosses a joint limit: joint 3"),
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

"""Sweep parameters: nested keys, TOML values, and studies refused before any case runs."""

from __future__ import annotations

import tomllib

import pytest

from irb140.errors import StudyError
from irb140.scenario import SHIPPED, scenario_from_dict
from irb140.study import grid

THESIS = SHIPPED / "thesis"


def scenario(name: str) -> dict:
    return tomllib.loads((THESIS / name).read_text())


@pytest.mark.parametrize(
    "spec, path, values",
    [
        ("segments[0].transition.radius=0.03,0.04", ("segments", 0, "transition", "radius"), (0.03, 0.04)),
        ("segments[0].profile.points[6][1]=9,10", ("segments", 0, "profile", "points", 6, 1), (9, 10)),
        ("limits.qd_max=[3,3,4],[3.4, 3.4, 4.5]", ("limits", "qd_max"), ([3, 3, 4], [3.4, 3.4, 4.5])),
        ('segments[0].profile.method=optimal,"spline"', ("segments", 0, "profile", "method"), ("optimal", "spline")),
        ("segments[0].elbow='up','down'", ("segments", 0, "elbow"), ("up", "down")),
        ("x=true,1e-3", ("x",), (True, 1e-3)),
    ],
)
def test_keys_nest_and_values_are_toml(spec, path, values):
    param = grid.parse_param(spec)
    assert param.path == path and param.values == values


@pytest.mark.parametrize(
    "spec, needle",
    [
        ("no value", "expected KEY=V1,V2"),
        ("a..b=1", "is not a key like"),
        ("a[x]=1", "is not a key like"),
        ("a=1,,2", "an empty value"),
    ],
)
def test_malformed_parameters(spec, needle):
    with pytest.raises(StudyError, match=needle):
        grid.parse_param(spec)


def test_values_are_set_where_the_key_points():
    data = scenario("hc-s.toml")
    grid.set_value(data, grid.parse_param("segments[0].profile.points[6][1]=9"), 9)
    assert data["segments"][0]["profile"]["points"][6] == [0, 9]


@pytest.mark.parametrize(
    "spec, needle",
    [
        ("limits.qd_max[2]=4", "limits does not exist in the scenario"),
        ("segments[3].elbow=up", r"segments\[3\] does not exist \(the list has 1 items\)"),
        ("segments[0].profile.points[13][1]=1", r"points\[13\] does not exist \(the list has 13 items\)"),
        ("name[0]=1", "name is not a list"),
    ],
)
def test_a_key_the_scenario_does_not_have_is_refused(spec, needle):
    param = grid.parse_param(spec)
    with pytest.raises(StudyError, match=needle):
        grid.check(scenario("hc-s.toml"), [param], scenario_from_dict)


@pytest.mark.parametrize(
    "spec, needle",
    [
        ("nosuchkey=1,2", r"nosuchkey=1: nosuchkey = 1: unknown key"),
        ("segments[0].profile.points[6][1]=fast", r"points\[6\]\[1\]=fast"),
        ("segments[0].elbow=sideways", "elbow"),
    ],
)
def test_a_value_the_scenario_refuses_stops_the_study(spec, needle):
    with pytest.raises(StudyError, match=needle):
        grid.check(scenario("hc-s.toml"), [grid.parse_param(spec)], scenario_from_dict)


def test_a_key_given_twice_is_refused():
    params = [grid.parse_param("segments[0].elbow=up"), grid.parse_param("segments[0].elbow=down")]
    with pytest.raises(StudyError, match="given twice"):
        grid.check(scenario("sl-s.toml"), params, scenario_from_dict)


def test_cases_are_the_product_with_the_first_parameter_slowest():
    params = [grid.parse_param("a=1,2"), grid.parse_param("b=[1,2],[3]")]
    cases = grid.cases({"a": 0, "b": []}, params)
    assert [c.values for c in cases] == [(1, [1, 2]), (1, [3]), (2, [1, 2]), (2, [3])]
    assert [c.index for c in cases] == [0, 1, 2, 3]
    assert cases[1].data == {"a": 1, "b": [3]} and cases[1].label(["a", "b"]) == "a=1,b=[3]"
    assert grid.format_value(0.1) == "0.1" and grid.format_value(True) == "true"

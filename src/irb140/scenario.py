"""Scenario files (TOML): segments of path + velocity profile, and limits.

Format (every key is checked; unknown keys are errors)::

    name = "hc-f"                       # optional
    description = "..."                 # optional

    [limits]                            # optional, Table 4.1 by default
    qd_max = [3.4907, 3.4907, 4.5379]   # rad/s, positive

    [[segments]]
    path = "hc"                         # preset: hc | vc | sl, or a table:
    # [segments.path]
    # kind = "circle"                   # centre, radius, unit normal, zero-angle direction
    # center = [0.65, 0.0, 0.3]         # m
    # radius = 0.2                      # m
    # normal = [0.0, 0.0, 1.0]
    # zero_direction = [1.0, 0.0, 0.0]
    # s_range = [-3.14159, 3.14159]     # rad
    # -- or --
    # kind = "line"
    # start = [0.45, 0.0, 0.3]          # m
    # end = [0.65, 0.0, 0.3]            # m
    # s_range = [0.45, 0.65]            # optional, arc length by default
    elbow = "up"                        # optional: up | down

    [segments.profile]
    method = "spline"
    interpolant = "natural"             # natural | not-a-knot | pchip
    points = [[-3.14159, 7.6], [0.0, 10.0], [3.14159, 7.6]]   # (s, sd)

The motion of a segment runs over its profile's range, which must lie inside
the path's range.
"""

from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass
from typing import Any

from .errors import IRB140Error, PathError, ProfileError, ScenarioError
from .joint_path import JointPath
from .parameters import QD_MAX, RobotParameters
from .paths import CircleArc, Line, Path, preset
from .profiles import INTERPOLANTS, SplineProfile

Vec3 = tuple[float, float, float]

_TOP_KEYS = {"name", "description", "limits", "segments"}
_LIMIT_KEYS = {"qd_max"}
_SEGMENT_KEYS = {"path", "elbow", "profile"}
_CIRCLE_KEYS = {"kind", "center", "radius", "normal", "zero_direction", "s_range"}
_LINE_KEYS = {"kind", "start", "end", "s_range"}
_SPLINE_KEYS = {"method", "interpolant", "points"}
PROFILE_METHODS = ("spline",)


@dataclass(frozen=True)
class Limits:
    """Joint limits used for planning.

    Attributes
    ----------
    qd_max : tuple of 3 float
        Joint velocity limits (rad/s), Table 4.1 by default.
    """

    qd_max: Vec3 = QD_MAX


@dataclass(frozen=True)
class Segment:
    """One path segment with its velocity profile.

    Attributes
    ----------
    path : Path
        Task-space path.
    path_label : str
        Preset name or path kind, for reports.
    elbow : {"up", "down"}
        Elbow configuration.
    profile : SplineProfile
        Velocity profile h(s) on ``[profile.s_start, profile.s_end]``.
    """

    path: Path
    path_label: str
    elbow: str
    profile: SplineProfile

    @property
    def s_start(self) -> float:
        """First path coordinate of the motion."""
        return self.profile.s_start

    @property
    def s_end(self) -> float:
        """Last path coordinate of the motion."""
        return self.profile.s_end


@dataclass(frozen=True)
class Scenario:
    """A validated scenario.

    Attributes
    ----------
    name : str
        Scenario name (the file stem by default).
    description : str
        Free text.
    segments : tuple of Segment
        The motion, in order.
    limits : Limits
        Planning limits.
    """

    name: str
    description: str
    segments: tuple[Segment, ...]
    limits: Limits


def _check_keys(table: dict, allowed: set[str], field: str) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(f"{field}.{key}" if field else key, table[key], f"unknown key (allowed: {', '.join(sorted(allowed))})")


def _table(value: Any, field: str) -> dict:
    if not isinstance(value, dict):
        raise ScenarioError(field, value, "must be a table")
    return value


def _number(value: Any, field: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError(field, value, "must be a finite number")
    return float(value)


def _numbers(value: Any, field: str, n: int | None = None) -> tuple[float, ...]:
    if not isinstance(value, list) or (n is not None and len(value) != n):
        raise ScenarioError(field, value, f"must be a list of {n} numbers" if n else "must be a list of numbers")
    return tuple(_number(v, f"{field}[{k}]") for k, v in enumerate(value))


def _limits(value: Any) -> Limits:
    table = _table(value, "limits")
    _check_keys(table, _LIMIT_KEYS, "limits")
    qd_max = QD_MAX
    if "qd_max" in table:
        qd_max = _numbers(table["qd_max"], "limits.qd_max", 3)  # type: ignore[assignment]
        for k, v in enumerate(qd_max):
            if v <= 0.0:
                raise ScenarioError(f"limits.qd_max[{k}]", v, "must be positive (rad/s)")
    return Limits(qd_max=qd_max)


def _path(value: Any, field: str) -> tuple[Path, str]:
    if isinstance(value, str):
        try:
            return preset(value), value
        except PathError as err:
            raise ScenarioError(field, value, str(err)) from None
    table = _table(value, field)
    kind = table.get("kind")
    try:
        if kind == "circle":
            _check_keys(table, _CIRCLE_KEYS, field)
            for key in _CIRCLE_KEYS - {"kind"}:
                if key not in table:
                    raise ScenarioError(f"{field}.{key}", None, "is required for a circle")
            return (
                CircleArc(
                    center=_numbers(table["center"], f"{field}.center", 3),
                    radius=_number(table["radius"], f"{field}.radius"),
                    normal=_numbers(table["normal"], f"{field}.normal", 3),
                    zero_direction=_numbers(table["zero_direction"], f"{field}.zero_direction", 3),
                    s_range=_numbers(table["s_range"], f"{field}.s_range", 2),
                ),
                "circle",
            )
        if kind == "line":
            _check_keys(table, _LINE_KEYS, field)
            for key in ("start", "end"):
                if key not in table:
                    raise ScenarioError(f"{field}.{key}", None, "is required for a line")
            s_range = _numbers(table["s_range"], f"{field}.s_range", 2) if "s_range" in table else None
            return (
                Line(
                    start=_numbers(table["start"], f"{field}.start", 3),
                    end=_numbers(table["end"], f"{field}.end", 3),
                    s_range=s_range,
                ),
                "line",
            )
    except PathError as err:
        raise ScenarioError(field, value, str(err)) from None
    raise ScenarioError(f"{field}.kind", kind, "must be 'circle' or 'line'")


def _profile(value: Any, field: str) -> SplineProfile:
    table = _table(value, field)
    _check_keys(table, _SPLINE_KEYS, field)
    method = table.get("method")
    if method not in PROFILE_METHODS:
        raise ScenarioError(f"{field}.method", method, f"must be one of {', '.join(PROFILE_METHODS)}")
    interpolant = table.get("interpolant", "natural")
    if interpolant not in INTERPOLANTS:
        raise ScenarioError(f"{field}.interpolant", interpolant, f"must be one of {', '.join(INTERPOLANTS)}")
    if "points" not in table:
        raise ScenarioError(f"{field}.points", None, "is required for a spline profile")
    points = table["points"]
    if not isinstance(points, list) or len(points) < 2:
        raise ScenarioError(f"{field}.points", points, "must be a list of at least two [s, sd] pairs")
    pairs = [_numbers(p, f"{field}.points[{k}]", 2) for k, p in enumerate(points)]
    try:
        return SplineProfile(tuple(p[0] for p in pairs), tuple(p[1] for p in pairs), interpolant)
    except ProfileError as err:
        raise ScenarioError(f"{field}.points", points, str(err)) from None


def _segment(value: Any, index: int, params: RobotParameters) -> Segment:
    field = f"segments[{index}]"
    table = _table(value, field)
    _check_keys(table, _SEGMENT_KEYS, field)
    for key in ("path", "profile"):
        if key not in table:
            raise ScenarioError(f"{field}.{key}", None, "is required")
    path, label = _path(table["path"], f"{field}.path")
    elbow = table.get("elbow", "up")
    if elbow not in ("up", "down"):
        raise ScenarioError(f"{field}.elbow", elbow, "must be 'up' or 'down'")
    profile = _profile(table["profile"], f"{field}.profile")
    lo, hi = path.s_range  # type: ignore[misc]
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    if profile.s_start < lo - tol or profile.s_end > hi + tol:
        raise ScenarioError(
            f"{field}.profile.points",
            [profile.s_start, profile.s_end],
            f"profile range [{profile.s_start:.6g}, {profile.s_end:.6g}] leaves the path range [{lo:.6g}, {hi:.6g}]",
        )
    try:
        JointPath(params, path, elbow).validate(profile.s_start, profile.s_end)  # type: ignore[arg-type]
    except PathError as err:
        raise ScenarioError(f"{field}.path", table["path"], str(err)) from None
    return Segment(path=path, path_label=label, elbow=elbow, profile=profile)


def scenario_from_dict(data: dict, name: str = "scenario", params: RobotParameters | None = None) -> Scenario:
    """Validate a parsed scenario.

    Parameters
    ----------
    data : dict
        Parsed TOML.
    name : str
        Default name when the data has none.
    params : RobotParameters, optional
        Robot used to validate the paths (thesis model by default).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Naming the field and the value.
    """
    params = params or RobotParameters()
    _check_keys(data, _TOP_KEYS, "")
    title = data.get("name", name)
    if not isinstance(title, str):
        raise ScenarioError("name", title, "must be a string")
    description = data.get("description", "")
    if not isinstance(description, str):
        raise ScenarioError("description", description, "must be a string")
    limits = _limits(data["limits"]) if "limits" in data else Limits()
    segments = data.get("segments")
    if not isinstance(segments, list) or not segments:
        raise ScenarioError("segments", segments, "must be a non-empty list of [[segments]] tables")
    parsed = tuple(_segment(seg, k, params) for k, seg in enumerate(segments))
    return Scenario(name=title, description=description, segments=parsed, limits=limits)


def load_scenario(path: str | pathlib.Path, params: RobotParameters | None = None) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        TOML file.
    params : RobotParameters, optional
        Robot used to validate the paths.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Missing or malformed file, or invalid content.
    """
    file = pathlib.Path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("scenario", str(file), "file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise ScenarioError("scenario", str(file), f"cannot be read ({err})") from None
    return loads_scenario(text, file.stem, params, source=str(file))


def loads_scenario(
    text: str, name: str = "scenario", params: RobotParameters | None = None, source: str = "<string>"
) -> Scenario:
    """Parse and validate scenario text (TOML).

    Parameters
    ----------
    text : str
        TOML text.
    name : str
        Default name.
    params : RobotParameters, optional
        Robot used to validate the paths.
    source : str
        Where the text came from, for messages.

    Returns
    -------
    Scenario
    """
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise ScenarioError("scenario", source, f"is not valid TOML ({err})") from None
    try:
        return scenario_from_dict(data, name, params)
    except ScenarioError:
        raise
    except IRB140Error as err:  # pragma: no cover - every path above converts its errors
        raise ScenarioError("scenario", source, str(err)) from None

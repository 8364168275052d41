"""Scenario files (TOML): segments of path + velocity profile, and limits.

Format (every key is checked; unknown keys are errors)::

    name = "hc-f"                       # optional
    description = "..."                 # optional

    [limits]                            # optional, Table 4.1 by default
    qd_max = [3.4907, 3.4907, 4.5379]   # rad/s, positive
    # qdd_max, tau_max: optional (rad/s^2, N m), for optimal profiles
    # tool_speed_max, tool_acceleration_max: optional (m/s, m/s^2: the norms of the tool's
    #                                   # velocity and acceleration), for optimal profiles
    # qddd_max, taud_max: optional (rad/s^3, N m/s: joint jerk, torque rate), for optimal
    #                                   # profiles: smooth ones, planned by sequential LP;
    #                                   # "zero" ends then also start and end at zero sdd
    # margin = 0.9                      # optional: optimal profiles plan to this fraction of
    #                                   # qd_max, qdd_max and tau_max, leaving the rest to feedback

    [[segments]]
    path = "hc"                         # preset: hc | vc | sl, or a table:
    # [segments.path]
    # kind = "circle"                   # centre, radius, normal, zero-angle direction
    # center = [0.65, 0.0, 0.3]         # m
    # radius = 0.2                      # m
    # normal = [0.0, 0.0, 1.0]          # any length, normalised
    # zero_direction = [1.0, 0.0, 0.0]  # optional: projected onto the plane, normalised;
    #                                   #   default the world z (or x) axis in the plane
    # s_range = [-3.14159, 3.14159]     # rad, optional: one turn (-pi, pi) by default
    # -- or, taught by three points (s = 0 at the first, s_range up to the last) --
    # kind = "circle"
    # points = [[0.65, 0.0, 0.3], [0.6, 0.05, 0.3], [0.55, 0.0, 0.3]]   # m: first, via, last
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
    start = "zero"                      # optional: replaces the first point's sd:
    end = "boundary"                    #   "zero" (0.001), "boundary" (sd_max there) or a number

    [segments.transition]               # optional: round the corner to the next segment
    radius = 0.04                       # m
    speed = "continue"                  # the arc keeps the incoming tool speed, or a number (m/s)

The motion of a segment runs over its profile's range, which must lie inside
the path's range. Consecutive segments must meet (within MEET_TOLERANCE, 1e-5 m); a
transition trims the two segments and inserts a tangent arc between them.
"""

from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass
from typing import Any

from irb140.errors import IRB140Error, PathError, ProfileError, ScenarioError
from irb140.model.parameters import QD_MAX, RobotParameters
from irb140.path.joint_path import JointPath
from irb140.path.paths import CircleArc, Line, Path, circle_through, distance_to, preset
from irb140.path.transitions import Transition, corner_angle, round_corner
from irb140.planning.profiles import INTERPOLANTS, SplineProfile, VelocityProfile, bound_curve
from irb140.tolerances import MEET_TOLERANCE

Vec3 = tuple[float, float, float]

_TOP_KEYS = {"name", "description", "limits", "segments", "uncertainty"}
_LIMIT_KEYS = {
    "qd_max",
    "qdd_max",
    "tau_max",
    "margin",
    "tool_speed_max",
    "tool_acceleration_max",
    "qddd_max",
    "taud_max",
}
_SEGMENT_KEYS = {"path", "elbow", "profile", "transition"}
_TRANSITION_KEYS = {"radius", "speed"}
#: How "zero" velocity is entered in spline points (the thesis's Maple code uses 0.001).
ZERO_VELOCITY = 0.001
_CIRCLE_KEYS = {"kind", "center", "radius", "normal", "zero_direction", "s_range", "points"}
_LINE_KEYS = {"kind", "start", "end", "s_range"}
_SPLINE_KEYS = {"method", "interpolant", "points", "start", "end"}
_OPTIMAL_KEYS = {"method", "start", "end", "intervals", "subdivisions", "friction"}
PROFILE_METHODS = ("spline", "optimal")


@dataclass(frozen=True)
class Limits:
    """The scenario's ``[limits]`` table.

    The planner's own type is :class:`irb140.planning.topp.optimal.PathLimits` (the limits a
    profile respects, and whether friction counts in the torques); :meth:`planned` gives it,
    with the margin applied. The margin, and the actuators' torque limits of closed-loop
    simulation, belong to the scenario only.

    Attributes
    ----------
    qd_max : tuple of 3 float
        Joint velocity limits (rad/s), Table 4.1 by default.
    qdd_max : tuple of 3 float or None
        Joint acceleration limits (rad/s^2), used by optimal profiles.
    tau_max : tuple of 3 float or None
        Joint torque limits (N m), used by optimal profiles; also the
        actuators' limits in closed-loop simulation.
    margin : float
        Fraction (0, 1] of every limit an optimal profile plans to, leaving
        the rest for feedback.
    tool_speed_max : float or None
        Tool speed limit (m/s), used by optimal profiles.
    tool_acceleration_max : float or None
        Tool acceleration limit (m/s^2, the norm of the vector), used by optimal profiles.
    qddd_max : tuple of 3 float or None
        Joint jerk limits (rad/s^3), used by optimal profiles.
    taud_max : tuple of 3 float or None
        Joint torque-rate limits (N m/s), used by optimal profiles.
    """

    qd_max: Vec3 = QD_MAX
    qdd_max: Vec3 | None = None
    tau_max: Vec3 | None = None
    margin: float = 1.0
    tool_speed_max: float | None = None
    tool_acceleration_max: float | None = None
    qddd_max: Vec3 | None = None
    taud_max: Vec3 | None = None

    def planned(self, friction: bool = True):
        """The limits an optimal profile plans to (each one times ``margin``), as the planner's
        :class:`~irb140.planning.topp.optimal.PathLimits`.

        Parameters
        ----------
        friction : bool
            Count Coulomb and viscous friction in the torques.
        """
        from irb140.planning.topp.optimal import PathLimits

        def scaled(vec):
            return None if vec is None else tuple(v * self.margin for v in vec)

        def one(value):
            return None if value is None else value * self.margin

        return PathLimits(
            scaled(self.qd_max),
            scaled(self.qdd_max),
            scaled(self.tau_max),
            friction,
            one(self.tool_speed_max),
            one(self.tool_acceleration_max),
            scaled(self.qddd_max),
            scaled(self.taud_max),
        )


@dataclass(frozen=True)
class Segment:
    """One path segment with its velocity profile.

    Attributes
    ----------
    path : Path
        Task-space path.
    path_label : str
        Preset name or path kind, for reports (``transition`` for an inserted arc).
    elbow : {"up", "down"}
        Elbow configuration.
    profile : VelocityProfile
        Velocity profile h(s) (a spline or a time-optimal profile), defined on a range
        containing the motion.
    s_start, s_end : float
        The motion's range of path coordinates (trimmed by transitions).
    source : int
        Index of the scenario's ``[[segments]]`` entry it comes from (for an
        inserted arc: the entry before it).
    transition : Transition or None
        For an inserted arc, its geometry.
    """

    path: Path
    path_label: str
    elbow: str
    profile: VelocityProfile
    s_start: float
    s_end: float
    source: int
    transition: Transition | None = None

    @property
    def is_transition(self) -> bool:
        """True for an arc inserted to round a corner."""
        return self.transition is not None


@dataclass(frozen=True)
class ConnectionInfo:
    """A connection between two consecutive scenario segments.

    Attributes
    ----------
    after : int
        Index of the incoming segment (``[[segments]]`` entry).
    gap : float
        Distance between the end of one and the start of the other (m).
    corner_angle : float
        Angle between their tangents (rad); 0 is smooth.
    rounded : bool
        A transition arc replaces the corner.
    """

    after: int
    gap: float
    corner_angle: float
    rounded: bool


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
    connections : tuple of ConnectionInfo
        Each connection of the scenario's segments (before transitions).
    original : tuple of Segment
        The segments as written, before transitions trimmed them.
    transitions : tuple of (dict or None)
        Per written segment, the transition to round its corner to the next with (``radius``,
        ``speed``); empty once planned (:func:`irb140.planning.plans.plan` rounds them).
    optimal : tuple of (dict or None)
        Per written segment, the options of its optimal profile (solved by planning; the
        segment's ``profile`` is None until then); empty once planned.

    A loaded scenario is as written: its optimal profiles are not solved and its corners not
    rounded. :func:`irb140.planning.plans.plan` does both, and its ``Plan.scenario`` is the
    scenario as planned (``segments`` trimmed, with their arcs and profiles).
    """

    name: str
    description: str
    segments: tuple[Segment, ...]
    limits: Limits
    connections: tuple["ConnectionInfo", ...] = ()
    original: tuple[Segment, ...] = ()
    transitions: tuple = ()
    optimal: tuple = ()

    @property
    def planned(self) -> bool:
        """Whether every segment has its profile and every corner its arc."""
        return not any(t is not None for t in self.transitions) and not any(o is not None for o in self.optimal)


def _check_keys(table: dict, allowed: set[str], field: str) -> None:
    for key in table:
        if key not in allowed:
            raise ScenarioError(
                f"{field}.{key}" if field else key, table[key], f"unknown key (allowed: {', '.join(sorted(allowed))})"
            )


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
    values: dict = {}
    for key, unit in (
        ("qd_max", "rad/s"),
        ("qdd_max", "rad/s^2"),
        ("tau_max", "N m"),
        ("qddd_max", "rad/s^3"),
        ("taud_max", "N m/s"),
    ):
        if key in table:
            vec = _numbers(table[key], f"limits.{key}", 3)
            for k, v in enumerate(vec):
                if v <= 0.0:
                    raise ScenarioError(f"limits.{key}[{k}]", v, f"must be positive ({unit})")
            values[key] = vec
    for key, unit in (("tool_speed_max", "m/s"), ("tool_acceleration_max", "m/s^2")):
        if key in table:
            value = _number(table[key], f"limits.{key}")
            if value <= 0.0:
                raise ScenarioError(f"limits.{key}", value, f"must be positive ({unit})")
            values[key] = value
    if "margin" in table:
        margin = _number(table["margin"], "limits.margin")
        if not 0.0 < margin <= 1.0:
            raise ScenarioError("limits.margin", margin, "must lie in (0, 1]: the fraction of each limit to plan to")
        values["margin"] = margin
    return Limits(**values)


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
            if "points" in table:
                extra = sorted(set(table) - {"kind", "points"})
                if extra:
                    raise ScenarioError(
                        f"{field}.{extra[0]}",
                        table[extra[0]],
                        "cannot be given with points (the three points fix the circle and its range)",
                    )
                pts = table["points"]
                if not isinstance(pts, list) or len(pts) != 3:
                    raise ScenarioError(f"{field}.points", pts, "must be three points [x, y, z] (m): first, via, last")
                return (
                    circle_through(*(_numbers(pt, f"{field}.points[{k}]", 3) for k, pt in enumerate(pts))),
                    "circle",
                )
            for key in ("center", "radius", "normal"):
                if key not in table:
                    raise ScenarioError(f"{field}.{key}", None, "is required for a circle (or give points)")
            optional = {}
            if "zero_direction" in table:
                optional["zero_direction"] = _numbers(table["zero_direction"], f"{field}.zero_direction", 3)
            if "s_range" in table:
                optional["s_range"] = _numbers(table["s_range"], f"{field}.s_range", 2)
            return (
                CircleArc(
                    center=_numbers(table["center"], f"{field}.center", 3),
                    radius=_number(table["radius"], f"{field}.radius"),
                    normal=_numbers(table["normal"], f"{field}.normal", 3),
                    **optional,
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


def _end_velocity(value: Any, field: str, jp: JointPath, s: float, qd_max) -> float:
    if value == "zero":
        return ZERO_VELOCITY
    if value == "boundary":
        return float(bound_curve(jp, [s], qd_max).sd_max[0])
    if isinstance(value, str):
        raise ScenarioError(field, value, "must be 'zero', 'boundary' or a positive number")
    number = _number(value, field)
    if number <= 0.0:
        raise ScenarioError(field, value, "must be 'zero', 'boundary' or a positive number")
    return number


def _optimal_spec(table: dict, field: str) -> dict:
    """The options of an optimal profile (it is solved once all segments are known)."""
    _check_keys(table, _OPTIMAL_KEYS, field)
    ends = []
    for key in ("start", "end"):
        value = table.get(key, "zero")
        if isinstance(value, str) and value not in ("zero", "boundary"):
            raise ScenarioError(f"{field}.{key}", value, "must be 'zero', 'boundary' or a velocity >= 0 (a number)")
        if value not in ("zero", "boundary"):
            value = _number(value, f"{field}.{key}")
            if value < 0.0:
                raise ScenarioError(f"{field}.{key}", value, "must be 'zero', 'boundary' or a velocity >= 0")
        ends.append(value)
    grid = {}  # None: the planner's default (the jerk planner has its own)
    for key, lo, hi in (("intervals", 10, 100_000), ("subdivisions", 2, 100)):
        value = table.get(key)
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or not lo <= value <= hi):
            raise ScenarioError(f"{field}.{key}", value, f"must be an integer from {lo} to {hi}")
        grid[key] = value
    friction = table.get("friction", True)
    if not isinstance(friction, bool):
        raise ScenarioError(f"{field}.friction", friction, "must be true or false")
    return {"start": ends[0], "end": ends[1], **grid, "friction": friction, "field": field}


def _profile(value: Any, field: str, jp: JointPath, limits: Limits):
    table = _table(value, field)
    _check_keys(table, _SPLINE_KEYS | _OPTIMAL_KEYS, field)
    method = table.get("method")
    if method not in PROFILE_METHODS:
        raise ScenarioError(f"{field}.method", method, f"must be one of {', '.join(PROFILE_METHODS)}")
    if method == "optimal":
        return _optimal_spec(table, field)
    _check_keys(table, _SPLINE_KEYS, field)
    qd_max = limits.qd_max
    interpolant = table.get("interpolant", "natural")
    if interpolant not in INTERPOLANTS:
        raise ScenarioError(f"{field}.interpolant", interpolant, f"must be one of {', '.join(INTERPOLANTS)}")
    if "points" not in table:
        raise ScenarioError(f"{field}.points", None, "is required for a spline profile")
    points = table["points"]
    if not isinstance(points, list) or len(points) < 2:
        raise ScenarioError(f"{field}.points", points, "must be a list of at least two [s, sd] pairs")
    pairs = [list(_numbers(p, f"{field}.points[{k}]", 2)) for k, p in enumerate(points)]
    try:
        if "start" in table:
            pairs[0][1] = _end_velocity(table["start"], f"{field}.start", jp, pairs[0][0], qd_max)
        if "end" in table:
            pairs[-1][1] = _end_velocity(table["end"], f"{field}.end", jp, pairs[-1][0], qd_max)
    except IRB140Error as err:
        if isinstance(err, ScenarioError):
            raise
        raise ScenarioError(f"{field}.points", points, str(err)) from None
    try:
        return SplineProfile(tuple(p[0] for p in pairs), tuple(p[1] for p in pairs), interpolant)
    except ProfileError as err:
        raise ScenarioError(f"{field}.points", points, str(err)) from None


def _segment(
    value: Any, index: int, params: RobotParameters, limits: Limits
) -> tuple[Segment, dict | None, dict | None]:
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
    jp = JointPath(params, path, elbow)  # type: ignore[arg-type]
    if isinstance(table["profile"], dict) and table["profile"].get("method") == "optimal":
        try:  # an optimal profile spans its path: check the path before planning on it
            jp.validate(*path.s_range)  # type: ignore[misc]
        except PathError as err:
            raise ScenarioError(f"{field}.path", table["path"], str(err)) from None
    profile = _profile(table["profile"], f"{field}.profile", jp, limits)
    optimal = profile if isinstance(profile, dict) else None
    lo, hi = path.s_range  # type: ignore[misc]
    if optimal is not None:
        segment = Segment(
            path=path,
            path_label=label,
            elbow=elbow,
            profile=None,  # type: ignore[arg-type]
            s_start=lo,
            s_end=hi,
            source=index,
        )
        return segment, _transition_spec(table, field), optimal
    tol = 1e-9 * max(1.0, abs(lo), abs(hi))
    if profile.s_start < lo - tol or profile.s_end > hi + tol:
        raise ScenarioError(
            f"{field}.profile.points",
            [profile.s_start, profile.s_end],
            f"profile range [{profile.s_start:.6g}, {profile.s_end:.6g}] leaves the path range [{lo:.6g}, {hi:.6g}]",
        )
    try:
        jp.validate(profile.s_start, profile.s_end)
    except PathError as err:
        raise ScenarioError(f"{field}.path", table["path"], str(err)) from None
    segment = Segment(
        path=path,
        path_label=label,
        elbow=elbow,
        profile=profile,
        s_start=profile.s_start,
        s_end=profile.s_end,
        source=index,
    )
    return segment, _transition_spec(table, field), None


def _transition_spec(table: dict, field: str) -> dict | None:
    transition = None
    if "transition" in table:
        transition = _table(table["transition"], f"{field}.transition")
        _check_keys(transition, _TRANSITION_KEYS, f"{field}.transition")
        if "radius" not in transition:
            raise ScenarioError(f"{field}.transition.radius", None, "is required")
        radius = _number(transition["radius"], f"{field}.transition.radius")
        if radius <= 0.0:
            raise ScenarioError(f"{field}.transition.radius", radius, "must be a positive number of metres")
        speed = transition.get("speed", "continue")
        if speed != "continue":
            speed = _number(speed, f"{field}.transition.speed")
            if speed <= 0.0:
                raise ScenarioError(f"{field}.transition.speed", speed, "must be 'continue' or a positive speed (m/s)")
        transition = {"radius": radius, "speed": speed}
    return transition


def gap_advice(prev: Segment, nxt: Segment, k: int, gap: float) -> str:
    """The gap message: how far apart the segments are and what to change."""
    end = prev.path.point(prev.s_end)
    where = "(" + ", ".join(f"{c:.6g}" for c in end) + ")"
    text = (
        f"does not start where segments[{k - 1}] ends at {where} m: gap {gap:.3g} m (tolerance {MEET_TOLERANCE:g} m); "
    )
    lo, hi = nxt.path.s_range
    s = min(max(nxt.path.project(end, near=nxt.s_start), lo), hi)
    if math.dist(nxt.path.point(s), end) <= MEET_TOLERANCE:
        return text + f"start segments[{k}]'s profile at s = {s:.12g} (its first point's s is {nxt.s_start:.12g})"
    nearest = distance_to(nxt.path, lo, hi, end)
    return text + f"move segments[{k}].path to pass through that point (it passes {nearest:.3g} m away)"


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
    if "uncertainty" in data:  # the Monte Carlo study's ranges (irb140 robustness); checked here, used there
        from irb140.study.uncertainty import parse_uncertainty

        parse_uncertainty(data["uncertainty"])
    limits = _limits(data["limits"]) if "limits" in data else Limits()
    segments = data.get("segments")
    if not isinstance(segments, list) or not segments:
        raise ScenarioError("segments", segments, "must be a non-empty list of [[segments]] tables")
    parsed = [_segment(seg, k, params, limits) for k, seg in enumerate(segments)]
    written, transitions, specs = ([p[i] for p in parsed] for i in range(3))
    infos = _check_connections(written, transitions, params)
    return Scenario(
        name=title,
        description=description,
        segments=tuple(written),
        limits=limits,
        connections=tuple(infos),
        original=tuple(written),
        transitions=tuple(transitions),
        optimal=tuple(specs),
    )


def _check_connections(segments: list[Segment], transitions: list[dict | None], params: RobotParameters):
    """Every connection as written: the segments meet, and each transition's arc fits its corner
    and stays in the workspace (planning rounds it: :mod:`irb140.planning.segments`)."""
    infos = []
    for k in range(1, len(segments)):
        prev, nxt, spec = segments[k - 1], segments[k], transitions[k - 1]
        gap = math.dist(prev.path.point(prev.s_end), nxt.path.point(nxt.s_start))
        if gap > MEET_TOLERANCE:
            raise ScenarioError(f"segments[{k}].path", nxt.path_label, gap_advice(prev, nxt, k, gap))
        angle = corner_angle(prev.path, prev.s_end, nxt.path, nxt.s_start)
        infos.append(ConnectionInfo(after=k - 1, gap=gap, corner_angle=angle, rounded=spec is not None))
        if spec is not None:
            rounded_corner(prev, nxt, spec, f"segments[{k - 1}].transition", params)
    if transitions[-1] is not None:
        raise ScenarioError(
            f"segments[{len(segments) - 1}].transition",
            transitions[-1]["radius"],
            "the last segment has no next segment to connect to",
        )
    return infos


def rounded_corner(prev: Segment, nxt: Segment, spec: dict, field: str, params: RobotParameters) -> Transition:
    """The transition arc of ``spec`` between two segments, checked in the workspace.

    Raises
    ------
    ScenarioError
        Naming ``field.radius``: a radius that does not fit, or an arc the arm cannot follow.
    """
    try:
        tr = round_corner(prev.path, (prev.s_start, prev.s_end), nxt.path, (nxt.s_start, nxt.s_end), spec["radius"])
    except PathError as err:
        raise ScenarioError(f"{field}.radius", spec["radius"], str(err)) from None
    try:
        JointPath(params, tr.arc, prev.elbow).validate(0.0, tr.arc.s_range[1], samples=201)  # type: ignore[arg-type]
    except PathError as err:
        raise ScenarioError(f"{field}.radius", spec["radius"], f"the transition arc: {err}") from None
    return tr


#: The scenarios shipped with the package (``scenarios/`` of the repository).
SHIPPED = pathlib.Path(__file__).resolve().parent / "scenarios"


def shipped_path(path: str | pathlib.Path) -> pathlib.Path:
    """``path`` itself where it exists; otherwise the shipped scenario it names, from any folder:
    ``thesis/hc-s``, ``thesis/hc-s.toml`` or ``scenarios/thesis/hc-s.toml`` (``path`` unchanged
    where none matches)."""
    file = pathlib.Path(path)
    if file.exists():
        return file
    parts = file.parts[1:] if file.parts[:1] == ("scenarios",) else file.parts
    if parts and not file.is_absolute():
        candidate = SHIPPED.joinpath(*parts)
        for option in (candidate, candidate.with_name(candidate.name + ".toml")):
            if option.is_file():
                return option
    return file


def shipped_scenario_text(case: str, folder: str = "thesis") -> str:
    """Text of a shipped scenario, e.g. ``shipped_scenario_text("hc-f")`` or ``("hc-s", "optimal")``."""
    return (SHIPPED / folder / f"{case}.toml").read_text(encoding="utf-8")


def load_scenario(path: str | pathlib.Path, params: RobotParameters | None = None) -> Scenario:
    """Read and validate a scenario file.

    Parameters
    ----------
    path : str or Path
        TOML file, or a shipped scenario's name (:func:`shipped_path`: ``thesis/hc-s``).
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
    file = shipped_path(path)
    try:
        text = file.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError("scenario", str(file), "file not found") from None
    except UnicodeDecodeError:
        kind = "an SSP package (run it with irb140 simulate)" if file.suffix.lower() == ".ssp" else "not UTF-8 text"
        raise ScenarioError("scenario", str(file), f"is not a scenario (TOML): {kind}") from None
    except OSError as err:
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

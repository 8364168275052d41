"""From a scenario as written to the motion as planned: profiles solved, corners rounded.

:func:`build` is what :func:`irb140.planning.plans.plan` runs first: the corners inside a chain
of optimal segments rounded (their arcs planned with the chain), every optimal profile solved
(a run of segments joined "boundary" to "boundary" as one chain), then the remaining corners
rounded with arcs that keep the incoming tool speed.
"""

from __future__ import annotations

from dataclasses import replace

from irb140.errors import IRB140Error, ScenarioError
from irb140.model.parameters import RobotParameters
from irb140.path.joint_path import JointPath
from irb140.path.transitions import corner_angle
from irb140.planning.profiles import SplineProfile
from irb140.scenario import Limits, Scenario, Segment, rounded_corner
from irb140.tolerances import SMOOTH_ANGLE


def build(scenario: Scenario, params: RobotParameters) -> Scenario:
    """The scenario as planned: every optimal profile solved, every corner rounded (a planned
    scenario is returned as it is)."""
    if scenario.planned:
        return scenario
    written = list(scenario.segments)
    transitions = list(scenario.transitions) or [None] * len(written)
    specs = list(scenario.optimal) or [None] * len(written)
    rounded, transitions, specs = round_optimal_corners(written, transitions, specs, params)
    solved = solve_profiles(rounded, specs, scenario.limits, params)
    final = connect(solved, transitions, params)
    return replace(scenario, segments=tuple(final), original=tuple(written), transitions=(), optimal=())


def solve_profiles(segments: list[Segment], specs: list[dict | None], limits: Limits, params) -> list[Segment]:
    """Solve the optimal profiles; a run of optimal segments joined end "boundary" to start
    "boundary" is planned as one chain, so the velocity through each connection is the largest
    feasible one (tool speed continuous; brought to rest at a corner when acceleration or
    torque limits apply, since the joint velocities would jump there)."""
    from irb140.planning.topp.optimal import DEFAULT_INTERVALS, DEFAULT_SUBDIVISIONS, solve_chain

    planned = limits.planned()
    out = list(segments)
    k = 0
    while k < len(segments):
        if specs[k] is None:
            k += 1
            continue
        chain = [k]
        while (
            chain[-1] + 1 < len(segments)
            and specs[chain[-1] + 1] is not None
            and specs[chain[-1]]["end"] == "boundary"
            and specs[chain[-1] + 1]["start"] == "boundary"
        ):
            chain.append(chain[-1] + 1)
        first, last = specs[chain[0]], specs[chain[-1]]
        junctions = []
        for a, b in zip(chain[:-1], chain[1:]):
            sa, sb = segments[a], segments[b]
            angle = corner_angle(sa.path, sa.s_end, sb.path, sb.s_start)
            limited = (
                planned.qdd_max is not None or planned.tau_max is not None or planned.tool_acceleration_max is not None
            )
            junctions.append("rest" if angle > SMOOTH_ANGLE and limited else "continuous")
        path_limits = limits.planned(friction=first["friction"])
        if path_limits.smooth:
            for i in chain:
                out[i] = solve_smooth(segments[i], specs[i], path_limits, params, len(chain) > 1)
            k = chain[-1] + 1
            continue
        pieces = [
            (JointPath(params, segments[i].path, segments[i].elbow), (segments[i].s_start, segments[i].s_end))  # type: ignore[arg-type]
            for i in chain
        ]
        try:
            profiles = solve_chain(
                pieces,
                path_limits,
                first["start"],
                last["end"],
                first["intervals"] or DEFAULT_INTERVALS,
                first["subdivisions"] or DEFAULT_SUBDIVISIONS,
                junctions=junctions,
            )
        except IRB140Error as err:
            raise ScenarioError(first["field"], {"start": first["start"], "end": last["end"]}, str(err)) from None
        for i, prof in zip(chain, profiles):
            out[i] = replace(segments[i], profile=prof)
        k = chain[-1] + 1
    return out


def solve_smooth(segment: Segment, spec: dict, path_limits, params, chained: bool) -> Segment:
    """One jerk- or torque-rate-limited segment (:func:`irb140.planning.topp.jerk.solve`)."""
    from irb140.planning.topp import jerk

    if chained:
        raise ScenarioError(
            f"{spec['field']}.end",
            spec["end"],
            'jerk and torque-rate limits plan each segment on its own: end it at "zero" or a number, '
            'not "boundary" into the next one',
        )
    jp = JointPath(params, segment.path, segment.elbow)  # type: ignore[arg-type]
    grid = {
        "intervals": spec["intervals"] or jerk.DEFAULT_INTERVALS,
        "subdivisions": spec["subdivisions"] or jerk.DEFAULT_SUBDIVISIONS,
    }
    try:
        profile = jerk.solve(jp, (segment.s_start, segment.s_end), path_limits, spec["start"], spec["end"], **grid)
    except IRB140Error as err:
        raise ScenarioError(spec["field"], {"start": spec["start"], "end": spec["end"]}, str(err)) from None
    return replace(segment, profile=profile)


def round_optimal_corners(
    segments: list[Segment], transitions: list[dict | None], specs: list[dict | None], params: RobotParameters
):
    """Round the corners inside a chain of optimal segments (end "boundary" into start "boundary")
    before planning, so that the arc is planned with them: the velocity through it is the largest
    feasible, tool speed continuous at both tangent points. (A spline's corner keeps the incoming
    tool speed over the arc, after planning: :func:`_connect`.) The segments, transitions (None
    where rounded here) and optimal specs of the pieces."""
    chained = [
        transitions[k] is not None
        and specs[k] is not None
        and k + 1 < len(segments)
        and specs[k + 1] is not None
        and specs[k]["end"] == "boundary"
        and specs[k + 1]["start"] == "boundary"
        for k in range(len(segments))
    ]
    if not any(chained):
        return segments, transitions, specs
    out, out_tr, out_specs = [segments[0]], [], [specs[0]]
    for k in range(1, len(segments)):
        prev, nxt, spec = out[-1], segments[k], transitions[k - 1]
        if not chained[k - 1]:
            out_tr.append(spec)
            out.append(nxt)
            out_specs.append(specs[k])
            continue
        field = f"segments[{k - 1}].transition"
        tr = rounded_corner(prev, nxt, spec, field, params)
        arc = Segment(
            path=tr.arc,
            path_label="transition",
            elbow=prev.elbow,
            profile=None,  # type: ignore[arg-type]
            s_start=0.0,
            s_end=tr.arc.s_range[1],
            source=prev.source,
            transition=tr,
        )
        out[-1] = replace(prev, s_end=tr.s_a)
        out += [arc, replace(nxt, s_start=tr.s_b)]
        out_tr += [None, None]
        out_specs += [dict(specs[k - 1], start="boundary", end="boundary", field=field), specs[k]]
    out_tr.append(transitions[-1])
    return out, out_tr, out_specs


def connect(segments: list[Segment], transitions: list[dict | None], params: RobotParameters) -> list[Segment]:
    """Insert the requested transition arcs (the connections were checked, and reported, as the
    scenario was loaded): each trims its two segments and keeps the incoming tool speed (``speed
    = "continue"``) or a given one."""
    out: list[Segment] = [segments[0]]
    for k in range(1, len(segments)):
        prev, nxt, spec = out[-1], segments[k], transitions[k - 1]
        if spec is None:
            out.append(nxt)
            continue
        tr = rounded_corner(prev, nxt, spec, f"segments[{k - 1}].transition", params)
        if spec["speed"] == "continue":
            h_end, _ = prev.profile.evaluate(tr.s_a)
            speed = h_end * prev.path.speed(tr.s_a)
        else:
            speed = spec["speed"]
        arc_rate = speed / tr.arc.radius
        arc_profile = SplineProfile((0.0, tr.arc.s_range[1]), (arc_rate, arc_rate), "natural")
        arc = Segment(
            path=tr.arc,
            path_label="transition",
            elbow=prev.elbow,
            profile=arc_profile,
            s_start=0.0,
            s_end=tr.arc.s_range[1],
            source=prev.source,
            transition=tr,
        )
        out[-1] = replace(prev, s_end=tr.s_a)
        out.append(arc)
        out.append(replace(nxt, s_start=tr.s_b))
    return out

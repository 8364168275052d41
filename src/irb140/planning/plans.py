"""Planning: from a scenario to per-segment joint paths, profiles, periods and bound checks."""

from __future__ import annotations

import collections
import dataclasses
import tomllib
from dataclasses import dataclass
from typing import TYPE_CHECKING

from irb140.model.parameters import RobotParameters
from irb140.path.joint_path import JointPath
from irb140.planning.profiles import BoundCheck, check_velocity_bounds, planned_period
from irb140.planning.segments import build

if TYPE_CHECKING:  # the scenario module imports the planning package (profiles): no cycle at run time
    from irb140.scenario import Scenario, Segment


@dataclass(frozen=True)
class SegmentPlan:
    """Plan of one segment.

    Attributes
    ----------
    segment : Segment
        The scenario's segment.
    joint_path : JointPath
        Phi(s) for the segment.
    period : float
        Planned period ``integral ds / h(s)`` over the profile's range (s).
    bounds : BoundCheck
        Largest ratio of h(s) to the joint-velocity bound, its joint and s.
    """

    segment: Segment
    joint_path: JointPath
    period: float
    bounds: BoundCheck


@dataclass(frozen=True)
class Plan:
    """Plan of a whole scenario.

    Attributes
    ----------
    scenario : Scenario
        The input.
    segments : tuple of SegmentPlan
        One plan per segment.
    """

    scenario: Scenario
    segments: tuple[SegmentPlan, ...]

    @property
    def period(self) -> float:
        """Planned period of the whole motion, the sum over segments (s)."""
        return sum(seg.period for seg in self.segments)


def plan(scenario: Scenario, params: RobotParameters | None = None) -> Plan:
    """Plan every segment of a scenario.

    Parameters
    ----------
    scenario : Scenario
        Validated scenario, as written (its optimal profiles are solved and its corners rounded
        here) or as planned.
    params : RobotParameters, optional
        Robot model (thesis values by default).

    Returns
    -------
    Plan
    """
    params = params or RobotParameters()
    scenario = build(scenario, params)  # optimal profiles solved, corners rounded
    plans = []
    for seg in scenario.segments:
        jp = JointPath(params, seg.path, seg.elbow)  # type: ignore[arg-type]
        plans.append(
            SegmentPlan(
                segment=seg,
                joint_path=jp,
                period=planned_period(seg.profile, seg.s_start, seg.s_end),
                bounds=check_velocity_bounds(jp, seg.profile, scenario.limits.qd_max, s_range=(seg.s_start, seg.s_end)),
            )
        )
    return Plan(scenario=scenario, segments=tuple(plans))


#: The last plans of scenario texts in this process (text -> Plan), most recent last.
_PLANS: collections.OrderedDict[str, Plan] = collections.OrderedDict()
_PLANS_KEPT = 16


def plan_text(text: str, name: str = "scenario", source: str = "scenario text") -> Plan:
    """Parse, validate and plan scenario text (TOML), remembering the last plans of a process.

    The co-simulation's trajectory unit and the study workers plan the same text in one process
    (an in-process host shares the library with its units): the second call is free.

    Parameters
    ----------
    text : str
        Scenario, TOML.
    name : str
        The scenario's name when the text has none (as :func:`irb140.scenario.loads_scenario`).
    source : str
        Where the text came from, for error messages.

    Returns
    -------
    Plan

    Raises
    ------
    ScenarioError
        As :func:`irb140.scenario.loads_scenario` (a text that fails is not remembered).
    """
    from irb140.scenario import loads_scenario

    planned = _PLANS.get(text)
    if planned is None:
        planned = plan(loads_scenario(text, name, source=source))
        _PLANS[text] = planned
        if len(_PLANS) > _PLANS_KEPT:
            _PLANS.popitem(last=False)
    else:
        _PLANS.move_to_end(text)
    if planned.scenario.name == name or "name" in tomllib.loads(text):
        return planned
    return dataclasses.replace(planned, scenario=dataclasses.replace(planned.scenario, name=name))

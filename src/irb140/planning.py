"""Planning: from a scenario to per-segment joint paths, profiles, periods and bound checks."""

from __future__ import annotations

from dataclasses import dataclass

from .joint_path import JointPath
from .parameters import RobotParameters
from .profiles import BoundCheck, check_velocity_bounds, planned_period
from .scenario import Scenario, Segment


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
        Validated scenario.
    params : RobotParameters, optional
        Robot model (thesis values by default).

    Returns
    -------
    Plan
    """
    params = params or RobotParameters()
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

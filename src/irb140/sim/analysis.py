"""Metrics and outcome of a closed-loop run: periods, tracking errors, status.

Works on recorded arrays (from any master), so the numbers do not depend on
how the run was made. Errors are measured on the plant's true joint angles,
projected anew onto the path: with a sensor in the loop the trajectory
unit's own projection is of the measured angles.

A run's :class:`Status` is one of ``completed`` (the end of the path reached
with tracking within the threshold and the robot within its limits),
``tracking_failed``, ``limits_exceeded`` (a joint's speed, or a commanded
torque, beyond :data:`LIMIT_TOLERANCE` times its limit: :func:`limit_excess`),
``not_reached`` (the run stopped before the end), ``joint_limit`` (a joint
reached a hard stop), ``diverged`` (a non-finite or out-of-bounds value),
``unit_failed`` (a unit's step failed) or ``interrupted`` (stopped by the
user).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from irb140.control.motion import SegmentTrajectory, end_of_motion
from irb140.errors import IRB140Error
from irb140.model.kinematics import fk_batch, ik_batch
from irb140.model.parameters import RobotParameters
from irb140.path.paths import distance_to, distance_to_batch
from irb140.planning.plans import Plan
from irb140.planning.profiles import planned_period


class Status(str, enum.Enum):
    """Outcome of a closed-loop run."""

    COMPLETED = "completed"
    TRACKING_FAILED = "tracking_failed"
    NOT_REACHED = "not_reached"
    JOINT_LIMIT = "joint_limit"
    DIVERGED = "diverged"
    UNIT_FAILED = "unit_failed"
    LIMITS_EXCEEDED = "limits_exceeded"
    INTERRUPTED = "interrupted"


#: Joint error above which tracking counts as failed (rad): about 5 mm at the tool (0.5 m
#: reach) and twice the largest error the thesis accepts as tracking (4.5 mrad, Section 6.2.3).
TRACKING_THRESHOLD = 0.01


#: How far beyond its limit a joint's speed or a commanded torque may go in a completed run.
LIMIT_TOLERANCE = 1.05


def run_status(
    error: str, limit_joint: int, reached_end: bool, tracking_failed: bool, limits_exceeded: bool = False
) -> Status:
    """The status of a run from what stopped it.

    Parameters
    ----------
    error : str
        The master's error kind: ``divergence``, ``unit``, ``interrupted`` or empty.
    limit_joint : int
        The first joint stop reached (signed, 1-based; 0 none).
    reached_end : bool
        The motion generator reported the end of the path.
    tracking_failed : bool
        The tracking error exceeded the threshold.
    limits_exceeded : bool
        A joint's speed or a commanded torque went beyond :data:`LIMIT_TOLERANCE` times its limit.

    Returns
    -------
    Status
    """
    if error == "interrupted":
        return Status.INTERRUPTED
    if error == "divergence":
        return Status.DIVERGED
    if error:
        return Status.UNIT_FAILED
    if limit_joint:
        return Status.JOINT_LIMIT
    if not reached_end:
        return Status.NOT_REACHED
    if tracking_failed:
        return Status.TRACKING_FAILED
    if limits_exceeded:
        return Status.LIMITS_EXCEEDED
    return Status.COMPLETED


@dataclass(frozen=True)
class LimitExcess:
    """The worst excess of a robot limit in a run.

    Attributes
    ----------
    quantity : str
        ``joint speed`` or ``torque``.
    joint : int
        1-based.
    peak : float
        The largest absolute value (rad/s or N m).
    limit : float
        The limit (rad/s or N m).
    time : float
        When the peak was recorded (s).
    """

    quantity: str
    joint: int
    peak: float
    limit: float
    time: float

    @property
    def ratio(self) -> float:
        """``peak / limit``."""
        return self.peak / self.limit

    def __str__(self) -> str:
        unit = "rad/s" if self.quantity == "joint speed" else "N m"
        return (
            f"joint {self.joint}'s {self.quantity} reached {self.peak:.4g} {unit}, {self.ratio:.3f} times its "
            f"limit {self.limit:.4g} {unit}, at t = {self.time:.3f} s"
        )


def as_planned(
    status: Status, excess: "LimitExcess | None", planned_ratio: float, tolerance: float = LIMIT_TOLERANCE
) -> bool:
    """The run did what its plan asked: it completed, or its only fault is a joint speed beyond its
    limit that the plan itself asks for (``planned_ratio``, the plan's largest ``h(s) / sd_max(s)``,
    above ``tolerance``; the run at most ``tolerance`` times that).

    The thesis's splines on the true horizontal circle ask joint 3 for 1.058 to 1.085 times its
    speed limit (erratum 1): their runs end ``limits_exceeded`` as planned.
    """
    if status is Status.COMPLETED:
        return True
    return (
        status is Status.LIMITS_EXCEEDED
        and excess is not None
        and excess.quantity == "joint speed"
        and planned_ratio > tolerance
        and excess.ratio <= tolerance * planned_ratio
    )


def limit_excess(
    time: np.ndarray,
    qd: np.ndarray,
    qd_max,
    tau: np.ndarray | None = None,
    tau_max=None,
    qd_ref: np.ndarray | None = None,
    tolerance: float = LIMIT_TOLERANCE,
) -> LimitExcess | None:
    """The largest excess of a joint's speed or a commanded torque over ``tolerance`` times its
    limit, or None.

    A commanded torque beyond its limit in a single sample next to a reversal of that joint's
    reference velocity (where the Coulomb compensation changes sign) is not counted.

    Parameters
    ----------
    time : ndarray, shape (n,)
        s.
    qd : ndarray, shape (n, 3)
        The plant's joint velocities (rad/s).
    qd_max : sequence of 3 float
        Joint speed limits (rad/s).
    tau : ndarray, shape (n, 3), optional
        Commanded torques (N m).
    tau_max : sequence of 3 float, optional
        Actuator limits (N m; 0 or None: none).
    qd_ref : ndarray, shape (n, 3), optional
        Reference joint velocities (rad/s), for the reversals.
    tolerance : float
        Allowed ratio.

    Returns
    -------
    LimitExcess or None
    """
    worst: LimitExcess | None = None
    if len(time) == 0:
        return None
    for j in range(3):
        speed = np.abs(np.asarray(qd, dtype=float)[:, j])
        k = int(np.argmax(speed))
        if speed[k] > tolerance * qd_max[j] and (worst is None or speed[k] / qd_max[j] > worst.ratio):
            worst = LimitExcess("joint speed", j + 1, float(speed[k]), float(qd_max[j]), float(time[k]))
    if tau is None or tau_max is None:
        return worst
    for j in range(3):
        limit = float(tau_max[j])
        if not limit > 0.0:
            continue
        size = np.abs(np.asarray(tau, dtype=float)[:, j])
        over = size > tolerance * limit
        if qd_ref is not None and over.any():
            sign = np.sign(np.asarray(qd_ref, dtype=float)[:, j])
            reversal = np.zeros(len(sign), dtype=bool)
            flips = np.flatnonzero(sign[1:] != sign[:-1])
            for offset in (0, 1):
                reversal[np.clip(flips + offset, 0, len(sign) - 1)] = True
            alone = over & ~np.roll(over, 1) & ~np.roll(over, -1)
            over = over & ~(alone & reversal)
        if over.any():
            k = int(np.flatnonzero(over)[np.argmax(size[over])])
            if worst is None or size[k] / limit > worst.ratio:
                worst = LimitExcess("torque", j + 1, float(size[k]), limit, float(time[k]))
    return worst


@dataclass(frozen=True)
class Trace:
    """Recorded signals of a run, one row per 4 ms sample.

    Attributes
    ----------
    time : ndarray, shape (n,)
        s.
    q, q_ref : ndarray, shape (n, 3)
        Measured and reference joint angles (rad); ``q_ref = Phi(Pr(q))``.
    s : ndarray, shape (n,)
        Path coordinate Pr(q).
    segment : ndarray, shape (n,)
        0-based segment index.
    done : ndarray of bool, shape (n,)
        End of the last segment reached.
    limit_joint : ndarray of int, shape (n,) or None
        The plant's first joint stop reached (signed, 1-based; 0 none), if recorded.
    s_ref : ndarray, shape (n,) or None
        The reference's path coordinate s* (the time law of the phase window), if recorded.
    qd, tau, qd_ref : ndarray, shape (n, 3) or None
        The plant's velocities (rad/s), the commanded torques (N m) and the reference velocities
        (rad/s), if recorded (for :func:`limit_excess`).
    """

    time: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    s: np.ndarray
    segment: np.ndarray
    done: np.ndarray
    limit_joint: np.ndarray | None = None
    s_ref: np.ndarray | None = None
    qd: np.ndarray | None = None
    tau: np.ndarray | None = None
    qd_ref: np.ndarray | None = None


@dataclass(frozen=True)
class RunMetrics:
    """Summary of a closed-loop run.

    Attributes
    ----------
    period : float
        Time at which ``s`` reached the end of the last segment, interpolated
        between samples (s); NaN if it never did.
    segment_periods : tuple of float
        Time spent in each segment (s): connections timed to the sample, the end interpolated.
    max_joint_error : float
        ``max_t max_i |q_i - Phi_i(Pr(q))|`` (rad), with ``Pr(q)`` as recorded.
    max_task_error : float
        ``max_t |fk(q) - p(Pr(q))|``, the distance of the tool from the path (m).
    joint_error_by_joint : tuple of float
        Per-joint maximum (rad).
    max_original_deviation : float
        Deviation of the path the tool traced from the scenario's path as
        written, before transitions rounded its corners (m); see
        :func:`deviation_from_original`.
    """

    period: float
    segment_periods: tuple[float, ...]
    max_joint_error: float
    max_task_error: float
    joint_error_by_joint: tuple[float, float, float]
    max_original_deviation: float = math.nan

    def tracking_failed(self, threshold: float = TRACKING_THRESHOLD) -> bool:
        """The documented failure criterion: the end not reached, or a joint error above ``threshold`` rad."""
        return not math.isfinite(self.period) or self.max_joint_error > threshold


def _polyline_distances(points: np.ndarray, polyline: np.ndarray) -> np.ndarray:
    """Distance from each point (n, 3) to a polyline (m, 3)."""
    a, b = polyline[:-1], polyline[1:]
    ab = b - a
    length2 = np.maximum((ab * ab).sum(axis=1), 1e-300)
    best = np.full(len(points), np.inf)
    for start in range(0, len(points), 256):
        p = points[start : start + 256, None, :]
        t = np.clip(((p - a) * ab).sum(axis=2) / length2, 0.0, 1.0)
        d = np.linalg.norm(p - (a + t[..., None] * ab), axis=2)
        best[start : start + 256] = d.min(axis=1)
    return best


def deviation_from_original(plan: Plan, trace_segment: np.ndarray, tool: np.ndarray, samples: int = 400) -> float:
    """Hausdorff-type deviation of the traced tool path from the path as written (m).

    The larger of: the tool's farthest distance from the original path, and
    the farthest distance of each corner's cut-away original pieces from the
    tool's path near that corner (the samples on the transition arc and
    100 ms either side). Measured locally because a path may pass a corner
    point twice (a full circle starts where it ends).
    """
    original = plan.scenario.original or plan.scenario.segments
    if len(tool) < 2:
        return math.nan
    worst = float(np.min([distance_to_batch(seg.path, seg.s_start, seg.s_end, tool) for seg in original], axis=0).max())
    for k, seg in enumerate(plan.segments):
        tr = seg.segment.transition
        if tr is None:
            continue
        incoming, outgoing = original[seg.segment.source], original[seg.segment.source + 1]
        cut = [incoming.path.point(s) for s in np.linspace(tr.s_a, incoming.s_end, samples)]
        cut += [outgoing.path.point(s) for s in np.linspace(outgoing.s_start, tr.s_b, samples)]
        idx = np.flatnonzero(trace_segment == k)
        if idx.size == 0:
            continue
        lo, hi = max(int(idx[0]) - 25, 0), min(int(idx[-1]) + 26, len(tool))
        if hi - lo >= 2:
            worst = max(worst, float(_polyline_distances(np.array(cut), tool[lo:hi]).max()))
    return float(worst)


def distance_to_segments(segments, point) -> float:
    """Distance from a point to the union of segments over their motion ranges (m)."""
    return min(distance_to(seg.path, seg.s_start, seg.s_end, point) for seg in segments)


def _time_law_arrival(t: np.ndarray, s_ref: np.ndarray, seg: np.ndarray, k: int, target: float, profile) -> float:
    """When the reference's time law reached ``target``: from its last sample before, the profile's own time."""
    first = k
    while first > 0 and seg[first - 1] == seg[k] and s_ref[first - 1] >= target:
        first -= 1
    if first == 0 or seg[first - 1] != seg[k]:
        return float(t[first])
    remaining = planned_period(profile, float(s_ref[first - 1]), target)
    return float(min(t[first - 1] + remaining, t[first]))


def _first_crossing(t: np.ndarray, s: np.ndarray, seg: np.ndarray, k: int, target: float) -> float:
    """When ``s`` first reached ``target`` in the last segment, up to sample ``k`` (interpolated; t[k] at most)."""
    first = k
    while first > 0 and seg[first - 1] == seg[k] and s[first - 1] >= target:
        first -= 1
    if first == 0 or seg[first - 1] != seg[k]:
        return float(t[first])
    return _crossing(t[first - 1], t[first], s[first - 1], s[first], target)


def _crossing(t0: float, t1: float, s0: float, s1: float, target: float) -> float:
    if s1 == s0:
        return t1
    frac = (target - s0) / (s1 - s0)
    return t0 + min(max(frac, 0.0), 1.0) * (t1 - t0)


def metrics(trace: Trace, plan: Plan, params: RobotParameters | None = None) -> RunMetrics:
    """Periods and tracking errors of a recorded run.

    Parameters
    ----------
    trace : Trace
        Recorded signals.
    plan : Plan
        The plan the run followed (segment ranges).
    params : RobotParameters, optional
        Robot for the forward kinematics (thesis model by default).

    Returns
    -------
    RunMetrics
    """
    params = params or RobotParameters()
    # The true arm's projection (the recorded s is the generator's, of the measured angles), and
    # Phi(Pr(q)) there, not clamped to the segment: in the sample where the arm passes the end of
    # the motion, the reference unit holds q* at the end, but the error to the path is the
    # distance to the path's continuation.
    q_star = np.array(trace.q_ref, dtype=float, copy=True)
    q_meas = np.asarray(trace.q, dtype=float).reshape(-1, 3)
    tool = fk_batch(params, q_meas)
    segment = np.asarray(trace.segment, dtype=int)
    s_true, p_star = np.zeros(len(tool)), np.zeros((len(tool), 3))
    for index in np.unique(segment):
        rows = np.flatnonzero(segment == index)
        jp = plan.segments[int(index)].joint_path
        s_k = jp.path.project_batch(tool[rows], near=np.asarray(trace.s, dtype=float)[rows])
        s_true[rows] = s_k
        p_star[rows] = jp.path.derivatives_batch(s_k)[0]
        try:
            q_star[rows] = ik_batch(jp.params, p_star[rows], jp.elbow)
        except IRB140Error:  # some sample beyond the workspace: those keep the unit's clamped reference
            for k in rows:
                try:
                    q_star[k] = jp.q(s_true[k])
                except IRB140Error:
                    pass
    err = np.abs(q_meas - q_star)
    by_joint = tuple(float(v) for v in err.max(axis=0)) if len(err) else (math.nan,) * 3
    task = np.linalg.norm(tool - p_star, axis=1) if len(tool) else []
    n_seg = len(plan.segments)
    starts = [0.0] + [math.nan] * n_seg
    t, s, seg = trace.time, np.array(s_true), trace.segment
    for k in range(1, len(t)):
        if seg[k] > seg[k - 1]:
            # Entered segment seg[k] at sample k. Its s is in the new segment's coordinate, so the
            # crossing is not interpolated: a connection is timed to the sample (4 ms).
            starts[int(seg[k])] = float(t[k])
    period = math.nan
    done_idx = np.flatnonzero(trace.done)
    if done_idx.size:
        k = int(done_idx[0])
        last = plan.segments[-1]
        # The end as the generator judges it (motion.end_of_motion), reached by the arm and, with
        # a phase window, by the reference's time law: the later of the two crossings.
        end = end_of_motion(
            SegmentTrajectory(last.joint_path, last.segment.profile, last.segment.s_start, last.segment.s_end)
        )
        period = _first_crossing(t, s, seg, k, end)
        if trace.s_ref is not None:
            period = max(
                period,
                _time_law_arrival(
                    t, np.asarray(trace.s_ref, dtype=float), seg, k, last.segment.s_end, last.segment.profile
                ),
            )
    starts[n_seg] = period
    seg_periods = tuple(starts[i + 1] - starts[i] for i in range(n_seg))
    deviation = deviation_from_original(plan, segment, tool)
    return RunMetrics(
        period=float(period),
        segment_periods=tuple(float(v) for v in seg_periods),
        max_joint_error=float(max(by_joint)),
        max_task_error=float(np.max(task)) if len(task) else math.nan,
        joint_error_by_joint=by_joint,  # type: ignore[arg-type]
        max_original_deviation=deviation,
    )

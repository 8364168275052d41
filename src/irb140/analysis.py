"""Metrics of a closed-loop run: periods, joint and task-space tracking errors.

Works on recorded arrays (from any master), so the numbers do not depend on
how the run was made.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .errors import IRB140Error
from .kinematics import fk
from .motion import SegmentTrajectory, end_of_motion
from .paths import distance_to
from .parameters import RobotParameters
from .planning import Plan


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
    """

    time: np.ndarray
    q: np.ndarray
    q_ref: np.ndarray
    s: np.ndarray
    segment: np.ndarray
    done: np.ndarray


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

    def tracking_failed(self, threshold: float = 0.01) -> bool:
        """The documented failure criterion: the end not reached, or a joint error above ``threshold`` rad.

        10 mrad is about 5 mm at the tool (0.5 m reach) and twice the largest
        error the thesis accepts as tracking (4.5 mrad, Section 6.2.3).
        """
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
    worst = max(distance_to_segments(original, p) for p in tool)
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
    # Phi(Pr(q)) with the recorded s, not clamped to the segment: in the sample where the arm
    # passes the end of the motion, the reference unit holds q* at the end, but the error to
    # the path is the distance to the path's continuation.
    q_star = np.array(trace.q_ref, dtype=float, copy=True)
    p_star = []
    for k, (seg, s) in enumerate(zip(trace.segment, trace.s)):
        jp = plan.segments[int(seg)].joint_path
        p_star.append(jp.path.point(float(s)))
        try:
            q_star[k] = jp.q(float(s))
        except IRB140Error:
            pass  # beyond the workspace: keep the unit's clamped reference
    err = np.abs(trace.q - q_star)
    by_joint = tuple(float(v) for v in err.max(axis=0)) if len(err) else (math.nan,) * 3
    task = [math.dist(fk(params, tuple(q)), p) for q, p in zip(trace.q, p_star)]
    n_seg = len(plan.segments)
    starts = [0.0] + [math.nan] * n_seg
    t, s, seg = trace.time, trace.s, trace.segment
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
        # The end as the generator judges it (motion.end_of_motion).
        end = min(end_of_motion(SegmentTrajectory(last.joint_path, last.segment.profile,
                                                  last.segment.s_start, last.segment.s_end)), float(s[k]))
        period = float(t[k]) if k == 0 or seg[k - 1] != seg[k] else _crossing(t[k - 1], t[k], s[k - 1], s[k], end)
    starts[n_seg] = period
    seg_periods = tuple(starts[i + 1] - starts[i] for i in range(n_seg))
    tool = np.array([fk(params, tuple(q)) for q in trace.q]) if len(trace.q) else np.zeros((0, 3))
    deviation = deviation_from_original(plan, np.asarray(trace.segment), tool)
    return RunMetrics(
        period=float(period),
        segment_periods=tuple(float(v) for v in seg_periods),
        max_joint_error=float(max(by_joint)),
        max_task_error=float(max(task)) if task else math.nan,
        joint_error_by_joint=by_joint,  # type: ignore[arg-type]
        max_original_deviation=deviation,
    )

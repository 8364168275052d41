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
        Time spent in each segment (s), from the interpolated crossings.
    max_joint_error : float
        ``max_t max_i |q_i - Phi_i(Pr(q))|`` (rad), with ``Pr(q)`` as recorded.
    max_task_error : float
        ``max_t |fk(q) - p(Pr(q))|``, the distance of the tool from the path (m).
    joint_error_by_joint : tuple of float
        Per-joint maximum (rad).
    """

    period: float
    segment_periods: tuple[float, ...]
    max_joint_error: float
    max_task_error: float
    joint_error_by_joint: tuple[float, float, float]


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
            # Entered segment seg[k] between samples k-1 and k: interpolate the end of the previous one.
            prev = int(seg[k - 1])
            end = plan.segments[prev].segment.s_end
            starts[int(seg[k])] = _crossing(t[k - 1], t[k], s[k - 1], end if s[k - 1] < end else s[k - 1], end)
    period = math.nan
    done_idx = np.flatnonzero(trace.done)
    if done_idx.size:
        k = int(done_idx[0])
        end = plan.segments[-1].segment.s_end
        period = float(t[k]) if k == 0 or seg[k - 1] != seg[k] else _crossing(t[k - 1], t[k], s[k - 1], s[k], end)
    starts[n_seg] = period
    seg_periods = tuple(starts[i + 1] - starts[i] for i in range(n_seg))
    return RunMetrics(
        period=float(period),
        segment_periods=tuple(float(v) for v in seg_periods),
        max_joint_error=float(max(by_joint)),
        max_task_error=float(max(task)) if task else math.nan,
        joint_error_by_joint=by_joint,  # type: ignore[arg-type]
    )

"""Motion generator: from the measured configuration to the reference (thesis Fig. 5.1, C.4, C.7).

Every 4 ms the generator projects the measured tool point onto the path,
``s = Pr(q)`` (closed form for circles and lines, continuous across the +-pi
wrap of a circle), and returns

    sd = h(s),  sdd = h'(s) h(s),
    q* = Phi(s),  qd* = Phi'(s) sd,  qdd* = Phi''(s) sd^2 + Phi'(s) sdd.

The reference therefore depends on where the arm is, not on time: this is
what makes the controller of (5.9) orbitally stabilising. When ``s`` passes
the end of a segment the generator moves to the next one and projects the
same configuration onto it (no sample is lost or repeated); ``done`` is
raised when ``s`` reaches the end of the last segment.

The phase window. With the reference at ``Pr(q)`` alone nothing holds the
arm's position *along* the path: a deviation along it is neutral, so any
force along the path that the feed-forward misses changes the speed for
good (a Coulomb friction 30 % below the model's runs hc-s 17 % fast), and an
arm held at rest by friction stays there for ever, since its projection,
and so its reference, cannot advance. With a ``window`` of w metres the
reference's path coordinate ``s*`` follows the planned time law
``ds*/dt = h(s*)`` from sample to sample, but is held within ``w`` of the
arm's projection, ``|s* - Pr(q)| |p'| <= w``. Within the window the
controller therefore tracks the planned motion in time, with a position
stiffness along the path (an arm stuck at rest is pulled with up to
``Kp |Phi'| w / |p'|`` of torque until it breaks away); beyond it the
reference stays ``w`` from the arm, so a blocked or saturated arm never
builds up a larger lag to catch up (the orbital property, with a bounded
phase error). ``window = 0`` is the thesis's law, ``s* = Pr(q)``. The end of
the motion is reached when both the arm and the time law have reached it.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import NamedTuple

from irb140.path.joint_path import JointPath
from irb140.model.kinematics import fk
from irb140.planning.plans import Plan
from irb140.planning.profiles import VelocityProfile

Vec3 = tuple[float, float, float]

#: Smallest path velocity the generator commands (the thesis's "zero", 0.001).
CREEP_VELOCITY = 0.001

#: Default phase window (m): the reference may run this far ahead of, or behind, the arm's
#: projection along the path.
PHASE_WINDOW = 5e-4

#: The end of the motion counts as reached within this distance along the path (m): the
#: IRB140's repeatability is 0.03 mm (Appendix E). A profile that brakes to rest at the end
#: leaves the arm creeping, and Coulomb friction may stop it a few micrometres short.
END_TOLERANCE = 5e-5


@dataclass(frozen=True)
class SegmentTrajectory:
    """What the generator needs of one segment.

    Attributes
    ----------
    joint_path : JointPath
        Phi(s) and its derivatives.
    profile : VelocityProfile
        h(s), defined on a range containing ``[s_start, s_end]``.
    s_start, s_end : float
        The motion's range of path coordinates.
    """

    joint_path: JointPath
    profile: VelocityProfile
    s_start: float
    s_end: float

    @functools.cached_property
    def end(self) -> float:
        """:func:`end_of_motion` of this segment (computed once)."""
        return end_of_motion(self)


class GeneratorState(NamedTuple):
    """Memory of the generator between samples (an immutable record, made every 4 ms).

    Attributes
    ----------
    segment : int
        0-based index of the current segment.
    s : float
        Last projected path coordinate (keeps the projection continuous).
    done : bool
        The end of the last segment has been reached.
    s_ref : float or None
        Path coordinate of the last reference (None: not started).
    """

    segment: int
    s: float
    done: bool = False
    s_ref: float | None = None


class Reference(NamedTuple):
    """The generator's output for one sample (an immutable record, made every 4 ms).

    Attributes
    ----------
    q, qd, qdd : tuple of 3 float
        ``Phi(s)`` (rad), ``Phi'(s) sd`` (rad/s), ``Phi''(s) sd^2 + Phi'(s) sdd`` (rad/s^2).
    s : float
        The arm's projection ``Pr(q)`` on the current path.
    sd, sdd : float
        Path velocity ``h(s*)`` and acceleration ``h'(s*) h(s*)`` of the reference.
    segment : int
        0-based segment index.
    done : bool
        The motion has reached the end of the last segment.
    """

    q: Vec3
    qd: Vec3
    qdd: Vec3
    s: float
    sd: float
    sdd: float
    segment: int
    done: bool
    s_ref: float = math.nan
    q_ff: Vec3 | None = None
    qd_ff: Vec3 | None = None
    qdd_ff: Vec3 | None = None


def end_of_motion(seg: SegmentTrajectory) -> float:
    """Path coordinate at which the last segment counts as finished.

    ``s_end`` itself, unless the profile brakes to rest there (an optimal
    profile's zero end, or the thesis's "zero", 0.001); then
    :data:`END_TOLERANCE` before it, since an arm brought to rest by friction
    may stop a few micrometres short.
    """
    h_end, _ = seg.profile.evaluate(seg.s_end)
    if h_end > 1.5 * CREEP_VELOCITY:
        return seg.s_end
    return seg.s_end - END_TOLERANCE / seg.joint_path.path.speed(seg.s_end)


def segments_of(plan: Plan) -> tuple[SegmentTrajectory, ...]:
    """The generator's segments of a plan."""
    return tuple(
        SegmentTrajectory(seg.joint_path, seg.segment.profile, seg.segment.s_start, seg.segment.s_end)
        for seg in plan.segments
    )


def initial_state(segments: tuple[SegmentTrajectory, ...]) -> GeneratorState:
    """Generator state at the start of the first segment."""
    return GeneratorState(segment=0, s=segments[0].s_start)


def start_configuration(segments: tuple[SegmentTrajectory, ...]) -> tuple[Vec3, Vec3]:
    """``Phi(s_start)`` and ``Phi'(s_start) h(s_start)`` of the first segment (rad, rad/s)."""
    first = segments[0]
    q, dq, _ = first.joint_path.evaluate(first.s_start)
    h, _ = first.profile.evaluate(first.s_start)
    return q, (dq[0] * h, dq[1] * h, dq[2] * h)


def _point(seg: SegmentTrajectory, s: float, rest: bool = False) -> tuple[Vec3, Vec3, Vec3]:
    """``Phi(s)``, ``Phi'(s) sd``, ``Phi''(s) sd^2 + Phi'(s) sdd`` of a segment at ``s`` on its profile
    (creeping at :data:`CREEP_VELOCITY` where the profile is slower; at rest with ``rest``)."""
    if rest:
        return seg.joint_path.evaluate(s)[0], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    h, dh = seg.profile.evaluate(s)
    sdd = dh * h
    if h < CREEP_VELOCITY:
        # A profile that starts or ends at rest (optimal profiles reach sd = 0) would hold the
        # reference still at that end: creep at the thesis's "zero" instead, without acceleration.
        h, sdd = CREEP_VELOCITY, 0.0
    phi, (d0, d1, d2), (e0, e1, e2) = seg.joint_path.evaluate(s)
    h2 = h * h
    return phi, (d0 * h, d1 * h, d2 * h), (e0 * h2 + d0 * sdd, e1 * h2 + d1 * sdd, e2 * h2 + d2 * sdd)


def ahead(segments: tuple[SegmentTrajectory, ...], k: int, s: float, lead: float,
          step: float = 0.004) -> tuple[int, float]:
    """Where the planned time law is ``lead`` seconds after ``s`` on segment ``k``: ``(segment, s)``,
    into the next segments where it passes an end, and at the end of the last one at most.

    The time law is stepped in steps of at most ``step`` (s)."""
    seg = segments[k]
    while lead > 0.0:
        n = max(1, math.ceil(lead / step - 1e-9))
        s_next = s
        for _ in range(n):
            s_next = seg.profile.advance(s_next, lead / n, CREEP_VELOCITY)
        if s_next < seg.s_end or k == len(segments) - 1:
            return k, min(s_next, seg.s_end)
        lead -= seg.profile.period(s, seg.s_end)
        k += 1
        seg = segments[k]
        s = seg.s_start
    return k, s


def reference(
    segments: tuple[SegmentTrajectory, ...],
    state: GeneratorState,
    q: Vec3,
    dt: float = 0.0,
    window: float = 0.0,
    lead: float = 0.0,
) -> tuple[Reference, GeneratorState]:
    """Reference for the measured configuration ``q`` (rad).

    Parameters
    ----------
    segments : tuple of SegmentTrajectory
        The motion.
    state : GeneratorState
        Memory from the previous sample.
    q : tuple of 3 float
        Measured joint angles (rad).
    dt : float
        Time since the previous sample (s), for the time law of the phase window.
    window : float
        Phase window (m); 0 (or ``dt = 0``) puts the reference at ``Pr(q)``.
    lead : float
        How far ahead of the measurement the feed-forward reference ``q_ff``, ``qd_ff``,
        ``qdd_ff`` is (s): the reference's time law followed for that long, where the
        controller's torque will act.

    Returns
    -------
    Reference
        The sample's reference. After the end of the motion it holds the end point at rest.
    GeneratorState
        Memory for the next sample.
    """
    k, s_near, was_done, s_prev_ref = state
    seg = segments[k]
    joint_path = seg.joint_path
    point = fk(joint_path.params, q)
    s = joint_path.path.project(point, s_near)
    last_k = len(segments) - 1
    while s >= seg.s_end and k < last_k:
        k += 1
        seg = segments[k]
        joint_path = seg.joint_path
        s = max(joint_path.path.project(point, seg.s_start), seg.s_start)
        s_prev_ref = None  # the time law restarts from the arm on the new segment
    s_start, s_end, profile = seg.s_start, seg.s_end, seg.profile
    s_arm = min(max(s, s_start), s_end)
    timed = window > 0.0 and dt > 0.0
    if timed:
        s_law = profile.advance(s_prev_ref, dt, CREEP_VELOCITY) if s_prev_ref is not None else s_arm
        band = window / joint_path.path.speed(s_arm)
        s_ref = min(max(s_law, s_arm - band), s_arm + band)
    else:
        s_ref = s_arm
    s_eval = min(max(s_ref, s_start), s_end)
    # The end: the arm within the end tolerance and, with a phase window, the time law arrived.
    done = was_done or (k == last_k and min(s, s_eval) >= seg.end and (s_eval >= s_end or not timed))
    if done:
        s_eval = s_end
    phi, qd, qdd = _point(seg, s_eval, done)
    h, dh = (0.0, 0.0) if done else profile.evaluate(s_eval)
    sdd = dh * h
    if not done and h < CREEP_VELOCITY:
        h, sdd = CREEP_VELOCITY, 0.0
    if lead > 0.0 and not done:
        k_ff, s_ff = ahead(segments, k, s_eval, lead)
        ff = _point(segments[k_ff], s_ff)
    else:
        ff = (phi, qd, qdd)
    ref = Reference(phi, qd, qdd, s, h, sdd, k, done, s_eval, *ff)
    return ref, GeneratorState(k, s, done, s_eval)

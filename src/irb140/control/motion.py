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

from irb140.binding import core, raise_typed
from irb140.path.joint_path import JointPath
from irb140.planning.plans import Plan
from irb140.planning.profiles import VelocityProfile

Vec3 = tuple[float, float, float]

#: Smallest path velocity the generator commands (the thesis's "zero", 0.001).
CREEP_VELOCITY = core.CREEP_VELOCITY

#: Default phase window (m): the reference may run this far ahead of, or behind, the arm's
#: projection along the path.
PHASE_WINDOW = core.PHASE_WINDOW

#: The end of the motion counts as reached within this distance along the path (m): the
#: IRB140's repeatability is 0.03 mm (Appendix E). A profile that brakes to rest at the end
#: leaves the arm creeping, and Coulomb friction may stop it a few micrometres short.
END_TOLERANCE = core.END_TOLERANCE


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
    def core_segment(self) -> tuple:
        """The segment as the core's plan packs it: ``(path, arm, elbow up, s_start, s_end, profile)``."""
        jp = self.joint_path
        return (
            jp.path.core_path,
            jp.params.arm,
            jp.elbow == "up",
            float(self.s_start),
            float(self.s_end),
            self.profile.core_profile,
        )

    @functools.cached_property
    def end(self) -> float:
        """:func:`end_of_motion` of this segment (computed once)."""
        return end_of_motion(self)


class Segments(tuple):
    """The generator's segments of a motion (a tuple of :class:`SegmentTrajectory`), with the
    plan the numeric core packs of them (:attr:`plan`) and reads once (:attr:`motion`)."""

    @functools.cached_property
    def plan(self) -> bytes:
        """The packed plan (doubles): what a native trajectory unit carries in its resources."""
        return core.plan([seg.core_segment for seg in self])

    @functools.cached_property
    def motion(self):
        """The core's reading of :attr:`plan`."""
        return core.motion(self.plan)


#: Segments made of plain tuples by :func:`_segments`, by identity (the tuple is kept alive).
_MADE: dict[int, tuple[tuple, Segments]] = {}


def _segments(segments) -> Segments:
    """``segments`` as :class:`Segments` (made once per tuple)."""
    if isinstance(segments, Segments):
        return segments
    made = _MADE.get(id(segments))
    if made is None or made[0] is not segments:
        if len(_MADE) > 64:
            _MADE.clear()
        made = _MADE[id(segments)] = (segments, Segments(segments))
    return made[1]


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
    s_ref : float
        The reference's path coordinate ``s*``.
    q_ff, qd_ff, qdd_ff : tuple of 3 float
        The same reference ``lead`` seconds later along the planned time law.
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
    return core.motion_ends(Segments((seg,)).motion)[0]


def segments_of(plan: Plan) -> Segments:
    """The generator's segments of a plan."""
    return Segments(
        SegmentTrajectory(seg.joint_path, seg.segment.profile, seg.segment.s_start, seg.segment.s_end)
        for seg in plan.segments
    )


def initial_state(segments: tuple[SegmentTrajectory, ...]) -> GeneratorState:
    """Generator state at the start of the first segment."""
    return GeneratorState(segment=0, s=segments[0].s_start)


def start_configuration(segments: tuple[SegmentTrajectory, ...]) -> tuple[Vec3, Vec3]:
    """``Phi(s_start)`` and ``Phi'(s_start) h(s_start)`` of the first segment (rad, rad/s)."""
    try:
        return core.motion_start_state(_segments(segments).motion)
    except core.CoreError as err:
        raise_typed(err, "the start of the motion")


def point(segments: tuple[SegmentTrajectory, ...], k: int, s: float, rest: bool = False) -> tuple[Vec3, Vec3, Vec3]:
    """``Phi(s)``, ``Phi'(s) sd``, ``Phi''(s) sd^2 + Phi'(s) sdd`` of segment ``k`` at ``s`` on its
    profile (creeping at :data:`CREEP_VELOCITY` where the profile is slower; at rest with ``rest``)."""
    try:
        return core.motion_point(_segments(segments).motion, k, s, rest)
    except core.CoreError as err:
        raise_typed(err, f"segment {k + 1} at s = {s:.6g}")


def ahead(segments: tuple[SegmentTrajectory, ...], k: int, s: float, lead: float) -> tuple[int, float]:
    """Where the planned time law is ``lead`` seconds after ``s`` on segment ``k``: ``(segment, s)``,
    into the next segments where it passes an end, and at the end of the last one at most.

    The time law is stepped in steps of at most 4 ms."""
    return core.motion_ahead(_segments(segments).motion, k, s, lead)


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
        The motion (:func:`segments_of`).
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
    k, s_near, done, s_ref = state
    memory = (k, s_near, done, s_ref is not None, 0.0 if s_ref is None else s_ref)
    try:
        ref, (k, s, done, _, s_ref) = core.motion_reference(_segments(segments).motion, memory, q, dt, window, lead)
    except core.CoreError as err:
        raise_typed(err, f"the reference at q = {tuple(q)!r}")
    return Reference(*ref), GeneratorState(k, s, done, s_ref)

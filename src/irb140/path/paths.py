"""Task-space paths p(s): circle arcs and straight lines (thesis Sections 4.1–4.3).

A path maps a path coordinate ``s`` (rad for arcs, m for lines, as in the
thesis) to a tool point, with exact first and second derivatives and a
closed-form projection ``s = Pr(p)`` onto the path. Motion runs in the
direction of increasing ``s``. The classes here check and hold a path's numbers; its
evaluation and projection are the numeric core's (``src/irb140/core/path.c``), which the
motion generator of every co-simulation unit runs.

Presets use exactly the thesis's path coordinates:

* ``hc``: horizontal circle, centre (0.65, 0, 0.3) m, R = 0.2 m,
  ``theta1 = atan2(y, x - xc)``, ``p = (R cos s + xc, R sin s, zc)`` (4.16);
* ``vc``: vertical circle, centre (0.45, 0, 0.5) m, R = 0.2 m,
  ``theta2 = atan2(y - yc, z - zc)``, ``p = (xc, R sin s, R cos s + zc)`` (4.37);
* ``sl``: straight line from (0.45, 0, 0.3) to (0.65, 0, 0.3) m, ``s = x`` (4.50).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence, Union

import numpy as np

from irb140.binding import core
from irb140.errors import PathError
from irb140.tolerances import MIN_COLLINEAR_SINE, MIN_DIRECTION_NORM, MIN_DIRECTION_SINE

Vec3 = tuple[float, float, float]


def _vec3(v: Sequence[float], name: str) -> Vec3:
    try:
        out = tuple(float(c) for c in v)
    except (TypeError, ValueError):
        raise PathError(f"{name} must be three numbers, got {v!r}") from None
    if len(out) != 3 or not all(math.isfinite(c) for c in out):
        raise PathError(f"{name} must be three finite numbers, got {v!r}")
    return out  # type: ignore[return-value]


def _dot(u: Vec3, v: Vec3) -> float:
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def _cross(u: Vec3, v: Vec3) -> Vec3:
    return (u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0])


def _norm(u: Vec3) -> float:
    return math.sqrt(_dot(u, u))


def _range(s_range: Sequence[float], name: str = "s_range") -> tuple[float, float]:
    try:
        lo, hi = (float(v) for v in s_range)
    except (TypeError, ValueError):
        raise PathError(f"{name} must be two numbers, got {s_range!r}") from None
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise PathError(f"{name} must be two finite increasing numbers, got {s_range!r}")
    return lo, hi


def _unit(v: Vec3, name: str) -> Vec3:
    norm = _norm(v)
    if norm < MIN_DIRECTION_NORM:
        raise PathError(f"{name} must not be the zero vector, got {list(v)!r}")
    return (v[0] / norm, v[1] / norm, v[2] / norm)


def _in_plane(u: Vec3, n: Vec3, name: str) -> Vec3:
    """``u`` with its component along the unit normal ``n`` removed, normalised."""
    norm = _norm(u)
    if norm < MIN_DIRECTION_NORM:
        raise PathError(f"{name} must not be the zero vector, got {list(u)!r}")
    along = _dot(u, n)
    w = (u[0] - along * n[0], u[1] - along * n[1], u[2] - along * n[2])
    if _norm(w) < MIN_DIRECTION_SINE * norm:
        raise PathError(
            f"{name} {list(u)!r} is (nearly) parallel to normal {list(n)!r}; it must lie in the circle's plane"
        )
    return _unit(w, name)


def default_zero_direction(normal: Sequence[float]) -> Vec3:
    """The direction of ``s = 0`` when none is given: the world z or x axis in the circle's plane.

    Whichever of the two axes lies closer to the plane (z on a tie) is projected onto it,
    so a vertical circle starts at its top (as the thesis's ``vc``) and a horizontal one at
    +x (as ``hc``).

    Parameters
    ----------
    normal : sequence of 3 float
        Normal of the circle's plane (any length but zero).

    Returns
    -------
    tuple of 3 float
        Unit vector normal to ``normal``.
    """
    n = _unit(_vec3(normal, "normal"), "normal")
    axis = (0.0, 0.0, 1.0) if abs(n[2]) <= abs(n[0]) else (1.0, 0.0, 0.0)
    return _in_plane(axis, n, "zero_direction")


@dataclass(frozen=True)
class CircleArc:
    """Circle arc ``p(s) = c + R (cos s u + sin s v)`` with ``v = n x u``.

    Parameters
    ----------
    center : sequence of 3 float
        Centre (m).
    radius : float
        Radius (m), positive.
    normal : sequence of 3 float
        Normal of the circle's plane, any length but zero (it is normalised); motion with
        increasing ``s`` turns counter-clockwise about it.
    zero_direction : sequence of 3 float, optional
        Direction from the centre to the point at ``s = 0``. Its component along ``normal``
        is removed and the rest normalised; it must not be (nearly) parallel to ``normal``.
        Default: :func:`default_zero_direction`.
    s_range : pair of float
        Angle range (rad), increasing; may span more than one turn. Default: one turn
        ``(-pi, pi)``.
    """

    center: Vec3
    radius: float
    normal: Vec3
    zero_direction: Vec3 | None = None
    s_range: tuple[float, float] = (-math.pi, math.pi)
    _v: Vec3 = field(init=False, repr=False, compare=False)
    core_path: bytes = field(init=False, repr=False, compare=False)

    kind = "circle"

    def __post_init__(self) -> None:
        object.__setattr__(self, "center", _vec3(self.center, "center"))
        try:
            radius = float(self.radius)
        except (TypeError, ValueError):
            raise PathError(f"radius must be a positive number, got {self.radius!r}") from None
        if not (math.isfinite(radius) and radius > 0.0):
            raise PathError(f"radius must be a positive number, got {self.radius!r}")
        object.__setattr__(self, "radius", radius)
        n = _unit(_vec3(self.normal, "normal"), "normal")
        if self.zero_direction is None:
            u = default_zero_direction(n)
        else:
            u = _in_plane(_vec3(self.zero_direction, "zero_direction"), n, "zero_direction")
        object.__setattr__(self, "normal", n)
        object.__setattr__(self, "zero_direction", u)
        object.__setattr__(self, "s_range", _range(self.s_range))
        object.__setattr__(self, "_v", _cross(n, u))
        object.__setattr__(self, "core_path", core.circle(self.center, radius, u, self._v, *self.s_range))

    def point(self, s: float) -> Vec3:
        """Tool point p(s) (m)."""
        return core.path_derivatives(self.core_path, s)[0]

    def derivatives(self, s: float) -> tuple[Vec3, Vec3, Vec3]:
        """``p(s)``, ``p'(s)`` and ``p''(s)`` (m, m/rad, m/rad^2)."""
        return core.path_derivatives(self.core_path, s)

    def derivatives_batch(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`derivatives` on many path coordinates: three arrays of shape (n, 3)."""
        return _batch(self.core_path, s)[:3]

    def third_derivative_batch(self, s) -> np.ndarray:
        """Third derivative ``p'''(s) = -p'(s)`` on many path coordinates, shape (n, 3) (m/rad^3)."""
        return _batch(self.core_path, s)[3]

    def speed(self, s: float) -> float:
        """Task-space speed per unit path coordinate ``|p'(s)|`` (m/rad)."""
        return self.radius

    def project(self, p: Sequence[float], near: float | None = None) -> float:
        """Path coordinate of the point of the circle nearest to ``p``.

        Parameters
        ----------
        p : sequence of 3 float
            A point (m).
        near : float, optional
            Previous path coordinate (rad). The angle is returned in the turn
            nearest to it, so that ``s`` stays continuous across +-pi.
            Without it the angle is in (-pi, pi] shifted by whole turns to the
            range's turn where possible.

        Returns
        -------
        float
            Path coordinate (rad); not clamped to ``s_range``.
        """
        return core.path_project(self.core_path, p, near)

    def project_batch(self, points, near=None) -> np.ndarray:
        """:meth:`project` of many points (n, 3), each in the turn nearest its ``near`` (array or float)."""
        return _project_batch(self.core_path, points, near)


def _batch(packed: bytes, s) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """p, p', p'', p''' of a packed path on many path coordinates (the core's), shape (n, 3) each."""
    s = np.ascontiguousarray(np.atleast_1d(np.asarray(s, dtype=float)))
    out = np.empty((4, len(s), 3))
    core.path_many(packed, s, out[0], out[1], out[2], out[3])
    return out[0], out[1], out[2], out[3]


def _project_batch(packed: bytes, points, near) -> np.ndarray:
    """The core's projection of many points (n, 3), each near its ``near`` (array, float or None)."""
    points = np.ascontiguousarray(np.asarray(points, dtype=float).reshape(-1, 3))
    out = np.empty(len(points))
    if near is not None:
        near = np.ascontiguousarray(np.broadcast_to(np.asarray(near, dtype=float), out.shape))
    core.path_project_many(packed, points, near, out)
    return out


def circle_through(first: Sequence[float], via: Sequence[float], last: Sequence[float]) -> CircleArc:
    """The arc from ``first`` through ``via`` to ``last`` (how a robot is taught an arc).

    Parameters
    ----------
    first, via, last : sequence of 3 float
        Three distinct points on the arc (m), not on one line, in the order of motion.

    Returns
    -------
    CircleArc
        The circle through the three points, with ``s = 0`` at ``first``, the normal
        oriented so that ``s`` increases from ``first`` through ``via``, and ``s_range``
        ``(0, angle of last)``, less than one turn.

    Raises
    ------
    PathError
        For points that coincide or lie (nearly) on one line.
    """
    a = np.asarray(_vec3(first, "points[0]"))
    b = np.asarray(_vec3(via, "points[1]"))
    c = np.asarray(_vec3(last, "points[2]"))
    ab, ac = b - a, c - a
    n = np.cross(ab, ac)
    lengths = (float(np.linalg.norm(ab)), float(np.linalg.norm(ac)), float(np.linalg.norm(c - b)))
    if min(lengths) < MIN_DIRECTION_NORM or float(np.linalg.norm(n)) < MIN_COLLINEAR_SINE * lengths[0] * lengths[1]:
        raise PathError(
            f"points {[list(map(float, x)) for x in (a, b, c)]!r} are (nearly) on one line or coincide; "
            "three points on an arc are needed"
        )
    # Circumcentre: a + (|ab|^2 (ac x n) + |ac|^2 (n x ab)) / (2 |n|^2).
    centre = a + (ab @ ab * np.cross(ac, n) + ac @ ac * np.cross(n, ab)) / (2.0 * (n @ n))
    radius = float(np.linalg.norm(a - centre))
    arc = CircleArc(tuple(centre), radius, tuple(n), tuple(a - centre), (0.0, 2.0 * math.pi))
    end = arc.project(tuple(c), near=math.pi)
    end = end % (2.0 * math.pi)
    return CircleArc(arc.center, radius, arc.normal, arc.zero_direction, (0.0, end))


@dataclass(frozen=True)
class Line:
    """Straight line from ``start`` (at ``s_range[0]``) to ``end`` (at ``s_range[1]``).

    Parameters
    ----------
    start, end : sequence of 3 float
        End points (m), distinct.
    s_range : pair of float
        Path coordinates of the end points, increasing. The default is the
        arc length ``(0, |end - start|)``; the thesis's ``sl`` uses ``s = x``.
    """

    start: Vec3
    end: Vec3
    s_range: tuple[float, float] | None = None
    _dp: Vec3 = field(init=False, repr=False, compare=False)
    core_path: bytes = field(init=False, repr=False, compare=False)

    kind = "line"

    def __post_init__(self) -> None:
        a = _vec3(self.start, "start")
        b = _vec3(self.end, "end")
        length = _norm((b[0] - a[0], b[1] - a[1], b[2] - a[2]))
        if length < MIN_DIRECTION_NORM:
            raise PathError(f"start {self.start!r} and end {self.end!r} of a line must differ")
        object.__setattr__(self, "start", a)
        object.__setattr__(self, "end", b)
        rng = (0.0, length) if self.s_range is None else _range(self.s_range)
        object.__setattr__(self, "s_range", rng)
        scale = 1.0 / (rng[1] - rng[0])
        object.__setattr__(self, "_dp", tuple((b[k] - a[k]) * scale for k in range(3)))
        object.__setattr__(self, "core_path", core.line(a, self._dp, *rng))

    def point(self, s: float) -> Vec3:
        """Tool point p(s) (m)."""
        return core.path_derivatives(self.core_path, s)[0]

    def derivatives(self, s: float) -> tuple[Vec3, Vec3, Vec3]:
        """``p(s)``, ``p'(s)`` and ``p''(s) = 0`` (m, m/m, m/m^2)."""
        return core.path_derivatives(self.core_path, s)

    def derivatives_batch(self, s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`derivatives` on many path coordinates: three arrays of shape (n, 3)."""
        return _batch(self.core_path, s)[:3]

    def third_derivative_batch(self, s) -> np.ndarray:
        """Third derivative ``p'''(s) = 0`` on many path coordinates, shape (n, 3) (m/m^3)."""
        return _batch(self.core_path, s)[3]

    def speed(self, s: float) -> float:
        """Task-space speed per unit path coordinate ``|p'(s)|``."""
        return _norm(self._dp)

    def project(self, p: Sequence[float], near: float | None = None) -> float:
        """Path coordinate of the foot of the perpendicular from ``p`` (not clamped)."""
        return core.path_project(self.core_path, p, near)

    def project_batch(self, points, near=None) -> np.ndarray:
        """:meth:`project` of many points (n, 3)."""
        return _project_batch(self.core_path, points, None)


Path = Union[CircleArc, Line]


def distance_to(path: Path, s_lo: float, s_hi: float, point: Sequence[float]) -> float:
    """Distance from a point to the part ``[s_lo, s_hi]`` of a path (m).

    The foot of the closed-form projection, clamped to the range (exact for
    lines; for arcs shorter than a turn, which is how it is used).
    """
    s = min(max(path.project(point, near=0.5 * (s_lo + s_hi)), s_lo), s_hi)
    return math.dist(path.point(s), point)


def distance_to_batch(path: Path, s_lo: float, s_hi: float, points) -> np.ndarray:
    """:func:`distance_to` of many points (n, 3) (m)."""
    points = np.asarray(points, dtype=float)
    s = np.clip(path.project_batch(points, near=0.5 * (s_lo + s_hi)), s_lo, s_hi)
    return np.linalg.norm(path.derivatives_batch(s)[0] - points, axis=1)


#: Thesis path presets (Section 4.3), exactly the thesis's path coordinates.
PRESETS: dict[str, Path] = {
    "hc": CircleArc(
        center=(0.65, 0.0, 0.3),
        radius=0.2,
        normal=(0.0, 0.0, 1.0),
        zero_direction=(1.0, 0.0, 0.0),
        s_range=(-math.pi, math.pi),
    ),
    "vc": CircleArc(
        center=(0.45, 0.0, 0.5),
        radius=0.2,
        normal=(-1.0, 0.0, 0.0),
        zero_direction=(0.0, 0.0, 1.0),
        s_range=(-math.pi, math.pi),
    ),
    "sl": Line(start=(0.45, 0.0, 0.3), end=(0.65, 0.0, 0.3), s_range=(0.45, 0.65)),
}


def preset(name: str) -> Path:
    """Thesis path by name (``hc``, ``vc`` or ``sl``).

    Raises
    ------
    PathError
        For an unknown name.
    """
    try:
        return PRESETS[name]
    except KeyError:
        raise PathError(f"unknown path preset {name!r} (known: {', '.join(sorted(PRESETS))})") from None

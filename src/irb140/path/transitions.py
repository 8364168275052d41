"""Corner transitions: round a tangent discontinuity with an arc tangent to both segments (ch. 7).

Given an incoming segment A that ends at a corner point P and an outgoing segment B that starts
there, with a tangent discontinuity, find a circle of radius ``r`` in the plane of the two
tangents that is tangent to A at ``s_a`` and to B at ``s_b``. Its centre lies on both *offset
curves*, the curves at distance ``r`` beside A and B on the inside of the turn: a line beside a
line, a concentric circle of radius ``R - r`` or ``R + r`` beside an arc of radius ``R`` (inside
or outside it, as the turn bends towards its centre or away). So the centre is, in closed form,
the intersection of two lines (the classical fillet), of a line and a circle, or of two circles;
of the candidates, the one whose tangent points lie on the segments nearest the corner is the
fillet. The thesis's case (7.6)–(7.11) — the horizontal circle into the line along its radius —
is one instance. Both segments must lie in the plane of the corner near it (a line always does;
an arc must be in that plane). A radius that does not fit is refused with the largest that does
(:func:`largest_radius`).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from irb140.errors import PathError
from irb140.path.paths import CircleArc, Line, Path, distance_to_batch
from irb140.tolerances import SMOOTH_ANGLE


def unit_tangent(path: Path, s: float) -> np.ndarray:
    """Unit tangent ``p'(s) / |p'(s)|`` of a path."""
    _, dp, _ = path.derivatives(s)
    v = np.asarray(dp, dtype=float)
    return v / np.linalg.norm(v)


def corner_angle(a: Path, s_a: float, b: Path, s_b: float) -> float:
    """Angle between the tangent of ``a`` at ``s_a`` and of ``b`` at ``s_b`` (rad, 0 = smooth)."""
    ta, tb = unit_tangent(a, s_a), unit_tangent(b, s_b)
    return float(math.acos(max(-1.0, min(1.0, float(ta @ tb)))))


@dataclass(frozen=True)
class Transition:
    """A rounded corner.

    Attributes
    ----------
    arc : CircleArc
        The transition arc, ``s`` from 0 to its turning angle (rad).
    s_a : float
        Where the incoming segment now ends (its path coordinate).
    s_b : float
        Where the outgoing segment now starts.
    corner_angle : float
        Angle between the tangents at the corner (rad).
    max_deviation : float
        Hausdorff distance between the rounded and the original corner path (m):
        for two lines, the distance from the corner point to the arc.
    """

    arc: CircleArc
    s_a: float
    s_b: float
    corner_angle: float
    max_deviation: float


def _check_in_plane(path: Path, k: np.ndarray, point: np.ndarray, which: str) -> None:
    if isinstance(path, Line):
        direction = np.asarray(path.end) - np.asarray(path.start)
        if abs(direction @ k) > 1e-9 * np.linalg.norm(direction):
            raise PathError(f"cannot round the corner: the {which} line leaves the plane of the corner")
    else:
        normal = np.asarray(path.normal)
        if np.linalg.norm(np.cross(normal, k)) > 1e-9 or abs((np.asarray(path.center) - point) @ k) > 1e-9:
            raise PathError(f"cannot round the corner: the {which} arc is not in the plane of the corner")


@dataclass(frozen=True)
class _Corner:
    """A corner in its plane: origin P, axes e1 (A's tangent at P) and e2 = k x e1, k the turn's axis."""

    p: np.ndarray
    k: np.ndarray
    e1: np.ndarray
    e2: np.ndarray

    def flat(self, x) -> np.ndarray:
        d = np.asarray(x, dtype=float) - self.p
        return np.array([d @ self.e1, d @ self.e2])

    def lift(self, x: np.ndarray) -> np.ndarray:
        return self.p + x[0] * self.e1 + x[1] * self.e2


def _offset(path: Path, corner: _Corner, radius: float):
    """The curve of centres at ``radius`` beside ``path``, on the inside of the turn, in the
    corner's plane: ``("line", point, direction)`` or ``("circle", centre, radius)``; None where
    there is none (a fillet inside an arc no larger than it)."""
    if isinstance(path, Line):
        d = corner.flat(np.asarray(path.end)) - corner.flat(np.asarray(path.start))
        d /= np.linalg.norm(d)
        n = np.array([-d[1], d[0]])  # k x d: the inside of a turn about k
        return "line", corner.flat(np.asarray(path.start)) + radius * n, d
    o = corner.flat(np.asarray(path.center))
    # Turning about k the inside is k x t; towards the centre where the arc turns about k too.
    towards = float(np.asarray(path.normal) @ corner.k) > 0.0
    rho = path.radius - radius if towards else path.radius + radius
    return ("circle", o, rho) if rho > 0.0 else None


def _intersections(u, v) -> list[np.ndarray]:
    """The points common to two offset curves (lines or circles in the plane)."""
    if u[0] == "circle" and v[0] == "line":
        u, v = v, u
    if u[0] == "line" and v[0] == "line":
        (_, p, d), (_, q, e) = u, v
        det = d[0] * (-e[1]) - d[1] * (-e[0])
        if abs(det) < 1e-15:
            return []
        w = q - p
        t = (w[0] * (-e[1]) - w[1] * (-e[0])) / det
        return [p + t * d]
    if u[0] == "line":  # a line and a circle: |p + t d - o|^2 = rho^2 with |d| = 1
        (_, p, d), (_, o, rho) = u, v
        w = p - o
        half_b, c = float(d @ w), float(w @ w) - rho * rho
        disc = half_b * half_b - c
        if disc < 0.0:
            return []
        root = math.sqrt(disc)
        return [p + (-half_b - root) * d, p + (-half_b + root) * d]
    (_, o1, r1), (_, o2, r2) = u, v  # two circles
    w = o2 - o1
    dist = float(np.linalg.norm(w))
    if dist < 1e-15 or dist > r1 + r2 or dist < abs(r1 - r2):
        return []
    along = (r1 * r1 - r2 * r2 + dist * dist) / (2.0 * dist)
    across = math.sqrt(max(r1 * r1 - along * along, 0.0))
    base, perp = o1 + along * w / dist, np.array([-w[1], w[0]]) / dist
    return [base - across * perp, base + across * perp]


def _foot(path: Path, corner: _Corner, centre: np.ndarray, radius: float) -> np.ndarray:
    """Where a fillet centred at ``centre`` touches ``path`` (a point of the plane)."""
    if isinstance(path, Line):
        d = corner.flat(np.asarray(path.end)) - corner.flat(np.asarray(path.start))
        d /= np.linalg.norm(d)
        return centre - radius * np.array([-d[1], d[0]])
    o = corner.flat(np.asarray(path.center))
    w = centre - o
    return o + path.radius * w / np.linalg.norm(w)


def _fillets(a: Path, a_range, b: Path, b_range, radius: float, corner: _Corner):
    """Candidate fillets ``(cut, s_a, s_b, centre)``: ``s_a`` at or before A's end, ``s_b`` at or
    after B's start, ``cut`` the path length they trim; nearest the corner first."""
    u, v = _offset(a, corner, radius), _offset(b, corner, radius)
    if u is None or v is None:
        return []
    found = []
    for c in _intersections(u, v):
        # On an arc, the touching point's angle in the turn ending at A's end (starting at B's start).
        sa = float(a.project(corner.lift(_foot(a, corner, c, radius)), near=a_range[1] - math.pi))
        sb = float(b.project(corner.lift(_foot(b, corner, c, radius)), near=b_range[0] + math.pi))
        back, ahead = (a_range[1] - sa) * a.speed(sa), (sb - b_range[0]) * b.speed(sb)
        if back >= -1e-12 and ahead >= -1e-12:
            found.append((back + ahead, sa, sb, c))
    return sorted(found, key=lambda f: f[0])


def _corner(a: Path, a_range, b: Path, b_range) -> tuple[_Corner, float]:
    """The corner's plane and its angle, with the checks that a corner can be rounded."""
    p = np.asarray(a.point(a_range[1]))
    if np.linalg.norm(p - np.asarray(b.point(b_range[0]))) > 1e-6:
        raise PathError("cannot round a corner between segments that do not meet")
    ta, tb = unit_tangent(a, a_range[1]), unit_tangent(b, b_range[0])
    angle = corner_angle(a, a_range[1], b, b_range[0])
    if angle < SMOOTH_ANGLE:
        raise PathError(
            f"the connection is already smooth (corner angle {math.degrees(angle):.3g} deg): no transition needed"
        )
    if angle > math.pi - 1e-6:
        raise PathError("the path reverses at the connection (corner angle 180 deg): a tangent arc cannot round it")
    k = np.cross(ta, tb)
    k /= np.linalg.norm(k)
    _check_in_plane(a, k, p, "incoming")
    _check_in_plane(b, k, p, "outgoing")
    return _Corner(p=p, k=k, e1=ta, e2=np.cross(k, ta)), angle


def _fits(a, a_range, b, b_range, radius: float, *, corner: _Corner):
    """The fillet of ``radius`` inside both ranges (strictly), or None."""
    for cut, sa, sb, c in _fillets(a, a_range, b, b_range, radius, corner):
        if a_range[0] < sa < a_range[1] and b_range[0] < sb < b_range[1]:
            return sa, sb, c
        return None  # the nearest candidate leaves a range: the others cut more
    return None


def largest_radius(a: Path, a_range: tuple[float, float], b: Path, b_range: tuple[float, float]) -> float:
    """The largest transition radius that fits the corner between ``a`` and ``b`` (m).

    Every radius from 0.1 mm (or the smallest that fits, where segments meet with a small gap) up
    to it has a fillet inside both motion ranges; it is found by doubling the radius until the
    fillet leaves a range, then bisection to 1e-12 m. 0 where no radius fits.

    Raises
    ------
    PathError
        Where the corner cannot be rounded at all (segments that do not meet, a smooth or
        reversing connection, segments out of the corner's plane).
    """
    corner, _ = _corner(a, a_range, b, b_range)
    fits = functools.partial(_fits, a, a_range, b, b_range, corner=corner)
    lo = 1e-4  # 0.1 mm; below, radii comparable to the 1e-5 m a connection may leave open
    while fits(lo) is None:
        lo *= 0.5
        if lo < 1e-9:
            return 0.0
    hi = 2.0 * lo
    while fits(hi) is not None:
        lo, hi = hi, 2.0 * hi
        if hi > 1e3:
            return lo
    while hi - lo > 1e-12 * max(1.0, hi):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if fits(mid) is not None else (lo, mid)
    return lo


def round_corner(
    a: Path, a_range: tuple[float, float], b: Path, b_range: tuple[float, float], radius: float
) -> Transition:
    """Transition arc of ``radius`` between the end of ``a`` and the start of ``b``.

    Parameters
    ----------
    a, b : Path
        Incoming and outgoing segments; ``a`` ends where ``b`` starts.
    a_range, b_range : pair of float
        Their motion ranges (path coordinates).
    radius : float
        Transition radius (m).

    Returns
    -------
    Transition

    Raises
    ------
    PathError
        Smooth connection (nothing to round), radius not positive or too large
        for the segments it trims, or segments not in the corner's plane.
    """
    if not (radius > 0.0 and math.isfinite(radius)):
        raise PathError(f"transition radius {radius!r} must be a positive number of metres")
    corner, angle = _corner(a, a_range, b, b_range)
    fit = _fits(a, a_range, b, b_range, radius, corner=corner)
    if fit is None:
        largest = largest_radius(a, a_range, b, b_range)
        if largest <= 0.0:
            raise PathError(
                f"transition radius {radius:g} m: no arc of any radius fits this corner inside both segments' ranges"
            )
        raise PathError(
            f"transition radius {radius:g} m is too large for this corner: a radius must be below "
            f"{largest:.6g} m to fit both segments' ranges"
        )
    sa, sb, c = fit
    k = corner.k
    centre = corner.lift(c)
    start_dir = (np.asarray(a.point(sa)) - centre) / radius
    end_dir = (np.asarray(b.point(sb)) - centre) / radius
    turn = math.atan2(float(np.cross(start_dir, end_dir) @ k), float(start_dir @ end_dir))
    if turn <= 0.0:  # the fillet turns about k, as the corner does
        turn += 2.0 * math.pi
    arc = CircleArc(
        center=tuple(centre),
        radius=radius,
        normal=tuple(k),
        zero_direction=tuple(start_dir),
        s_range=(0.0, turn),
    )
    # Hausdorff distance between the rounded and the original corner: from the arc to the
    # original path, and from the cut-away pieces of the original path to the arc.
    on_arc = arc.derivatives_batch(np.linspace(0.0, turn, 201))[0]
    to_original = float(
        np.max(
            np.minimum(
                distance_to_batch(a, a_range[0], a_range[1], on_arc),
                distance_to_batch(b, b_range[0], b_range[1], on_arc),
            )
        )
    )
    cut = np.vstack(
        [
            a.derivatives_batch(np.linspace(sa, a_range[1], 201))[0],
            b.derivatives_batch(np.linspace(b_range[0], sb, 201))[0],
        ]
    )
    to_rounded = float(np.max(distance_to_batch(arc, 0.0, turn, cut)))
    deviation = max(to_original, to_rounded)
    return Transition(arc=arc, s_a=sa, s_b=sb, corner_angle=angle, max_deviation=float(deviation))

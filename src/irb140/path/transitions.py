"""Corner transitions: round a tangent discontinuity with an arc tangent to both segments (ch. 7).

Given an incoming segment A that ends at a corner point P and an outgoing
segment B that starts there, with a tangent discontinuity, find a circle of
radius ``r`` in the plane of the two tangents that is tangent to A at
``s_a`` and to B at ``s_b``:

    c = p_A(s_a) + r n_A(s_a) = p_B(s_b) + r n_B(s_b),

with ``n`` the unit normal of each curve, in that plane, pointing to the
inside of the corner. For two lines this is the classical fillet; for arcs
(any radius, either sense of turning) the two scalar unknowns are solved
with :func:`scipy.optimize.root` from the line–line fillet of the corner
tangents. The thesis's case (7.6)–(7.11) — the horizontal circle into the
line along its radius — is one instance. Both segments must lie in the plane
of the corner near it (a line always does; an arc must be in that plane).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from irb140.errors import PathError
from irb140.path.paths import CircleArc, Line, Path, distance_to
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


def _in_plane_normal(path: Path, s: float, k: np.ndarray, inside: np.ndarray) -> np.ndarray:
    t = unit_tangent(path, s)
    n = np.cross(k, t)
    n /= np.linalg.norm(n)
    return n if n @ inside >= 0.0 else -n


def _check_in_plane(path: Path, k: np.ndarray, point: np.ndarray, which: str) -> None:
    if isinstance(path, Line):
        direction = np.asarray(path.end) - np.asarray(path.start)
        if abs(direction @ k) > 1e-9 * np.linalg.norm(direction):
            raise PathError(f"cannot round the corner: the {which} line leaves the plane of the corner")
    else:
        normal = np.asarray(path.normal)
        if np.linalg.norm(np.cross(normal, k)) > 1e-9 or abs((np.asarray(path.center) - point) @ k) > 1e-9:
            raise PathError(f"cannot round the corner: the {which} arc is not in the plane of the corner")


def round_corner(a: Path, a_range: tuple[float, float], b: Path, b_range: tuple[float, float], radius: float) -> Transition:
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
    p = np.asarray(a.point(a_range[1]))
    if np.linalg.norm(p - np.asarray(b.point(b_range[0]))) > 1e-6:
        raise PathError("cannot round a corner between segments that do not meet")
    ta, tb = unit_tangent(a, a_range[1]), unit_tangent(b, b_range[0])
    angle = corner_angle(a, a_range[1], b, b_range[0])
    if angle < SMOOTH_ANGLE:
        raise PathError(f"the connection is already smooth (corner angle {math.degrees(angle):.3g} deg): no transition needed")
    if angle > math.pi - 1e-6:
        raise PathError("the path reverses at the connection (corner angle 180 deg): a tangent arc cannot round it")
    k = np.cross(ta, tb)
    k /= np.linalg.norm(k)
    inside = tb - ta  # points to the inside of the turn
    inside /= np.linalg.norm(inside)
    _check_in_plane(a, k, p, "incoming")
    _check_in_plane(b, k, p, "outgoing")
    # Line-line fillet of the corner tangents: the tangent points lie r / tan(phi/2) from P,
    # phi the interior angle (pi - turning angle).
    half_interior = 0.5 * (math.pi - angle)
    back = radius / math.tan(half_interior)
    guess = (a_range[1] - back / a.speed(a_range[1]), b_range[0] + back / b.speed(b_range[0]))

    def residual(x):
        sa, sb = x
        ca = np.asarray(a.point(sa)) + radius * _in_plane_normal(a, sa, k, inside)
        cb = np.asarray(b.point(sb)) + radius * _in_plane_normal(b, sb, k, inside)
        d = ca - cb
        e1 = ta
        e2 = np.cross(k, ta)
        return [d @ e1, d @ e2]

    sol = root(residual, guess, method="hybr", options={"xtol": 1e-13})
    sa, sb = (float(v) for v in sol.x)
    if not sol.success or np.max(np.abs(residual(sol.x))) > 1e-9:
        raise PathError(f"transition radius {radius:g} m: no arc tangent to both segments was found")
    if not (a_range[0] < sa < a_range[1]) or not (b_range[0] < sb < b_range[1]):
        raise PathError(
            f"transition radius {radius:g} m is too large for the segments it trims "
            f"(it would cut the incoming one at s = {sa:.6g}, outside [{a_range[0]:.6g}, {a_range[1]:.6g}], "
            f"or the outgoing one at s = {sb:.6g}, outside [{b_range[0]:.6g}, {b_range[1]:.6g}])"
        )
    na = _in_plane_normal(a, sa, k, inside)
    centre = np.asarray(a.point(sa)) + radius * na
    start_dir = -na
    end_dir = -_in_plane_normal(b, sb, k, inside)
    turn = math.atan2(float(np.cross(start_dir, end_dir) @ k), float(start_dir @ end_dir))
    normal = k if turn > 0.0 else -k
    arc = CircleArc(
        center=tuple(centre), radius=radius, normal=tuple(normal), zero_direction=tuple(start_dir),
        s_range=(0.0, abs(turn)),
    )
    # Hausdorff distance between the rounded and the original corner: from the arc to the
    # original path, and from the cut-away pieces of the original path to the arc.
    to_original = max(
        min(distance_to(a, a_range[0], a_range[1], np.asarray(arc.point(s))),
            distance_to(b, b_range[0], b_range[1], np.asarray(arc.point(s))))
        for s in np.linspace(0.0, abs(turn), 201)
    )
    cut = [np.asarray(a.point(s)) for s in np.linspace(sa, a_range[1], 201)]
    cut += [np.asarray(b.point(s)) for s in np.linspace(b_range[0], sb, 201)]
    to_rounded = max(distance_to(arc, 0.0, abs(turn), x) for x in cut)
    deviation = max(to_original, to_rounded)
    return Transition(arc=arc, s_a=sa, s_b=sb, corner_angle=angle, max_deviation=float(deviation))

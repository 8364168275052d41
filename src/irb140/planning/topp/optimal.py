"""Time-optimal velocity profiles along a path, under joint velocity, acceleration, torque and tool limits.

:func:`solve` and :func:`solve_chain` plan on the discretised problem of
:mod:`irb140.planning.topp.reachability` (reachability analysis with exact stage sets, limits imposed on
whole intervals) and refine it until the limits hold between the sub-samples too; then, in
:data:`SLOPE_PASSES` passes, plan again with sdd linear in s on each interval (its slope from the
last solution), which makes the period error close to second order in the interval.
:mod:`irb140.planning.topp.limit_ratios` checks a profile densely. The profile, :class:`OptimalProfile`,
is ``sd = sqrt(x(s))`` with ``x`` piecewise quadratic (piecewise linear where the slopes are zero).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from irb140.errors import InfeasibleError, ProfileError
from irb140.path.joint_path import JointPath
from irb140.tolerances import MARGIN, REST, SET_REL
from irb140.planning.topp.reachability import (
    Passes, StageRows, Structure, backward, end_bound, forward, overshoot, stage_rows, with_slopes,
)

__all__ = ["DEFAULT_INTERVALS", "DEFAULT_SUBDIVISIONS", "REFINEMENTS", "SLOPE_PASSES", "OptimalProfile", "PathLimits", "solve",
           "solve_chain"]

#: Default grid: intervals N and sub-intervals per interval where the limits are imposed.
DEFAULT_INTERVALS = 200
DEFAULT_SUBDIVISIONS = 2

#: Re-solves with rows tightened where a limit rises above its bound between sub-samples.
REFINEMENTS = 3

#: Re-solves with sdd linear in s on each interval, its slope taken from the last solution: each
#: pass is kept only if it shortens the period (0: constant sdd per interval, first order).
SLOPE_PASSES = 1

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class PathLimits:
    """Limits the optimal profile respects.

    Attributes
    ----------
    qd_max : tuple of 3 float
        Joint velocity limits (rad/s).
    qdd_max : tuple of 3 float or None
        Joint acceleration limits (rad/s^2).
    tau_max : tuple of 3 float or None
        Joint torque limits (N m), with the dynamics of the model.
    friction : bool
        Include Coulomb and viscous friction in the torques.
    tool_speed_max : float or None
        Tool speed limit |p_dot| = |p'(s)| sd (m/s).
    tool_acceleration_max : float or None
        Tool acceleration limit |p_ddot| = |p'(s) sdd + p''(s) sd^2| (m/s^2): the norm of the
        vector, not each axis (see :func:`irb140.planning.topp.reachability.stage_rows`).
    qddd_max : tuple of 3 float or None
        Joint jerk limits (rad/s^3), planned by :func:`irb140.planning.topp.jerk.solve`.
    taud_max : tuple of 3 float or None
        Joint torque-rate limits (N m/s), with the dynamics of the model (and viscous
        friction's rate when ``friction``), planned by :func:`irb140.planning.topp.jerk.solve`.
    """

    qd_max: tuple[float, float, float]
    qdd_max: tuple[float, float, float] | None = None
    tau_max: tuple[float, float, float] | None = None
    friction: bool = True
    tool_speed_max: float | None = None
    tool_acceleration_max: float | None = None
    qddd_max: tuple[float, float, float] | None = None
    taud_max: tuple[float, float, float] | None = None

    @property
    def smooth(self) -> bool:
        """True when a jerk or torque-rate limit is set (the profile must be planned by the jerk planner)."""
        return self.qddd_max is not None or self.taud_max is not None

    def second_order(self) -> "PathLimits":
        """The same limits without the jerk and torque-rate ones."""
        return replace(self, qddd_max=None, taud_max=None)


#: Gauss-Legendre nodes and weights on [0, 1] for the traversal time of an interval whose sdd varies.
GAUSS_T, GAUSS_W = (lambda g: ((g[0] + 1.0) / 2.0, g[1] / 2.0))(np.polynomial.legendre.leggauss(12))


@dataclass(frozen=True)
class OptimalProfile:
    """A profile ``sd = sqrt(x(s))`` on a grid, with sdd linear in s on each interval.

    On interval ``i`` (``s_i <= s <= s_i+1``, length ``D_i``, middle ``m_i``) the path
    acceleration is ``sdd(s) = u_i + w_i (s - m_i)``, so ``x = sd^2`` is quadratic:
    ``x(s) = x_i + 2 u_i d + w_i (d^2 - D_i d)`` with ``d = s - s_i``, and
    ``u_i = (x_i+1 - x_i) / (2 D_i)`` (the mean, the value at the middle). With ``w`` zero
    (the default) sdd is constant per interval and ``x`` piecewise linear.

    Attributes
    ----------
    grid : tuple of float
        Gridpoints ``s_0 < ... < s_N``.
    x : tuple of float
        ``sd^2`` at the gridpoints (path units^2/s^2).
    compute_time : float
        Wall time of the planning (s); not part of the profile's equality.
    limits : PathLimits or None
        The limits it was planned for.
    w : tuple of float or None
        The slope of sdd in s on each interval (1/s^2); None: zero everywhere.
    rest_ends : pair of bool
        Whether the first (last) interval leaves (comes to) rest under a constant path jerk
        ``J``, from ``sd = sdd = 0``: ``s - s_0 = J t^3 / 6``, so ``x = x_1 (d / D)^(4/3)`` and
        ``sdd = a (d / D)^(1/3)`` with ``a = 2 x_1 / (3 D)`` and ``J = sqrt(a^3 / (6 D))``
        (mirrored at the end). Jerk-limited profiles (:mod:`irb140.planning.topp.jerk`) start and
        end this way, at zero path velocity and acceleration; ``w`` is ignored there.
    """

    grid: tuple[float, ...]
    x: tuple[float, ...]
    compute_time: float = field(default=0.0, compare=False)
    limits: PathLimits | None = None
    w: tuple[float, ...] | None = None
    rest_ends: tuple[bool, bool] = (False, False)
    _g: np.ndarray = field(init=False, repr=False, compare=False)
    _x: np.ndarray = field(init=False, repr=False, compare=False)
    _u: np.ndarray = field(init=False, repr=False, compare=False)
    _w: np.ndarray = field(init=False, repr=False, compare=False)
    _gl: list[float] = field(init=False, repr=False, compare=False)
    _xl: list[float] = field(init=False, repr=False, compare=False)
    _ul: list[float] = field(init=False, repr=False, compare=False)
    _wl: list[float] = field(init=False, repr=False, compare=False)

    method: ClassVar[str] = "optimal"

    @property
    def label(self) -> str:
        """``time-optimal``, or ``jerk-limited`` when planned under jerk or torque-rate limits."""
        return "jerk-limited" if self.limits is not None and self.limits.smooth else "time-optimal"

    def __post_init__(self) -> None:
        g = np.asarray(self.grid, dtype=float)
        x = np.maximum(np.asarray(self.x, dtype=float), 0.0)
        u = np.diff(x) / (2.0 * np.diff(g))
        w = np.zeros(len(u)) if self.w is None else np.asarray(self.w, dtype=float)
        if w.shape != u.shape or not np.all(np.isfinite(w)):
            raise ProfileError(f"w must hold {len(u)} finite slopes, one per interval")
        rest = tuple(bool(v) for v in self.rest_ends)
        if len(rest) != 2 or (rest[0] and x[0] != 0.0) or (rest[1] and x[-1] != 0.0) or (all(rest) and len(u) < 2):
            raise ProfileError("rest_ends needs x = 0 at those ends (and two intervals when both)")
        object.__setattr__(self, "rest_ends", rest)
        for name, value in (("_g", g), ("_x", x), ("_u", u), ("_w", w)):
            object.__setattr__(self, name, value)
        object.__setattr__(self, "_gl", [float(v) for v in g])
        object.__setattr__(self, "_xl", [float(v) for v in x])
        object.__setattr__(self, "_ul", [float(v) for v in u])
        object.__setattr__(self, "_wl", [float(v) for v in w])

    @property
    def s_start(self) -> float:
        """First gridpoint."""
        return float(self.grid[0])

    @property
    def s_end(self) -> float:
        """Last gridpoint."""
        return float(self.grid[-1])

    def _x_of(self, s):
        """``x(s)`` and ``sdd(s)`` on many path coordinates (clamped to the range)."""
        g, x, u, w = self._g, self._x, self._u, self._w
        s = np.clip(np.asarray(s, dtype=float), g[0], g[-1])
        k = np.clip(np.searchsorted(g, s, side="right") - 1, 0, len(g) - 2)
        d = s - g[k]
        span = g[k + 1] - g[k]
        xs = x[k] + 2.0 * u[k] * d + w[k] * (d * d - span * d)
        sdd = u[k] + w[k] * (d - 0.5 * span)
        for i in self._rest_intervals():
            at = k == i
            xr, sr = self._rest_state(i, s[at])
            xs, sdd = np.where(at, 0.0, xs), np.where(at, 0.0, sdd)
            xs[at], sdd[at] = xr, sr
        return np.maximum(xs, 0.0), sdd

    def _rest_intervals(self) -> list[int]:
        """Indices of the rest intervals (see ``rest_ends``)."""
        return [i for i, rest in zip((0, len(self._gl) - 2), self.rest_ends) if rest]

    def _rest_top(self, k: int) -> tuple[float, float, float]:
        """Rest interval ``k``'s ``x`` at its far end, its length ``D`` and ``a = 2 x / (3 D)``, the
        magnitude of sdd there."""
        g = self._gl
        top, span = (self._xl[1] if k == 0 else self._xl[-2]), g[k + 1] - g[k]
        return top, span, 2.0 * top / (3.0 * span)

    def _rest_state(self, k: int, s):
        """``(x, sdd)`` on a rest interval ``k`` (the first or the last); floats or arrays."""
        g = self._gl
        top, span, a = self._rest_top(k)
        first = k == 0
        theta = np.clip(((s - g[0]) if first else (g[-1] - s)) / span, 0.0, 1.0)
        cube = np.cbrt(theta)
        return top * theta * cube, (a if first else -a) * cube

    def _rest_jerk(self, k: int) -> float:
        """The constant path jerk ``J = sqrt(a^3 / (6 D))`` of rest interval ``k`` (1/s^3)."""
        _, span, a = self._rest_top(k)
        return math.sqrt(a**3 / (6.0 * span))

    def _is_rest(self, k: int) -> bool:
        return (k == 0 and self.rest_ends[0]) or (k == len(self._gl) - 2 and self.rest_ends[1])

    def __call__(self, s):
        """h(s) = sqrt(x(s)) (path units/s); arrays are accepted."""
        xs, _ = self._x_of(s)
        return np.sqrt(xs)

    def acceleration(self, s):
        """Path acceleration sdd(s) (path units/s^2); arrays accepted."""
        return self._x_of(s)[1]

    def jerk(self, s):
        """Path jerk sddd(s) = d sdd / dt (path units/s^3): ``w sd`` where sdd is linear in s,
        the constant ``J`` on a rest interval; arrays accepted."""
        g = self._g
        s = np.clip(np.asarray(s, dtype=float), g[0], g[-1])
        k = np.clip(np.searchsorted(g, s, side="right") - 1, 0, len(g) - 2)
        out = self._w[k] * np.sqrt(self._x_of(s)[0])
        for i in self._rest_intervals():
            out = np.where(k == i, self._rest_jerk(i), out)
        return out

    def derivative(self, s):
        """h'(s) = sdd / h (1/s); infinite where h = 0."""
        xs, u = self._x_of(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return u / np.sqrt(xs)

    def _state(self, k: int, s: float) -> tuple[float, float]:
        """``(x(s), sdd(s))`` on interval ``k``."""
        g = self._gl
        if self._is_rest(k):
            xr, sr = self._rest_state(k, s)
            return max(float(xr), 0.0), float(sr)
        d, span = s - g[k], g[k + 1] - g[k]
        u, w = self._ul[k], self._wl[k]
        return max(self._xl[k] + 2.0 * u * d + w * (d * d - span * d), 0.0), u + w * (d - 0.5 * span)

    def evaluate(self, s: float) -> tuple[float, float]:
        """``(h(s), h'(s))`` for one float, clamped to the range; h' h = sdd(s)."""
        import bisect

        g = self._gl
        s = min(max(s, g[0]), g[-1])
        k = min(max(bisect.bisect_right(g, s) - 1, 0), len(g) - 2)
        xs, sdd = self._state(k, s)
        h = math.sqrt(xs)
        return h, (sdd / h if h > 0.0 else 0.0)

    def advance(self, s: float, dt: float, floor: float = 0.0) -> float:
        """Where the planned time law is ``dt`` seconds after ``s`` (exact on every interval).

        With constant sdd on an interval ``s(t) = s_c + sd_c t + u t^2 / 2``; with sdd linear in
        s, ``sdd = w (s - s_eq)`` is a linear ODE solved in closed form (cosh/sinh for w > 0,
        cos/sin for w < 0). The time law crosses gridpoints as it goes and stops at ``s_end``.
        Where the profile is at rest and not accelerating it creeps at ``floor``.
        """
        import bisect

        g, xl, ul, wl = self._gl, self._xl, self._ul, self._wl
        s = min(max(s, g[0]), g[-1])
        left = dt
        while left > 0.0 and s < g[-1]:
            k = min(max(bisect.bisect_right(g, s) - 1, 0), len(g) - 2)
            if self._is_rest(k) and xl[1 if k == 0 else -2] > 0.0:
                jerk = self._rest_jerk(k)
                if k == 0:  # s - s_0 = J t^3 / 6 from rest
                    t_now, t_end = (6.0 * (s - g[0]) / jerk) ** (1.0 / 3.0), (6.0 * (g[1] - g[0]) / jerk) ** (1.0 / 3.0)
                    if t_end - t_now > left:
                        return min(g[0] + jerk * (t_now + left) ** 3 / 6.0, g[1])
                    s, left = g[1], left - (t_end - t_now)
                    continue
                to_go = (6.0 * (g[-1] - s) / jerk) ** (1.0 / 3.0)  # s_N - s = J tau^3 / 6 to rest
                return g[-1] if to_go <= left else max(g[-1] - jerk * (to_go - left) ** 3 / 6.0, s)
            xs, sdd = self._state(k, s)
            h = math.sqrt(xs)
            if h <= 0.0 and sdd <= 0.0:
                return min(s + floor * left, g[-1])
            w = wl[k]
            if w == 0.0:
                u = ul[k]
                h_next = math.sqrt(max(xl[k + 1], 0.0))
                span = (h_next - h) / u if u != 0.0 else (g[k + 1] - s) / h  # time to the interval's end
                if span > left:
                    return min(s + h * left + 0.5 * u * left * left, g[k + 1])
            else:
                span = self._crossing(k, s, h, sdd, left)
                if span is None:
                    pos, vel = _linear_ode(s, h, sdd, w, left)
                    if vel < 0.0:
                        # The solution came to rest within dt and turned back: that rest point is
                        # where x reaches 0, the interval's end (a profile braking to rest); the
                        # time law stops there.
                        return g[k + 1] if xl[k + 1] <= 0.0 else max(pos, s)
                    return min(pos, g[k + 1])
            s, left = g[k + 1], left - span
        return s

    def _crossing(self, k: int, s: float, h: float, sdd: float, horizon: float) -> float | None:
        """Time from ``s`` to the end of interval ``k`` under sdd linear in s (None if beyond ``horizon``)."""
        end = self._gl[k + 1]
        if _linear_ode(s, h, sdd, self._wl[k], horizon)[0] < end:
            return None
        lo, hi = 0.0, horizon  # s(t) increases: bisection, then Newton (sd > 0 on the way)
        t = 0.5 * horizon
        for _ in range(60):
            pos, vel = _linear_ode(s, h, sdd, self._wl[k], t)
            if abs(pos - end) <= 1e-15 * max(1.0, abs(end)):
                return t
            if pos < end:
                lo = t
            else:
                hi = t
            step = t - (pos - end) / vel if vel > 0.0 else 0.5 * (lo + hi)
            t = step if lo < step < hi else 0.5 * (lo + hi)
            if hi - lo <= 1e-15 * horizon:
                break
        return 0.5 * (lo + hi)

    def _interval_times(self, k: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        """Traversal times ``integral ds / sqrt(x(s))`` over ``[a, b]`` within intervals ``k`` (s)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            linear = 2.0 * (b - a) / (self(a) + self(b))
        curved = self._w[k] != 0.0
        if not curved.any():
            return linear
        # From each end to the middle with s = end +- (L/2) t^2: smooth where x vanishes at an end.
        half = 0.5 * (b - a)[:, None]
        nodes = half * GAUSS_T[None, :] ** 2
        total = np.zeros(len(k))
        for points in (a[:, None] + nodes, b[:, None] - nodes):  # x is continuous: any interval's formula
            with np.errstate(divide="ignore", invalid="ignore"):
                total += np.sum(GAUSS_W[None, :] * 2.0 * half * GAUSS_T[None, :] / self(points), axis=1)
        return np.where(curved, total, linear)

    def period(self, s_lo: float | None = None, s_hi: float | None = None) -> float:
        """Traversal time between two path coordinates (s): ``sum 2 ds / (sd_i + sd_i+1)`` where sdd is
        constant, Gauss-Legendre (12 points from each end, exact to rounding) where it varies."""
        lo = self.s_start if s_lo is None else s_lo
        hi = self.s_end if s_hi is None else s_hi
        if hi <= lo:
            return 0.0
        g = self._g
        pts = np.concatenate([[lo], g[(g > lo) & (g < hi)], [hi]])
        a, b = pts[:-1], pts[1:]
        k = np.clip(np.searchsorted(g, 0.5 * (a + b), side="right") - 1, 0, len(g) - 2)
        times = self._interval_times(k, a, b)
        for i in self._rest_intervals():  # x = top (d / D)^(4/3): integral of dd / sqrt(x) in closed form
            at = k == i
            if at.any():
                top, span, _ = self._rest_top(i)
                da, db = (a[at] - g[0], b[at] - g[0]) if i == 0 else (g[-1] - b[at], g[-1] - a[at])
                with np.errstate(divide="ignore"):
                    times[at] = 3.0 * span ** (2.0 / 3.0) * (np.cbrt(db) - np.cbrt(da)) / np.sqrt(top)
        total = float(np.sum(times))
        return total if math.isfinite(total) else math.inf


def _linear_ode(s: float, v: float, a: float, w: float, t: float) -> tuple[float, float]:
    """Position and velocity after ``t`` under ``sdd = a + w (s' - s)`` from ``(s, v)`` (exact)."""
    if w > 0.0:
        r = math.sqrt(w)
        c, sh = math.cosh(r * t), math.sinh(r * t)
        return s + (a / w) * (c - 1.0) + v * sh / r, v * c + (a / r) * sh
    r = math.sqrt(-w)
    c, sn = math.cos(r * t), math.sin(r * t)
    return s + (a / w) * (c - 1.0) + v * sn / r, v * c + (a / r) * sn


def _velocity_label(value) -> str:
    return value if isinstance(value, str) else f"{value!r}"


def solve(
    jp: JointPath,
    s_range: tuple[float, float],
    limits: PathLimits,
    start="zero",
    end="zero",
    intervals: int = DEFAULT_INTERVALS,
    subdivisions: int = DEFAULT_SUBDIVISIONS,
    slope_passes: int | None = None,
) -> OptimalProfile:
    """Time-optimal profile on ``s_range``.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    s_range : pair of float
        Path coordinates of the motion.
    limits : PathLimits
        Velocity, acceleration and torque limits.
    start, end : "zero", "boundary" or float
        Path velocity at the ends (path units/s); "boundary" is the largest feasible.
    intervals : int
        Number of grid intervals N.
    subdivisions : int
        Sub-samples per interval where the constraints are imposed.
    slope_passes : int, optional
        Passes with sdd linear in s on each interval (default :data:`SLOPE_PASSES`; 0: constant
        sdd per interval, the first-order discretisation).

    Returns
    -------
    OptimalProfile

    Raises
    ------
    InfeasibleError
        When the requested end velocities cannot be met, with the largest feasible value.
    """
    return solve_chain([(jp, s_range)], limits, start, end, intervals, subdivisions, slope_passes=slope_passes)[0]


def solve_chain(
    pieces,
    limits: PathLimits,
    start="zero",
    end="zero",
    intervals: int = DEFAULT_INTERVALS,
    subdivisions: int = DEFAULT_SUBDIVISIONS,
    junctions=None,
    slope_passes: int | None = None,
) -> list[OptimalProfile]:
    """Time-optimal profiles along consecutive segments planned together.

    At each junction the velocity is either carried through with the tool speed
    continuous (``"continuous"``: ``sd_b |p_b'| = sd_a |p_a'|``), which gives the
    largest feasible velocity through the connection, or brought to rest
    (``"rest"``, needed at a corner under acceleration or torque limits, where
    the joint velocities would jump).

    The limits are imposed at ``subdivisions + 1`` sub-samples of every interval.
    After a solve, each limit's left side is modelled between the sub-samples by
    the quadratic through three of them (:func:`_overshoot`); where the model rises
    above a bound, those rows are tightened by the excess and the problem is solved
    again (at most :data:`REFINEMENTS` times), so that the limits hold between the
    sub-samples too, up to terms of third order in their spacing.

    Parameters
    ----------
    pieces : list of (JointPath, (s0, s1))
        The segments in order.
    limits : PathLimits
        Limits, common to all pieces.
    start, end : "zero", "boundary" or float
        Path velocity at the first start and the last end (path units/s).
    intervals, subdivisions : int
        Grid of each piece: intervals N, sub-intervals per interval (at least 2).
    junctions : list of {"continuous", "rest"}, optional
        One per connection; "continuous" by default.
    slope_passes : int, optional
        As in :func:`solve`.

    Returns
    -------
    list of OptimalProfile
        One per piece; each carries the chain's compute time shared out.

    Raises
    ------
    InfeasibleError
        When the start or end velocity cannot be met, with the feasible value.
    ProfileError
        For a grid too coarse to plan on.
    """
    t0 = time.perf_counter()
    slope_passes = SLOPE_PASSES if slope_passes is None else slope_passes
    if intervals < 2 or subdivisions < 2:
        raise ProfileError(f"grid of {intervals} intervals x {subdivisions} subdivisions is too coarse")
    junctions = junctions or ["continuous"] * (len(pieces) - 1)
    grids = [np.linspace(s_range[0], s_range[1], intervals + 1) for _, s_range in pieces]
    rows = [stage_rows(jp, grid, subdivisions, limits) for (jp, _), grid in zip(pieces, grids)]
    # Tool-speed ratio at each junction: x_next_start = x_end * scale.
    scales = [
        (jp_a.path.speed(ra[1]) / jp_b.path.speed(rb[0])) ** 2
        for (jp_a, ra), (jp_b, rb) in zip(pieces[:-1], pieces[1:])
    ]
    caps = [end_bound(jp, s_range[1], limits) for jp, s_range in pieces]
    structures = [Structure(r) for r in rows]  # the refinement and the slopes change only c

    def refined(start_value, base, strict=False):
        """x at the gridpoints, refined until the limits hold between sub-samples; with ``strict``,
        None when the refinement cap leaves an excess (instead of a warning)."""
        imposed, passes, changed = base, None, None
        cap = 2 * REFINEMENTS if strict else REFINEMENTS
        for attempt in range(cap + 1):
            xs, passes = _solve_rows(structures, imposed, grids, caps, scales, junctions, start_value, end, passes, changed)
            excess = [_excess(r, x) for r, x in zip(base, xs)]
            if all(e is None for e in excess):
                return xs
            if attempt == cap:
                if strict:
                    return None
                stages = sum(int(e.any(axis=1).sum()) for e in excess if e is not None)
                _log.warning(
                    "time-optimal profile: a limit still rises above its planned bound between sub-samples "
                    "in %d stages after %d refinements (within the %.0e margin of the true limit, or not: "
                    "check it densely with limit_ratios, or plan on more intervals)", stages, REFINEMENTS, MARGIN)
                return xs
            imposed = [r if e is None else replace(r, c=r.c - e) for r, e in zip(imposed, excess)]
            changed = [np.zeros(0, dtype=int) if e is None else np.nonzero(e.any(axis=1))[0] for e in excess]
        return xs

    try:
        xs = refined(start, rows)
    except _StartOutOfRange as err:
        # The refinement only shrinks the sets: the largest feasible start is where "boundary" starts.
        top = math.sqrt(refined("boundary", rows)[0][0])
        raise InfeasibleError(
            f"start velocity {float(start):.6g} is infeasible: the feasible range is [{err.lowest:.6g}, {top:.6g}] "
            f"(the largest value that can still be braked is {top:.6g})"
        ) from None
    ws = [np.zeros(len(g) - 1) for g in grids]
    best = sum(OptimalProfile(tuple(g), tuple(x)).period() for g, x in zip(grids, xs))
    for _ in range(slope_passes):
        # sdd linear in s on each interval, its slope from the last solution (van Leer's limited
        # mean of the neighbouring differences: zero at a switch): a second-order time law.
        trial_w = [_slopes(g, x) for g, x in zip(grids, xs)]
        try:
            trial = refined(start, [with_slopes(r, w) for r, w in zip(rows, trial_w)], strict=True)
        except InfeasibleError:
            break
        if trial is None:  # a pass is kept only when every limit holds between the sub-samples too
            break
        profiles = [OptimalProfile(tuple(g), tuple(x), w=tuple(w)) for g, x, w in zip(grids, trial, trial_w)]
        if not all(_holds_densely(jp, prof, limits) for (jp, _), prof in zip(pieces, profiles)):
            break
        period = sum(prof.period() for prof in profiles)
        if not period < best:
            break
        xs, ws, best = trial, trial_w, period
    elapsed = time.perf_counter() - t0
    return [OptimalProfile(tuple(g.tolist()), tuple(x.tolist()), elapsed / len(pieces), limits,
                           None if not np.any(w) else tuple(w.tolist())) for g, x, w in zip(grids, xs, ws)]


#: Points per interval of the dense check a slope pass must pass (its x is quadratic between
#: sub-samples, where the rows' three-point model of each limit is not exact).
SLOPE_CHECK_POINTS = 16


def _holds_densely(jp, prof: OptimalProfile, limits: PathLimits) -> bool:
    """Every limit at least a tenth of :data:`MARGIN` inside its true value on a grid of
    :data:`SLOPE_CHECK_POINTS` points per interval (between those points a limit moves by far
    less: 5e-7 at most on the thesis's paths against a grid a hundred times finer)."""
    from irb140.planning.topp.limit_ratios import constraint_ratios

    s = np.linspace(prof.s_start, prof.s_end, SLOPE_CHECK_POINTS * (len(prof.grid) - 1) + 1)
    return max(constraint_ratios(jp, prof, limits, s).values()) <= 1.0 - 0.1 * MARGIN


def _slopes(grid: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Per interval, the slope of sdd in s: van Leer's harmonic mean of the differences of the
    intervals' mean sdd with their neighbours (zero where they differ in sign); the two end
    intervals take the difference with their one neighbour.

    The ends matter most: a profile starting (or ending) at rest has ``x = sd^2`` of the order of
    the first interval's length there, so a zero slope in the first interval is a first-order
    *relative* error of x, carried along the whole acceleration arc that follows (on sl it was
    nearly all of the period error: 1.6e-4 with zero end slopes, 3.6e-6 without, at 200 intervals).
    """
    d = np.diff(grid)
    u = np.diff(x) / (2.0 * d)
    gaps = 0.5 * (d[1:] + d[:-1])
    diff = np.diff(u) / gaps
    w = np.zeros(len(u))
    p, q = diff[:-1], diff[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        w[1:-1] = np.where(p * q > 0.0, 2.0 * p * q / (p + q), 0.0)
    if len(diff):
        w[0], w[-1] = diff[0], diff[-1]
    return w


class _StartOutOfRange(InfeasibleError):
    """A numeric start velocity outside the first controllable set (message made by solve_chain)."""

    def __init__(self, lowest: float):
        super().__init__(f"start velocity below {lowest:.6g} or above the largest feasible value")
        self.lowest = lowest


def _excess(rows: StageRows, x: np.ndarray):
    """Tightening of the rows where the limits rise above their planned bounds between sub-samples.

    Half of :data:`MARGIN` is tolerated (the planned bounds lie MARGIN inside the limits). The
    tightening is 1.25 times the excess, spread to the same limit in the neighbouring stages,
    whose sdd the re-solve changes too. None when nothing exceeds.
    """
    over = overshoot(rows, x)
    bad = over * rows.scale > 0.5 * MARGIN * rows.limit
    if not bad.any():
        return None
    e = np.where(bad, 1.25 * over, 0.0)
    e[1:] = np.maximum(e[1:], e[:-1])
    e[:-1] = np.maximum(e[:-1], np.where(bad[1:], 1.25 * over[1:], 0.0))
    return e


def _solve_rows(structures, rows, grids, caps, scales, junctions, start, end, previous=None, changed=None):
    """x at the gridpoints of every piece (backward controllable sets, then the greedy forward
    pass) and the passes used; ``previous`` and ``changed`` update the passes of a looser c."""
    previous = previous or [None] * len(rows)
    changed = changed or [None] * len(rows)
    passes = [p if p is not None and ch is not None and len(ch) == 0 else (Passes.of(sr, r.c) if p is None else p.tightened(r.c, ch))
              for sr, r, p, ch in zip(structures, rows, previous, changed)]
    end_cap = caps[-1]
    if end == "zero":
        end_set = (0.0, 0.0)
    elif end == "boundary":
        end_set = (0.0, end_cap)
    else:
        v2 = float(end) ** 2
        if v2 > end_cap * (1 + SET_REL):
            raise InfeasibleError(
                f"end velocity {float(end):.6g} is infeasible: the largest feasible value is {math.sqrt(end_cap):.6g}"
            )
        end_set = (v2, v2)
    sets: list = [None] * len(rows)
    for k in range(len(rows) - 1, -1, -1):
        if k < len(rows) - 1:
            lo_b, hi_b = sets[k + 1][0][0], sets[k + 1][1][0]
            end_set = (0.0, 0.0) if junctions[k] == "rest" else (lo_b / scales[k], min(hi_b / scales[k], caps[k]))
        try:
            sets[k] = backward(passes[k], end_set, grids[k])
        except InfeasibleError:
            raise InfeasibleError(
                f"end velocity {_velocity_label(end)} cannot be reached: no feasible profile on segment {k}"
            ) from None
    k0_lo, k0_hi = float(sets[0][0][0]), float(sets[0][1][0])
    if start == "zero":
        x0 = 0.0
        if k0_lo > REST:
            raise InfeasibleError(f"start velocity 0 is infeasible: the smallest feasible value is {math.sqrt(k0_lo):.6g}")
    elif start == "boundary":
        x0 = k0_hi
    else:
        x0 = float(start) ** 2
        if x0 > k0_hi * (1 + SET_REL) or x0 < k0_lo * (1 - SET_REL):
            raise _StartOutOfRange(math.sqrt(k0_lo))
    xs: list[np.ndarray] = []
    for k, (p, grid) in enumerate(zip(passes, grids)):
        lo, hi = sets[k]
        if k > 0:
            x0 = 0.0 if junctions[k - 1] == "rest" else float(xs[-1][-1]) * scales[k - 1]
            x0 = min(max(x0, float(lo[0])), float(hi[0]))
        xs.append(forward(p, structures[k].two_d, lo, hi, x0))
    return xs, passes

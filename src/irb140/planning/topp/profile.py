"""The limits a time-optimal profile is planned to, and the profile itself.

:class:`PathLimits` holds every limit (joint velocity, acceleration, torque with friction, tool
speed and acceleration, jerk, torque rate); :class:`OptimalProfile` is ``sd = sqrt(x(s))`` on a
grid with sdd a polynomial of degree two in s on each interval, evaluated, timed and advanced by
the numeric core. The planners that make them are :mod:`irb140.planning.topp.optimal` and
:mod:`irb140.planning.topp.jerk`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import ClassVar

import numpy as np

from irb140.binding import core
from irb140.errors import ProfileError
from irb140.planning.topp.reachability import (
    diff1,
    rest_ends_held,
)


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


#: Gauss-Legendre nodes and weights on [0, 1] (12 points) for the traversal time of an interval
#: whose sdd varies: the numeric core's, which its time law and period integrate with.
GAUSS_T, GAUSS_W = np.array(core.GAUSS_T), np.array(core.GAUSS_W)
#: Longest Runge-Kutta step of the time law where sdd is quadratic in s (s).
CURVED_STEP = core.CURVED_STEP

#: Longest Runge-Kutta step (s) of the time law on a curved interval at rest at an end, where it
#: integrates s'' = sdd(s) (smooth; ds/dt = sqrt(x) is not there): 1e-11 path units per 4 ms on hc.
REST_STEP = core.REST_STEP


@dataclass(frozen=True)
class OptimalProfile:
    """A profile ``sd = sqrt(x(s))`` on a grid, with sdd a polynomial of degree two in s on each interval.

    On interval ``i`` (``s_i <= s <= s_i+1``, length ``D_i``, middle ``m_i``, ``t = s - m_i``) the
    path acceleration is ``sdd(s) = u_i + w_i t + v_i (t^2 - D_i^2 / 12)``, so ``x = sd^2`` is
    cubic: ``x(s) = x_i + 2 u_i d + w_i (d^2 - D_i d) + v_i X2(d)`` with ``d = s - s_i`` and
    ``X2(d) = 2 ((t^3 + D^3 / 8) / 3 - D^2 d / 12)``; ``u_i = (x_i+1 - x_i) / (2 D_i)``
    is the mean of sdd over the interval. With ``w`` and ``v`` zero (the default) sdd is constant
    per interval and ``x`` piecewise linear; with ``v`` zero, sdd is linear and x quadratic.

    Its evaluation, its time law (exact on every interval: closed forms where sdd is constant or
    linear in s, Runge–Kutta steps of at most :data:`CURVED_STEP` where it is quadratic, of
    ``s'' = sdd(s)`` near rest) and its period (``2 D / (sd_i + sd_i+1)`` where sdd is constant,
    12-point Gauss–Legendre from both ends where it varies, closed form on a rest interval) are
    the numeric core's (``src/irb140/core/profile.c``).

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
    v : tuple of float or None
        The curvature of sdd in s on each interval (1/(path unit s^2)); None: zero everywhere.
        On an interval at rest at one end (x = 0 there) sdd must leave rest there (sdd > 0 at a
        start from rest, < 0 at an end at rest) wherever v is not zero; zero on an interval at
        rest at both ends; the rest intervals of ``rest_ends`` ignore it.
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
    v: tuple[float, ...] | None = None
    _g: np.ndarray = field(init=False, repr=False, compare=False)
    _x: np.ndarray = field(init=False, repr=False, compare=False)
    _u: np.ndarray = field(init=False, repr=False, compare=False)
    _w: np.ndarray = field(init=False, repr=False, compare=False)
    _v: np.ndarray = field(init=False, repr=False, compare=False)
    core_profile: bytes = field(init=False, repr=False, compare=False)

    method: ClassVar[str] = "optimal"

    @property
    def label(self) -> str:
        """``time-optimal``, or ``jerk-limited`` when planned under jerk or torque-rate limits."""
        return "jerk-limited" if self.limits is not None and self.limits.smooth else "time-optimal"

    def __post_init__(self) -> None:
        g = np.asarray(self.grid, dtype=float)
        x = np.maximum(np.asarray(self.x, dtype=float), 0.0)
        span = diff1(g)
        u = diff1(x) / (2.0 * span)
        w = np.zeros(len(u)) if self.w is None else np.asarray(self.w, dtype=float)
        if w.shape != u.shape or not np.isfinite(w).all():
            raise ProfileError(f"w must hold {len(u)} finite slopes, one per interval")
        v = np.zeros(len(u)) if self.v is None else np.asarray(self.v, dtype=float)
        if v.shape != u.shape or not np.isfinite(v).all():
            raise ProfileError(f"v must hold {len(u)} finite curvatures, one per interval")
        _check_rest_rule(x, w, v, span)
        rest = tuple(bool(v) for v in self.rest_ends)
        if len(rest) != 2 or (rest[0] and x[0] != 0.0) or (rest[1] and x[-1] != 0.0) or (all(rest) and len(u) < 2):
            raise ProfileError("rest_ends needs x = 0 at those ends (and two intervals when both)")
        object.__setattr__(self, "rest_ends", rest)
        for name, value in (("_g", g), ("_x", x), ("_u", u), ("_w", w), ("_v", v)):
            object.__setattr__(self, name, value)
        object.__setattr__(
            self,
            "core_profile",
            core.optimal_profile(
                g, x, np.ascontiguousarray(w), np.ascontiguousarray(v), int(rest[0]) | 2 * int(rest[1])
            ),
        )

    @property
    def s_start(self) -> float:
        """First gridpoint."""
        return float(self.grid[0])

    @property
    def s_end(self) -> float:
        """Last gridpoint."""
        return float(self.grid[-1])

    def _x_of(self, s):
        """``x(s)`` and ``sdd(s)`` on many path coordinates (clamped to the range), the core's."""
        s = np.asarray(s, dtype=float)
        flat = np.ascontiguousarray(s.reshape(-1))
        xs, sdd = np.empty_like(flat), np.empty_like(flat)
        core.profile_states(self.core_profile, flat, xs, sdd)
        return xs.reshape(s.shape), sdd.reshape(s.shape)

    def _rest_intervals(self) -> list[int]:
        """Indices of the rest intervals (see ``rest_ends``)."""
        return [i for i, rest in zip((0, len(self._g) - 2), self.rest_ends) if rest]

    def _rest_jerk(self, k: int) -> float:
        """The constant path jerk ``J = sqrt(a^3 / (6 D))`` of rest interval ``k`` (1/s^3), with
        ``a = 2 x / (3 D)`` from the interval's ``x`` at its far end and its length ``D``."""
        g = self._g
        top, span = (self._x[1] if k == 0 else self._x[-2]), g[k + 1] - g[k]
        a = 2.0 * top / (3.0 * span)
        return math.sqrt(a**3 / (6.0 * span))

    def __call__(self, s):
        """h(s) = sqrt(x(s)) (path units/s); arrays are accepted."""
        xs, _ = self._x_of(s)
        return np.sqrt(xs)

    def acceleration(self, s):
        """Path acceleration sdd(s) (path units/s^2); arrays accepted."""
        return self._x_of(s)[1]

    def state(self, s) -> tuple[np.ndarray, np.ndarray]:
        """``(h(s), sdd(s))`` at once (path units/s, path units/s^2); arrays accepted."""
        xs, sdd = self._x_of(s)
        return np.sqrt(xs), sdd

    def jerk(self, s):
        """Path jerk sddd(s) = d sdd / dt (path units/s^3): ``(w + 2 v t) sd`` (``t = s - m_i``),
        the constant ``J`` on a rest interval; arrays accepted."""
        g = self._g
        s = np.clip(np.asarray(s, dtype=float), g[0], g[-1])
        k = np.clip(np.searchsorted(g, s, side="right") - 1, 0, len(g) - 2)
        t = s - 0.5 * (g[k] + g[k + 1])
        out = (self._w[k] + 2.0 * self._v[k] * t) * np.sqrt(self._x_of(s)[0])
        for i in self._rest_intervals():
            out = np.where(k == i, self._rest_jerk(i), out)
        return out

    def derivative(self, s):
        """h'(s) = sdd / h (1/s); infinite where h = 0."""
        xs, u = self._x_of(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return u / np.sqrt(xs)

    def evaluate(self, s: float) -> tuple[float, float]:
        """``(h(s), h'(s))`` for one float, clamped to the range; h' h = sdd(s) (0 where h = 0)."""
        return core.profile_evaluate(self.core_profile, s)

    def advance(self, s: float, dt: float, floor: float = 0.0) -> float:
        """Where the planned time law is ``dt`` seconds after ``s`` (exact on every interval).

        With constant sdd on an interval ``s(t) = s_c + sd_c t + u t^2 / 2``; with sdd linear in
        s, ``sdd = w (s - s_eq)`` is a linear ODE solved in closed form (cosh/sinh for w > 0,
        cos/sin for w < 0). The time law crosses gridpoints as it goes and stops at ``s_end``.
        Where the profile is at rest and not accelerating it creeps at ``floor``.
        """
        return core.profile_advance(self.core_profile, s, dt, floor)

    def period(self, s_lo: float | None = None, s_hi: float | None = None) -> float:
        """Traversal time between two path coordinates (s): ``sum 2 ds / (sd_i + sd_i+1)`` where sdd is
        constant, Gauss-Legendre (12 points from each end, exact to rounding) where it varies;
        infinite where the profile rests inside."""
        lo = self.s_start if s_lo is None else s_lo
        hi = self.s_end if s_hi is None else s_hi
        return core.profile_period(self.core_profile, lo, hi)


def _check_rest_rule(x: np.ndarray, w: np.ndarray, v: np.ndarray, span: np.ndarray) -> None:
    """Raise :class:`ProfileError` where an interval at rest at an end has sdd shaped (``w`` or
    ``v`` not zero) that does not leave rest there (or come to rest): sdd must be > 0 at a start
    from rest, < 0 at an end at rest (else x would dip below zero next to it, or touch it, and the
    motion never get there); at rest at both ends, no shape. ``x`` clipped at zero."""
    shaped = ((x[:-1] <= 0.0) | (x[1:] <= 0.0)) & ((v != 0.0) | (w != 0.0))  # shaped and at rest at an end
    if not shaped.any():
        return
    held, sdd_start, sdd_end = rest_ends_held(x, w, v, span)
    wrong = shaped & held
    if wrong.any():
        raise ProfileError(
            f"w and v on an interval at rest at an end must leave or reach rest there (interval "
            f"{int(np.nonzero(wrong)[0][0])}: sdd {float(sdd_start[wrong][0]):.6g} at its start, "
            f"{float(sdd_end[wrong][0]):.6g} at its end)"
        )


def linear_period(grid: np.ndarray, x: np.ndarray, w: np.ndarray) -> float:
    """``OptimalProfile(grid, x, w=w).period()`` (s), sdd linear on each interval, from the
    profile's packed numbers without building it (the same value, and the same
    :class:`ProfileError` where the slopes break the rest rule)."""
    g = np.ascontiguousarray(grid, dtype=float)
    xs = np.maximum(np.asarray(x, dtype=float), 0.0)
    w = np.ascontiguousarray(w, dtype=float)
    _check_rest_rule(xs, w, np.zeros(len(w)), diff1(g))
    packed = core.optimal_profile(g, xs, w, np.zeros(len(w)), 0)
    return core.profile_period(packed, g[0], g[-1])

"""Time-optimal velocity profiles along a path: reachability analysis with exact stage sets.

The path is cut into ``N`` intervals; on interval ``i`` the path acceleration
``u_i = sdd`` is constant, so ``x = sd^2`` is linear in ``s``:
``x(s) = x_i + 2 u_i (s - s_i)``. Every constraint is imposed on the sub-samples
``s_i + k Delta / m`` (k = 0..m, m = ``subdivisions``) of each interval, where it
is linear in ``(x_i, u_i)``:

* joint velocity, ``phi'_j(s)^2 x(s) <= qd_max_j^2`` and ``x(s) >= 0``;
* joint acceleration, ``|phi''_j(s) x(s) + phi'_j(s) u_i| <= qdd_max_j``;
* joint torque, ``|alpha_j(s) u_i + beta_j(s) x(s) + gamma_j(s) + F_j| <= tau_max_j``
  with (4.63) ``alpha = M phi'``, ``beta = M phi'' + C(phi, phi') phi'``, ``gamma = G``,
  and friction ``F_j = F_c sgn(phi'_j) +- beta_v |phi'_j| sd_max(s)`` (the
  viscous term bounded by its largest value, a safe side).

A stage's constraints define a convex polygon in ``(x, u)``; eliminating ``u``
pairwise (Fourier–Motzkin, exact for two variables) gives the interval of
``x_i`` from which the next stage's set is reachable. A backward pass builds
these controllable sets from the end condition, a forward pass then takes the
largest ``u_i`` that stays inside them (TOPP-RA, Pham & Pham 2018, with the
constraints imposed inside each interval rather than at its ends, so the
profile respects the limits between gridpoints too).
"""

from __future__ import annotations

import functools
import math
import time
from dataclasses import dataclass, replace
from typing import Sequence

import numpy as np

from .dynamics import path_dynamics
from .errors import InfeasibleError, ProfileError
from .joint_path import JointPath

#: Relative tolerance of the set computations (keeps rounding from emptying a set).
EPS = 1e-12

#: The limits are imposed tightened by this relative margin: between two sub-samples a
#: constraint can exceed its sub-sample values by O((Delta/m)^2); the margin keeps the
#: profile inside the true limits everywhere, at a cost of 1e-5 of the period.
MARGIN = 1e-5

#: Default grid: intervals N and sub-intervals per interval where the limits are imposed.
DEFAULT_INTERVALS = 200
DEFAULT_SUBDIVISIONS = 2

#: Re-solves with rows tightened where a limit rises above its bound between sub-samples.
REFINEMENTS = 3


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
    """

    qd_max: tuple[float, float, float]
    qdd_max: tuple[float, float, float] | None = None
    tau_max: tuple[float, float, float] | None = None
    friction: bool = True


@dataclass(frozen=True)
class OptimalProfile:
    """A profile ``sd = sqrt(x(s))`` with ``x`` piecewise linear on a grid (constant sdd per interval).

    Attributes
    ----------
    grid : tuple of float
        Gridpoints ``s_0 < ... < s_N``.
    x : tuple of float
        ``sd^2`` at the gridpoints (path units^2/s^2).
    compute_time : float
        Wall time of the planning (s).
    """

    grid: tuple[float, ...]
    x: tuple[float, ...]
    compute_time: float = 0.0
    interpolant = "optimal"

    def __post_init__(self) -> None:
        g = np.asarray(self.grid, dtype=float)
        x = np.maximum(np.asarray(self.x, dtype=float), 0.0)
        object.__setattr__(self, "_g", g)
        object.__setattr__(self, "_x", x)
        object.__setattr__(self, "_u", np.diff(x) / (2.0 * np.diff(g)))
        object.__setattr__(self, "_gl", [float(v) for v in g])
        object.__setattr__(self, "_xl", [float(v) for v in x])
        object.__setattr__(self, "_ul", [float(v) for v in self._u])  # type: ignore[attr-defined]

    @property
    def s_start(self) -> float:
        """First gridpoint."""
        return float(self.grid[0])

    @property
    def s_end(self) -> float:
        """Last gridpoint."""
        return float(self.grid[-1])

    def _x_of(self, s):
        g, x, u = self._g, self._x, self._u  # type: ignore[attr-defined]
        s = np.clip(np.asarray(s, dtype=float), g[0], g[-1])
        k = np.clip(np.searchsorted(g, s, side="right") - 1, 0, len(g) - 2)
        return np.maximum(x[k] + 2.0 * u[k] * (s - g[k]), 0.0), u[k]

    def __call__(self, s):
        """h(s) = sqrt(x(s)) (path units/s); arrays are accepted."""
        xs, _ = self._x_of(s)
        return np.sqrt(xs)

    def acceleration(self, s):
        """Path acceleration sdd(s) = u of the interval holding s (path units/s^2); arrays accepted."""
        return self._x_of(s)[1]

    def derivative(self, s):
        """h'(s) = u / h (1/s); infinite where h = 0."""
        xs, u = self._x_of(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return u / np.sqrt(xs)

    def evaluate(self, s: float) -> tuple[float, float]:
        """``(h(s), h'(s))`` for one float, clamped to the range; h' h = sdd is the interval's u."""
        import bisect

        g = self._gl  # type: ignore[attr-defined]
        s = min(max(s, g[0]), g[-1])
        k = min(max(bisect.bisect_right(g, s) - 1, 0), len(g) - 2)
        u = self._ul[k]  # type: ignore[attr-defined]
        xs = max(self._xl[k] + 2.0 * u * (s - g[k]), 0.0)  # type: ignore[attr-defined]
        h = math.sqrt(xs)
        return h, (u / h if h > 0.0 else 0.0)

    def period(self, s_lo: float | None = None, s_hi: float | None = None) -> float:
        """Exact traversal time ``sum 2 ds / (sd_i + sd_{i+1})`` between two path coordinates (s)."""
        lo = self.s_start if s_lo is None else s_lo
        hi = self.s_end if s_hi is None else s_hi
        pts = [lo] + [g for g in self._gl if lo < g < hi] + [hi]  # type: ignore[attr-defined]
        total = 0.0
        for a, b in zip(pts[:-1], pts[1:]):
            ha, hb = float(self(a)), float(self(b))
            if ha + hb <= 0.0:
                return math.inf
            total += 2.0 * (b - a) / (ha + hb)
        return total


@dataclass(frozen=True)
class StageRows:
    """The discretised problem: one-sided rows ``a x_i + b u_i <= c`` of every stage.

    Attributes
    ----------
    grid : ndarray, shape (n + 1,)
        Gridpoints (path units).
    a, b, c : ndarray, shape (n, rows)
        Row coefficients of stage i (x_i = sd^2 at s_i, u_i = sdd on the interval),
        each row scaled to ``|a| + |b| = 1``.
    scale : ndarray, shape (n, rows)
        The factor each row was divided by (back to physical units: rad^2/s^2, rad/s^2, N m).
    limit : ndarray, shape (n, rows)
        The (tightened) limit of each row in those units (0 for x >= 0).
    samples : int
        Sub-samples per stage (m + 1). The first rows are blocks of ``samples x 3`` (sample,
        joint) per limit family; the last two keep x >= 0.
    """

    grid: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    scale: np.ndarray
    limit: np.ndarray
    samples: int


def stage_rows(jp: JointPath, grid: np.ndarray, m: int, limits: PathLimits) -> StageRows:
    """Build the rows of every stage from the path sampled at ``m`` sub-intervals per interval.

    Every limit is a constraint ``p(s) x(s) + q(s) u + r(s) <= lim`` at each sub-sample
    ``s = s_i + D`` with ``x(s) = x_i + 2 D u``, a row linear in ``(x_i, u_i)``. (Between
    sub-samples the planner checks and tightens the rows afterwards, see :func:`solve_chain`.)
    Coulomb friction's sign is taken at its worst over each sample's neighbours, so a joint
    velocity crossing zero between samples is covered; viscous friction is bounded by its
    value at the largest velocity the velocity limits allow.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    grid : ndarray, shape (n + 1,)
        Uniform gridpoints (path units).
    m : int
        Sub-intervals per interval.
    limits : PathLimits
        The limits.

    Returns
    -------
    StageRows
    """
    n = len(grid) - 1
    fine = np.linspace(grid[0], grid[-1], n * m + 1)
    q, dq, ddq = jp.sample(fine)  # (n m + 1, 3)
    shrink = 1.0 - MARGIN
    zeros = np.zeros_like(dq)
    families = [(dq**2, zeros, zeros, np.asarray(limits.qd_max, dtype=float) ** 2 * shrink)]  # (p, q, r, lim)
    if limits.qdd_max is not None:
        a_max = np.asarray(limits.qdd_max, dtype=float) * shrink
        families += [(ddq, dq, zeros, a_max), (-ddq, -dq, zeros, a_max)]
    if limits.tau_max is not None:
        t_max = np.asarray(limits.tau_max, dtype=float) * shrink
        alpha, beta, gamma = path_dynamics(jp.params, q, dq, ddq)
        if limits.friction:
            sign = np.sign(dq)
            padded = np.concatenate([sign[:1], sign, sign[-1:]])
            neighbours = np.stack([padded[:-2], padded[1:-1], padded[2:]])
            coulomb = np.asarray(jp.params.coulomb)
            c_hi, c_lo = coulomb * neighbours.max(axis=0), coulomb * neighbours.min(axis=0)
            sd_max = np.min(np.asarray(limits.qd_max) / np.maximum(np.abs(dq), 1e-300), axis=1)
            viscous = np.asarray(jp.params.viscous) * np.abs(dq) * sd_max[:, None]  # bound of beta_v qd
        else:
            c_hi = c_lo = viscous = zeros
        families += [(beta, alpha, gamma + viscous + c_hi, t_max), (-beta, -alpha, viscous - gamma - c_lo, t_max)]
    idx = np.arange(n)[:, None] * m + np.arange(m + 1)[None, :]  # (n, m + 1) fine indices of each stage
    D = (fine[idx] - grid[:-1, None])[..., None]  # (n, m + 1, 1)
    rows_a, rows_b, rows_c, rows_lim = [], [], [], []
    for p, qq, r, lim in families:
        ps = p[idx]
        rows_a.append(ps)
        rows_b.append(2.0 * D * ps + qq[idx])
        rows_c.append(lim - r[idx])
        rows_lim.append(np.broadcast_to(lim, ps.shape))
    # x >= 0 at both ends of the interval (x is linear on it).
    two_d = 2.0 * np.diff(grid)[:, None]
    a = np.concatenate([r.reshape(n, -1) for r in rows_a] + [-np.ones((n, 2))], axis=1)
    b = np.concatenate([r.reshape(n, -1) for r in rows_b] + [np.zeros((n, 1)), -two_d], axis=1)
    c = np.concatenate([r.reshape(n, -1) for r in rows_c] + [np.zeros((n, 2))], axis=1)
    scale = np.abs(a) + np.abs(b)
    scale = np.where(scale > 0.0, scale, 1.0)
    limit = np.concatenate([r.reshape(n, -1) for r in rows_lim] + [np.zeros((n, 2))], axis=1)
    return StageRows(np.asarray(grid, dtype=float), a / scale, b / scale, c / scale, scale, limit, m + 1)


def _overshoot(rows: StageRows, x: np.ndarray) -> np.ndarray:
    """How far each sampled limit may rise above its bound between the sub-samples (row units).

    Along a stage the left side ``g(s)`` of each limit is smooth; through three consecutive
    sub-samples it is modelled by the quadratic they define, whose maximum inside them is
    exact for quadratics (the error is third order in the sub-sample spacing). Returns, per
    row, the largest positive excess of that maximum over the bound among the triples the
    row's sample belongs to (0 where the model stays within the bound).
    """
    n, k = len(rows.grid) - 1, rows.samples
    u = np.diff(x) / (2.0 * np.diff(rows.grid))
    width = (rows.a.shape[1] - 2) // (3 * k) * 3 * k
    slack = (rows.a[:, :width] * x[:-1, None] + rows.b[:, :width] * u[:, None] - rows.c[:, :width]) * rows.scale[:, :width]
    g = slack.reshape(n, -1, k, 3)  # (stage, family, sample, joint), g - bound in physical units
    g0, g1, g2 = g[:, :, :-2], g[:, :, 1:-1], g[:, :, 2:]
    curv = g0 - 2.0 * g1 + g2
    with np.errstate(divide="ignore", invalid="ignore"):
        vertex = (g0 - g2) / (2.0 * curv)  # in sample spacings from the middle sample
        peak = g1 - (g2 - g0) ** 2 / (8.0 * curv)
    excess = np.where((curv < 0.0) & (np.abs(vertex) < 1.0), np.maximum(peak, 0.0), 0.0)  # (n, f, k - 2, 3)
    per_sample = np.zeros_like(g)
    for offset in range(3):  # a triple's excess applies to its three samples
        per_sample[:, :, offset : offset + k - 2] = np.maximum(per_sample[:, :, offset : offset + k - 2], excess)
    out = np.zeros_like(rows.a)
    out[:, :width] = per_sample.reshape(n, width) / rows.scale[:, :width]
    return out



@dataclass(frozen=True)
class _Stages:
    """Rows split by the sign of their u coefficient, ``u <= cu - au x`` (up) and ``u >= cl - al x`` (down),
    with each stage's exact projection ``[x_lo, x_hi]`` on x and ``two_d = 2 Delta``."""

    cu: np.ndarray
    au: np.ndarray
    cl: np.ndarray
    al: np.ndarray
    x_lo: np.ndarray
    x_hi: np.ndarray
    two_d: np.ndarray


def _split(rows: StageRows) -> _Stages:
    a, b, c = rows.a, rows.b, rows.c
    up, dn = b > EPS, b < -EPS
    zero = ~(up | dn)
    with np.errstate(divide="ignore", invalid="ignore"):
        cu = np.where(up, c / b, np.inf)
        au = np.where(up, a / b, 0.0)
        cl = np.where(dn, c / b, -np.inf)
        al = np.where(dn, a / b, 0.0)
        z_hi = np.min(np.where(zero & (a > EPS), c / a, np.inf), axis=1)
        z_lo = np.max(np.where(zero & (a < -EPS), c / a, -np.inf), axis=1)
    z_lo = np.maximum(z_lo, 0.0)
    empty = np.any(zero & (np.abs(a) <= EPS) & (c < -1e-9), axis=1) | (z_lo > z_hi)
    x_hi = _newton_edge(cu, au, cl, al, z_hi, -1.0)
    x_lo = _newton_edge(cu, au, cl, al, z_lo, +1.0)
    empty |= ~np.isfinite(x_hi) | ~np.isfinite(x_lo) | (x_lo > x_hi * (1 + 1e-9) + 1e-12)
    return _Stages(cu, au, cl, al, np.where(empty, np.inf, x_lo), np.where(empty, -np.inf, x_hi), 2.0 * np.diff(rows.grid))


def _newton_edge(cu, au, cl, al, x, direction: float, iterations: int = 100) -> np.ndarray:
    """An end of ``{x : max_k (cl_k - al_k x) <= min_j (cu_j - au_j x)}`` for every stage.

    ``phi(x) = U(x) - L(x)`` is concave and piecewise linear; Newton steps from the start
    value toward the set (``direction`` -1 from above, +1 from below) stay outside it and stop
    on its edge after finitely many pieces. NaN where the set is empty.
    """
    x = np.array(x, dtype=float)
    rows = np.arange(len(x))
    active = np.ones(len(x), dtype=bool)
    for _ in range(iterations):
        upper = cu - au * x[:, None]
        lower = cl - al * x[:, None]
        j, k = np.argmin(upper, axis=1), np.argmax(lower, axis=1)
        u_hi, u_lo = upper[rows, j], lower[rows, k]
        phi = u_hi - u_lo
        slope = al[rows, k] - au[rows, j]  # phi'(x)
        finite = np.isfinite(u_hi) & np.isfinite(u_lo)
        # phi is known to rounding: its terms' size, and the slope times the resolution of x.
        tol = np.where(finite, 1e-12 * (1.0 + np.abs(u_hi) + np.abs(u_lo)) + 1e-14 * np.abs(slope) * (1.0 + np.abs(x)), 0.0)
        outside = active & (phi < -tol)
        if not outside.any():
            return np.where(active, x, np.nan)
        toward = slope * direction > 0.0  # moving toward the set raises phi
        with np.errstate(divide="ignore", invalid="ignore"):
            x = np.where(outside & toward, x - phi / slope, x)
        active &= ~(outside & ~toward)
    return np.where(active & ~outside, x, np.nan)


def _compact(mask: np.ndarray, slope: np.ndarray, offset: np.ndarray):
    """Per stage, the ``(slope, offset)`` entries where ``mask`` holds, as plain Python lists for
    the sequential passes (padded with the neutral line ``(0, -inf)``); None when no stage has any."""
    counts = mask.sum(axis=1)
    width = int(counts.max(initial=0))
    if width == 0:
        return None
    order = np.argsort(~mask, axis=1, kind="stable")[:, :width]
    keep = np.take_along_axis(mask, order, axis=1)
    s = np.where(keep, np.take_along_axis(slope, order, axis=1), 0.0)
    t = np.where(keep, np.take_along_axis(offset, order, axis=1), -np.inf)
    return list(zip(s.tolist(), t.tolist()))


class _Passes:
    """Stage data for the sequential passes, in plain floats.

    Stage i's controllable set given the next set ``[lo, hi]`` follows from
    ``L(x) <= (hi - x) / 2 Delta`` (down rows) and ``(lo - x) / 2 Delta <= U(x)`` (up
    rows), i.e. ``A x <= hi - B`` and ``A' x >= lo - B'``: lines ``x <= s v - t`` (or
    ``-x <= s v - t`` for the lower ends) in ``v = hi`` or ``lo``.
    """

    def __init__(self, st: _Stages):
        td = st.two_d[:, None]
        dn, up = np.isfinite(st.cl), np.isfinite(st.cu)
        with np.errstate(invalid="ignore", divide="ignore"):
            A, B = 1.0 - td * st.al, td * st.cl
            A2, B2 = 1.0 - td * st.au, td * st.cu
            inv_a, inv_a2 = 1.0 / A, 1.0 / A2
            # Upper ends x <= s v - t; lower ends x >= s v - t stored negated as -x <= -s v + t.
            self.hi_upper = _compact(dn & (A > EPS), inv_a, B * inv_a)
            self.hi_lower = _compact(dn & (A < -EPS), -inv_a, -B * inv_a)
            # The lo-terms are needed only where lo > 0: built on first use.
            self._lo_terms = (up & (A2 < -EPS), up & (A2 > EPS), inv_a2, B2 * inv_a2)
            self.b_max = np.max(np.where(dn & (np.abs(A) <= EPS), B, -np.inf), axis=1).tolist()  # needs B <= hi
            self.b_min = np.min(np.where(up & (np.abs(A2) <= EPS), B2, np.inf), axis=1).tolist()  # needs B' >= lo
            # With lo = 0 (the usual case) the lo-terms are constants of each stage.
            lo0_upper = np.min(np.where(up & (A2 < -EPS), -B2 * inv_a2, np.inf), axis=1)
            lo0_lower = np.max(np.where(up & (A2 > EPS), -B2 * inv_a2, -np.inf), axis=1)
        self.up_rows = _compact(up, -st.au, -st.cu)  # u <= cu - au x = s x - t
        self.x_lo = np.maximum(st.x_lo, 0.0).tolist()
        self.x_hi = st.x_hi.tolist()
        self.upper0 = np.minimum(st.x_hi, lo0_upper).tolist()
        self.lower0 = np.maximum(np.maximum(st.x_lo, 0.0), lo0_lower).tolist()
        self.cu, self.au = st.cu, st.au

    @functools.cached_property
    def lo_upper(self):
        mask, _, inv, off = self._lo_terms
        return _compact(mask, inv, off)

    @functools.cached_property
    def lo_lower(self):
        _, mask, inv, off = self._lo_terms
        return _compact(mask, -inv, -off)


def _lowest(lines, v: float) -> float:
    s, t = lines
    return min([a * v - b for a, b in zip(s, t)])


def _backward(passes: _Passes, end_set, grid) -> tuple[np.ndarray, np.ndarray]:
    """Controllable sets [lo_i, hi_i] of x at every gridpoint, from the end set (exact)."""
    n = len(grid) - 1
    lo, hi = [0.0] * (n + 1), [0.0] * (n + 1)
    lo_n, hi_n = (float(v) for v in end_set)
    lo[n], hi[n] = lo_n, hi_n
    p = passes
    hi_upper, hi_lower = p.hi_upper, p.hi_lower
    for i in range(n - 1, -1, -1):
        if lo_n == 0.0:
            upper, lower = p.upper0[i], p.lower0[i]
        else:
            upper, lower = p.x_hi[i], p.x_lo[i]
            if p.lo_upper is not None:
                upper = min(upper, _lowest(p.lo_upper[i], lo_n))
            if p.lo_lower is not None:
                lower = max(lower, -_lowest(p.lo_lower[i], lo_n))
        if hi_upper is not None:
            s, t = hi_upper[i]
            upper = min(upper, min([a * hi_n - b for a, b in zip(s, t)]))
        if hi_lower is not None:
            s, t = hi_lower[i]
            lower = max(lower, -min([a * hi_n - b for a, b in zip(s, t)]))
        ok = p.b_max[i] <= hi_n * (1 + 1e-12) + 1e-15 and p.b_min[i] >= lo_n * (1 - 1e-12) - 1e-15
        if not (ok and lower <= upper * (1 + 1e-9) + 1e-12):
            raise InfeasibleError(f"no feasible profile from s = {grid[i]:.6g}")
        lo[i], hi[i] = lo_n, hi_n = lower, max(upper, lower)
    return np.array(lo), np.array(hi)


def _forward(passes: _Passes, two_d: np.ndarray, lo: np.ndarray, hi: np.ndarray, x0: float) -> np.ndarray:
    """The largest path acceleration on each interval that stays in the controllable sets."""
    his, los, tds = hi.tolist(), lo.tolist(), two_d.tolist()
    rows = passes.up_rows
    if rows is None:  # no row bounds u from above: ride the upper ends of the sets
        return np.array([x0] + his[1:])
    at_top = np.min(passes.cu - passes.au * hi[:-1, None], axis=1).tolist()  # u bound at x = hi_i
    xs = [x0]
    x = x0
    for i in range(len(tds)):
        if x == his[i]:
            u = at_top[i]
        else:
            s, t = rows[i]
            u = min([a * x - b for a, b in zip(s, t)])
        nxt = x + tds[i] * u
        x = his[i + 1] if nxt >= his[i + 1] else max(nxt, los[i + 1], 0.0)
        xs.append(x)
    return np.array(xs)


def _end_bound(jp: JointPath, s: float, limits: PathLimits) -> float:
    """Largest x = sd^2 the (tightened) velocity limits allow at ``s``."""
    dq = np.asarray(jp.evaluate(float(s))[1])
    return float(np.min((np.asarray(limits.qd_max) * (1.0 - MARGIN)) ** 2 / np.maximum(dq**2, 1e-300)))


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

    Returns
    -------
    OptimalProfile

    Raises
    ------
    InfeasibleError
        When the requested end velocities cannot be met, with the largest feasible value.
    """
    return solve_chain([(jp, s_range)], limits, start, end, intervals, subdivisions)[0]


def solve_chain(
    pieces,
    limits: PathLimits,
    start="zero",
    end="zero",
    intervals: int = DEFAULT_INTERVALS,
    subdivisions: int = DEFAULT_SUBDIVISIONS,
    junctions=None,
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
    caps = [_end_bound(jp, s_range[1], limits) for jp, s_range in pieces]
    imposed = rows
    for attempt in range(REFINEMENTS + 1):
        xs = _solve_rows(imposed, grids, caps, scales, junctions, start, end)
        excess = [_excess(r, x) for r, x in zip(rows, xs)]
        if attempt == REFINEMENTS or all(e is None for e in excess):
            break
        imposed = [r if e is None else replace(r, c=r.c - e) for r, e in zip(imposed, excess)]
    elapsed = time.perf_counter() - t0
    return [OptimalProfile(tuple(g.tolist()), tuple(x.tolist()), elapsed / len(pieces)) for g, x in zip(grids, xs)]


def _excess(rows: StageRows, x: np.ndarray):
    """Tightening of the rows where the limits rise above their planned bounds between sub-samples.

    Half of :data:`MARGIN` is tolerated (the planned bounds lie MARGIN inside the limits). The
    tightening is 1.25 times the excess, spread to the same limit in the neighbouring stages,
    whose sdd the re-solve changes too. None when nothing exceeds.
    """
    over = _overshoot(rows, x)
    bad = over * rows.scale > 0.5 * MARGIN * rows.limit
    if not bad.any():
        return None
    e = np.where(bad, 1.25 * over, 0.0)
    e[1:] = np.maximum(e[1:], e[:-1])
    e[:-1] = np.maximum(e[:-1], np.where(bad[1:], 1.25 * over[1:], 0.0))
    return e


def _solve_rows(rows, grids, caps, scales, junctions, start, end) -> list[np.ndarray]:
    """x at the gridpoints of every piece: backward controllable sets, then the greedy forward pass."""
    passes = [_Passes(_split(r)) for r in rows]
    end_bound = caps[-1]
    if end == "zero":
        end_set = (0.0, 0.0)
    elif end == "boundary":
        end_set = (0.0, end_bound)
    else:
        v2 = float(end) ** 2
        if v2 > end_bound * (1 + 1e-9):
            raise InfeasibleError(
                f"end velocity {float(end):.6g} is infeasible: the largest feasible value is {math.sqrt(end_bound):.6g}"
            )
        end_set = (v2, v2)
    sets: list = [None] * len(rows)
    for k in range(len(rows) - 1, -1, -1):
        if k < len(rows) - 1:
            lo_b, hi_b = sets[k + 1][0][0], sets[k + 1][1][0]
            end_set = (0.0, 0.0) if junctions[k] == "rest" else (lo_b / scales[k], min(hi_b / scales[k], caps[k]))
        try:
            sets[k] = _backward(passes[k], end_set, grids[k])
        except InfeasibleError:
            raise InfeasibleError(
                f"end velocity {_velocity_label(end)} cannot be reached: no feasible profile on segment {k}"
            ) from None
    k0_lo, k0_hi = float(sets[0][0][0]), float(sets[0][1][0])
    if start == "zero":
        x0 = 0.0
        if k0_lo > 1e-12:
            raise InfeasibleError(f"start velocity 0 is infeasible: the smallest feasible value is {math.sqrt(k0_lo):.6g}")
    elif start == "boundary":
        x0 = k0_hi
    else:
        x0 = float(start) ** 2
        if x0 > k0_hi * (1 + 1e-9) or x0 < k0_lo * (1 - 1e-9):
            raise InfeasibleError(
                f"start velocity {float(start):.6g} is infeasible: the feasible range is "
                f"[{math.sqrt(k0_lo):.6g}, {math.sqrt(k0_hi):.6g}] (the largest value that can still be braked is "
                f"{math.sqrt(k0_hi):.6g})"
            )
    xs: list[np.ndarray] = []
    for k, (p, grid) in enumerate(zip(passes, grids)):
        lo, hi = sets[k]
        if k > 0:
            x0 = 0.0 if junctions[k - 1] == "rest" else float(xs[-1][-1]) * scales[k - 1]
            x0 = min(max(x0, float(lo[0])), float(hi[0]))
        xs.append(_forward(p, 2.0 * np.diff(grid), lo, hi, x0))
    return xs


def joint_ratios(jp: JointPath, profile, limits: PathLimits, s_values) -> dict[str, np.ndarray]:
    """Ratio of every limit (``velocity 1`` ... ``torque 3``) to its bound on many path coordinates.

    The profile's actual joint velocities ``Phi' sd``, accelerations
    ``Phi'' sd^2 + Phi' sdd`` and torques ``M qdd + C qd + G`` (plus friction
    ``F_c sgn(qd) + beta_v qd`` when the limits include it), evaluated along the
    path at once.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    profile : OptimalProfile or profile with ``__call__`` and ``derivative``
        sd = h(s).
    limits : PathLimits
        The limits.
    s_values : array_like
        Path coordinates.

    Returns
    -------
    dict of str to ndarray
        One array of ratios (1 means at the limit) per limit and joint.
    """
    s = np.atleast_1d(np.asarray(s_values, dtype=float))
    q, dq, ddq = jp.sample(s)
    h = np.asarray(profile(s), dtype=float)
    if isinstance(profile, OptimalProfile):
        sdd = profile.acceleration(s)
    else:
        with np.errstate(invalid="ignore"):
            sdd = np.where(h > 0.0, np.asarray(profile.derivative(s)) * h, 0.0)
    qd = dq * h[:, None]
    qdd = ddq * (h * h)[:, None] + dq * sdd[:, None]
    out = {f"velocity {j + 1}": np.abs(qd[:, j]) / limits.qd_max[j] for j in range(3)}
    if limits.qdd_max is not None:
        out |= {f"acceleration {j + 1}": np.abs(qdd[:, j]) / limits.qdd_max[j] for j in range(3)}
    if limits.tau_max is not None:
        alpha, beta, gamma = path_dynamics(jp.params, q, dq, ddq)
        tau = alpha * sdd[:, None] + beta * (h * h)[:, None] + gamma  # M qdd + C qd + G, eq. (4.63)
        if limits.friction:  # Coulomb with the sign of the motion (also its limit at rest, h -> 0+)
            tau = tau + np.asarray(jp.params.coulomb) * np.sign(dq) + np.asarray(jp.params.viscous) * qd
        out |= {f"torque {j + 1}": np.abs(tau[:, j]) / limits.tau_max[j] for j in range(3)}
    return out


def constraint_ratios(jp: JointPath, profile, limits: PathLimits, s_values) -> dict[str, float]:
    """Largest ratio of each limit family (``velocity``, ``acceleration``, ``torque``) on path coordinates.

    See :func:`joint_ratios`; 1 means at the limit, families without a limit give 0.
    """
    out = {"velocity": 0.0, "acceleration": 0.0, "torque": 0.0}
    for name, values in joint_ratios(jp, profile, limits, s_values).items():
        family = name.split()[0]
        out[family] = max(out[family], float(np.max(values)))
    return out


def binding_constraints(jp: JointPath, profile: OptimalProfile, limits: PathLimits, tight: float = 1e-2) -> list[dict]:
    """Runs of path where one limit is active: ``[{"constraint", "s_from", "s_to"}]``.

    On each interval the limit with the largest ratio over nine interior points
    (this interval's own constant sdd) is active when within ``tight`` of 1;
    consecutive intervals with the same active limit form a run (``none`` where
    no limit is active).

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    profile : OptimalProfile
        The profile.
    limits : PathLimits
        The limits it was planned for.
    tight : float
        Ratio distance from 1 within which a limit counts as active.

    Returns
    -------
    list of dict
        Runs in path order, with ``s_from``, ``s_to`` in path units.
    """
    grid = np.asarray(profile.grid)
    n = len(grid) - 1
    offsets = np.linspace(0.0, 1.0, 11)[1:-1]
    s = (grid[:-1, None] + np.diff(grid)[:, None] * offsets[None, :]).ravel()
    ratios = joint_ratios(jp, profile, limits, s)
    names = list(ratios)
    best = np.stack([ratios[k].reshape(n, -1).max(axis=1) for k in names])  # (limits, n)
    which, value = np.argmax(best, axis=0), np.max(best, axis=0)
    runs: list[dict] = []
    for i in range(n):
        label = names[which[i]] if value[i] >= 1.0 - tight else "none"
        if runs and runs[-1]["constraint"] == label:
            runs[-1]["s_to"] = float(grid[i + 1])
        else:
            runs.append({"constraint": label, "s_from": float(grid[i]), "s_to": float(grid[i + 1])})
    return runs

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

import math
import time
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from . import dynamics_generated as gen
from .errors import InfeasibleError, ProfileError
from .joint_path import JointPath

#: Relative tolerance of the set computations (keeps rounding from emptying a set).
EPS = 1e-12

#: The limits are imposed tightened by this relative margin: between two sub-samples a
#: constraint can exceed its sub-sample values by O((Delta/m)^2); the margin keeps the
#: profile inside the true limits everywhere, at a cost of 1e-5 of the period.
MARGIN = 1e-5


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


def _stage_constraints(jp: JointPath, grid: np.ndarray, m: int, limits: PathLimits):
    """Rows ``lo <= P x + Q u + R <= hi`` of every stage, shape (stages, rows), and their labels.

    The path is evaluated once on the sub-sample grid (neighbouring intervals share their
    end points); stage i uses sub-samples ``i m .. i m + m`` with ``d`` their distance from
    ``s_i``, where ``x(s) = x_i + 2 d u_i``.
    """
    n = len(grid) - 1
    fine = np.concatenate([np.linspace(grid[i], grid[i + 1], m + 1)[:-1] for i in range(n)] + [grid[-1:]])
    evaluated = [jp.evaluate(float(s)) for s in fine]
    dq = np.array([e[1] for e in evaluated])  # (n m + 1, 3)
    ddq = np.array([e[2] for e in evaluated])
    idx = np.arange(n)[:, None] * m + np.arange(m + 1)[None, :]  # (n, m + 1)
    d = fine[idx] - grid[:-1, None]  # (n, m + 1)
    D = d[..., None]  # broadcast over joints
    dq_s, ddq_s = dq[idx], ddq[idx]  # (n, m + 1, 3)
    shrink = 1.0 - MARGIN
    qd_max = np.asarray(limits.qd_max, dtype=float) * shrink
    ones = np.ones_like(dq_s)
    blocks = [  # (P, Q, R, lo, hi, label)
        (dq_s**2, 2 * D * dq_s**2, 0 * ones, -np.inf * ones, qd_max**2 * ones, "velocity"),
        (np.ones_like(d)[..., None], 2 * D, np.zeros_like(D), np.zeros_like(D), np.full_like(D, np.inf), "x >= 0"),
    ]
    if limits.qdd_max is not None:
        a = np.asarray(limits.qdd_max, dtype=float) * shrink
        blocks.append((ddq_s, dq_s + 2 * D * ddq_s, 0 * ones, -a * ones, a * ones, "acceleration"))
    if limits.tau_max is not None:
        pvec = jp.params.dynamic_vector()
        t = np.asarray(limits.tau_max, dtype=float) * shrink
        alpha, beta, gamma = np.zeros_like(dq), np.zeros_like(dq), np.zeros_like(dq)
        for k, e in enumerate(evaluated):
            q, v, w = e
            mm = np.asarray(gen.mass_matrix(q, pvec))
            alpha[k] = mm @ v
            beta[k] = mm @ w + np.asarray(gen.coriolis_matrix(q, v, pvec)) @ v
            gamma[k] = gen.gravity(q, pvec)
        if limits.friction:
            sd_max = np.min(np.asarray(limits.qd_max) / np.maximum(np.abs(dq), 1e-300), axis=1)
            gamma = gamma + np.asarray(jp.params.coulomb) * np.sign(dq)
            viscous = np.asarray(jp.params.viscous) * np.abs(dq) * sd_max[:, None]
        else:
            viscous = np.zeros_like(dq)
        al, be, ga, vi = alpha[idx], beta[idx], gamma[idx], viscous[idx]
        blocks.append((be, al + 2 * D * be, ga, -t + vi, t - vi, "torque"))
    P, Q, R, LO, HI = (
        np.concatenate([np.broadcast_to(blk[k], blocks[0][0].shape[:2] + blk[k].shape[2:]).reshape(n, -1)
                        for blk in blocks], axis=1)
        for k in range(5)
    )
    labels = [blk[5] for blk in blocks]
    return P, Q, R, LO, HI, labels


def _one_sided(P, Q, R, lo, hi):
    """``a x + b u <= c`` rows from two-sided rows (finite sides only)."""
    a = np.concatenate([P, -P])
    b = np.concatenate([Q, -Q])
    c = np.concatenate([hi - R, R - lo])
    keep = np.isfinite(c)
    return a[keep], b[keep], c[keep]


def _x_interval(a, b, c) -> tuple[float, float]:
    """The projection on x of ``{(x, u): a x + b u <= c}`` (exact, pairwise elimination of u)."""
    scale = np.maximum(np.abs(a) + np.abs(b), 1e-300)
    a, b, c = a / scale, b / scale, c / scale
    up = b > EPS
    dn = b < -EPS
    zero = ~(up | dn)
    xlo, xhi = -np.inf, np.inf
    az, cz = a[zero], c[zero]
    if az.size:
        pos, neg = az > EPS, az < -EPS
        if pos.any():
            xhi = min(xhi, float(np.min(cz[pos] / az[pos])))
        if neg.any():
            xlo = max(xlo, float(np.max(cz[neg] / az[neg])))
        if np.any((~pos & ~neg) & (cz < -EPS)):
            return 1.0, 0.0
    if up.any() and dn.any():
        # u <= (c_j - a_j x) / b_j (b_j > 0), u >= (c_k - a_k x) / b_k (b_k < 0)
        mu, nu = c[up] / b[up], -a[up] / b[up]
        ell, em = c[dn] / b[dn], -a[dn] / b[dn]
        D = em[:, None] - nu[None, :]
        E = mu[None, :] - ell[:, None]
        pos, neg = D > EPS, D < -EPS
        if pos.any():
            xhi = min(xhi, float(np.min(E[pos] / D[pos])))
        if neg.any():
            xlo = max(xlo, float(np.max(E[neg] / D[neg])))
        if np.any(~pos & ~neg & (E < -1e-9)):
            return 1.0, 0.0
    return xlo, xhi


def _u_range(a, b, c, x: float) -> tuple[float, float]:
    rhs = c - a * x
    up, dn = b > EPS, b < -EPS
    u_hi = float(np.min(rhs[up] / b[up])) if up.any() else np.inf
    u_lo = float(np.max(rhs[dn] / b[dn])) if dn.any() else -np.inf
    return u_lo, u_hi


def _velocity_label(value) -> str:
    return value if isinstance(value, str) else f"{value!r}"


def _end_bound(jp: JointPath, s: float, limits: PathLimits) -> float:
    """Largest x = sd^2 the (tightened) velocity limits allow at ``s``."""
    dq = np.asarray(jp.evaluate(float(s))[1])
    return float(np.min((np.asarray(limits.qd_max) * (1.0 - MARGIN)) ** 2 / np.maximum(dq**2, 1e-300)))


def _backward(stages, delta, end_set, grid) -> list[tuple[float, float]]:
    """Controllable sets of x at every gridpoint, from the end set (exact stage projections)."""
    n = len(stages)
    sets = [(0.0, 0.0)] * (n + 1)
    sets[n] = end_set
    for i in range(n - 1, -1, -1):
        a, b, c = stages[i]
        lo_n, hi_n = sets[i + 1]
        two_d = 2.0 * delta[i]
        # lo_n <= x + 2 Delta u <= hi_n
        a2 = np.concatenate([a, [1.0, -1.0]])
        b2 = np.concatenate([b, [two_d, -two_d]])
        c2 = np.concatenate([c, [hi_n * (1 + 1e-12) + 1e-15, -lo_n * (1 - 1e-12)]])
        xlo, xhi = _x_interval(a2, b2, c2)
        xlo = max(xlo, 0.0)
        if xlo > xhi * (1 + 1e-9) + 1e-12:
            raise InfeasibleError(f"no feasible profile from s = {grid[i]:.6g}")
        sets[i] = (xlo, max(xhi, xlo))
    return sets


def _forward(stages, delta, sets, x0: float) -> list[float]:
    """The largest path acceleration on each interval that stays in the controllable sets."""
    xs = [x0]
    for i, (a, b, c) in enumerate(stages):
        two_d = 2.0 * delta[i]
        lo_n, hi_n = sets[i + 1]
        u_lo, u_hi = _u_range(a, b, c, xs[-1])
        u_hi = min(u_hi, (hi_n - xs[-1]) / two_d)
        u_lo = max(u_lo, (lo_n - xs[-1]) / two_d)
        u = u_hi if u_hi >= u_lo else u_lo
        xs.append(max(min(max(xs[-1] + two_d * u, lo_n), hi_n), 0.0))
    return xs


def solve(
    jp: JointPath,
    s_range: tuple[float, float],
    limits: PathLimits,
    start="zero",
    end="zero",
    intervals: int = 400,
    subdivisions: int = 10,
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
    intervals: int = 400,
    subdivisions: int = 10,
    junctions=None,
) -> list[OptimalProfile]:
    """Time-optimal profiles along consecutive segments planned together.

    At each junction the velocity is either carried through with the tool speed
    continuous (``"continuous"``: ``sd_b |p_b'| = sd_a |p_a'|``), which gives the
    largest feasible velocity through the connection, or brought to rest
    (``"rest"``, needed at a corner under acceleration or torque limits, where
    the joint velocities would jump).

    Parameters
    ----------
    pieces : list of (JointPath, (s0, s1))
        The segments in order.
    limits : PathLimits
        Limits, common to all pieces.
    start, end : "zero", "boundary" or float
        Path velocity at the first start and the last end.
    intervals, subdivisions : int
        Grid of each piece.
    junctions : list of {"continuous", "rest"}, optional
        One per connection; "continuous" by default.

    Returns
    -------
    list of OptimalProfile
        One per piece.
    """
    t0 = time.perf_counter()
    if intervals < 2 or subdivisions < 1:
        raise ProfileError(f"grid of {intervals} intervals x {subdivisions} subdivisions is too coarse")
    junctions = junctions or ["continuous"] * (len(pieces) - 1)
    built = []
    for jp, s_range in pieces:
        grid = np.linspace(s_range[0], s_range[1], intervals + 1)
        P, Q, R, LO, HI, _ = _stage_constraints(jp, grid, subdivisions, limits)
        stages = [_one_sided(P[i], Q[i], R[i], LO[i], HI[i]) for i in range(intervals)]
        built.append((jp, s_range, grid, stages, np.diff(grid)))
    # Tool-speed ratio at each junction: x_next_start = x_end * scale.
    scales = []
    for (jp_a, ra, *_), (jp_b, rb, *_) in zip(built[:-1], built[1:]):
        scales.append((jp_a.path.speed(ra[1]) / jp_b.path.speed(rb[0])) ** 2)
    jp_last, r_last = built[-1][0], built[-1][1]
    end_bound = _end_bound(jp_last, r_last[1], limits)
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
    all_sets: list = [None] * len(built)
    for k in range(len(built) - 1, -1, -1):
        jp, s_range, grid, stages, delta = built[k]
        if k < len(built) - 1:
            lo_b, hi_b = all_sets[k + 1][0]
            if junctions[k] == "rest":
                end_set = (0.0, 0.0)
            else:
                cap = _end_bound(jp, s_range[1], limits)
                end_set = (lo_b / scales[k], min(hi_b / scales[k], cap))
        try:
            all_sets[k] = _backward(stages, delta, end_set, grid)
        except InfeasibleError:
            raise InfeasibleError(
                f"end velocity {_velocity_label(end)} cannot be reached: no feasible profile on segment {k}"
            ) from None
    k0_lo, k0_hi = all_sets[0][0]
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
    profiles = []
    for k, (jp, s_range, grid, stages, delta) in enumerate(built):
        if k > 0:
            x0 = 0.0 if junctions[k - 1] == "rest" else profiles[-1].x[-1] * scales[k - 1]
            lo, hi = all_sets[k][0]
            x0 = min(max(x0, lo), hi)
        xs = _forward(stages, delta, all_sets[k], x0)
        profiles.append(OptimalProfile(tuple(float(v) for v in grid), tuple(xs), 0.0))
    elapsed = time.perf_counter() - t0
    return [OptimalProfile(p.grid, p.x, elapsed / len(profiles)) for p in profiles]


def constraint_ratios(jp: JointPath, profile: OptimalProfile, limits: PathLimits, s_values: Sequence[float]) -> dict:
    """Largest ratio of each limit family on given path coordinates (1 means at the limit).

    Evaluates the profile's actual joint velocities, accelerations and torques
    (friction included when the limits say so, with the actual velocity).
    """
    out = {"velocity": 0.0, "acceleration": 0.0, "torque": 0.0}
    for s in s_values:
        for name, value in per_joint_ratios(jp, profile, limits, s).items():
            family = name.split()[0]
            out[family] = max(out[family], float(value))
    return out


def binding_constraints(jp: JointPath, profile: OptimalProfile, limits: PathLimits, tight: float = 1e-2) -> list[dict]:
    """Runs of path where one limit is active: ``[{"constraint", "s_from", "s_to"}]``.

    On each interval the limit with the largest ratio over its sub-samples
    (where the planner imposes the limits) is active when within ``tight`` of
    1; consecutive intervals with the same active limit form a run (``none``
    where no limit is active).
    """
    runs: list[dict] = []
    grid = profile.grid
    for a, b in zip(grid[:-1], grid[1:]):
        best: dict[str, float] = {}
        for s in np.linspace(a, b, 11)[1:-1]:  # interior sub-samples: this interval's own (x, u)
            for key, value in per_joint_ratios(jp, profile, limits, float(s)).items():
                best[key] = max(best.get(key, 0.0), value)
        name, value = max(best.items(), key=lambda kv: kv[1])
        label = name if value >= 1.0 - tight else "none"
        if runs and runs[-1]["constraint"] == label:
            runs[-1]["s_to"] = b
        else:
            runs.append({"constraint": label, "s_from": a, "s_to": b})
    return runs


def per_joint_ratios(jp: JointPath, profile: OptimalProfile, limits: PathLimits, s: float) -> dict[str, float]:
    """Ratio of every limit (``velocity 1`` ... ``torque 3``) to its bound at one path coordinate."""
    pvec = jp.params.dynamic_vector()
    q, dq, ddq = jp.evaluate(float(s))
    h, dh = profile.evaluate(float(s))
    sdd = dh * h
    qd = np.asarray(dq) * h
    qdd = np.asarray(ddq) * h * h + np.asarray(dq) * sdd
    out = {f"velocity {j + 1}": abs(qd[j]) / limits.qd_max[j] for j in range(3)}
    if limits.qdd_max is not None:
        out |= {f"acceleration {j + 1}": abs(qdd[j]) / limits.qdd_max[j] for j in range(3)}
    if limits.tau_max is not None:
        tau = np.asarray(gen.mass_matrix(q, pvec)) @ qdd + np.asarray(gen.coriolis_matrix(q, tuple(qd), pvec)) @ qd
        tau = tau + np.asarray(gen.gravity(q, pvec))
        if limits.friction:
            tau = tau + np.asarray(jp.params.coulomb) * np.sign(np.asarray(dq)) * (h > 0) + np.asarray(jp.params.viscous) * qd
        out |= {f"torque {j + 1}": abs(tau[j]) / limits.tau_max[j] for j in range(3)}
    return out

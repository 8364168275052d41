"""Jerk- and torque-rate-limited time-optimal profiles: sequential linear programming.

Joint jerk and torque rate along ``q = Phi(s)`` are

    qddd    = Phi' sddd + 3 Phi'' sd sdd + Phi''' sd^3 = sd (Phi' a' + 3 Phi'' sdd + Phi''' x),
    tau_dot = alpha sddd + (alpha' + 2 beta) sd sdd + beta' sd^3 + gamma' sd + beta_v qdd

with ``x = sd^2``, ``a = sdd`` and ``a' = d sdd / ds = sddd / sd``: a factor ``sigma = sd = sqrt(x)``
times an expression affine in ``(x, a, a')``, plus (viscous friction) one linear in ``(x, a)``. The
constraint is not convex in ``(x, a)``. Following Debrouwere et al. (2013, "Time-optimal path
following for robots with convex-concave constraints using sequential convex programming", IEEE
TRO 29(6)), the problem is solved as a sequence of convex (here linear) programs, each a safe
restriction around the last solution:

* **Discretisation.** ``x`` and ``a`` at the gridpoints; on each interval
  ``a = a_i + (a_i+1 - a_i) psi(theta)`` with ``psi = theta + kappa theta (1 - theta)``, so ``x`` is
  piecewise cubic, C1, with ``x_i+1 - x_i = D (a_i + a_i+1) + kappa D (a_i+1 - a_i) / 3`` (the
  profile is an :class:`~irb140.planning.topp.optimal.OptimalProfile` with slopes ``w`` and
  curvatures ``v``). ``kappa`` is fixed per solve from the last solution (:func:`_shape`: the
  path jerk constant across an interval where sd varies as there; the first solve's from the
  jerk-free optimum); after it the intervals where the binding limit changes are split
  (:func:`_split_at_switches`) and the problem solved again. The grid is graded geometrically at
  a rest end (:func:`_graded_grid`). At a "zero" end the
  first (last) interval leaves (reaches) rest at zero path acceleration under a constant path
  jerk (``OptimalProfile.rest_ends``): sdd linear in s could never leave rest. Every limit is
  imposed at ``subdivisions + 1`` samples of every interval (both ends included, the jerk
  changing at a gridpoint), where each is linear in the variables, except for ``sigma``.
* **The restriction.** A limit without a term outside sigma (joint jerk; torque rate without
  viscous friction) reads ``|L . z + l0| <= R / sigma``, and ``R / sigma = R / sqrt(sigma^2)`` is
  convex in ``sigma^2`` (linear in the variables): its tangent at any ``t > 0`` lies below it, so
  the two rows ``+-(L . z + l0) + c sigma^2 <= b`` (``c = R / (2 t^1.5)``, ``b = 3 R / (2 sqrt t)``)
  imply the limit for every sigma (the convex-concave procedure; exact at ``sigma^2 = t``). The
  tangents start at the jerk-free optimum and move to each new iterate where their row is near its
  bound (:class:`_Tangents`; any tangent point is safe, so the others stay). With viscous friction
  the torque rate has a term ``k`` outside sigma; there a trust bound ``x <= X`` makes
  ``sqrt(X) l + k <= R`` and ``k <= R`` imply ``sigma l + k <= R``. ``X`` starts at the jerk-free
  optimum (no feasible profile is faster anywhere) and follows the last iterate,
  ``X = min(x_opt, (1 + delta) x_k)``, ``delta`` shrinking (:data:`TRUST_SHRINK`) when the period stops
  falling. Every iterate is truly feasible at the samples.
* **The objective.** The traversal time linearised at the last iterate; the shortest iterate is
  kept; the loop ends when the period falls by less than :data:`CONVERGED` (and, with trust-bound
  rows, ``delta`` is below :data:`TRUST_END`). The programs share one HiGHS model
  (:class:`~irb140.planning.topp.lp.WarmLP`), each re-solved from the last basis.
* **Between the samples.** A dense check (:data:`CHECK_POINTS` per interval, a parabola through
  each local maximum) of every limit; where one peaks above its bound, every limit is imposed at
  that point too (a cut) and the last program solved again (:data:`REFINEMENTS` times at most).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from irb140.errors import InfeasibleError, ProfileError
from irb140.model.dynamics import path_dynamics_rates
from irb140.path.joint_path import JointPath
from irb140.planning.topp.lp import WarmLP
from irb140.planning.topp.optimal import GAUSS_T, GAUSS_W, OptimalProfile, PathLimits
from irb140.planning.topp.optimal import solve as solve_second_order
from irb140.planning.topp.reachability import limit_families
from irb140.tolerances import JERK_MARGIN as MARGIN

__all__ = ["CHECK_POINTS", "CUT_BRACKET", "DEFAULT_INTERVALS", "DEFAULT_SUBDIVISIONS", "REFINEMENTS", "solve"]

_log = logging.getLogger(__name__)

#: Default grid of jerk-limited profiles: intervals, and samples per interval minus one.
DEFAULT_INTERVALS = 100
DEFAULT_SUBDIVISIONS = 2

#: Trust region of the programs after the first (whose bound is the jerk-free optimum):
#: ``X = min(x_opt, (1 + delta) x_k)``; ``delta`` starts at TRUST_START, stays while the period
#: falls by CONVERGED or more, shrinks by TRUST_SHRINK otherwise, down to TRUST_END.
TRUST_START = 1.0
TRUST_SHRINK = 0.2
TRUST_END = 1e-3
CONVERGED = 1e-4
MAX_PROGRAMS = 40

#: HiGHS's feasibility tolerances: the shortest graded interval (D / 2^GRADING) turns an equality's
#: residual into a path-acceleration error of residual / D, so they are tighter than its 1e-7.
LP_TOLERANCE = 1e-10

#: Re-solves with cuts where a limit peaks above its bound between samples, and the points per
#: interval of that check.
REFINEMENTS = 5
CHECK_POINTS = 16
#: A cut is imposed at a peak and this many check-point spacings on either side of it: the
#: re-solved profile peaks beside a single cut.
CUT_BRACKET = 0.5

#: Tangent rows (:class:`_Tangents`) move to a new iterate where within TANGENT_NEAR (relative)
#: of their bound there and where sigma^2 moved by more than TANGENT_MOVED (relative); sigma^2 at
#: or below TANGENT_FLOOR (relative) keeps its tangent.
TANGENT_NEAR = 0.2
TANGENT_MOVED = 1e-6
TANGENT_FLOOR = 1e-12


@dataclass(frozen=True)
class _Samples:
    """The variables' coefficients at every sample: ``value = coef . z`` over the columns ``cols``.

    ``z = (x_0 .. x_N, a_0 .. a_N)``; each sample touches at most three columns. ``xd``, ``sdd``:
    ``x`` and ``sdd`` there; ``e``, ``s``, ``x``: the jerk basis, ``sddd = sigma e``,
    ``sd sdd = sigma s``, ``sd^3 = sigma x`` with ``one`` the number with ``sd = sigma one``;
    ``sigma`` is ``sqrt(x)`` at the sample (``sqrt(|a|)`` of the end's variable on a rest interval).
    """

    cols: np.ndarray  # (n, 3) int
    xd: np.ndarray  # (n, 3)
    sdd: np.ndarray
    e: np.ndarray
    s: np.ndarray
    x: np.ndarray
    one: np.ndarray  # (n,)
    rest: np.ndarray  # (n,) bool: sigma = sqrt(a) of a rest interval
    interval: np.ndarray  # (n,) int
    theta: np.ndarray  # (n,) fraction of the interval
    where: np.ndarray  # (n,) path coordinate
    sq: np.ndarray  # (n, 3): sigma^2 = sq . z (x, or the end's sign * a on a rest interval)


def _samples(
    grid: np.ndarray, interval: np.ndarray, theta: np.ndarray, rest: tuple[bool, bool], kappa: np.ndarray | None = None
) -> _Samples:
    """The samples at ``theta`` (fraction of the interval, 0..1) of intervals ``interval``, sdd
    shaped by ``kappa`` (one per interval, :func:`_shape`; zero: linear in s)."""
    n = len(grid) - 1
    span = np.diff(grid)[interval]
    k = np.zeros(len(interval)) if kappa is None else np.asarray(kappa, dtype=float)[interval]
    psi = theta + k * theta * (1.0 - theta)  # sdd = a_i + (a_i+1 - a_i) psi(theta)
    dpsi = 1.0 + k * (1.0 - 2.0 * theta)
    big_p = 0.5 * theta**2 + k * (0.5 * theta**2 - theta**3 / 3.0)  # the integral of psi
    xa = lambda i: i  # noqa: E731  (column of x_i)
    aa = lambda i: n + 1 + i  # noqa: E731  (column of a_i)
    cols = np.column_stack([xa(interval), aa(interval), aa(interval + 1)])
    d = theta * span
    xd = np.column_stack([np.ones_like(d), 2.0 * span * (theta - big_p), 2.0 * span * big_p])
    sdd = np.column_stack([np.zeros_like(d), 1.0 - psi, psi])
    e = np.column_stack([np.zeros_like(d), -dpsi / span, dpsi / span])
    s, x, sq = sdd.copy(), xd.copy(), xd.copy()
    one = np.ones_like(d)
    is_rest = np.zeros(len(d), dtype=bool)
    for end in (0, 1):
        if not rest[end]:
            continue
        i = 0 if end == 0 else n - 1
        at = interval == i
        root6 = math.sqrt(6.0 * (grid[i + 1] - grid[i]))
        c15 = 1.5 * (grid[i + 1] - grid[i])
        th = theta[at] if end == 0 else 1.0 - theta[at]  # distance from the rest end / D
        col = aa(1) if end == 0 else aa(n - 1)  # a at the interval's other end (>= 0 first, <= 0 last)
        sign = 1.0 if end == 0 else -1.0  # the end's "a" magnitude is sign * a_col
        z3 = np.zeros((int(at.sum()), 3))
        cols[at] = col
        for arr, first in (
            (xd, c15 * th ** (4.0 / 3.0) * sign),
            (sdd, np.cbrt(th)),
            (sq, np.full(len(th), sign)),
            (e, np.full(len(th), sign / root6)),
            (s, math.sqrt(c15) * th),
            (x, c15**1.5 * th**2 * sign),
        ):
            block = z3.copy()
            block[:, 0] = first
            arr[at] = block
        one[at] = math.sqrt(c15) * th ** (2.0 / 3.0)
        is_rest[at] = True
    return _Samples(cols, xd, sdd, e, s, x, one, is_rest, interval, theta, grid[interval] + d, sq)


@dataclass(frozen=True)
class _Trust:
    """The trust bound of a program: ``X = min(x_opt, (1 + delta) x_k)`` at every sample, ``x_k``
    the iterate ``z`` (``X = x_opt``, the jerk-free optimum, when ``z`` is None)."""

    z: np.ndarray | None = None
    delta: float = 0.0


@dataclass
class _Tangents:
    """Sigma rows without a term outside sigma, ``|sigma (L . z + l0)| <= R``, as the convex-concave
    restriction ``+-(L . z + l0) + c sigma^2 <= b`` with ``c = R / (2 t^1.5)``, ``b = 3 R / (2 sqrt t)``:
    the tangent at ``sigma^2 = t`` of the convex ``R / sigma``, below it everywhere, so every row
    holds the true limit for every sigma^2 > 0 (exact at ``t``). Two rows (``up``, ``down``) each."""

    up: np.ndarray  # row indices
    down: np.ndarray
    l: np.ndarray  # (rows, 3) on cols
    l0: np.ndarray  # (rows,)
    r: np.ndarray
    cols: np.ndarray  # (rows, 3)
    sq: np.ndarray  # (rows, 3): sigma^2 on cols
    t: np.ndarray  # (rows,) the tangent points


@dataclass
class _Block:
    """One set of samples and where its rows sit in the program: fixed rows, trust rows (``x <= X``
    and the velocity limits' cap; the cap alone on the rest intervals), tangent rows (:class:`_Tangents`), and sigma rows with a
    term ``k`` outside sigma (coefficients ``sqrt(X) l + k`` change per program) with their
    companions ``|k . z| <= R``."""

    samples: _Samples
    keep: np.ndarray  # the samples with fixed and trust rows
    upper: np.ndarray  # the jerk-free optimum's x at every sample (the first trust bound)
    cap: np.ndarray  # the velocity limits' bound of x there
    trust: np.ndarray  # row indices
    tangents: _Tangents | None
    mixed: np.ndarray
    mixed_parts: tuple  # (l (rows, 3), l0, k (rows, 3), r, cols (rows, 3))
    mixed_sample: np.ndarray


def _new_points(sm: _Samples) -> np.ndarray:
    """The samples that are not the end of an interval whose successor's start is sampled too."""
    starts = set(sm.interval[sm.theta == 0.0].tolist())
    return ~((sm.theta == 1.0) & np.isin(sm.interval + 1, list(starts)))


class _Program:
    """The linear programs of one path, kept in one warm-started HiGHS model: the rows are built
    once per set of samples (a block); a program changes the trust rows' bounds, the tangent rows
    near their bounds, the trust-bound sigma rows' coefficients and bounds, the end columns and the
    objective. ``upper(s)`` is the jerk-free optimum's x (the first trust bound and tangent points)."""

    def __init__(
        self,
        jp: JointPath,
        grid: np.ndarray,
        m: int,
        limits: PathLimits,
        rest: tuple[bool, bool],
        upper,
        kappa: np.ndarray | None = None,
    ):
        n = len(grid) - 1
        self.jp, self.grid, self.n, self.rest, self.limits = jp, grid, n, rest, limits
        self.kappa = np.zeros(n) if kappa is None else np.asarray(kappa, dtype=float)
        self.upper = upper
        self.upper_grid = np.asarray(upper(grid), dtype=float)
        self.spans = np.diff(grid)
        self.nvar = 2 * (n + 1)
        lower = np.concatenate([np.zeros(n + 1), np.full(n + 1, -np.inf)])
        upper = np.full(self.nvar, np.inf)
        if rest[0]:
            upper[n + 1] = lower[n + 1] = 0.0
        if rest[1]:
            upper[2 * n + 1] = lower[2 * n + 1] = 0.0
        self.lp = WarmLP(lower, upper, LP_TOLERANCE)
        eq, eq_b = self._equalities()
        self.lp.add_rows(eq, eq_b, eq_b)
        self.blocks: list[_Block] = []
        self._period_nodes = None
        self.add_samples(np.repeat(np.arange(n), m + 1), np.tile(np.arange(m + 1) / m, n))

    def add_samples(self, interval: np.ndarray, theta: np.ndarray) -> None:
        """Impose every limit at more points (``theta`` of ``interval``): the refinement's cuts."""
        jp, grid, limits, lp = self.jp, self.grid, self.limits, self.lp
        sm = _samples(grid, interval, theta, self.rest, self.kappa)
        q, dq, ddq, dddq = jp.sample3(sm.where)
        shrink = 1.0 - MARGIN
        # Convex rows p x(s) + q sdd(s) + r <= lim, at the samples that are not a gridpoint already
        # sampled (x and sdd are continuous: the end of an interval is the next one's start); a
        # family and its negation (both signs of a limit) make one ranged row.
        keep = _new_points(sm)
        families = limit_families(jp, sm.where, q, dq, ddq, limits.second_order(), shrink)
        (p_v, _, _, lim_v), rest_families = families[0], families[1:]
        with np.errstate(divide="ignore"):
            cap = np.min(np.where(p_v > 0.0, lim_v[None, :] / p_v, np.inf), axis=1)  # velocity: x <= cap
        coef, lo, hi = [], [], []
        k = 0
        while k < len(rest_families):
            p, qq, r, lim = rest_families[k]
            coef.append(p[keep, :, None] * sm.xd[keep, None, :] + qq[keep, :, None] * sm.sdd[keep, None, :])
            hi.append(lim[None, :] - r[keep])
            pair = k + 1 < len(rest_families) and all(
                np.array_equal(-a, b) for a, b in zip((p, qq), rest_families[k + 1][:2])
            )
            if pair:
                r2, lim2 = rest_families[k + 1][2:]
                lo.append(r2[keep] - lim2[None, :])
                k += 2
            else:
                lo.append(np.full(hi[-1].shape, -np.inf))
                k += 1
        if coef:
            lp.add_rows(
                self._matrix(sm.cols[keep], np.concatenate(coef, axis=1)),
                np.concatenate(lo, axis=1).ravel(),
                np.concatenate(hi, axis=1).ravel(),
            )
        # Trust rows x <= min(X, cap) (only the velocity cap at the rest samples, whose x follows
        # the end's a).
        count = int(keep.sum())
        trust = lp.add_rows(
            sparse.csr_matrix(
                (sm.xd[keep].ravel(), (np.repeat(np.arange(count), 3), sm.cols[keep].ravel())), shape=(count, self.nvar)
            ),
            np.full(count, -np.inf),
            np.full(count, np.inf),
        )
        # Sigma rows: sigma (l . z + l0) + k . z <= R in magnitude, per joint.
        sig_l, sig_l0, sig_k, sig_r = [], [], [], []
        if limits.qddd_max is not None:
            j_max = np.asarray(limits.qddd_max, dtype=float) * shrink
            lin3 = (
                dq[:, :, None] * sm.e[:, None, :]
                + 3.0 * ddq[:, :, None] * sm.s[:, None, :]
                + dddq[:, :, None] * sm.x[:, None, :]
            )
            sig_l.append(lin3)
            sig_l0.append(np.zeros(dq.shape))
            sig_k.append(np.zeros_like(lin3))
            sig_r.append(np.broadcast_to(j_max, dq.shape))
        if limits.taud_max is not None:
            r_max = np.asarray(limits.taud_max, dtype=float) * shrink
            (alpha, dalpha), (beta, dbeta), (_, dgamma) = path_dynamics_rates(jp.params, q, dq, ddq, dddq)
            lin3 = (
                alpha[:, :, None] * sm.e[:, None, :]
                + (dalpha + 2.0 * beta)[:, :, None] * sm.s[:, None, :]
                + dbeta[:, :, None] * sm.x[:, None, :]
            )
            sig_l.append(lin3)
            sig_l0.append(dgamma * sm.one[:, None])
            if limits.friction:  # d/dt (beta_v qd) = beta_v qdd = beta_v (Phi' sdd + Phi'' x)
                bv = np.asarray(jp.params.viscous)[None, :]
                sig_k.append((bv * dq)[:, :, None] * sm.sdd[:, None, :] + (bv * ddq)[:, :, None] * sm.xd[:, None, :])
            else:
                sig_k.append(np.zeros_like(lin3))
            sig_r.append(np.broadcast_to(r_max, dq.shape))
        empty = np.zeros(0, dtype=np.int32)
        mixed, mixed_parts, mixed_sample, tangents = empty, (), empty, None
        upper = np.asarray(self.upper(sm.where), dtype=float)
        if sig_l:
            l, l0, k, r = (np.concatenate(part, axis=1) for part in (sig_l, sig_l0, sig_k, sig_r))
            sample = np.broadcast_to(np.arange(len(sm.where))[:, None], l0.shape)
            cols = np.broadcast_to(sm.cols[:, None, :], l.shape)
            used = np.any(k != 0.0, axis=2)
            plain = ~used
            if plain.any():
                at = sample[plain]
                top = upper.copy()  # sigma^2 of the jerk-free optimum: the first tangent points
                for i, value in self._rest_top(_Trust()):
                    top[sm.interval == i] = value**2
                t = np.maximum(top[at], TANGENT_FLOOR * max(float(np.max(upper)), 1.0))
                tangents = _Tangents(empty, empty, l[plain], l0[plain], r[plain], cols[plain], sm.sq[at], t)
                lo = np.full(len(t), -np.inf)
                up_m, down_m, b_up, b_down = self._tangent_rows(tangents, np.arange(len(t)))
                tangents.up = lp.add_rows(up_m, lo, b_up)
                tangents.down = lp.add_rows(down_m, lo, b_down)
            if used.any():
                kk, rr = k[used], r[used]
                mixed = lp.add_rows(
                    self._rows(l[used] + kk, cols[used]), np.full(len(rr), -np.inf), np.full(len(rr), np.inf)
                )
                lp.add_rows(self._rows(kk, cols[used]), -rr, rr)  # the companions k . z <= R
                mixed_parts, mixed_sample = (l[used], l0[used], kk, rr, cols[used]), sample[used]
        self.blocks.append(_Block(sm, keep, upper, cap[keep], trust, tangents, mixed, mixed_parts, mixed_sample))

    def _tangent_rows(self, tg: _Tangents, rows: np.ndarray):
        """The up and down rows (matrices over all columns) and right-hand sides of tangents ``rows``."""
        t, r = tg.t[rows], tg.r[rows]
        c = 0.5 * r / t**1.5
        b = 1.5 * r / np.sqrt(t)
        cx = c[:, None] * tg.sq[rows]
        return (
            self._rows(tg.l[rows] + cx, tg.cols[rows]),
            self._rows(cx - tg.l[rows], tg.cols[rows]),
            b - tg.l0[rows],
            b + tg.l0[rows],
        )

    def _move_tangents(self, tg: _Tangents, z: np.ndarray) -> None:
        """Place the tangents at iterate ``z`` where their row is within TANGENT_NEAR of its bound
        there and sigma^2 moved (the others hold as they are: any tangent point is safe)."""
        s2 = np.sum(tg.sq * z[tg.cols], axis=1)
        ok = s2 > TANGENT_FLOOR * max(float(np.max(tg.t)), 1.0)
        lz = np.sum(tg.l * z[tg.cols], axis=1) + tg.l0
        c, b = 0.5 * tg.r / tg.t**1.5, 1.5 * tg.r / np.sqrt(tg.t)
        near = np.abs(lz) + c * s2 >= (1.0 - TANGENT_NEAR) * b
        move = ok & near & (np.abs(s2 - tg.t) > TANGENT_MOVED * tg.t)
        rows = np.flatnonzero(move)
        if not len(rows):
            return
        tg.t[rows] = s2[rows]
        up_m, down_m, b_up, b_down = self._tangent_rows(tg, rows)
        for index, m, b in ((tg.up[rows], up_m, b_up), (tg.down[rows], down_m, b_down)):
            m = m.tocsr()
            m.sort_indices()
            self.lp.coefficients(index[np.repeat(np.arange(len(rows)), np.diff(m.indptr))], m.indices, m.data)
            self.lp.row_bounds(index, np.full(len(rows), -np.inf), b)

    @property
    def has_mixed(self) -> bool:
        """Whether some sigma rows rely on the trust bound (a term outside sigma: viscous friction's rate)."""
        return any(len(b.mixed) for b in self.blocks)

    def _equalities(self):
        """``x_i+1 - x_i - D (a_i + a_i+1) - kappa_i D (a_i+1 - a_i) / 3 = 0`` on the shaped
        intervals (the integral of sdd, :func:`_shape`); the rest intervals tie the
        end's ``a`` to ``x``: ``a_1 = 2 x_1 / (3 D)`` (``a_N-1 = -2 x_N-1 / (3 D)``)."""
        n = self.n
        rows, cols, vals, count = [], [], [], 0
        for i in range(n):
            span = float(self.spans[i])
            if (i == 0 and self.rest[0]) or (i == n - 1 and self.rest[1]):
                k, sign = (1, 1.0) if i == 0 else (n - 1, -1.0)
                rows += [count, count]
                cols += [n + 1 + k, k]
                vals += [1.0, -sign * 2.0 / (3.0 * span)]
            else:
                k3 = float(self.kappa[i]) / 3.0
                rows += [count] * 4
                cols += [i + 1, i, n + 1 + i, n + 2 + i]
                vals += [1.0, -1.0, -span * (1.0 - k3), -span * (1.0 + k3)]
            count += 1
        return sparse.csr_matrix((vals, (rows, cols)), shape=(count, self.nvar)), np.zeros(count)

    def _matrix(self, cols: np.ndarray, coef: np.ndarray) -> sparse.csr_matrix:
        """Rows (samples, joints, 3) over the samples' columns (samples, 3) as a sparse matrix."""
        return self._rows(coef.reshape(-1, 3), np.broadcast_to(cols[:, None, :], coef.shape).reshape(-1, 3))

    def _rows(self, coef: np.ndarray, cols: np.ndarray) -> sparse.csr_matrix:
        """Rows (rows, 3) of coefficients on columns (rows, 3) as a sparse matrix (repeated columns summed)."""
        rows = np.repeat(np.arange(len(coef)), 3)
        return sparse.csr_matrix((coef.ravel(), (rows, cols.ravel())), shape=(len(coef), self.nvar))

    def _rest_top(self, trust: _Trust) -> list[tuple[int, float]]:
        """On each rest interval, ``sqrt`` of the trust bound of the end's ``a`` (which is
        ``2 x / (3 D)`` at the interval's other gridpoint): ``(interval, value)``."""
        out = []
        for end in (0, 1):
            if self.rest[end]:
                i, gp = (0, 1) if end == 0 else (self.n - 1, self.n - 1)
                top = float(self.upper_grid[gp])
                if trust.z is not None:
                    top = min(top, (1.0 + trust.delta) * max(float(trust.z[gp]), 0.0))
                out.append((i, math.sqrt(max(2.0 * top / (3.0 * self.spans[i]), 0.0))))
        return out

    def solve(self, trust: _Trust, weights: np.ndarray, ends: tuple[float, float]):
        """One linear program under the trust bound ``x <= X`` at the samples, maximising ``weights . x``.

        Returns z or None when infeasible.
        """
        lp = self.lp
        rest_top = self._rest_top(trust)
        for b in self.blocks:
            sm = b.samples
            x_top = b.upper
            if trust.z is not None:  # x of the last iterate at the samples, through their linear map
                last = np.maximum(np.sum(sm.xd * trust.z[sm.cols], axis=1), 0.0)
                x_top = np.minimum(x_top, (1.0 + trust.delta) * last)
            top = np.where(sm.rest[b.keep], np.inf, x_top[b.keep])
            lp.row_bounds(b.trust, np.full(len(b.trust), -np.inf), np.minimum(top, b.cap))
            if b.tangents is not None and trust.z is not None:
                self._move_tangents(b.tangents, trust.z)
            if not len(b.mixed):
                continue
            sig = np.sqrt(np.maximum(x_top, 0.0))
            for i, value in rest_top:
                sig[sm.interval == i] = value
            if len(b.mixed):
                l, l0, k, r, cols = b.mixed_parts
                sg = sig[b.mixed_sample]
                m = self._rows(sg[:, None] * l + k, cols)  # repeated columns (rest samples) summed
                lp.coefficients(b.mixed[np.repeat(np.arange(len(b.mixed)), np.diff(m.indptr))], m.indices, m.data)
                lp.row_bounds(b.mixed, -r - sg * l0, r - sg * l0)
        n = self.n
        lp.col_bounds(np.array([0, n]), np.array(ends, dtype=float), np.array(ends, dtype=float))
        c = np.zeros(self.nvar)
        c[: n + 1] = -weights
        return lp.solve(c)

    def period(self, z: np.ndarray) -> float:
        """The traversal time of iterate ``z`` (s): :meth:`OptimalProfile.period`'s Gauss rule and
        closed-form rest intervals, with x at the nodes through their linear map (no profile built)."""
        if self._period_nodes is None:
            n = self.n
            inner = np.array([i for i in range(n) if not ((i == 0 and self.rest[0]) or (i == n - 1 and self.rest[1]))])
            theta = np.concatenate([0.5 * GAUSS_T**2, 1.0 - 0.5 * GAUSS_T**2])
            sm = _samples(self.grid, np.repeat(inner, len(theta)), np.tile(theta, len(inner)), self.rest, self.kappa)
            weight = np.tile(np.concatenate([GAUSS_W * GAUSS_T, GAUSS_W * GAUSS_T]), len(inner))
            weight = weight * np.repeat(self.spans[inner], len(theta))  # 2 (D / 2) W t per node
            self._period_nodes = (sm, weight)
        sm, weight = self._period_nodes
        x = np.maximum(np.sum(sm.xd * z[sm.cols], axis=1), 0.0)
        with np.errstate(divide="ignore"):
            total = float(np.sum(weight / np.sqrt(x)))
        for end in (0, 1):  # x = top (d / D)^(4/3) on a rest interval: 3 D / sqrt(top)
            if self.rest[end]:
                i, gp = (0, 1) if end == 0 else (self.n - 1, self.n - 1)
                top = max(float(z[gp]), 0.0)
                total += 3.0 * self.spans[i] / math.sqrt(top) if top > 0.0 else math.inf
        return total if math.isfinite(total) else math.inf

    def profile(self, z: np.ndarray, limits: PathLimits, elapsed: float = 0.0) -> OptimalProfile:
        n = self.n
        x = np.maximum(z[: n + 1], 0.0)
        a = z[n + 1 :]
        if self.rest[0]:
            x[0] = 0.0
        if self.rest[1]:
            x[-1] = 0.0
        span = np.diff(self.grid)
        w = np.diff(a) / span
        v = -self.kappa * np.diff(a) / span**2  # sdd = u + w t + v (t^2 - D^2 / 12), t from the middle
        for i, end in ((0, 0), (n - 1, 1)):
            if self.rest[end]:
                v[i] = 0.0
        return OptimalProfile(
            tuple(self.grid.tolist()),
            tuple(x.tolist()),
            elapsed,
            limits,
            tuple(w.tolist()),
            rest_ends=self.rest,
            v=tuple(v.tolist()),
        )


#: At a rest end the grid is graded geometrically, from GRADING_SMALLEST of an interval D, each
#: interval ``1 + GRADING_SCALE / sqrt(N)`` times the last (1.25 at the default 100 intervals)
#: until it reaches D: from rest sd grows as s^(2/3) under a jerk limit, and a shaped interval
#: (:func:`_shape`) follows it the better the closer its ends' sd are. On the jerk-limited arc the
#: period's excess over the closed form halves from N = 100 to 400 (1.6e-4, 0.8e-4).
GRADING_SMALLEST = 2.0**-12
GRADING_SCALE = 2.5


def _graded_grid(s_range, intervals: int, rest: tuple[bool, bool]) -> np.ndarray:
    """``intervals`` equal intervals, graded geometrically at a rest end: gridpoints at distances
    ``D GRADING_SMALLEST r^k`` from it (``r = 1 + GRADING_SCALE / sqrt(intervals)``) until their
    spacing reaches ``D``, then the equal intervals."""
    grid = np.linspace(s_range[0], s_range[1], intervals + 1)
    span = grid[1] - grid[0]
    ratio = 1.0 + GRADING_SCALE / math.sqrt(intervals)
    reach = span / (1.0 - 1.0 / ratio)  # the distance where the spacing reaches D
    count = int(math.ceil(math.log(reach / (span * GRADING_SMALLEST)) / math.log(ratio)))
    pieces = span * GRADING_SMALLEST * ratio ** np.arange(count)  # distances from the end
    pieces = pieces[pieces < 0.5 * (s_range[1] - s_range[0])]
    keep = np.ones(len(grid), dtype=bool)
    parts = []
    if rest[0]:
        parts.append(grid[0] + pieces)
        keep &= grid - grid[0] >= reach - 0.5 * span
    if rest[1]:
        parts.append(grid[-1] - pieces)
        keep &= grid[-1] - grid >= reach - 0.5 * span
    keep[[0, -1]] = True
    return np.unique(np.concatenate([grid[keep], *parts]))


def _time_weights(grid: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Minus the gradient of ``sum 2 D / (sd_i + sd_i+1)`` in x: the linearised traversal time."""
    span = np.diff(grid)
    root = np.sqrt(np.maximum(x, 1e-9 * max(float(np.max(x)), 1e-12)))
    pair = (root[:-1] + root[1:]) ** 2
    g = np.zeros(len(x))
    g[:-1] += span / (pair * root[:-1])
    g[1:] += span / (pair * root[1:])
    return g / np.max(g)


def _end_value(value, x_opt_end: float) -> tuple[float, bool]:
    """``x`` at an end and whether it is a rest end."""
    if value == "zero":
        return 0.0, True
    if value == "boundary":
        return x_opt_end, False
    return float(value) ** 2, False


def solve(
    jp: JointPath,
    s_range: tuple[float, float],
    limits: PathLimits,
    start="zero",
    end="zero",
    intervals: int = DEFAULT_INTERVALS,
    subdivisions: int = DEFAULT_SUBDIVISIONS,
) -> OptimalProfile:
    """Time-optimal profile under jerk and torque-rate limits (and every other limit), by SLP.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    s_range : pair of float
        Path coordinates of the motion.
    limits : PathLimits
        The limits, with ``qddd_max`` (rad/s^3) and/or ``taud_max`` (N m/s).
    start, end : "zero", "boundary" or float
        Path velocity at the ends (path units/s). "zero": at rest with zero path acceleration;
        "boundary": the largest feasible under the jerk limits (at most the jerk-free optimum's).
    intervals : int
        Grid intervals N.
    subdivisions : int
        Sub-intervals per interval where the limits are imposed.

    Returns
    -------
    OptimalProfile
        ``sdd`` continuous and linear in s on each interval, rest intervals at "zero" ends.

    Raises
    ------
    InfeasibleError
        When the end velocities cannot be met, with the largest feasible value.
    """
    t0 = time.perf_counter()
    if intervals < 4 or subdivisions < 1:
        raise ProfileError(f"grid of {intervals} intervals x {subdivisions} subdivisions is too coarse")
    base = solve_second_order(jp, s_range, limits.second_order(), start, end)
    x0, rest0 = _end_value(start, base.x[0])
    x1, rest1 = _end_value(end, base.x[-1])
    grid = _graded_grid(s_range, intervals, (rest0, rest1))

    def upper(s):  # no feasible profile is faster than the jerk-free optimum, anywhere
        return np.asarray(base(s), dtype=float) ** 2 * (1.0 + 1e-6)

    kappa, rounds, asked = _shape(base, grid, (rest0, rest1)), [], (x0, x1)
    for round_ in range(SHAPE_ROUNDS + 1):
        program = _Program(jp, grid, subdivisions, limits, (rest0, rest1), upper, kappa)
        if "boundary" in (start, end):  # the largest feasible end velocity of this discretisation
            x0, x1 = _boundary_ends(program, grid, asked, start, end, base)
        best, best_t, trust = _sequence(program, grid, base, (x0, x1))
        if best is None:
            if rounds:
                break  # a shape that admits no profile (not expected from a feasible one): keep the last
            raise _infeasible(program, grid, x0, x1)
        # "boundary" ends: the largest end velocity first, then the shortest period.
        reach = (x0 if start == "boundary" else 0.0) + (x1 if end == "boundary" else 0.0)
        rounds.append((-reach, best_t, program, best, trust, (x0, x1), grid))
        _log.debug("jerk round %d on %d intervals: %.7f s", round_, len(grid) - 1, best_t)
        last = program.profile(best, limits)
        if round_ == SPLIT_ROUND:
            grid = _split_at_switches(jp, last, limits, grid, (rest0, rest1))
        kappa = _shape(last, grid, (rest0, rest1))
    _, _, program, best, trust, ends, grid = min(rounds, key=lambda r: r[:2])
    best = _refine(jp, program, best, trust, grid, limits, ends)
    return program.profile(best, limits, time.perf_counter() - t0)


#: Solves after the first, each with every interval's sdd shaped by the last solution
#: (:func:`_shape`; the first is shaped by the jerk-free optimum); after round
#: :data:`SPLIT_ROUND` the intervals where the binding limit changes are split
#: (:func:`_split_at_switches`). On the jerk-limited arc (100 intervals) the shape takes the
#: period from 3.7e-3 above its closed form to 3.8e-4, the split to 1.6e-4; more rounds gain
#: under 1e-7.
SHAPE_ROUNDS = 1
SPLIT_ROUND = 0


def _shape(profile: OptimalProfile, grid: np.ndarray, rest: tuple[bool, bool]) -> np.ndarray:
    """Each interval's shape ``kappa`` for ``sdd = a_i + (a_i+1 - a_i) psi``, ``psi(theta) = theta
    + kappa theta (1 - theta)``: ``psi'`` falls from ``1 + kappa`` to ``1 - kappa`` across the
    interval, in the ratio ``sd_i / sd_i+1`` of ``profile``, so that the path jerk ``sd dsdd/ds``
    is constant across it where sd varies as there. With sdd linear in s (kappa = 0) a jerk limit
    binds only where sd is largest, at one end: from rest, where sd grows as s^(2/3), a uniform
    grid gives away a share of the jerk that grows as the intervals shrink against the distance
    from rest, and the period rose with N."""
    root = np.asarray(profile(grid), dtype=float)
    total = root[:-1] + root[1:]
    with np.errstate(invalid="ignore", divide="ignore"):
        kappa = np.where(total > 0.0, (root[1:] - root[:-1]) / total, 0.0)
    if rest[0]:
        kappa[0] = 0.0
    if rest[1]:
        kappa[-1] = 0.0
    return np.clip(kappa, -SHAPE_MAX, SHAPE_MAX)


#: Points per interval where :func:`_split_at_switches` reads which limit binds, the ratio from
#: which one does, and the pieces a switching interval is cut into.
SWITCH_POINTS = 8
SWITCH_TIGHT = 0.995
SWITCH_PIECES = 4


def _split_at_switches(
    jp: JointPath, profile: OptimalProfile, limits: PathLimits, grid: np.ndarray, rest: tuple[bool, bool]
) -> np.ndarray:
    """``grid`` with the intervals where the binding limit family changes (velocity, acceleration,
    torque, tool, jerk, torque rate; through a stretch where none binds, or directly) cut into
    :data:`SWITCH_PIECES`, and their neighbours too. A corner of sdd (jerk giving way to the
    acceleration limit) inside an interval leaves a stretch below every limit, and the speed lost
    there is lost for the whole phase that follows."""
    from irb140.planning.topp.limit_ratios import ratio_table

    n = len(grid) - 1
    points = np.linspace(grid[:-1], grid[1:], SWITCH_POINTS + 1)[:-1].T.ravel()
    names, table = ratio_table(jp, profile, limits, points)
    families = sorted({name.rstrip(" 0123456789") for name in names})
    ratio = np.zeros((len(families), len(points)))
    for name, row in zip(names, table):
        k = families.index(name.rstrip(" 0123456789"))
        ratio[k] = np.maximum(ratio[k], row)
    label = np.where(ratio.max(axis=0) >= SWITCH_TIGHT, ratio.argmax(axis=0), -1)
    marked = np.zeros(n, dtype=bool)
    bound = np.flatnonzero(label >= 0)
    for a, b in zip(bound[:-1], bound[1:]):
        if label[a] != label[b]:  # a switch between samples a and b (through none where b > a + 1)
            lo, hi = a // SWITCH_POINTS, b // SWITCH_POINTS
            marked[max(lo - 1, 0) : min(hi + 2, n)] = True
    if rest[0]:
        marked[0] = False
    if rest[1]:
        marked[-1] = False
    if not marked.any():
        return grid
    cuts = [np.linspace(grid[i], grid[i + 1], SWITCH_PIECES + 1)[1:-1] for i in np.flatnonzero(marked)]
    return np.unique(np.concatenate([grid, *cuts]))


#: The largest |kappa|: psi stays increasing (psi' >= 1 - SHAPE_MAX > 0).
SHAPE_MAX = 0.9


def _boundary_ends(program, grid, ends, start, end, base):
    """ "boundary" ends: the largest feasible end velocity (the jerk-free one may not be, under jerk limits)."""
    x0, x1 = ends
    weights = _time_weights(grid, np.asarray(base(grid)) ** 2)
    if program.solve(_Trust(), weights, (x0, x1)) is not None:
        return x0, x1
    return (
        _largest(program, grid, 0, (x0, x1)) if start == "boundary" else x0,
        _largest(program, grid, 1, (x0, x1)) if end == "boundary" else x1,
    )


def _sequence(program: _Program, grid: np.ndarray, base, ends):
    """The sequence of linear programs from the jerk-free optimum: the shortest iterate, its
    period and trust region; ``(None, inf, None)`` when the first program is infeasible."""
    first = _Trust()
    z = program.solve(first, _time_weights(grid, np.asarray(base(grid)) ** 2), ends)
    if z is None:
        return None, math.inf, None
    best, best_t, trust = z, program.period(z), first
    delta, programs = TRUST_START, 1
    while delta >= TRUST_END and programs < MAX_PROGRAMS:
        around = _Trust(best, delta)
        trial = program.solve(around, _time_weights(grid, best[: len(grid)]), ends)
        programs += 1
        period = math.inf if trial is None else program.period(trial)
        if period < best_t:
            gain = (best_t - period) / best_t
            best, best_t, trust = trial, period, around
            if gain >= CONVERGED:
                continue  # the same trust region while the period keeps falling
            if not program.has_mixed:
                break  # the tangent rows are exact at the iterate: converged
        delta *= TRUST_SHRINK
    return best, best_t, trust


def _refine(jp, program: _Program, z, trust: _Trust, grid, limits, ends):
    """Impose every limit also where one peaks above its bound between the samples, and re-solve."""
    from irb140.planning.topp.limit_ratios import joint_ratios

    n = len(grid) - 1
    theta = np.append(np.arange(CHECK_POINTS) / CHECK_POINTS, 1.0 - 1e-12)  # each interval's own formula
    s = (grid[:-1, None] + np.diff(grid)[:, None] * theta[None, :]).ravel()
    derivatives = jp.sample3(s)
    for attempt in range(REFINEMENTS + 1):
        values = joint_ratios(jp, program.profile(z, limits), limits, s, derivatives)
        peaks = {k: _peaks(v.reshape(n, -1)) for k, v in values.items()}
        worst = max(float(np.max(v[0])) for v in peaks.values())
        if worst <= 1.0 - 0.1 * MARGIN:  # what remains between the check points is far smaller
            return z
        if attempt == REFINEMENTS:
            break
        # Cut: impose every limit also where one peaks above its bound.
        where = [(np.nonzero(v > 1.0 - 0.5 * MARGIN)[0], at) for v, at in peaks.values()]
        cut_i = np.concatenate([i for i, _ in where])
        cut_t = np.concatenate([at[i] for i, at in where])
        h = CUT_BRACKET / CHECK_POINTS
        cut_i = np.concatenate([cut_i, cut_i, cut_i])
        cut_t = np.clip(np.concatenate([cut_t, cut_t - h, cut_t + h]), 0.0, 1.0)
        program.add_samples(cut_i, cut_t)
        trial = program.solve(trust, _time_weights(grid, z[: n + 1]), ends)
        if trial is None:
            break
        z = trial
    if worst <= 1.0:  # inside every bound, only not yet by the planning margin's tenth
        _log.debug(
            "jerk-limited profile: a limit within %.2g of its bound after %d refinements", 1.0 - worst, REFINEMENTS
        )
        return z
    _log.warning(
        "jerk-limited profile: a limit still exceeds its bound by %.2g between samples after %d "
        "refinements (plan on more intervals)",
        worst - 1.0,
        REFINEMENTS,
    )
    return z


def _peaks(v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per interval (rows of ``v``, values at ``theta = k / (columns - 1)``... the check's points):
    the largest value, or the vertex of the parabola through a local maximum and its two
    neighbours where larger, and where it lies (fraction of the interval)."""
    cols = v.shape[1]
    theta = np.append(np.arange(cols - 1) / (cols - 1), 1.0)
    k = np.argmax(v, axis=1)
    best = v[np.arange(len(v)), k]
    at = theta[k]
    inner = (k > 0) & (k < cols - 1)
    r = np.arange(len(v))[inner]
    left, mid, right = v[r, k[inner] - 1], best[inner], v[r, k[inner] + 1]
    curve = 2.0 * mid - left - right
    ok = (curve > 0.0) & (curve <= 1e-3 * np.abs(mid))  # a smooth local maximum, not a kink
    step = np.where(ok, (right - left) / (2.0 * np.where(ok, curve, 1.0)), 0.0)  # in points, within +-1/2
    best[inner] = np.where(ok, mid + (right - left) * step / 4.0, mid)
    at[inner] = theta[k[inner]] + step / (cols - 1)
    return best, np.clip(at, 0.0, 1.0)


def _largest(program: _Program, grid: np.ndarray, which: int, ends: tuple[float, float]) -> float:
    """The largest feasible x at end ``which`` (0 start, 1 end), the other end as given, by bisection
    on the programs (below ``ends[which]``; 0 when even that is infeasible)."""

    def feasible(value):
        trial = (value, ends[1]) if which == 0 else (ends[0], value)
        return program.solve(_Trust(), np.ones(len(grid)), trial) is not None

    lo, hi = 0.0, ends[which]
    if not feasible(lo):
        return 0.0
    for _ in range(BISECTIONS):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if feasible(mid) else (lo, mid)
    return lo


#: Bisection steps on an end's x when the requested one is infeasible (1e-9 of it).
BISECTIONS = 30


def _infeasible(program, grid, x0, x1) -> InfeasibleError:
    """The largest feasible value of the fixed (nonzero) end velocity."""
    for which, value, label in ((0, x0, "start"), (1, x1, "end")):
        if value <= 0.0:
            continue
        other = (0.0, x1) if which == 0 else (x0, 0.0)
        if program.solve(_Trust(), np.ones(len(grid)), other) is None:
            continue  # the other end is the trouble
        top = _largest(program, grid, which, (x0, x1))
        return InfeasibleError(
            f"{label} velocity {math.sqrt(value):.6g} is infeasible under the jerk and torque-rate limits: "
            f"the largest feasible is {math.sqrt(top):.6g}"
        )
    return InfeasibleError(
        "the limits cannot be met along this path (even at rest: the static torques or their rates exceed them)"
    )

"""The linear programs of the jerk-limited planner (:mod:`irb140.planning.topp.jerk`).

One path's programs share one warm-started HiGHS model (:class:`Program`): every limit imposed
at the samples of every interval (:func:`samples`: the variables' coefficients there, sdd shaped
per interval), the jerk and torque-rate limits as convex-concave tangent rows
(:class:`Tangents`) or under a trust bound (:class:`Trust`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import sparse

from irb140.model.dynamics import path_dynamics_rates
from irb140.path.joint_path import JointPath
from irb140.planning.topp.lp import WarmLP
from irb140.planning.topp.profile import GAUSS_T, GAUSS_W, OptimalProfile, PathLimits
from irb140.planning.topp.reachability import limit_families
from irb140.tolerances import JERK_MARGIN as MARGIN

#: HiGHS's feasibility tolerances: the shortest graded interval (D / 2^GRADING) turns an equality's
#: residual into a path-acceleration error of residual / D, so they are tighter than its 1e-7.
LP_TOLERANCE = 1e-10

#: Tangent rows (:class:`Tangents`) move to a new iterate where within TANGENT_NEAR (relative)
#: of their bound there and where sigma^2 moved by more than TANGENT_MOVED (relative); sigma^2 at
#: or below TANGENT_FLOOR (relative) keeps its tangent.
TANGENT_NEAR = 0.2
TANGENT_MOVED = 1e-6
TANGENT_FLOOR = 1e-12


@dataclass(frozen=True)
class Samples:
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


def samples(
    grid: np.ndarray, interval: np.ndarray, theta: np.ndarray, rest: tuple[bool, bool], kappa: np.ndarray | None = None
) -> Samples:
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
    return Samples(cols, xd, sdd, e, s, x, one, is_rest, interval, theta, grid[interval] + d, sq)


@dataclass(frozen=True)
class Trust:
    """The trust bound of a program: ``X = min(x_opt, (1 + delta) x_k)`` at every sample, ``x_k``
    the iterate ``z`` (``X = x_opt``, the jerk-free optimum, when ``z`` is None)."""

    z: np.ndarray | None = None
    delta: float = 0.0


@dataclass
class Tangents:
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
class Block:
    """One set of samples and where its rows sit in the program: fixed rows, trust rows (``x <= X``
    and the velocity limits' cap; the cap alone on the rest intervals), tangent rows (:class:`Tangents`), and sigma rows with a
    term ``k`` outside sigma (coefficients ``sqrt(X) l + k`` change per program) with their
    companions ``|k . z| <= R``."""

    samples: Samples
    keep: np.ndarray  # the samples with fixed and trust rows
    upper: np.ndarray  # the jerk-free optimum's x at every sample (the first trust bound)
    cap: np.ndarray  # the velocity limits' bound of x there
    trust: np.ndarray  # row indices
    tangents: Tangents | None
    mixed: np.ndarray
    mixed_parts: tuple  # (l (rows, 3), l0, k (rows, 3), r, cols (rows, 3))
    mixed_sample: np.ndarray


def new_points(sm: Samples) -> np.ndarray:
    """The samples that are not the end of an interval whose successor's start is sampled too."""
    starts = set(sm.interval[sm.theta == 0.0].tolist())
    return ~((sm.theta == 1.0) & np.isin(sm.interval + 1, list(starts)))


class Program:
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
        self.blocks: list[Block] = []
        self._period_nodes = None
        self.add_samples(np.repeat(np.arange(n), m + 1), np.tile(np.arange(m + 1) / m, n))

    def add_samples(self, interval: np.ndarray, theta: np.ndarray) -> None:
        """Impose every limit at more points (``theta`` of ``interval``): the refinement's cuts."""
        jp, grid, limits, lp = self.jp, self.grid, self.limits, self.lp
        sm = samples(grid, interval, theta, self.rest, self.kappa)
        q, dq, ddq, dddq = jp.sample3(sm.where)
        shrink = 1.0 - MARGIN
        # Convex rows p x(s) + q sdd(s) + r <= lim, at the samples that are not a gridpoint already
        # sampled (x and sdd are continuous: the end of an interval is the next one's start); a
        # family and its negation (both signs of a limit) make one ranged row.
        keep = new_points(sm)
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
                for i, value in self._rest_top(Trust()):
                    top[sm.interval == i] = value**2
                t = np.maximum(top[at], TANGENT_FLOOR * max(float(np.max(upper)), 1.0))
                tangents = Tangents(empty, empty, l[plain], l0[plain], r[plain], cols[plain], sm.sq[at], t)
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
        self.blocks.append(Block(sm, keep, upper, cap[keep], trust, tangents, mixed, mixed_parts, mixed_sample))

    def _tangent_rows(self, tg: Tangents, rows: np.ndarray):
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

    def _move_tangents(self, tg: Tangents, z: np.ndarray) -> None:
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

    def _rest_top(self, trust: Trust) -> list[tuple[int, float]]:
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

    def solve(self, trust: Trust, weights: np.ndarray, ends: tuple[float, float]):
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
            sm = samples(self.grid, np.repeat(inner, len(theta)), np.tile(theta, len(inner)), self.rest, self.kappa)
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

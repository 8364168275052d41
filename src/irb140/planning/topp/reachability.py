"""The discretised time-optimal problem: stage rows, their exact projections, the passes.

The path is cut into ``N`` intervals; on interval ``i`` the path acceleration
``u_i = sdd`` is constant, so ``x = sd^2`` is linear in ``s``:
``x(s) = x_i + 2 u_i (s - s_i)``. Every constraint is imposed on the sub-samples
``s_i + k Delta / m`` (k = 0..m, m = ``subdivisions``) of each interval, where it
is linear in ``(x_i, u_i)`` (:func:`stage_rows`):

* joint velocity, ``phi'_j(s)^2 x(s) <= qd_max_j^2`` and ``x(s) >= 0``;
* joint acceleration, ``|phi''_j(s) x(s) + phi'_j(s) u_i| <= qdd_max_j``;
* joint torque, ``|alpha_j(s) u_i + beta_j(s) x(s) + gamma_j(s) + F_j| <= tau_max_j``
  with (4.63) ``alpha = M phi'``, ``beta = M phi'' + C(phi, phi') phi'``, ``gamma = G``,
  and friction ``F_j = F_c sgn(phi'_j) +- beta_v |phi'_j| sd_max(s)`` (the
  viscous term bounded by its largest value, a safe side);
* tool speed, ``|p'(s)|^2 x(s) <= v_max^2``;
* tool acceleration, ``|p'(s) u_i + p''(s) x(s)| <= a_max``: a norm of a vector affine in
  ``(x, u)``, in the plane of ``p'`` and ``p''``. It is imposed as that vector lying in the regular
  polygon of :data:`TOOL_FACETS` sides inscribed in the disk of radius ``a_max`` (its half with
  the ``p''`` side, where the vector lies since ``x >= 0``): every row is linear, the norm bound
  holds wherever the rows do, and the polygon gives away at most ``1 - cos(pi / TOOL_FACETS)``
  (0.38 %) of the bound, only in directions between its vertices. On a line (``p'' = 0``) it is
  exactly ``|p'| |u| <= a_max``.

Between the sub-samples the limits must hold too:

* the velocity limit is a line under a curve, ``x(s) <= f_j(s) = qd_max_j^2 / phi'_j(s)^2``;
  where ``f_j`` is convex between two sub-samples, its tangents there (from ``phi''``) lie below
  it, and one row at their intersection keeps the line under them (:func:`stage_rows`);
* for the other limits, after a solve each limit is modelled between three consecutive
  sub-samples by the quadratic through them (:func:`overshoot`); the planner
  (:func:`irb140.planning.topp.optimal.solve_chain`) tightens the rows where it rises above the bound and
  solves again.

A stage's rows define a convex polygon in ``(x, u)``; its projection on ``x`` is found exactly
by Newton steps on the concave piecewise-linear boundary ``U(x) - L(x)`` (:func:`_newton_edge`),
and the controllable set of stage i follows from the next one's ``[lo, hi]`` in closed form
(:class:`Structure`). A backward pass builds these controllable sets from the end condition,
a forward pass then takes the largest ``u_i`` that stays inside them (TOPP-RA, Pham & Pham 2018,
with the constraints imposed on whole intervals rather than at gridpoints). Where the compiled
kernel is built (:mod:`irb140.model.kernel`) both passes run in C straight from the rows
(:func:`compiled_backward`, :func:`compiled_forward`: the same formulas, stage by stage);
otherwise in plain Python floats over per-stage lists prepared with numpy (:class:`Passes`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from irb140.model import kernel as _kernel
from irb140.model.dynamics import path_dynamics
from irb140.errors import InfeasibleError, ProfileError
from irb140.path.joint_path import JointPath
from irb140.planning.profiles import bound_curve
from irb140.tolerances import (
    EMPTY_ROW, EPS, MARGIN, NEWTON_REL, NEWTON_X, NULL_ROW, NULL_SCALE, SET_ABS, SET_REL, STEP_ABS, STEP_REL, TINY,
)


#: |q| at or below this (row units): a row of ``a x(s) + q sdd(s) <= c`` bounds x alone (a velocity limit).
X_ROW = 1e-12

#: Sides of the polygon that imposes the tool acceleration's norm bound (a multiple of 6: half
#: of them, in groups of three, make the rows).
TOOL_FACETS = 36


def diff1(a) -> np.ndarray:
    """``np.diff`` of a 1-D float array (``a[1:] - a[:-1]``, the same values) without its
    per-call overhead: the planner takes some sixty differences per solve."""
    a = np.asarray(a)
    return a[1:] - a[:-1]


def _tool_families(path, fine: np.ndarray, limits, shrink: float) -> list:
    """Row families ``(p, q, r, lim)`` of the tool speed and acceleration limits at ``fine``, in
    groups of three columns like the joints' (unused columns are rows ``0 <= 1``)."""
    families = []
    if limits.tool_speed_max is None and limits.tool_acceleration_max is None:
        return families
    _, dp, ddp = path.derivatives_batch(fine)
    n = len(fine)
    zeros = np.zeros((n, 3))
    if limits.tool_speed_max is not None:
        p = zeros.copy()
        p[:, 0] = np.sum(dp * dp, axis=1)
        families.append((p, zeros, zeros, np.array([limits.tool_speed_max**2 * shrink, 1.0, 1.0])))
    if limits.tool_acceleration_max is not None:
        speed = np.linalg.norm(dp, axis=1)
        e1 = dp / np.maximum(speed, TINY)[:, None]
        along = np.sum(ddp * e1, axis=1)  # p'' . e1
        across = np.linalg.norm(ddp - along[:, None] * e1, axis=1)  # |p'' - (p'' . e1) e1| >= 0
        # In the basis (e1, e2) of the plane: v = (|p'| u + along x, across x), with x >= 0.
        angles = (2.0 * np.arange(TOOL_FACETS // 2) + 1.0) * np.pi / TOOL_FACETS  # in (0, pi)
        cos, sin = np.cos(angles)[None, :], np.sin(angles)[None, :]
        p = cos * along[:, None] + sin * across[:, None]  # (n, facets): the x coefficient
        q = cos * speed[:, None]  # the u coefficient
        bound = limits.tool_acceleration_max * np.cos(np.pi / TOOL_FACETS) * shrink
        for k in range(0, TOOL_FACETS // 2, 3):
            families.append((p[:, k:k + 3], q[:, k:k + 3], zeros, np.full(3, bound)))
    return families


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
        Sub-samples per stage (m + 1). The first ``blocks`` columns are blocks of ``samples x 3``
        (sample, joint) per limit family; then come the velocity rows between sub-samples and
        the two rows that keep x >= 0.
    blocks : int
        Number of those leading columns.
    offset : ndarray, shape (n, rows)
        Where in its interval each row holds: ``s - s_i`` (path units). With sdd linear in s,
        ``sdd(s) = u_i + w_i (s - m_i)``, a row's right-hand side shifts by a term linear in
        ``w_i`` (:func:`with_slopes`); its ``a`` and ``b`` do not change.
    curved_c : ndarray, shape (n, 3 (samples - 1)), optional
        The right-hand sides of the velocity rows between sub-samples (the columns after the
        blocks) for an interval whose x curves (sdd shaped): the bound curve's own value there,
        not its tangents' (:meth:`shaped_c`).
    squared : ndarray of bool, shape (rows,), optional
        The columns whose left side is the square of the limited quantity, on x alone (joint
        velocity and tool speed, and the velocity rows between sub-samples): where the limit's
        ratio rises by a fraction e above its bound, such a row must come down by 2 e.
    """

    grid: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    scale: np.ndarray
    limit: np.ndarray
    samples: int
    blocks: int
    offset: np.ndarray
    curved_c: np.ndarray | None = None
    squared: np.ndarray | None = None

    def shaped_c(self, w: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
        """The right-hand sides for the shapes ``(w, v)`` before their shift (:func:`with_slopes`).

        Where an interval's sdd is shaped, x curves between the sub-samples. The tangent rows
        between them would then hold x below the bound curve by the curve's sag, every other
        sub-sample, so there each such row takes the curve's own value at its point instead
        (:attr:`curved_c`). Between the rows the curved x is checked densely, as any shaped profile.
        """
        if self.curved_c is None:
            return self.c
        shaped = np.asarray(w, dtype=float) != 0.0
        if v is not None:
            shaped = shaped | (np.asarray(v, dtype=float) != 0.0)
        if not shaped.any():
            return self.c
        c = self.c.copy()
        cols = slice(self.blocks, self.blocks + self.curved_c.shape[1])
        c[shaped, cols] = self.curved_c[shaped]
        return c

    @functools.cached_property
    def shift_basis(self) -> tuple[np.ndarray, np.ndarray]:
        """Per row, the shifts of its right-hand side per unit slope and per unit curvature of
        sdd (:func:`with_slopes`), computed once."""
        q = self.sdd_coefficient
        x1, y1, x2, y2 = shape_terms(self.offset, diff1(self.grid)[:, None])
        return self.a * x1 + q * y1, self.a * x2 + q * y2

    @functools.cached_property
    def sample_offsets(self) -> np.ndarray:
        """``s - s_i`` of every interval's sub-samples, shape (n, samples) (the same for every family; contiguous)."""
        return np.ascontiguousarray(self.offset[:, : self.blocks].reshape(len(self.grid) - 1, -1, self.samples, 3)[:, 0, :, 0])

    def with_c(self, c: np.ndarray) -> "StageRows":
        """The same rows with the right-hand side ``c``, keeping the cached properties (none of
        them depends on ``c``): a copy of the instance's fields and caches, ``c`` replaced (what
        ``dataclasses.replace`` and a copy of the caches do, in a twentieth of the time; the
        planner makes some ten of these per solve)."""
        out = object.__new__(type(self))
        out.__dict__.update(self.__dict__)
        out.__dict__["c"] = c
        return out

    @functools.cached_property
    def row_kinds(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per block limit (shape (n, families, 3)): whether its rows bound sdd from above (``q > 0``
        at every sub-sample), from below (``q < 0``), or bound x alone (``q = 0``, ``a > 0``)."""
        n = len(self.grid) - 1
        q = self.sdd_coefficient[:, : self.blocks].reshape(n, -1, self.samples, 3)
        a = self.a[:, : self.blocks].reshape(q.shape)
        return (np.all(q > X_ROW, axis=2), np.all(q < -X_ROW, axis=2),
                np.all(np.abs(q) <= X_ROW, axis=2) & np.all(a > 0.0, axis=2))

    @functools.cached_property
    def selection_codes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:attr:`row_kinds` as the compiled kernel's ``binding_limits`` reads them, float64: per block
        limit (n, families * 3) 1 upper, -1 lower, 2 x alone, 0 neither; per velocity row between
        sub-samples (n, 3 (samples - 1)) 1 where it bounds x (``a > 0``); per interval (n,) 1 where
        every velocity limit bounds x alone."""
        n = len(self.grid) - 1
        if _kernel.KERNEL is not None:  # compiled, from q and a directly (without row_kinds)
            rows_total = self.a.shape[1]
            families3 = self.blocks // self.samples
            tangents = max(0, min(3 * (self.samples - 1), rows_total - self.blocks))
            codes, positive, velocity = np.empty((n, families3)), np.empty((n, tangents)), np.empty(n)
            _kernel.KERNEL.row_codes(np.ascontiguousarray(self.sdd_coefficient), np.ascontiguousarray(self.a), self.blocks,
                                     self.samples, X_ROW, codes, positive, velocity)
            return codes, positive, velocity
        up, dn, xonly = self.row_kinds
        codes = np.where(up, 1.0, np.where(dn, -1.0, np.where(xonly, 2.0, 0.0))).reshape(n, -1)
        tangent = slice(self.blocks, self.blocks + 3 * (self.samples - 1))
        positive = (self.a[:, tangent] > 0.0).astype(float)
        return np.ascontiguousarray(codes), np.ascontiguousarray(positive), xonly[:, 0, :].all(axis=1).astype(float)

    @functools.cached_property
    def sample_shape_terms(self) -> tuple[np.ndarray, ...]:
        """:func:`shape_terms` at :attr:`sample_offsets`, each shape (n, samples)."""
        return shape_terms(self.sample_offsets, diff1(self.grid)[:, None])

    @functools.cached_property
    def sdd_coefficient(self) -> np.ndarray:
        """Per row, ``q`` of ``a x(s) + q sdd(s) <= c`` at its offset (``b = 2 (s - s_i) a + q``), shape (n, rows)."""
        return self.b - 2.0 * self.offset * self.a


def limit_families(jp: JointPath, fine: np.ndarray, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, limits,
                   shrink: float) -> list:
    """The limits as row families ``p(s) x(s) + q(s) sdd(s) + r(s) <= lim`` at the samples ``fine``.

    Each family is ``(p, q, r, lim)`` with arrays of shape (n, 3) (three columns: the joints, or
    groups of three tool rows) and ``lim`` of shape (3,): joint velocity, acceleration (both
    signs), torque (both signs; Coulomb friction's sign at its worst over each sample's
    neighbours, viscous friction bounded by its value at the largest velocity the velocity limits
    allow), tool speed and acceleration (:func:`_tool_families`). Every limit is multiplied by
    ``shrink``.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    fine : ndarray, shape (n,)
        Path coordinates of the samples (path units).
    q, dq, ddq : ndarray, shape (n, 3)
        ``Phi``, ``Phi'``, ``Phi''`` there.
    limits : irb140.planning.topp.optimal.PathLimits
        The limits.
    shrink : float
        Fraction of each limit to impose.

    Returns
    -------
    list of tuple
    """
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
            sd_max = np.min(np.asarray(limits.qd_max) / np.maximum(np.abs(dq), TINY), axis=1)
            viscous = np.asarray(jp.params.viscous) * np.abs(dq) * sd_max[:, None]  # bound of beta_v qd
        else:
            c_hi = c_lo = viscous = zeros
        families += [(beta, alpha, gamma + viscous + c_hi, t_max), (-beta, -alpha, viscous - gamma - c_lo, t_max)]
    families += _tool_families(jp.path, fine, limits, shrink)
    return families


def stage_rows(jp: JointPath, grid: np.ndarray, m: int, limits) -> StageRows:
    """Build the rows of every stage from the path sampled at ``m`` sub-intervals per interval.

    Every limit is a constraint ``p(s) x(s) + q(s) u + r(s) <= lim`` at each sub-sample
    ``s = s_i + D`` with ``x(s) = x_i + 2 D u``, a row linear in ``(x_i, u_i)``. Between two
    sub-samples the velocity limit gets one more row, at the intersection of the tangents of its
    bound curve where that is convex (the tangents come from ``Phi''``); the other limits are
    checked and tightened between sub-samples after a solve (see :func:`irb140.planning.topp.optimal.solve_chain`).
    Coulomb friction's sign is taken at its worst over each sample's neighbours, so a joint
    velocity crossing zero between samples is covered; viscous friction is bounded by its
    value at the largest velocity the velocity limits allow.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    grid : ndarray, shape (n + 1,)
        Increasing gridpoints (path units), uniform or with some moved onto switches.
    m : int
        Sub-intervals per interval.
    limits : irb140.planning.topp.optimal.PathLimits
        The limits.

    Returns
    -------
    StageRows
    """
    n = len(grid) - 1
    grid = np.asarray(grid, dtype=float)
    step = diff1(grid)
    if n < 1 or not np.all(step > 0.0):
        raise ProfileError(f"the stage rows need an increasing grid of at least one interval; spacings range "
                           f"over [{step.min() if n else 0.0:.6g}, {step.max() if n else 0.0:.6g}]")
    uniform = (grid[-1] - grid[0]) / n
    if (np.abs(step - uniform) <= 1e-12 * abs(uniform)).all():  # np.allclose(rtol=1e-12), without its overhead
        fine = np.linspace(grid[0], grid[-1], n * m + 1)
    else:  # gridpoints moved onto switches (irb140.planning.topp.switches): m sub-intervals of each
        fine = np.append((grid[:-1, None] + step[:, None] * (np.arange(m) / m)[None, :]).ravel(), grid[-1])
    q, dq, ddq = jp.sample(fine)  # (n m + 1, 3)
    shrink = 1.0 - MARGIN
    families = limit_families(jp, fine, q, dq, ddq, limits, shrink)
    if _kernel.KERNEL is not None:  # compiled: the same rows, formulas and order of operations
        return _compiled_rows(grid, fine, m, families, dq, ddq, np.asarray(limits.qd_max, dtype=float) ** 2 * shrink,
                              _squared_columns(limits, len(families), m))
    idx = np.arange(n)[:, None] * m + np.arange(m + 1)[None, :]  # (n, m + 1) fine indices of each stage
    D = (fine[idx] - grid[:-1, None])[..., None]  # (n, m + 1, 1)
    # All families at once, shape (n, family, sample, column): the blocks' columns in that order.
    squared = _squared_columns(limits, len(families), m)
    P, Q, R = (np.stack([f[k] for f in families])[:, idx].transpose(1, 0, 2, 3) for k in range(3))
    L = np.stack([f[3] for f in families])[None, :, None, :]  # (1, family, 1, column)
    Db = D[:, None]  # (n, 1, samples, 1)
    shape = P.shape
    # Between sub-samples the velocity limit is a line under a curve: x(s) <= f_j(s) = qd_max_j^2 / Phi'_j(s)^2.
    # Where f_j is convex the tangents at both ends of a sub-interval lie below it, so the line
    # must stay under them: one row at their intersection (no sampling error left there).
    v_max = np.asarray(limits.qd_max, dtype=float) ** 2 * shrink
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        f = v_max / dq**2
        df = -2.0 * f * ddq / dq
        s_f = fine[:, None]
        f0, f1, d0, d1, s0, s1 = f[:-1], f[1:], df[:-1], df[1:], s_f[:-1], s_f[1:]
        s_star = (f1 - f0 + d0 * s0 - d1 * s1) / (d0 - d1)
        value = f0 + d0 * (s_star - s0)
        valid = np.isfinite(value) & np.isfinite(s_star) & (d0 < d1) & (s_star > s0) & (s_star < s1)
        # Where f_j curves strongly (Phi'_j near zero, the limit far from binding) the tangents
        # fall far below it; those sub-intervals are left to the refinement.
        valid &= value > 0.5 * np.minimum(f0, f1)
    sub = (np.arange(n)[:, None] * m + np.arange(m)[None, :])  # (n, m) sub-interval indices of each stage
    t_a = np.where(valid, 1.0, 0.0)[sub]
    t_d = np.where(valid, s_star - np.repeat(grid[:-1], m)[:, None], 0.0)[sub]  # where in the interval
    t_b = 2.0 * t_d  # x(s*) = x_i + 2 (s* - s_i) u_i
    t_c = np.where(valid, value, 1.0)[sub]
    t_lim = np.where(valid, value, 0.0)[sub]
    # Where x curves (shaped sdd) the rows take f_j itself at s*: its cubic Hermite interpolant
    # from the values and slopes at the sub-samples (error f'''' h^4 / 384: where the limit binds,
    # on hc's default grid, on the safe side of f_j and within MARGIN of it, typically 1e-8).
    with np.errstate(invalid="ignore", over="ignore"):
        h = s1 - s0
        t = (s_star - s0) / h
        curve = (((2.0 * t - 3.0) * t * t + 1.0) * f0 + ((t - 2.0) * t + 1.0) * t * h * d0
                 + (3.0 - 2.0 * t) * t * t * f1 + (t - 1.0) * t * t * h * d1)
    t_h = np.where(valid, np.where(np.isfinite(curve), np.maximum(curve, value), value), 1.0)[sub]
    # x >= 0 at both ends of the interval (x is linear on it).
    two_d = 2.0 * diff1(grid)[:, None]
    a = np.concatenate([P.reshape(n, -1), t_a.reshape(n, -1), -np.ones((n, 2))], axis=1)
    b = np.concatenate([(2.0 * Db * P + Q).reshape(n, -1), t_b.reshape(n, -1), np.zeros((n, 1)), -two_d], axis=1)
    c = np.concatenate([(L - R).reshape(n, -1), t_c.reshape(n, -1), np.zeros((n, 2))], axis=1)
    scale = np.abs(a) + np.abs(b)
    # A row whose (x, u) terms vanish beside its bound (|a| + |b| <= 1e-100 |c|: x and u are far
    # below 1e100) only says whether the bound holds at all. It keeps its physical right-hand side
    # (the refinement compares rows of one limit in those units), and no scaled value can overflow.
    null = (scale <= NULL_SCALE) | (np.abs(c) * NULL_ROW >= scale)
    a, b = np.where(null, 0.0, a), np.where(null, 0.0, b)
    scale = np.where(null, 1.0, scale)
    limit = np.concatenate([np.broadcast_to(L, shape).reshape(n, -1), t_lim.reshape(n, -1), np.zeros((n, 2))], axis=1)
    blocks = shape[1] * shape[2] * shape[3]
    offset = np.concatenate([np.broadcast_to(Db, shape).reshape(n, -1), t_d.reshape(n, -1), np.zeros((n, 1)),
                             two_d / 2.0], axis=1)
    cols = slice(blocks, blocks + t_h.reshape(n, -1).shape[1])
    curved_c = t_h.reshape(n, -1) / scale[:, cols]
    return StageRows(np.asarray(grid, dtype=float), a / scale, b / scale, c / scale, scale, limit, m + 1, blocks, offset,
                     curved_c, squared)


def _squared_columns(limits, families: int, m: int) -> np.ndarray:
    """:attr:`StageRows.squared` for :func:`limit_families`' ``families`` families at ``m + 1``
    sub-samples: the joint velocity family (the first) and the tool speed family (after the
    acceleration and torque families, where there is one), then the velocity rows between
    sub-samples, then the two rows x >= 0 (not squared)."""
    speed = None
    if limits.tool_speed_max is not None:
        speed = 1 + 2 * (limits.qdd_max is not None) + 2 * (limits.tau_max is not None)
    return _squared_layout(families, m, speed)


@functools.lru_cache(maxsize=64)
def _squared_layout(families: int, m: int, speed: int | None) -> np.ndarray:
    """The mask of :func:`_squared_columns` (read-only, shared)."""
    cols = np.zeros((families, 3), dtype=bool)
    cols[0] = True
    if speed is not None:
        cols[speed] = True  # its unused columns are rows 0 <= 1, which no cut changes
    blocks = np.repeat(cols[:, None, :], m + 1, axis=1).ravel()
    out = np.concatenate([blocks, np.ones(3 * m, dtype=bool), np.zeros(2, dtype=bool)])
    out.flags.writeable = False
    return out


def _compiled_rows(grid: np.ndarray, fine: np.ndarray, m: int, families: list, dq: np.ndarray, ddq: np.ndarray,
                   v_max: np.ndarray, squared: np.ndarray) -> StageRows:
    """:func:`stage_rows`'s rows from the limit families, by the compiled kernel's ``stage_assemble``."""
    n, k = len(grid) - 1, m + 1
    blocks = len(families) * 3 * k
    width = blocks + 3 * m + 2
    p, q, r = (np.ascontiguousarray(np.stack([f[i] for f in families]), dtype=float) for i in range(3))
    lim = np.ascontiguousarray(np.stack([f[3] for f in families]), dtype=float)
    a, b, c, scale, limit, offset, sdd, slope, curve = (np.empty((n, width)) for _ in range(9))
    curved_c = np.empty((n, 3 * m))
    _kernel.KERNEL.stage_assemble(fine, grid, m, p, q, r, lim, np.ascontiguousarray(dq), np.ascontiguousarray(ddq),
                                  np.ascontiguousarray(v_max), NULL_SCALE, NULL_ROW, a, b, c, scale, limit, offset, curved_c,
                                  sdd, slope, curve)
    rows = StageRows(grid, a, b, c, scale, limit, k, blocks, offset, curved_c, squared)
    # The cached properties the kernel computed with the rows (the same formulas): set as computed.
    rows.__dict__.update(sdd_coefficient=sdd, shift_basis=(slope, curve))
    return rows


def shape_terms(d: np.ndarray, span: np.ndarray):
    """At ``d = s - s_i`` in an interval of length ``span``: the terms ``(X1, Y1, X2, Y2)`` by which
    the slope ``w`` and the curvature ``v`` of sdd move ``x(s)`` and ``sdd(s)``, for
    ``sdd(s) = u + w t + v (t^2 - span^2 / 12)`` with ``t = d - span / 2`` (the mean stays ``u``, so
    ``x_i+1 = x_i + 2 span u`` still): ``x(s) = x_i + 2 u d + w X1 + v X2``, ``sdd = u + w Y1 + v Y2``."""
    t = d - 0.5 * span
    tt, sq = t * t, span * span
    x1 = d * (d - span)
    x2 = (2.0 / 3.0) * (tt * t) + (sq * span) / 12.0 - (sq / 6.0) * d  # 2 ((t^3 + D^3 / 8) / 3 - D^2 d / 12)
    return x1, t, x2, tt - sq / 12.0


def rest_ends_held(x: np.ndarray, w: np.ndarray, v: np.ndarray, span: np.ndarray):
    """Per interval, whether sdd shaped by ``(w, v)`` keeps a motion at rest at an end: sdd <= 0 at
    a start from rest (x = 0 there), >= 0 at an end at rest, or x = 0 at both ends. Also sdd at
    each interval's start and end (path units/s^2).

    Parameters
    ----------
    x : ndarray, shape (n + 1,)
        x = sd^2 at the gridpoints ((path units/s)^2).
    w, v : ndarray, shape (n,)
        Slope and curvature of sdd on each interval (:func:`with_slopes`).
    span : ndarray, shape (n,)
        Interval lengths (path units).

    Returns
    -------
    held : ndarray of bool, shape (n,)
    sdd_start, sdd_end : ndarray, shape (n,)
    """
    u = diff1(x) / (2.0 * span)
    sdd_start = u - 0.5 * w * span + v * span * span / 6.0
    sdd_end = u + 0.5 * w * span + v * span * span / 6.0
    starts, ends = x[:-1] <= 0.0, x[1:] <= 0.0
    held = (starts & ends) | (starts & ~(sdd_start > 0.0)) | (ends & ~(sdd_end < 0.0))
    return held, sdd_start, sdd_end


def with_slopes(rows: StageRows, w: np.ndarray, v: np.ndarray | None = None) -> StageRows:
    """The rows for sdd of degree two in s on each interval, ``sdd(s) = u_i + w_i t + v_i (t^2 - D^2 / 12)``
    with ``t = s - m_i`` (``v`` None: linear).

    A row ``p x(s) + q sdd(s) <= c`` at ``d = s - s_i`` has ``x(s) = x_i + 2 d u_i + w_i X1(d) + v_i X2(d)``
    and ``sdd(s) = u_i + w_i Y1(d) + v_i Y2(d)`` (:func:`shape_terms`): the same ``a = p``,
    ``b = 2 d p + q`` and the right-hand side less ``w_i (a X1 + (b - 2 d a) Y1) + v_i (a X2 +
    (b - 2 d a) Y2)`` (:attr:`StageRows.shift_basis`). The mean of sdd over the interval stays
    ``u_i``, so the transition ``x_i+1 = x_i + 2 D u_i`` is unchanged.
    """
    slope, curve = rows.shift_basis
    if _kernel.KERNEL is not None:  # compiled: shaped_c and the shift in one pass (the same operations)
        c = np.empty(rows.c.shape)
        _kernel.KERNEL.shifted_c(np.ascontiguousarray(rows.c), rows.curved_c, rows.blocks, slope, curve,
                                 np.ascontiguousarray(w, dtype=float), None if v is None else np.ascontiguousarray(v, dtype=float), c)
        return rows.with_c(c)
    shift = np.asarray(w, dtype=float)[:, None] * slope
    if v is not None:
        shift = shift + np.asarray(v, dtype=float)[:, None] * curve
    return rows.with_c(rows.shaped_c(w, v) - shift)


def overshoot(rows: StageRows, x: np.ndarray) -> np.ndarray:
    """How far each sampled limit may rise above its bound between the sub-samples (row units).

    Along a stage the left side ``g(s)`` of each limit is smooth; through three consecutive
    sub-samples it is modelled by the quadratic they define, whose maximum inside them is
    exact for quadratics (the error is third order in the sub-sample spacing). Returns, per
    row, the largest positive excess of that maximum over the bound among the triples the
    row's sample belongs to (0 where the model stays within the bound).
    """
    n, k = len(rows.grid) - 1, rows.samples
    width = rows.blocks
    if _kernel.KERNEL is not None:  # compiled (the same formulas)
        out = np.empty(rows.a.shape)
        _kernel.KERNEL.overshoot(*(np.ascontiguousarray(v, dtype=float) for v in (rows.a, rows.b, rows.c, rows.scale, x, rows.grid)),
                                 k, width, out)
        return out
    u = diff1(x) / (2.0 * diff1(rows.grid))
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


class _Lines:
    """Per-stage lines ``s v - t`` selected by a mask, ordered once (the slopes do not depend on c)."""

    def __init__(self, mask: np.ndarray, slope: np.ndarray):
        width = int(mask.sum(axis=1).max(initial=0))
        self.empty = width == 0
        if self.empty:
            return
        self.order = np.argsort(~mask, axis=1, kind="stable")[:, :width]
        self.keep = np.take_along_axis(mask, self.order, axis=1)
        self.slopes = np.where(self.keep, np.take_along_axis(slope, self.order, axis=1), 0.0).tolist()

    def lists(self, offset: np.ndarray, idx):
        """``(slopes, offsets)`` of the stages ``idx`` (a slice of all, or indices; ``offset`` holds
        their rows) as Python lists, padded with the neutral ``(0, -inf)``; None if no stage has any."""
        if self.empty:
            return None
        keep = self.keep[idx]
        t = np.where(keep, np.take_along_axis(offset, self.order[idx], axis=1), -np.inf).tolist()
        slopes = self.slopes if isinstance(idx, slice) else [self.slopes[i] for i in idx.tolist()]
        return list(zip(slopes, t))


class Structure:
    """What the passes need from the rows' ``a`` and ``b`` (unchanged when the refinement tightens c).

    Rows split by the sign of their u coefficient: ``u <= cu - au x`` (up), ``u >= cl - al x``
    (down), ``a x <= c`` (zero). Stage i's controllable set given the next set ``[lo, hi]``
    follows from ``L(x) <= (hi - x) / 2 Delta`` (down rows) and ``(lo - x) / 2 Delta <= U(x)``
    (up rows), i.e. ``A x <= hi - B`` and ``A' x >= lo - B'`` with ``B = 2 Delta cl``,
    ``B' = 2 Delta cu``: lines ``x <= s v - t`` (``-x <= s v - t`` for lower ends) in v = hi or lo.
    """

    def __init__(self, rows: StageRows):
        a, b = rows.a, rows.b
        self.up, self.dn = b > EPS, b < -EPS
        self.zero = ~(self.up | self.dn)
        with np.errstate(divide="ignore", invalid="ignore"):
            self.inv_b = np.where(self.up | self.dn, 1.0 / b, 0.0)
            self.inv_a_zero = np.where(self.zero & (np.abs(a) > EPS), 1.0 / a, 0.0)
            self.au = np.where(self.up, a * self.inv_b, 0.0)
            self.al = np.where(self.dn, a * self.inv_b, 0.0)
            self.two_d = 2.0 * diff1(rows.grid)
            td = self.two_d[:, None]
            A, A2 = 1.0 - td * self.al, 1.0 - td * self.au
            self.inv_a, self.inv_a2 = np.where(self.dn, 1.0 / A, 0.0), np.where(self.up, 1.0 / A2, 0.0)
        self.m_hi_upper, self.m_hi_lower = self.dn & (A > EPS), self.dn & (A < -EPS)
        self.m_lo_upper, self.m_lo_lower = self.up & (A2 < -EPS), self.up & (A2 > EPS)
        self.m_b_max, self.m_b_min = self.dn & (np.abs(A) <= EPS), self.up & (np.abs(A2) <= EPS)
        self.zero_pos, self.zero_neg = self.zero & (self.inv_a_zero > 0.0), self.zero & (self.inv_a_zero < 0.0)
        self.zero_null = self.zero & (self.inv_a_zero == 0.0)
        names = ("m_hi_upper", "m_hi_lower", "m_lo_upper", "m_lo_lower", "m_b_max", "m_b_min")
        self.any = {name: bool(getattr(self, name).any()) for name in names}  # which masks select anything
        self.hi_upper = _Lines(self.m_hi_upper, self.inv_a)
        self.hi_lower = _Lines(self.m_hi_lower, -self.inv_a)
        self.up_rows = _Lines(self.up, -self.au)  # u <= cu - au x = s x - t with t = -cu

    @functools.cached_property
    def lo_upper(self) -> _Lines:
        """Lines in lo, needed only where the next set's lower end is above 0: built on first use."""
        return _Lines(self.m_lo_upper, self.inv_a2)

    @functools.cached_property
    def lo_lower(self) -> _Lines:
        return _Lines(self.m_lo_lower, -self.inv_a2)


def _newton_edge(cu, au, cl, al, x, direction: float, iterations: int = 100) -> np.ndarray:
    """An end of ``{x : max_k (cl_k - al_k x) <= min_j (cu_j - au_j x)}`` for every stage.

    ``phi(x) = U(x) - L(x)`` is concave and piecewise linear; Newton steps from the start
    value toward the set (``direction`` -1 from above, +1 from below) stay outside it and stop
    on its edge after finitely many pieces. NaN where the set is empty.
    """
    x = np.array(x, dtype=float)
    todo = np.arange(len(x))  # stages still outside the set
    for it in range(iterations):
        full = it == 0  # all stages: use the arrays themselves, not copies
        cu_, au_, cl_, al_ = (cu, au, cl, al) if full else (cu[todo], au[todo], cl[todo], al[todo])
        xs = x[todo]
        upper = cu_ - au_ * xs[:, None]
        lower = cl_ - al_ * xs[:, None]
        j, k = np.argmin(upper, axis=1), np.argmax(lower, axis=1)
        rows = np.arange(len(todo))
        u_hi, u_lo = upper[rows, j], lower[rows, k]
        phi = u_hi - u_lo
        slope = al_[rows, k] - au_[rows, j]  # phi'(x)
        finite = np.isfinite(u_hi) & np.isfinite(u_lo)
        # phi is known to rounding: its terms' size, and the slope times the resolution of x.
        with np.errstate(invalid="ignore"):
            tol = np.where(finite, NEWTON_REL * (1.0 + np.abs(u_hi) + np.abs(u_lo)) + NEWTON_X * np.abs(slope) * (1.0 + np.abs(xs)), 0.0)
        outside = phi < -tol
        if not outside.any():
            return x
        toward = slope * direction > 0.0  # moving toward the set raises phi
        x[todo[outside & ~toward]] = np.nan  # empty
        move = outside & toward
        x[todo[move]] = xs[move] - phi[move] / slope[move]
        todo = todo[move]
    x[todo] = np.nan
    return x


def _stage_arrays(sr: Structure, c: np.ndarray, idx, floor_hi=None, floor_lo=None) -> dict:
    """The stage data of the stages ``idx`` (a slice of all, or indices) for the right-hand side ``c``.

    ``floor_hi`` / ``floor_lo``: a looser c's projections of these stages, where Newton starts
    (the sets only shrink as c tightens).
    """
    ci = c[idx]
    cu = np.where(sr.up[idx], ci * sr.inv_b[idx], np.inf)
    cl = np.where(sr.dn[idx], ci * sr.inv_b[idx], -np.inf)
    au, al, inv_a_zero = sr.au[idx], sr.al[idx], sr.inv_a_zero[idx]
    ca = ci * inv_a_zero
    z_hi = np.min(np.where(sr.zero_pos[idx], ca, np.inf), axis=1)
    z_lo = np.maximum(np.max(np.where(sr.zero_neg[idx], ca, -np.inf), axis=1), 0.0)
    empty = np.any(sr.zero_null[idx] & (ci < -EMPTY_ROW), axis=1) | (z_lo > z_hi)
    if floor_hi is not None:
        z_hi, z_lo = np.minimum(z_hi, floor_hi), np.maximum(z_lo, floor_lo)
    x_hi = _newton_edge(cu, au, cl, al, z_hi, -1.0)
    x_lo = _newton_edge(cu, au, cl, al, z_lo, +1.0)
    empty |= ~np.isfinite(x_hi) | ~np.isfinite(x_lo) | (x_lo > x_hi * (1 + SET_REL) + SET_ABS)
    x_lo, x_hi = np.where(empty, np.inf, np.maximum(x_lo, 0.0)), np.where(empty, -np.inf, x_hi)
    td = sr.two_d[idx, None]
    inv_a, inv_a2 = sr.inv_a[idx], sr.inv_a2[idx]
    with np.errstate(invalid="ignore"):
        B, B2 = np.where(sr.dn[idx], td * cl, 0.0), np.where(sr.up[idx], td * cu, 0.0)
        t_hi, t_lo = B * inv_a, B2 * inv_a2
        b_max = _masked(sr, "m_b_max", idx, B, -np.inf, np.max)  # needs B <= hi
        b_min = _masked(sr, "m_b_min", idx, B2, np.inf, np.min)  # needs B' >= lo
        # With lo = 0 (the usual case) the lo-terms are constants of each stage.
        upper0 = np.minimum(x_hi, _masked(sr, "m_lo_upper", idx, -t_lo, np.inf, np.min))
        lower0 = np.maximum(x_lo, _masked(sr, "m_lo_lower", idx, -t_lo, -np.inf, np.max))
    return {
        "cu": cu, "t_hi": t_hi, "t_lo": t_lo, "x_lo": x_lo, "x_hi": x_hi, "upper0": upper0, "lower0": lower0,
        "b_max": b_max, "b_min": b_min,
        "lines": (sr.hi_upper.lists(t_hi, idx), sr.hi_lower.lists(-t_hi, idx), sr.up_rows.lists(-cu, idx)),
    }


class Passes:
    """Stage data for the sequential passes, in plain floats, for one right-hand side c.

    :meth:`of` computes every stage; :meth:`tightened` recomputes only the stages whose rows
    were tightened since, from the passes of the looser c of the same structure.
    """

    #: Stage data as arrays (for patching) and as lists (for the passes).
    cu: np.ndarray
    t_hi: np.ndarray
    t_lo: np.ndarray
    x_lo_array: np.ndarray
    x_hi_array: np.ndarray
    upper0_array: np.ndarray
    lower0_array: np.ndarray

    def __init__(self, sr: Structure):
        self._structure = sr
        self.au = sr.au

    @classmethod
    def of(cls, sr: Structure, c: np.ndarray) -> "Passes":
        """Every stage's data for the right-hand side ``c``."""
        out = cls(sr)
        d = _stage_arrays(sr, c, slice(None))
        out.cu, out.t_hi, out.t_lo = d["cu"], d["t_hi"], d["t_lo"]
        out.x_lo_array, out.x_hi_array = d["x_lo"], d["x_hi"]
        out.upper0_array, out.lower0_array = d["upper0"], d["lower0"]
        out.b_max, out.b_min = d["b_max"].tolist(), d["b_min"].tolist()
        out.x_lo, out.x_hi = d["x_lo"].tolist(), d["x_hi"].tolist()
        out.upper0, out.lower0 = d["upper0"].tolist(), d["lower0"].tolist()
        out.hi_upper, out.hi_lower, out.up_rows = d["lines"]
        out._fast_sets(np.arange(len(out.x_lo)), None)
        return out

    def tightened(self, c: np.ndarray, changed) -> "Passes":
        """The passes of a tighter ``c`` whose rows changed only at the stages ``changed``.

        Only those stages are recomputed, their projections' Newton iterations starting where
        this one's ended (the sets only shrink).
        """
        idx = np.asarray(changed, dtype=int)
        sr = self._structure
        out = type(self)(sr)
        d = _stage_arrays(sr, c, idx, self.x_hi_array[idx], self.x_lo_array[idx])
        for name, key in (("cu", "cu"), ("t_hi", "t_hi"), ("t_lo", "t_lo"), ("x_lo_array", "x_lo"),
                          ("x_hi_array", "x_hi"), ("upper0_array", "upper0"), ("lower0_array", "lower0")):
            values = getattr(self, name).copy()
            values[idx] = d[key]
            setattr(out, name, values)
        for name in ("b_max", "b_min", "x_lo", "x_hi", "upper0", "lower0"):
            setattr(out, name, _patched(getattr(self, name), idx, d[name].tolist()))
        for name, values in zip(("hi_upper", "hi_lower", "up_rows"), d["lines"]):
            setattr(out, name, None if values is None else _patched(getattr(self, name), idx, values))
        near = np.unique(np.concatenate([idx, idx - 1]))  # stages whose own or next stage's data changed
        out._fast_sets(near[near >= 0], self)
        return out

    def _fast_sets(self, near: np.ndarray, previous: "Passes | None") -> None:
        """Where the next set is ``[0, upper0 of the next stage]`` (no braking ahead): the sets at once."""
        sr = self._structure
        ref = np.append(self.upper0_array[1:], np.nan)[near, None]
        inv_n, t_n = sr.inv_a[near], self.t_hi[near]
        with np.errstate(invalid="ignore"):
            fast_upper = np.minimum(self.upper0_array[near], _masked(sr, "m_hi_upper", near, ref * inv_n - t_n, np.inf, np.min))
            fast_lower = np.maximum(self.lower0_array[near], _masked(sr, "m_hi_lower", near, ref * inv_n - t_n, -np.inf, np.max))
        if previous is None:
            self.ref, self.fast_upper, self.fast_lower = ref[:, 0].tolist(), fast_upper.tolist(), fast_lower.tolist()
        else:
            self.ref = _patched(previous.ref, near, ref[:, 0].tolist())
            self.fast_upper = _patched(previous.fast_upper, near, fast_upper.tolist())
            self.fast_lower = _patched(previous.fast_lower, near, fast_lower.tolist())

    @functools.cached_property
    def lo_upper(self):
        """The lo-terms, needed only where lo > 0: built on first use."""
        return self._structure.lo_upper.lists(self.t_lo, slice(None))

    @functools.cached_property
    def lo_lower(self):
        return self._structure.lo_lower.lists(-self.t_lo, slice(None))


def _patched(values: list, idx: np.ndarray, new: list) -> list:
    """A copy of ``values`` with the entries ``idx`` replaced by ``new``."""
    out = list(values)
    for i, v in zip(idx.tolist(), new):
        out[i] = v
    return out


def _masked(sr: Structure, mask: str, idx, values: np.ndarray, fill: float, fn) -> np.ndarray:
    """``fn`` over each row of ``values`` where the structure's mask ``mask`` holds at ``idx`` (``fill`` where none)."""
    if not sr.any[mask]:
        return np.full(len(values), fill)
    return fn(np.where(getattr(sr, mask)[idx], values, fill), axis=1)


def _lowest(lines, v: float) -> float:
    """The lowest of one stage's lines ``s v - t`` at ``v``."""
    s, t = lines
    return min([a * v - b for a, b in zip(s, t)])


def backward(passes: Passes, end_set, grid) -> tuple[np.ndarray, np.ndarray]:
    """Controllable sets [lo_i, hi_i] of x at every gridpoint, from the end set (exact)."""
    n = len(grid) - 1
    lo, hi = [0.0] * (n + 1), [0.0] * (n + 1)
    lo_n, hi_n = (float(v) for v in end_set)
    lo[n], hi[n] = lo_n, hi_n
    p = passes
    hi_upper, hi_lower = p.hi_upper, p.hi_lower
    ref, fast_upper, fast_lower = p.ref, p.fast_upper, p.fast_lower
    for i in range(n - 1, -1, -1):
        if lo_n == 0.0 and hi_n == ref[i]:  # no braking ahead: computed for all stages at once
            upper, lower = fast_upper[i], fast_lower[i]
        else:
            if lo_n == 0.0:
                upper, lower = p.upper0[i], p.lower0[i]
            else:
                upper, lower = p.x_hi[i], p.x_lo[i]
                if p.lo_upper is not None:
                    upper = min(upper, _lowest(p.lo_upper[i], lo_n))
                if p.lo_lower is not None:
                    lower = max(lower, -_lowest(p.lo_lower[i], lo_n))
            if hi_upper is not None:
                upper = min(upper, _lowest(hi_upper[i], hi_n))
            if hi_lower is not None:
                lower = max(lower, -_lowest(hi_lower[i], hi_n))
        ok = p.b_max[i] <= hi_n * (1 + STEP_REL) + STEP_ABS and p.b_min[i] >= lo_n * (1 - STEP_REL) - STEP_ABS
        if not (ok and lower <= upper * (1 + SET_REL) + SET_ABS):
            raise InfeasibleError(f"no feasible profile from s = {grid[i]:.6g}")
        lo[i], hi[i] = lo_n, hi_n = lower, max(upper, lower)
    return np.array(lo), np.array(hi)


def forward(passes: Passes, two_d: np.ndarray, lo: np.ndarray, hi: np.ndarray, x0: float) -> np.ndarray:
    """The largest path acceleration on each interval that stays in the controllable sets."""
    his, los, tds = hi.tolist(), lo.tolist(), two_d.tolist()
    rows = passes.up_rows
    if rows is None:  # no row bounds u from above: ride the upper ends of the sets
        return np.array([x0] + his[1:])
    at_top = np.min(passes.cu - passes.au * hi[:-1, None], axis=1).tolist()  # u bound at x = hi_i
    xs = [x0]
    x = x0
    for i in range(len(tds)):
        u = at_top[i] if x == his[i] else _lowest(rows[i], x)
        nxt = x + tds[i] * u
        x = his[i + 1] if nxt >= his[i + 1] else max(nxt, los[i + 1], 0.0)
        xs.append(x)
    return np.array(xs)


#: The tolerances of the passes, in the order the compiled kernel reads them.
_KERNEL_TOLERANCES = (EPS, SET_REL, SET_ABS, STEP_REL, STEP_ABS, EMPTY_ROW, NEWTON_REL, NEWTON_X)


def compiled_backward(rows: StageRows, end_set, grid) -> tuple[np.ndarray, np.ndarray]:
    """:func:`backward` by the compiled kernel, from the rows themselves in place of the
    :class:`Passes` (the same arguments otherwise).

    The same classification of the rows, projections and sets, stage by stage in C
    (:mod:`irb140.model.kernel`, which must be there); the sets agree with :func:`backward`'s
    to rounding (its Newton iterations may start elsewhere: within their tolerance).
    """
    kernel = _kernel.KERNEL
    two_d = 2.0 * diff1(rows.grid)
    n = len(two_d)
    lo, hi = np.empty(n + 1), np.empty(n + 1)
    failed = kernel.backward(np.ascontiguousarray(rows.a), np.ascontiguousarray(rows.b), np.ascontiguousarray(rows.c),
                             np.ascontiguousarray(two_d), float(end_set[0]), float(end_set[1]), _KERNEL_TOLERANCES,
                             lo, hi)
    if failed >= 0:
        raise InfeasibleError(f"no feasible profile from s = {grid[failed]:.6g}")
    return lo, hi


def compiled_forward(rows: StageRows, two_d: np.ndarray, lo: np.ndarray, hi: np.ndarray, x0: float) -> np.ndarray:
    """:func:`forward` by the compiled kernel, from the rows in place of the :class:`Passes`
    (see :func:`compiled_backward`)."""
    xs = np.empty(len(two_d) + 1)
    _kernel.KERNEL.forward(np.ascontiguousarray(rows.a), np.ascontiguousarray(rows.b), np.ascontiguousarray(rows.c),
                           np.ascontiguousarray(two_d), np.ascontiguousarray(lo, dtype=float),
                           np.ascontiguousarray(hi, dtype=float), float(x0), EPS, xs)
    return xs


def end_bound(jp: JointPath, s: float, limits) -> float:
    """Largest x = sd^2 the (tightened) joint velocity and tool speed limits allow at ``s``."""
    sd_max = bound_curve(jp, [s], limits.qd_max).sd_max[0]
    if getattr(limits, "tool_speed_max", None) is not None:
        sd_max = min(sd_max, limits.tool_speed_max / max(jp.path.speed(s), TINY))
    return float((sd_max * (1.0 - MARGIN)) ** 2)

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
  and friction ``F_j = F_c sgn(phi'_j) + beta_v phi'_j sqrt(x)``: the viscous term bounded by its
  largest value (a safe side) for a first solve, then linearised at that solution, to a fixed
  point (:func:`_viscous_rows`);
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
with the constraints imposed on whole intervals rather than at gridpoints). The rows' assembly,
both passes and the overshoot are the numeric core's (``src/irb140/core/planner.c``), stage by
stage straight from the rows; this module builds the limit families and reads the results.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from irb140.binding import core
from irb140.errors import InfeasibleError, ProfileError
from irb140.model.dynamics import path_dynamics
from irb140.path.joint_path import JointPath
from irb140.planning.profiles import bound_curve
from irb140.tolerances import (
    EMPTY_ROW,
    EPS,
    MARGIN,
    NEWTON_REL,
    NEWTON_X,
    NULL_ROW,
    NULL_SCALE,
    SET_ABS,
    SET_REL,
    STEP_ABS,
    STEP_REL,
    TINY,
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
            families.append((p[:, k : k + 3], q[:, k : k + 3], zeros, np.full(3, bound)))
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
    sdd_coefficient : ndarray, shape (n, rows), optional
        Per row, ``q`` of ``a x(s) + q sdd(s) <= c`` at its offset (``b = 2 (s - s_i) a + q``).
    shift_basis : tuple of two ndarray, shape (n, rows), optional
        Per row, the shifts of its right-hand side per unit slope and per unit curvature of sdd
        (:func:`with_slopes`). Both made with the rows (:func:`stage_rows`).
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
    sdd_coefficient: np.ndarray | None = None
    shift_basis: tuple | None = None

    def shaped_c(self, w: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
        """The right-hand sides for the shapes ``(w, v)`` before their shift (:func:`with_slopes`).

        Where an interval's sdd is shaped, x curves between the sub-samples. The tangent rows
        between them would then hold x below the bound curve by the curve's sag, every other
        sub-sample, so there each such row takes the curve's own value at its point instead
        (:attr:`curved_c`). Between the rows the curved x is checked densely, as any shaped profile.
        """
        zero = np.zeros(self.c.shape)
        return _shifted(self, zero, zero, w, v)

    @functools.cached_property
    def sample_offsets(self) -> np.ndarray:
        """``s - s_i`` of every interval's sub-samples, shape (n, samples) (the same for every family; contiguous)."""
        return np.ascontiguousarray(
            self.offset[:, : self.blocks].reshape(len(self.grid) - 1, -1, self.samples, 3)[:, 0, :, 0]
        )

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
    def selection_codes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The rows' kinds as the binding limits' selection reads them, float64: per block limit
        (n, families * 3) 1 where it bounds sdd from above at every sub-sample (``q > 0``), -1 from
        below (``q < 0``), 2 where it bounds x alone (``q = 0``, ``a > 0``), 0 neither; per
        velocity row between sub-samples (n, 3 (samples - 1)) 1 where it bounds x (``a > 0``); per
        interval (n,) 1 where every velocity limit bounds x alone."""
        n = len(self.grid) - 1
        rows_total = self.a.shape[1]
        families3 = self.blocks // self.samples
        tangents = max(0, min(3 * (self.samples - 1), rows_total - self.blocks))
        codes, positive, velocity = np.empty((n, families3)), np.empty((n, tangents)), np.empty(n)
        core.row_codes(
            np.ascontiguousarray(self.sdd_coefficient),
            np.ascontiguousarray(self.a),
            self.blocks,
            self.samples,
            X_ROW,
            codes,
            positive,
            velocity,
        )
        return codes, positive, velocity


def limit_families(
    jp: JointPath,
    fine: np.ndarray,
    q: np.ndarray,
    dq: np.ndarray,
    ddq: np.ndarray,
    limits,
    shrink: float,
    x_hat: np.ndarray | None = None,
) -> list:
    """The limits as row families ``p(s) x(s) + q(s) sdd(s) + r(s) <= lim`` at the samples ``fine``.

    Each family is ``(p, q, r, lim)`` with arrays of shape (n, 3) (three columns: the joints, or
    groups of three tool rows) and ``lim`` of shape (3,): joint velocity, acceleration (both
    signs), torque (both signs; Coulomb friction's sign at its worst over each sample's
    neighbours, viscous friction bounded by its value at the largest velocity the velocity limits
    allow, or, given ``x_hat``, linearised there: :func:`_viscous_rows`), tool speed and
    acceleration (:func:`_tool_families`). Every limit is multiplied by ``shrink``.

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
    x_hat : ndarray, shape (n,), optional
        ``x = sd^2`` of a profile near the solution at the samples ((path units/s)^2), where
        viscous friction's torque is linearised.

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
            c_hi, c_lo = _coulomb_bounds(dq, np.asarray(jp.params.coulomb))
            sd_max = np.min(np.asarray(limits.qd_max) / np.maximum(np.abs(dq), TINY), axis=1)
            if x_hat is None:
                viscous = np.asarray(jp.params.viscous) * np.abs(dq) * sd_max[:, None]  # bound of beta_v qd
                up_p = down_p = zeros
                up_r = down_r = viscous
            else:
                k = np.asarray(jp.params.viscous) * dq  # viscous torque k sd = k sqrt(x)
                up_p, up_r = _viscous_rows(k, x_hat, sd_max**2)
                down_p, down_r = _viscous_rows(-k, x_hat, sd_max**2)
        else:
            c_hi = c_lo = up_p = down_p = up_r = down_r = zeros
        families += [
            (beta + up_p, alpha, gamma + up_r + c_hi, t_max),
            (down_p - beta, -alpha, down_r - gamma - c_lo, t_max),
        ]
    families += _tool_families(jp.path, fine, limits, shrink)
    return families


#: A joint whose |phi'| is below this fraction of its largest on the path is at rest at that sample
#: (a reversal of its motion lies there): its Coulomb friction may take either sign.
REVERSAL = 1e-9


def _coulomb_bounds(dq: np.ndarray, coulomb: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The largest and smallest Coulomb torque ``F_c sgn(phi')`` each row at a sample must allow.

    The sign of each sample's own joint velocity where no reversal is next to it; where one lies
    between two samples (the signs differ), both take both signs, so the rows between them cover
    the jump; at a sample where the joint is at rest (a reversal on the sample, as on a grid
    aligned to it: :func:`reversal_points`) that sample takes both and its neighbours their own.
    """
    scale = np.abs(dq).max(axis=0)
    sign = np.where(np.abs(dq) <= REVERSAL * scale, 0.0, np.sign(dq))
    still = scale <= TINY  # a joint the path never moves: no friction torque to plan for
    hi, lo = sign.copy(), sign.copy()
    flip = sign[:-1] * sign[1:] < 0.0  # a reversal strictly between samples k and k + 1
    for a, b in ((slice(None, -1), slice(1, None)), (slice(1, None), slice(None, -1))):
        hi[a] = np.where(flip, np.maximum(hi[a], sign[b]), hi[a])
        lo[a] = np.where(flip, np.minimum(lo[a], sign[b]), lo[a])
    rest = (sign == 0.0) & ~still
    hi, lo = np.where(rest, 1.0, hi), np.where(rest, -1.0, lo)
    return coulomb * hi, coulomb * lo


def reversal_points(jp: JointPath, s_range: tuple[float, float], samples: int = 2001) -> np.ndarray:
    """Path coordinates inside ``s_range`` where a joint's velocity reverses (``phi'_j = 0``), where
    Coulomb friction's torque jumps: sign changes on ``samples`` points, refined by Brent's method."""
    from scipy.optimize import brentq

    s = np.linspace(s_range[0], s_range[1], samples)
    dq = jp.sample(s)[1]
    found = []
    for j in np.nonzero(np.abs(dq).max(axis=0) > TINY)[0]:  # the joints that move
        for k in np.nonzero(dq[:-1, j] * dq[1:, j] < 0.0)[0]:
            found.append(brentq(lambda x: float(jp.sample(np.array([x]))[1][0, j]), s[k], s[k + 1], xtol=1e-14))
        found.extend(s[1:-1][dq[1:-1, j] == 0.0])
    return np.unique(np.array(found, dtype=float))


#: Where viscous friction is linearised, x is taken at least this fraction of its largest value
#: (the velocity limits'): the tangent of sqrt(x) stays finite near rest, and its error there is
#: at most half a percent of the largest viscous torque.
VISCOUS_FLOOR = 1e-4


def _viscous_rows(k: np.ndarray, x_hat: np.ndarray, x_max: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A term ``k sqrt(x)`` of a row, linear in x: its tangent at ``x_hat``, ``k sqrt(x0) / 2 + k x /
    (2 sqrt(x0))``, returned as the coefficient of x and the constant.

    Where ``k > 0`` (the friction the torque must overcome) the tangent of the concave term lies
    above it at every x: the row is safe everywhere and exact at ``x_hat``. Where ``k < 0`` (friction
    helping) it lies below: the row is exact at ``x_hat`` and off by ``|k| (sqrt(x) -
    sqrt(x0))^2 / (2 sqrt(x0))`` elsewhere, which the planner takes to a fixed point (re-linearising
    at its solution) and the dense check with the exact friction holds. ``x0`` is ``x_hat`` at least
    :data:`VISCOUS_FLOOR` times ``x_max``.
    """
    root = np.sqrt(np.maximum(x_hat, VISCOUS_FLOOR * x_max))[:, None]
    return k / (2.0 * root), 0.5 * k * root


def stage_rows(jp: JointPath, grid: np.ndarray, m: int, limits, linearised_at=None) -> StageRows:
    """Build the rows of every stage from the path sampled at ``m`` sub-intervals per interval.

    Every limit is a constraint ``p(s) x(s) + q(s) u + r(s) <= lim`` at each sub-sample
    ``s = s_i + D`` with ``x(s) = x_i + 2 D u``, a row linear in ``(x_i, u_i)``. Between two
    sub-samples the velocity limit gets one more row, at the intersection of the tangents of its
    bound curve where that is convex (the tangents come from ``Phi''``); the other limits are
    checked and tightened between sub-samples after a solve (see :func:`irb140.planning.topp.optimal.solve_chain`).
    Coulomb friction's sign is taken at its worst over each sample's neighbours, so a joint
    velocity crossing zero between samples is covered; viscous friction is bounded by its
    value at the largest velocity the velocity limits allow, or linearised at ``linearised_at``.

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
    linearised_at : pair of ndarray, optional
        ``(grid, x)`` of a profile near the solution (x piecewise linear between its gridpoints):
        viscous friction's torque is linearised there (:func:`_viscous_rows`) instead of bounded.

    Returns
    -------
    StageRows
    """
    n = len(grid) - 1
    grid = np.asarray(grid, dtype=float)
    step = diff1(grid)
    if n < 1 or not np.all(step > 0.0):
        raise ProfileError(
            f"the stage rows need an increasing grid of at least one interval; spacings range "
            f"over [{step.min() if n else 0.0:.6g}, {step.max() if n else 0.0:.6g}]"
        )
    uniform = (grid[-1] - grid[0]) / n
    if (np.abs(step - uniform) <= 1e-12 * abs(uniform)).all():  # np.allclose(rtol=1e-12), without its overhead
        fine = np.linspace(grid[0], grid[-1], n * m + 1)
    else:  # gridpoints moved onto switches (irb140.planning.topp.switches): m sub-intervals of each
        fine = np.append((grid[:-1, None] + step[:, None] * (np.arange(m) / m)[None, :]).ravel(), grid[-1])
    q, dq, ddq = jp.sample(fine)  # (n m + 1, 3)
    shrink = 1.0 - MARGIN
    x_hat = None if linearised_at is None else np.interp(fine, *linearised_at)
    families = limit_families(jp, fine, q, dq, ddq, limits, shrink, x_hat)
    return _assembled(
        grid,
        fine,
        m,
        families,
        dq,
        ddq,
        np.asarray(limits.qd_max, dtype=float) ** 2 * shrink,
        _squared_columns(limits, len(families), m),
    )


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


def _assembled(
    grid: np.ndarray,
    fine: np.ndarray,
    m: int,
    families: list,
    dq: np.ndarray,
    ddq: np.ndarray,
    v_max: np.ndarray,
    squared: np.ndarray,
) -> StageRows:
    """:func:`stage_rows`'s rows from the limit families (the core's assembly): at each sub-sample
    ``s_i + D`` a family's row ``p x_i + (2 D p + q) u_i <= lim - r``; between two sub-samples, where
    the velocity limit's bound curve ``f_j = qd_max_j^2 / Phi'_j^2`` is convex, one row at the
    intersection of its tangents there (from ``Phi''``; where x curves, the curve's cubic Hermite
    value instead, :attr:`StageRows.curved_c`); the two rows x >= 0; every row scaled to
    ``|a| + |b| = 1``, a row whose (x, u) terms vanish beside its bound keeping its physical
    right-hand side."""
    n, k = len(grid) - 1, m + 1
    blocks = len(families) * 3 * k
    width = blocks + 3 * m + 2
    p, q, r = (np.ascontiguousarray(np.stack([f[i] for f in families]), dtype=float) for i in range(3))
    lim = np.ascontiguousarray(np.stack([f[3] for f in families]), dtype=float)
    a, b, c, scale, limit, offset, sdd, slope, curve = (np.empty((n, width)) for _ in range(9))
    curved_c = np.empty((n, 3 * m))
    core.stage_assemble(
        fine,
        grid,
        m,
        p,
        q,
        r,
        lim,
        np.ascontiguousarray(dq),
        np.ascontiguousarray(ddq),
        np.ascontiguousarray(v_max),
        NULL_SCALE,
        NULL_ROW,
        a,
        b,
        c,
        scale,
        limit,
        offset,
        curved_c,
        sdd,
        slope,
        curve,
    )
    return StageRows(grid, a, b, c, scale, limit, k, blocks, offset, curved_c, squared, sdd, (slope, curve))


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
    n = len(span)
    held, sdd_start, sdd_end = np.empty(n), np.empty(n), np.empty(n)
    core.rest_held(*(np.ascontiguousarray(a, dtype=float) for a in (x, w, v, span)), held, sdd_start, sdd_end)
    return held > 0.5, sdd_start, sdd_end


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
    return rows.with_c(_shifted(rows, slope, curve, w, v))


def _shifted(rows: StageRows, slope: np.ndarray, curve: np.ndarray, w, v) -> np.ndarray:
    """The right-hand sides shaped by ``(w, v)``: :attr:`StageRows.curved_c` on the velocity rows
    between sub-samples of a shaped interval, less ``w slope + v curve``."""
    c = np.empty(rows.c.shape)
    core.shifted_c(
        np.ascontiguousarray(rows.c),
        rows.curved_c,
        rows.blocks,
        np.ascontiguousarray(slope),
        np.ascontiguousarray(curve),
        np.ascontiguousarray(w, dtype=float),
        None if v is None else np.ascontiguousarray(v, dtype=float),
        c,
    )
    return c


def overshoot(rows: StageRows, x: np.ndarray) -> np.ndarray:
    """How far each sampled limit may rise above its bound between the sub-samples (row units).

    Along a stage the left side ``g(s)`` of each limit is smooth; through three consecutive
    sub-samples it is modelled by the quadratic they define, whose maximum inside them is
    exact for quadratics (the error is third order in the sub-sample spacing). Returns, per
    row, the largest positive excess of that maximum over the bound among the triples the
    row's sample belongs to (0 where the model stays within the bound).
    """
    out = np.empty(rows.a.shape)
    core.overshoot(
        *(np.ascontiguousarray(v, dtype=float) for v in (rows.a, rows.b, rows.c, rows.scale, x, rows.grid)),
        rows.samples,
        rows.blocks,
        out,
    )
    return out


#: The tolerances of the passes, in the order the core reads them.
_TOLERANCES = (EPS, SET_REL, SET_ABS, STEP_REL, STEP_ABS, EMPTY_ROW, NEWTON_REL, NEWTON_X)


def backward(rows: StageRows, end_set, grid) -> tuple[np.ndarray, np.ndarray]:
    """Controllable sets [lo_i, hi_i] of x at every gridpoint, from the end set (exact).

    Rows split by the sign of their u coefficient: ``u <= cu - au x`` (up), ``u >= cl - al x``
    (down), ``a x <= c`` (zero). A stage's polygon is projected on x by Newton steps on the
    concave piecewise-linear boundary ``U(x) - L(x)``; its controllable set given the next set
    ``[lo, hi]`` follows from ``L(x) <= (hi - x) / 2 Delta`` (down rows) and
    ``(lo - x) / 2 Delta <= U(x)`` (up rows) in closed form. The numeric core's pass.

    Raises
    ------
    InfeasibleError
        Naming the path coordinate from which no profile is feasible.
    """
    two_d = 2.0 * diff1(rows.grid)
    n = len(two_d)
    lo, hi = np.empty(n + 1), np.empty(n + 1)
    failed = core.backward(
        np.ascontiguousarray(rows.a),
        np.ascontiguousarray(rows.b),
        np.ascontiguousarray(rows.c),
        np.ascontiguousarray(two_d),
        float(end_set[0]),
        float(end_set[1]),
        _TOLERANCES,
        lo,
        hi,
    )
    if failed >= 0:
        raise InfeasibleError(f"no feasible profile from s = {grid[failed]:.6g}")
    return lo, hi


def forward(rows: StageRows, two_d: np.ndarray, lo: np.ndarray, hi: np.ndarray, x0: float) -> np.ndarray:
    """The largest path acceleration on each interval that stays in the controllable sets (the
    greedy forward pass from ``x0``; the numeric core's)."""
    xs = np.empty(len(two_d) + 1)
    core.forward(
        np.ascontiguousarray(rows.a),
        np.ascontiguousarray(rows.b),
        np.ascontiguousarray(rows.c),
        np.ascontiguousarray(two_d),
        np.ascontiguousarray(lo, dtype=float),
        np.ascontiguousarray(hi, dtype=float),
        float(x0),
        EPS,
        xs,
    )
    return xs


def end_bound(jp: JointPath, s: float, limits) -> float:
    """Largest x = sd^2 the (tightened) joint velocity and tool speed limits allow at ``s``."""
    sd_max = bound_curve(jp, [s], limits.qd_max).sd_max[0]
    if getattr(limits, "tool_speed_max", None) is not None:
        sd_max = min(sd_max, limits.tool_speed_max / max(jp.path.speed(s), TINY))
    return float((sd_max * (1.0 - MARGIN)) ** 2)


#: The exact chain optimum (:func:`chain_optimum`): the interior-point method's tolerance on the
#: complementarity and dual residual (relative), its iterations at the most, and the rows'
#: relative slack at the greedy pass's x below which a row enters the working set.
CHAIN_TOL = 1e-11
CHAIN_ITERATIONS = 200
CHAIN_WORKING_SLACK = 0.05
#: The tightening (relative to the largest x) of the rows for a strictly feasible start.
CHAIN_INTERIOR = 1e-3


def _interior_start(rows: StageRows, x: np.ndarray, two_d, A, B, live) -> np.ndarray | None:
    """A strictly feasible start for the interior-point method, the ends of ``x`` held: the greedy
    pass on the rows tightened where they touch a free x, by :data:`CHAIN_INTERIOR` of the largest
    x, or by a hundred, ten thousand, a million times less where a held end sits at the top of its
    set and a wider margin leaves it outside; None where none is strictly feasible."""
    c = rows.c
    for shrink in CHAIN_INTERIOR_SHRINKS:
        delta = CHAIN_INTERIOR * shrink * max(float(np.max(x)), 1.0)
        try:
            tight = rows.with_c(np.where(live, c - delta, c))
            t_lo, t_hi = backward(tight, (float(x[-1]), float(x[-1])), rows.grid)
            if not (t_lo[0] <= x[0] <= t_hi[0] * (1.0 + SET_REL) + SET_ABS):
                continue
            start = forward(tight, two_d, t_lo, t_hi, float(min(max(x[0], t_lo[0]), t_hi[0])))
        except InfeasibleError:
            continue
        start[0], start[-1] = x[0], x[-1]
        slack = c - A * start[:-1, None] - B * start[1:, None]
        if np.all(slack[live] > 0.0) and np.all(start[1:-1] > 0.0):
            return start
    return None


#: The margins :func:`_interior_start` tries, as fractions of :data:`CHAIN_INTERIOR`.
CHAIN_INTERIOR_SHRINKS = (1.0, 1e-2, 1e-4, 1e-6)


def chain_optimum(rows: StageRows, x: np.ndarray) -> np.ndarray:
    """The exact optimum of the first-order problem on ``rows`` with the ends of ``x`` held.

    The greedy forward pass takes the largest path acceleration at each stage; where a higher
    ``x_i`` forces a lower ``x_i+1`` (a row at an interior sub-sample, as the joint velocity's at
    the middle of an interval, bounds ``x_i + x_i+1``), that is not the shortest profile. The
    traversal time ``sum 2 D / (sqrt x_i + sqrt x_i+1)`` is convex in x and the rows are linear in
    ``(x_i, x_i+1)``: the numeric core's interior-point method (``chain.c``) finds the optimum,
    from a strictly feasible start (the greedy pass on rows tightened by :data:`CHAIN_INTERIOR`
    of the largest x), on a working set of the rows (those x meets within a move of
    :data:`CHAIN_WORKING_SLACK` of its largest value from the greedy x, and each stage's tightest
    on either gridpoint), the rows it leaves out checked at the result and added where they fail.
    The greedy ``x`` where the method does not improve on it.

    Parameters
    ----------
    rows : StageRows
        The stage rows.
    x : ndarray, shape (n + 1,)
        The greedy pass's x (its ends are held).

    Returns
    -------
    ndarray, shape (n + 1,)
    """
    x = np.asarray(x, dtype=float)
    n = len(x) - 1
    span = diff1(rows.grid)
    two_d = 2.0 * span
    a, b, c = rows.a, rows.b, rows.c
    A = a - b / two_d[:, None]
    B = b / two_d[:, None]
    stage = np.broadcast_to(np.arange(n, dtype=float)[:, None], A.shape)
    free_a = (A != 0.0) & (np.arange(n) > 0)[:, None]  # a coefficient on a free x_i (x_0 is held)
    free_b = (B != 0.0) & (np.arange(n) < n - 1)[:, None]
    live = free_a | free_b
    if not live.any():
        return x
    start = _interior_start(rows, x, two_d, A, B, live)
    if start is None:
        return x
    slack = c - A * start[:-1, None] - B * start[1:, None]
    # The working set.
    greedy_slack = c - A * x[:-1, None] - B * x[1:, None]
    with np.errstate(over="ignore"):  # rows of an infinite bound never meet x
        reach = greedy_slack / np.maximum(np.abs(A) + np.abs(B), TINY)  # how far x must move to meet the row
    work = live & (reach <= CHAIN_WORKING_SLACK * max(float(np.max(x)), TINY))
    for coef in (free_a, free_b):  # each stage's tightest row on either gridpoint
        masked = np.where(coef, greedy_slack, np.inf)
        k = np.argmin(masked, axis=1)
        has = np.isfinite(masked[np.arange(n), k])
        work[np.arange(n)[has], k[has]] = True
    held = np.zeros(n + 1)
    held[0] = held[-1] = 1.0
    best = x
    best_time = core.chain_time(span, x)
    point = start
    for _ in range(4):
        trial = point.copy()
        used = work
        status = core.chain_optimum(
            span,
            np.ascontiguousarray(stage[used]),
            np.ascontiguousarray(A[used]),
            np.ascontiguousarray(B[used]),
            np.ascontiguousarray(c[used]),
            held,
            CHAIN_TOL,
            CHAIN_ITERATIONS,
            trial,
        )
        if status == -1:
            break
        out = c - A * trial[:-1, None] - B * trial[1:, None]
        failed = live & (out < -1e-12 * max(float(np.max(trial)), 1.0)) & ~work
        if not failed.any() and np.all(trial[1:-1] > 0.0):
            t = core.chain_time(span, trial)
            if t < best_time:
                best, best_time = trial, t
            break
        # The rows left out that fail: added, and a new start on the segment towards the result.
        work = work | failed
        d = trial - start
        rise = A * d[:-1, None] + B * d[1:, None]
        up = live & (rise > 0.0)
        shrink = np.full(rise.shape, np.inf)
        shrink[up] = slack[up] / rise[up]
        theta = min(1.0, 0.9 * float(shrink.min()))
        point = start + theta * d
    return best

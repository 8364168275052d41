"""Where the binding limit switches, and sdd shaped along the binding limits.

A time-optimal profile follows one limit at a time: on an arc where joint j's acceleration (or
torque) binds, ``sdd(s) = (lim - r(s) - p(s) x(s)) / q(s)`` is that limit's bound, a smooth
function of s; on the velocity limit ``x = f(s)``; where the binding limit changes, sdd has a
kink (or a jump). Shaped sdd on a grid follows a smooth arc to high order, but an interval
holding a kink loses the difference of the two slopes over its whole length: on hc with
q'' <= 20 rad/s^2 the switch from joint 1 to joint 3 at 0.165 rad from the start, where sdd turns
from rising to falling steeply, held most of the period error at 200 intervals; a gridpoint
4e-3 rad off it still costs 5e-4 of the period. So, after a solve:

* :func:`switch_points` finds where the binding limit changes between consecutive intervals,
  from x continued from the side the arc comes from (see there), to about 1e-3 of the spacing;
* :func:`aligned_grid` moves the nearest gridpoint there, so that the kink falls on a gridpoint;
* :func:`binding_shapes` gives each interval the slope and curvature of sdd along the envelope of
  the limits that bind it, at its sub-samples (rather than differences of the intervals' means),
  so that the next solve follows the arcs to third order.

The experiments that led here (on hc at 200 intervals, without refinement): the exact linear
shape on a uniform grid gave 4.7e-4, with the switches on gridpoints 1.8e-4, with the exact
quadratic shape there 3.4e-5.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from irb140.model import kernel as _kernel
from irb140.planning.topp.reachability import StageRows, diff1, rest_ends_held, shape_terms

#: A row binds when its slack is below this (row units: each row scaled to ``|a| + |b| = 1``).
ACTIVE = 1e-6
#: A moved gridpoint keeps at least this fraction of the uniform spacing to its neighbours.
MIN_SPACING = 0.5


def _sample_state(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray | None = None):
    """``(x(s), sdd(s))`` at every interval's sub-samples, shape (n, samples), for the profile ``(x, w, v)``."""
    u = (diff1(x) / (2.0 * diff1(rows.grid)))[:, None]
    d = rows.sample_offsets
    x1, y1, x2, y2 = rows.sample_shape_terms
    xs = x[:-1, None] + 2.0 * u * d + w[:, None] * x1
    sdd = u + w[:, None] * y1
    if v is not None:
        xs, sdd = xs + v[:, None] * x2, sdd + v[:, None] * y2
    return xs, sdd


@dataclass(frozen=True)
class _View:
    """The block rows at a profile, shaped ``(n, families, samples, 3)``: ``a x(s) + q sdd(s) <= c``."""

    a: np.ndarray
    q: np.ndarray
    c: np.ndarray
    slack: np.ndarray
    d: np.ndarray  # (n, samples): s - s_i of the samples
    limit: np.ndarray  # (n,): the binding row's limit, family * 3 + column; -1 where none binds
    kind: np.ndarray  # (n,): +1 an upper bound on sdd binds, -1 a lower one, 0 a bound on x alone
    xs: np.ndarray  # (n, samples): x(s) at the samples
    rows: StageRows  # the rows viewed
    codes: np.ndarray  # StageRows.selection_codes[0]: the block limits' kinds as 1, -1, 2 (0 none), (n, families * 3)

    @property
    def kinds(self) -> tuple:
        """StageRows.row_kinds: (upper, lower, x alone), each (n, families, 3) (made when asked)."""
        return self.rows.row_kinds


def _view(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray | None = None) -> _View:
    """The rows at the profile ``(x, w, v)`` and, per interval, the limit that binds it (-1 where
    none binds: at rest or inside every limit). An interval bound by no row of its own just before
    a braking arc is on that arc (the forward pass lands on the next set's top there): it gets that
    arc's limit (on sl this took the period error at 200 intervals from 2.4e-6 to 2.6e-8)."""
    n, k = len(rows.grid) - 1, rows.samples
    shape = (n, -1, k, 3)
    a, c = rows.a[:, :rows.blocks].reshape(shape), rows.c[:, :rows.blocks].reshape(shape)
    q = rows.sdd_coefficient[:, :rows.blocks].reshape(shape)
    if _kernel.KERNEL is not None:  # the slack, x at the samples and the selection below, compiled (the same rules)
        slope, curve = rows.shift_basis
        slack_all, xs = np.empty(rows.a.shape), np.empty((n, k))
        as_doubles = np.ascontiguousarray
        _kernel.KERNEL.profile_slack(rows.a, rows.b, as_doubles(rows.c), rows.curved_c, rows.blocks, slope, curve,
                                     as_doubles(x, dtype=float), as_doubles(w, dtype=float),
                                     None if v is None else as_doubles(v, dtype=float), rows.grid, rows.sample_offsets,
                                     slack_all, xs)
        limit, kind = _kernel.KERNEL.binding_limits(slack_all, *rows.selection_codes, k, ACTIVE)
        return _View(a, q, c, slack_all[:, :rows.blocks].reshape(shape), rows.sample_offsets, np.array(limit),
                     np.array(kind), xs, rows, rows.selection_codes[0])
    xs, _ = _sample_state(rows, x, w, v)
    u = diff1(x) / (2.0 * diff1(rows.grid))
    # Every row at the profile: a x(s) + q sdd(s) = a x_i + b u_i + w_i B1 + v_i B2 (with_slopes).
    slope, curve = rows.shift_basis
    lhs = rows.a * x[:-1, None] + rows.b * u[:, None] + w[:, None] * slope
    if v is not None:
        lhs = lhs + v[:, None] * curve
    slack_all = rows.shaped_c(w, v) - lhs
    slack = slack_all[:, :rows.blocks].reshape(shape)
    up, dn, xonly = rows.row_kinds
    f = slack.shape[1]
    worst = np.where(up | dn | xonly, slack.min(axis=2), np.inf).reshape(n, f * 3)
    # Of the limits that bind somewhere in the interval, the one nearest its bound across the
    # interval: at a switch one limit binds the whole interval and the next one touches at its end.
    mean = np.where(worst <= ACTIVE, slack.mean(axis=2).reshape(n, f * 3), np.inf)
    best = np.where(np.isfinite(mean).any(axis=1), np.argmin(mean, axis=1), np.argmin(worst, axis=1))
    pick = np.arange(n)
    bound = worst[pick, best] <= ACTIVE
    kind = np.where(up.reshape(n, -1)[pick, best], 1, np.where(dn.reshape(n, -1)[pick, best], -1, 0))
    # The velocity rows between sub-samples (after the blocks; columns: sub-interval, joint) bind
    # x alone too: they count as the first family's (the velocity limit's) joint.
    tangent = slice(rows.blocks, rows.blocks + 3 * (k - 1))
    t_worst = np.where(rows.a[:, tangent] > 0.0, slack_all[:, tangent], np.inf)
    if t_worst.shape[1]:
        t_bound = (~bound) & (t_worst.min(axis=1) <= ACTIVE) & xonly[:, 0, :].all(axis=1)
        best = np.where(t_bound, np.argmin(t_worst, axis=1) % 3, best)
        kind = np.where(t_bound, 0, kind)
        bound = bound | t_bound
    limit, kind = np.where(bound, best, -1), np.where(bound, kind, 0)
    # An interval no row of its own binds is on the braking arc of a later stage (the forward pass
    # there lands on the next controllable set's top): it follows that arc's limit.
    free = np.nonzero((limit[:-1] < 0) & (limit[1:] >= 0) & (kind[1:] < 0))[0]
    if len(free):
        dn_flat = dn.reshape(n, -1)
        lim_l, kind_l = limit.tolist(), kind.tolist()
        for i in range(int(free[-1]), -1, -1):
            nxt = lim_l[i + 1]
            if lim_l[i] < 0 and nxt >= 0 and kind_l[i + 1] < 0 and dn_flat[i, nxt]:
                lim_l[i], kind_l[i] = nxt, -1
        limit, kind = np.array(lim_l), np.array(kind_l)
    return _View(a, q, c, slack, rows.sample_offsets, limit, kind, xs, rows, rows.selection_codes[0])


def _envelopes(view: _View, xs: np.ndarray) -> np.ndarray:
    """At every interval's samples, shape (n, samples): the least upper bound on sdd where an upper
    bound binds, the greatest lower bound where a lower one does (with x(s) = ``xs``), the least
    bound on x alone where such a bound (a velocity limit) binds; nan where nothing binds."""
    if _kernel.KERNEL is not None:  # compiled (the same arithmetic; minima and maxima are exact)
        env = np.empty(np.shape(xs))
        _kernel.KERNEL.envelopes(np.ascontiguousarray(view.a), np.ascontiguousarray(view.q), np.ascontiguousarray(view.c),
                                 np.ascontiguousarray(xs, dtype=float), view.codes, view.limit.astype(float),
                                 view.kind.astype(float), env)
        return env
    a, q, c = view.a, view.q, view.c  # (n, f, k, 3)
    with np.errstate(divide="ignore", invalid="ignore"):
        b = (c - a * xs[:, None, :, None]) / q
        xb = c / a
    upper, lower, xonly = (m[:, :, None, :] for m in view.kinds)
    up = np.where(upper, b, np.inf).min(axis=(1, 3))
    lo = np.where(lower, b, -np.inf).max(axis=(1, 3))
    xo = np.where(xonly & (a > 0.0), xb, np.inf).min(axis=(1, 3))
    kind = view.kind[:, None]
    env = np.where(kind > 0, up, np.where(kind < 0, lo, xo))
    return np.where((view.limit[:, None] >= 0) & np.isfinite(env), env, np.nan)


def _fit(design: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Least-squares coefficients of ``design @ c = values`` for a stack of small problems."""
    if _kernel.KERNEL is not None and design.ndim == 3 and design.shape[2] == 3:
        out = np.empty((design.shape[0], 3))  # the normal equations, compiled (to rounding)
        _kernel.KERNEL.fit3(np.ascontiguousarray(design, dtype=float), np.ascontiguousarray(values, dtype=float), out)
        return out
    dt = np.swapaxes(design, 1, 2)
    return np.linalg.solve(dt @ design, (dt @ values[..., None]))[..., 0]


def _row_bound(view: _View, i: int, limit: int, kind: int, xs: np.ndarray) -> np.ndarray:
    """One limit's bound at interval i's samples: on sdd (kind +-1, with x = ``xs``) or on x (0)."""
    f, col = divmod(limit, 3)
    a, q, c = view.a[i, f, :, col], view.q[i, f, :, col], view.c[i, f, :, col]
    return c / a if kind == 0 else (c - a * xs) / q


def binding_shapes(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray,
                   fallback: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per interval, the slope ``w`` and curvature ``v`` of sdd along the limits that bind it.

    Where a bound on sdd binds: the quadratic through the envelope of those bounds at the
    sub-samples (the least upper bound where an upper bound binds, the greatest lower bound where
    a lower one does, with x from the profile ``(x, w, v)``), so that a sliver of a neighbouring
    limit's arc inside the interval is followed too. Where a bound on x alone binds (a velocity
    limit, ``x <= f(s)``): sdd = f'/2, whose slope is half the curvature of the parabola through
    the envelope of f. Elsewhere the ``fallback`` slope and no curvature. An interval at rest at
    one end (x = 0 there) takes the quadratic too where its sdd leaves (reaches) rest there, else
    the envelope's chord end to end; at rest at both ends, the chord. The rows have at least three
    sub-samples (``solve_chain`` refuses fewer).
    """
    view = _view(rows, x, w, v)
    if _kernel.KERNEL is not None:  # the envelopes, fits and rest rules below, compiled (the same formulas)
        out_w, out_v = np.array(fallback, dtype=float), np.empty(len(view.limit))
        _kernel.KERNEL.shapes_fit(rows.a, rows.sdd_coefficient, np.ascontiguousarray(rows.c), rows.blocks, rows.samples,
                                  view.xs, view.codes, view.limit.astype(float), view.kind.astype(float),
                                  np.ascontiguousarray(x, dtype=float), rows.sample_offsets, rows.grid, out_w, out_v)
        return out_w, out_v
    env = _envelopes(view, view.xs)  # (n, k)
    out_w, out_v = np.array(fallback, dtype=float), np.zeros(len(view.limit))
    ok = np.all(np.isfinite(env), axis=1)
    # Next to an interval bound by nothing (the profile between two arcs, or where a bound on sdd
    # turns singular, q -> 0) the envelope is no arc's: the fallback there.
    free = view.limit < 0
    ok[1:] &= ~free[:-1]
    ok[:-1] &= ~free[1:]
    d = view.d
    span = diff1(rows.grid)[:, None]
    chord = (env[:, -1] - env[:, 0]) / (d[:, -1] - d[:, 0])
    velocity = ok & (view.kind == 0)
    starts, ends = x[:-1] <= 0.0, x[1:] <= 0.0  # at rest at an end: x vanishes there
    straight = ok & (view.kind != 0) & starts & ends
    bent = ok & (view.kind != 0) & ~straight
    out_w[straight] = chord[straight]
    if velocity.any():  # x = A + B d + C d^2 along the velocity limit: sdd = B / 2 + C d
        dv = d[velocity]
        out_w[velocity] = _fit(np.stack([np.ones_like(dv), dv, dv * dv], axis=2), env[velocity])[:, 2]
    if bent.any():
        _, y1, _, y2 = shape_terms(d[bent], span[bent])
        coef = _fit(np.stack([np.ones_like(y1), y1, y2], axis=2), env[bent])
        out_w[bent], out_v[bent] = coef[:, 1], coef[:, 2]
        # At rest at an end the curved sdd must leave (reach) rest there: positive at a start from
        # rest, negative at an end at rest (OptimalProfile refuses it otherwise); else the chord.
        unsafe = bent & rest_ends_held(x, out_w, out_v, span[:, 0])[0]
        out_w[unsafe], out_v[unsafe] = chord[unsafe], 0.0
    return out_w, out_v


def _continued_x(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray | None, i: int, s: np.ndarray) -> np.ndarray:
    """Interval ``i``'s polynomial x(s) evaluated (continued) at ``s``."""
    g = rows.grid
    span = g[i + 1] - g[i]
    u = (x[i + 1] - x[i]) / (2.0 * span)
    d = s - g[i]
    x1, _, x2, _ = shape_terms(d, span)
    return x[i] + 2.0 * u * d + w[i] * x1 + (0.0 if v is None else v[i] * x2)


def switch_points(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
    """Path coordinates where the binding limit changes between consecutive intervals.

    For intervals i, i+1 bound by different limits A and B the switch is found over the
    sub-samples of both, by the sign change of a gap (then the quadratic through three samples
    around it). The profile is least accurate right at a switch (what moving a gridpoint there
    mends), so x there is the polynomial of the arc's own side continued: of interval i-1 on an
    accelerating arc, of interval i+2 on a braking one (where those follow the same limit).

    * two upper (two lower) bounds on sdd: where the bounds cross, ``(c_A - a_A x) / q_A =
      (c_B - a_B x) / q_B``;
    * accelerating to braking: where the two continued x meet;
    * an accelerating arc reaching a velocity limit ``x <= f(s)``: where its x meets f; leaving
      one onto a braking arc: where that arc's x meets f; one velocity limit to another: where
      the two f cross.

    Other changes (onto an accelerating arc, off a braking one) are tangent, without a kink of
    the kind a gridpoint mends, and pairs with no single crossing are left alone.
    """
    n = len(rows.grid) - 1
    view = _view(rows, x, w, v)
    if _kernel.KERNEL is not None:  # compiled: the same rules and formulas
        as_doubles = np.ascontiguousarray
        return np.asarray(_kernel.KERNEL.switch_points(
            rows.a, rows.sdd_coefficient, as_doubles(rows.c), rows.samples, view.limit.astype(float), view.kind.astype(float),
            as_doubles(x, dtype=float), as_doubles(w, dtype=float), None if v is None else as_doubles(v, dtype=float),
            rows.grid, rows.sample_offsets), dtype=float)
    lim, kind = view.limit.tolist(), view.kind.tolist()  # Python ints: the loop reads them one by one
    s = rows.grid[:-1, None] + view.d  # (n, k)
    out = []
    bound = [i for i, limit in enumerate(lim) if limit >= 0]
    with np.errstate(divide="ignore", invalid="ignore"):  # (a bound's q or a where it vanishes: not finite, skipped)
        for i, j in zip(bound[:-1], bound[1:]):
            if j - i > 2 or lim[i] == lim[j]:
                continue  # (one unbound interval between is the switch's own: its sdd fits neither arc)
            ka, kb = kind[i], kind[j]
            span_idx = list(range(i, j + 1))
            pts = np.concatenate([s[span_idx[0]]] + [s[t][1:] for t in span_idx[1:]])
            left = i - 1 if i >= 1 and lim[i - 1] == lim[i] else i
            right = j + 1 if j + 1 <= n - 1 and lim[j + 1] == lim[j] else j
            k = len(s[i])

            def on_both(limit, kk, xe, span_idx=span_idx, k=k):
                """A limit's bound over the samples of intervals i..j (x = xe there)."""
                parts = [_row_bound(view, t, limit, kk, xe[r * (k - 1): r * (k - 1) + k]) for r, t in enumerate(span_idx)]
                return np.concatenate([parts[0]] + [p[1:] for p in parts[1:]])

            if ka == kb and ka != 0:
                xe = _continued_x(rows, x, w, v, left if ka > 0 else right, pts)
                gap = on_both(lim[i], ka, xe) - on_both(lim[j], kb, xe)
            elif ka > 0 and kb < 0:
                gap = _continued_x(rows, x, w, v, left, pts) - _continued_x(rows, x, w, v, right, pts)
            elif ka > 0 and kb == 0:
                gap = on_both(lim[j], 0, pts) - _continued_x(rows, x, w, v, left, pts)
            elif ka == 0 and kb < 0:
                gap = on_both(lim[i], 0, pts) - _continued_x(rows, x, w, v, right, pts)
            elif ka == 0 and kb == 0:
                gap = on_both(lim[i], 0, pts) - on_both(lim[j], 0, pts)
            else:
                continue
            if not np.all(np.isfinite(gap)):
                continue
            change = np.nonzero(np.sign(gap[:-1]) * np.sign(gap[1:]) < 0.0)[0]
            if len(change) != 1:
                continue
            at = int(change[0])
            root = pts[at] + (pts[at + 1] - pts[at]) * gap[at] / (gap[at] - gap[at + 1])
            lo = min(max(at - 1, 0), len(pts) - 3)  # the quadratic through three samples around it
            roots = [r + root for r in _quadratic_roots(pts[lo:lo + 3] - root, gap[lo:lo + 3])]
            roots = [r for r in roots if pts[at] <= r <= pts[at + 1]]
            out.append(float(roots[0]) if len(roots) == 1 else root)
    return np.asarray(out, dtype=float)


def _quadratic_roots(z: np.ndarray, g: np.ndarray) -> list[float]:
    """The real roots of the quadratic through the three points ``(z_m, g_m)`` (Newton's divided
    differences; the stable form of the quadratic formula); of the line where it is one."""
    z0, z1, z2 = (float(v) for v in z)
    g0, g1, g2 = (float(v) for v in g)
    f01, f12 = (g1 - g0) / (z1 - z0), (g2 - g1) / (z2 - z1)
    a = (f12 - f01) / (z2 - z0)
    b = f01 - a * (z0 + z1)
    c = g0 - f01 * z0 + a * z0 * z1
    if a == 0.0:
        return [] if b == 0.0 else [-c / b]
    disc = b * b - 4.0 * a * c
    if disc < 0.0:
        return []
    q = -0.5 * (b + math.copysign(math.sqrt(disc), b))
    return [q / a] if q == 0.0 else [q / a, c / q]


def aligned_grid(grid: np.ndarray, points: np.ndarray) -> np.ndarray:
    """``grid`` with the gridpoint nearest to each of ``points`` moved onto it, where that keeps
    every interval at least :data:`MIN_SPACING` of the uniform spacing (the ends never move)."""
    g = np.array(grid, dtype=float)
    h = (g[-1] - g[0]) / (len(g) - 1)
    for p in points:
        i = int(np.argmin(np.abs(g - p)))
        if 0 < i < len(g) - 1 and p - g[i - 1] >= MIN_SPACING * h and g[i + 1] - p >= MIN_SPACING * h:
            g[i] = p
    return g

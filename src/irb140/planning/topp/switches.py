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

The passes over the rows (the slack at a profile, the selection of the binding limit, the
envelopes and their fits, the search for the switches) are the numeric core's
(``src/irb140/core/planner.c``); this module says what they are and asks for them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irb140.binding import core
from irb140.planning.topp.reachability import StageRows

#: A row binds when its slack is below this (row units: each row scaled to ``|a| + |b| = 1``).
ACTIVE = 1e-6
#: A moved gridpoint keeps at least this fraction of the uniform spacing to its neighbours.
MIN_SPACING = 0.5


def _doubles(values) -> np.ndarray | None:
    return None if values is None else np.ascontiguousarray(values, dtype=float)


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


def _view(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray | None = None) -> _View:
    """The rows at the profile ``(x, w, v)`` and, per interval, the limit that binds it (-1 where
    none binds: at rest or inside every limit).

    Of the limits that bind somewhere in an interval (slack within :data:`ACTIVE`), the one
    nearest its bound across the interval (at a switch one limit binds the whole interval and the
    next one touches at its end); the velocity rows between sub-samples bind x alone, as the
    velocity limit's joint. An interval bound by no row of its own just before a braking arc is on
    that arc (the forward pass lands on the next set's top there): it gets that arc's limit (on sl
    this took the period error at 200 intervals from 2.4e-6 to 2.6e-8)."""
    n, k = len(rows.grid) - 1, rows.samples
    shape = (n, -1, k, 3)
    a, c = rows.a[:, : rows.blocks].reshape(shape), rows.c[:, : rows.blocks].reshape(shape)
    q = rows.sdd_coefficient[:, : rows.blocks].reshape(shape)
    slope, curve = rows.shift_basis
    slack_all, xs = np.empty(rows.a.shape), np.empty((n, k))
    core.profile_slack(
        rows.a,
        rows.b,
        _doubles(rows.c),
        rows.curved_c,
        rows.blocks,
        slope,
        curve,
        _doubles(x),
        _doubles(w),
        _doubles(v),
        rows.grid,
        rows.sample_offsets,
        slack_all,
        xs,
    )
    limit, kind = core.binding_limits(slack_all, *rows.selection_codes, k, ACTIVE)
    return _View(
        a,
        q,
        c,
        slack_all[:, : rows.blocks].reshape(shape),
        rows.sample_offsets,
        np.array(limit),
        np.array(kind),
        xs,
        rows,
        rows.selection_codes[0],
    )


def _envelopes(view: _View, xs: np.ndarray) -> np.ndarray:
    """At every interval's samples, shape (n, samples): the least upper bound on sdd where an upper
    bound binds, the greatest lower bound where a lower one does (with x(s) = ``xs``), the least
    bound on x alone where such a bound (a velocity limit) binds; nan where nothing binds."""
    env = np.empty(np.shape(xs))
    core.envelopes(
        _doubles(view.a),
        _doubles(view.q),
        _doubles(view.c),
        _doubles(xs),
        view.codes,
        view.limit.astype(float),
        view.kind.astype(float),
        env,
    )
    return env


def binding_shapes(
    rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray, fallback: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Per interval, the slope ``w`` and curvature ``v`` of sdd along the limits that bind it.

    Where a bound on sdd binds: the quadratic through the envelope of those bounds at the
    sub-samples (the least upper bound where an upper bound binds, the greatest lower bound where
    a lower one does, with x from the profile ``(x, w, v)``), so that a sliver of a neighbouring
    limit's arc inside the interval is followed too. Where a bound on x alone binds (a velocity
    limit, ``x <= f(s)``): sdd = f'/2, whose slope is half the curvature of the parabola through
    the envelope of f. Elsewhere (next to an interval bound by nothing, or where the envelope is
    not finite) the ``fallback`` slope and no curvature. An interval at rest at one end (x = 0
    there) takes the quadratic too where its sdd leaves (reaches) rest there, else the envelope's
    chord end to end; at rest at both ends, the chord. The rows have at least three sub-samples
    (``solve_chain`` refuses fewer).
    """
    view = _view(rows, x, w, v)
    out_w, out_v = np.array(fallback, dtype=float), np.empty(len(view.limit))
    core.shapes_fit(
        rows.a,
        rows.sdd_coefficient,
        _doubles(rows.c),
        rows.blocks,
        rows.samples,
        view.xs,
        view.codes,
        view.limit.astype(float),
        view.kind.astype(float),
        _doubles(x),
        rows.sample_offsets,
        rows.grid,
        out_w,
        out_v,
    )
    return out_w, out_v


def switch_points(rows: StageRows, x: np.ndarray, w: np.ndarray, v: np.ndarray | None = None) -> np.ndarray:
    """Path coordinates where the binding limit changes between consecutive intervals.

    For intervals i, i+1 bound by different limits A and B (at most one unbound interval
    between) the switch is found over the sub-samples of both, by the sign change of a gap (then
    the quadratic through three samples around it). The profile is least accurate right at a
    switch (what moving a gridpoint there mends), so x there is the polynomial of the arc's own
    side continued: of interval i-1 on an accelerating arc, of interval i+2 on a braking one
    (where those follow the same limit).

    * two upper (two lower) bounds on sdd: where the bounds cross, ``(c_A - a_A x) / q_A =
      (c_B - a_B x) / q_B``;
    * accelerating to braking: where the two continued x meet;
    * an accelerating arc reaching a velocity limit ``x <= f(s)``: where its x meets f; leaving
      one onto a braking arc: where that arc's x meets f; one velocity limit to another: where
      the two f cross.

    Other changes (onto an accelerating arc, off a braking one) are tangent, without a kink of
    the kind a gridpoint mends, and pairs with no single crossing are left alone.
    """
    view = _view(rows, x, w, v)
    return np.asarray(
        core.switch_points(
            rows.a,
            rows.sdd_coefficient,
            _doubles(rows.c),
            rows.samples,
            view.limit.astype(float),
            view.kind.astype(float),
            _doubles(x),
            _doubles(w),
            _doubles(v),
            rows.grid,
            rows.sample_offsets,
        ),
        dtype=float,
    )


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

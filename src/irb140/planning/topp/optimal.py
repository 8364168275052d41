"""Time-optimal velocity profiles along a path, under joint velocity, acceleration, torque and tool limits.

:func:`solve` and :func:`solve_chain` plan on the discretised problem of
:mod:`irb140.planning.topp.reachability` (reachability analysis with exact stage sets, limits imposed on
whole intervals) and refine it until the limits hold between the sub-samples too. Then they
shape sdd along s on each interval (:data:`SLOPE_PASSES`): first linear, its slope from the
first-order solution (second order in the interval); then, with gridpoints moved onto the
switches of the binding limit (where sdd has a kink) and sdd of degree two following the
binding limits (:mod:`irb140.planning.topp.switches`), third order away from the switches.
Every profile is checked on a dense grid (:data:`SLOPE_CHECK_POINTS` per interval, more on coarse grids) with
the formulas of :mod:`irb140.planning.topp.limit_ratios`, and between its points (each limit's
quadratic through three of them, :func:`_interval_peaks`), before it is kept. The profile, :class:`OptimalProfile`,
is ``sd = sqrt(x(s))`` with ``x`` piecewise cubic (piecewise linear where the shapes are zero).
"""

from __future__ import annotations

import logging
import math
import time
from dataclasses import dataclass

import numpy as np

from irb140.binding import core
from irb140.errors import InfeasibleError, ProfileError
from irb140.model.dynamics import path_dynamics
from irb140.path.joint_path import JointPath
from irb140.planning.topp.profile import (  # noqa: F401  (the profile and its limits, re-exported)
    CURVED_STEP,
    GAUSS_T,
    GAUSS_W,
    REST_STEP,
    OptimalProfile,
    PathLimits,
    linear_period,
)
from irb140.planning.topp.reachability import (
    StageRows,
    backward,
    chain_optimum,
    diff1,
    end_bound,
    forward,
    reversal_points,
    stage_rows,
    with_slopes,
)
from irb140.planning.topp.switches import aligned_grid, binding_shapes, switch_points
from irb140.tolerances import MARGIN, REST, SET_REL

__all__ = [
    "DEFAULT_INTERVALS",
    "DEFAULT_SUBDIVISIONS",
    "REFINEMENTS",
    "SLOPE_PASSES",
    "OptimalProfile",
    "PathLimits",
    "solve",
    "solve_chain",
]

#: Default grid: intervals N and sub-intervals per interval where the limits are imposed.
DEFAULT_INTERVALS = 200
DEFAULT_SUBDIVISIONS = 2

#: Re-solves with rows tightened where a limit rises above its bound between sub-samples.
REFINEMENTS = 3

#: Passes that shape sdd along s on each interval (0: constant sdd per interval, first order; 1:
#: linear, its slope from the first-order solution, second order; more: then gridpoints onto the
#: switches and ``SLOPE_PASSES - 1`` passes with sdd of degree two along the binding limits, the
#: last of them refined and checked densely). A shaped profile is kept only if it is shorter.
SLOPE_PASSES = 4

_log = logging.getLogger(__name__)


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
        Passes that shape sdd along s on each interval (default :data:`SLOPE_PASSES`; 0: constant
        sdd per interval, the first-order discretisation; 1: linear; more: with the grid's
        switches aligned and sdd of degree two, see :data:`SLOPE_PASSES`).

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
    chain = _Chain(pieces, limits, start, end, intervals, subdivisions, junctions or ["continuous"] * (len(pieces) - 1))
    best_period, grids, xs, ws, vs = min(chain.candidates(slope_passes), key=lambda c: c[0])
    _check_rests(grids, xs, best_period)
    elapsed = time.perf_counter() - t0
    return [
        OptimalProfile(
            tuple(g.tolist()),
            tuple(x.tolist()),
            elapsed / len(pieces),
            limits,
            None if not np.any(w) else tuple(w.tolist()),
            v=None if not np.any(v) else tuple(v.tolist()),
        )
        for g, x, w, v in zip(grids, xs, ws, vs)
    ]


class _Chain:
    """The discretised problem of a chain of pieces and the ways of planning on it: the grids,
    their stage rows (friction's torque linearised, :data:`FRICTION_ROUNDS`), and the passes
    of :func:`solve_chain` (``grids``, ``rows`` and ``structures`` change as gridpoints move)."""

    def __init__(self, pieces, limits: PathLimits, start, end, intervals: int, subdivisions: int, junctions):
        self.pieces, self.limits, self.start, self.end = pieces, limits, start, end
        self.intervals, self.subdivisions, self.junctions = intervals, subdivisions, junctions
        self.grids = [np.linspace(s_range[0], s_range[1], intervals + 1) for _, s_range in pieces]
        self.rows = [stage_rows(jp, grid, subdivisions, limits) for (jp, _), grid in zip(pieces, self.grids)]
        # Tool-speed ratio at each junction: x_next_start = x_end * scale.
        self.scales = [
            (jp_a.path.speed(ra[1]) / jp_b.path.speed(rb[0])) ** 2
            for (jp_a, ra), (jp_b, rb) in zip(pieces[:-1], pieces[1:])
        ]
        self.caps = [end_bound(jp, s_range[1], limits) for jp, s_range in pieces]
        self.structures = [_structure(r) for r in self.rows]  # the refinement and the slopes change only c
        self.linear_at = [None] * len(pieces)  # where viscous friction's torque is linearised: (grid, x)
        self.dense_path: dict = {}  # the path at each grid's dense points, sampled once
        # Where a joint reverses, Coulomb friction's torque jumps: a gridpoint there (when the grid
        # is aligned) lets the rows on either side take their own sign.
        self.reversals = [np.zeros(0)] * len(pieces)
        if limits.friction and limits.tau_max is not None:
            self.reversals = [reversal_points(jp, s_range) for jp, s_range in pieces]
            self._linearise_friction()

    def _linearise_friction(self) -> None:
        """Bounded by its largest value the viscous torque gives away up to ~10 % of the limit at
        low speed; linearised at the last solution, to a fixed point, it is exact there."""
        for _ in range(FRICTION_ROUNDS):
            try:
                xs = self._solve(self.rows)[0]
            except InfeasibleError:
                break  # the request itself: the passes say why
            self.linear_at = [(g, x) for g, x in zip(self.grids, xs)]
            self.rows = [
                stage_rows(jp, g, self.subdivisions, self.limits, at)
                for (jp, _), g, at in zip(self.pieces, self.grids, self.linear_at)
            ]
            self.structures = [_structure(r) for r in self.rows]

    def _solve(self, rows, start_value=None, previous=None, changed=None, exact=False):
        return _solve_rows(
            self.structures,
            rows,
            self.grids,
            self.caps,
            self.scales,
            self.junctions,
            self.start if start_value is None else start_value,
            self.end,
            previous,
            changed,
            exact,
        )

    def refined(self, start_value, base, strict=False, resume=None, exact=False):
        """x at the gridpoints, refined until the limits hold between sub-samples, with the rows
        imposed last and their passes; with ``strict``, x is None when the refinement cap leaves an
        excess (without, the last x: :meth:`held`'s dense check judges it). ``resume``:
        ``(imposed, passes, changed)`` to go on from tighter rows than ``base`` whose passes differ
        from ``passes`` only at the stages ``changed``."""
        imposed, passes, changed = (base, None, None) if resume is None else resume
        cap = 2 * REFINEMENTS if strict else REFINEMENTS
        for solves in range(cap + 1):
            try:
                xs, passes = self._solve(imposed, start_value, passes, changed, exact)
            except _StartOutOfRange:
                raise
            except InfeasibleError:
                if solves == 0 and resume is None:
                    raise  # the untightened rows: the request itself
                # The rows tightened where a limit rose between sub-samples left no profile: the
                # grid is too coarse for a limit that changes steeply (near a singular point).
                raise _CoarseGrid(
                    _coarse_message(self.grids, "the limits cannot be held between its sub-samples")
                ) from None
            excess = [_excess(r, x) for r, x in zip(base, xs)]
            if all(e is None for e in excess):
                return xs, imposed, passes
            if solves == cap:
                if strict:
                    return None, imposed, passes
                # Above the planned bounds between sub-samples, perhaps within the margin of the
                # true limits: the dense check that follows (:meth:`held`) decides.
                stages = sum(int(e.any(axis=1).sum()) for e in excess if e is not None)
                _log.debug(
                    "time-optimal profile: %d stages above their planned bounds after %d refinements", stages, cap
                )
                return xs, imposed, passes
            imposed = [r if e is None else r.with_c(r.c - e) for r, e in zip(imposed, excess)]
            changed = [np.zeros(0, dtype=int) if e is None else np.nonzero(e.any(axis=1))[0] for e in excess]
        return xs, imposed, passes

    def held(self, base, shapes, strict):
        """``(x, period)`` of the profile planned on the rows ``base`` (with the shapes ``(w, v)``
        they were shifted by, or None: constant sdd), refined and checked densely. Where the dense
        check finds a limit above its bound (the rows' three-point model of each limit is not exact:
        on a coarse grid, and where x is not linear between sub-samples), that stage's rows are
        tightened by the excess and the profile planned again, at most :data:`DENSE_RETRIES` times.
        With ``strict``, None where the refinement or the retries leave an excess (or the shapes
        give no profile); without, the last plan where it is within the true limits (inside their
        margin only), else :class:`_CoarseGrid`: a plan never breaks a limit."""
        resume = None
        for retry in range(DENSE_RETRIES + 1):
            trial, imposed_last, passes_last = self.refined(
                self.start, base, strict=strict, resume=resume, exact=shapes is None
            )
            if trial is None:  # a pass is kept only when every limit holds between the sub-samples too
                return None
            if shapes is None:
                profiles = [OptimalProfile(tuple(g.tolist()), tuple(x.tolist())) for g, x in zip(self.grids, trial)]
            else:
                try:
                    profiles = [
                        OptimalProfile(tuple(g.tolist()), tuple(x.tolist()), w=tuple(w.tolist()), v=tuple(v.tolist()))
                        for g, x, w, v in zip(self.grids, trial, *shapes)
                    ]
                except ProfileError:  # a curved interval at rest that would not leave rest: not this shape
                    return None
            over = [
                _dense_excess(jp, prof, self.limits, self.dense_path) for (jp, _), prof in zip(self.pieces, profiles)
            ]
            if all(o is None for o in over):
                return trial, sum(prof.period() for prof in profiles)
            if retry == DENSE_RETRIES:
                if strict:
                    return None
                worst = max(float(o.max()) for o in over if o is not None) - MARGIN  # above the true limit
                if worst > 0.0:  # a plan never breaks a limit
                    raise _CoarseGrid(
                        _coarse_message(
                            self.grids,
                            f"a limit still rises {worst:.1e} of it above its true value between the sub-samples "
                            f"after {DENSE_RETRIES} re-plans",
                        )
                    )
                _log.debug("time-optimal profile: within the limits, inside their %.0e margin", MARGIN)
                return trial, sum(prof.period() for prof in profiles)
            # Tighten base and imposed rows alike, and go on from the last passes (only those stages
            # change): by 1.5 times the excess, twice that on the rows of a squared rate (velocity).
            cut = [
                None if o is None else 1.5 * o[:, None] * b.limit / b.scale * np.where(b.squared, 2.0, 1.0)
                for b, o in zip(base, over)
            ]
            base = [b if d is None else b.with_c(b.c - d) for b, d in zip(base, cut)]
            imposed_next = [r if d is None else r.with_c(r.c - d) for r, d in zip(imposed_last, cut)]
            changed = [np.zeros(0, dtype=int) if o is None else np.nonzero(o > 0.0)[0] for o in over]
            resume = imposed_next, passes_last, changed

    def first_order(self):
        """``(x, period)`` of the first-order profile, refined and checked densely (the fallback, and
        the whole plan without slope passes)."""
        try:
            return self.held(self.rows, None, False)
        except _StartOutOfRange as err:
            # The refinement only shrinks the sets: the largest feasible start is where "boundary" starts.
            top = math.sqrt(self.refined("boundary", self.rows)[0][0][0])
            raise InfeasibleError(
                f"start velocity {float(self.start):.6g} is infeasible: the feasible range is "
                f"[{err.lowest:.6g}, {top:.6g}] (the largest value that can still be braked is {top:.6g})"
            ) from None

    def _shifted(self, trial_w, trial_v):
        return [with_slopes(r, w, v) for r, w, v in zip(self.rows, trial_w, trial_v)]

    def attempt(self, trial_w, trial_v):
        """``(x, period)`` of the profile with these shapes, refined, or None unless every limit
        holds densely (:meth:`held`, strict)."""
        try:
            return self.held(self._shifted(trial_w, trial_v), (trial_w, trial_v), True)
        except (InfeasibleError, _CoarseGrid):
            return None

    def plain(self, trial_w, trial_v, exact=False):
        """x with these shapes, planned without refinement or dense check (for the next shapes)."""
        return self._solve(self._shifted(trial_w, trial_v), exact=exact)[0]

    def candidates(self, slope_passes: int) -> list:
        """``(period, grids, x, w, v)`` of every plan made in full and checked densely: the
        first-order one without slope passes; with them, the shaped ones (and the first-order
        one where it could win)."""
        zeros = [np.zeros(len(g) - 1) for g in self.grids]
        candidates: list = []
        if slope_passes == 0:
            xs, period = self.first_order()
            return [(period, self.grids, xs, zeros, zeros)]
        try:
            x0 = self.plain(zeros, zeros, exact=True)
        except _StartOutOfRange:
            self.first_order()  # raises the full message
            raise
        # sdd linear on each interval, its slope van Leer's limited mean of the neighbouring
        # differences of the first-order solution (zero at an extremum): a second-order time law.
        w1 = [_slopes(g, x) for g, x in zip(self.grids, x0)]
        uniform = self.grids, self.rows, self.structures
        lower = math.inf  # the period of that pass without refinement: no refined plan beats it
        cur = None
        if slope_passes > 1:
            try:
                x1 = self.plain(w1, zeros)
                cur = x1, w1, zeros, self.rows
                lower = sum(linear_period(g, x, w) for g, x, w in zip(self.grids, x1, w1))
            except InfeasibleError:
                cur = None
            except ProfileError:  # slopes that would not leave or reach rest at an end: no bound
                pass
        if cur is not None:
            self._aligned_rounds(cur, slope_passes, candidates)
        if not candidates or not candidates[-1][0] < lower:
            self.grids, self.rows, self.structures = uniform
            got = self.attempt(w1, zeros)
            if got is not None:
                candidates.append((got[1], self.grids, got[0], w1, zeros))
            else:
                xs, period = self.first_order()
                candidates.append((period, self.grids, xs, zeros, zeros))
        # The shapes can lose to constant sdd where the binding limits change abruptly between
        # gridpoints (near a zero-inertia point on a coarse grid). The refinement only tightens, so
        # the unrefined first-order pass's period bounds the refined one's from below: plan that
        # one in full only where it could win.
        best = min(c[0] for c in candidates)
        first_bound = sum(linear_period(g, x, z) for g, x, z in zip(uniform[0], x0, zeros))
        if first_bound < best:
            self.grids, self.rows, self.structures = uniform
            xs, period = self.first_order()
            candidates.append((period, self.grids, xs, zeros, zeros))
        return candidates

    def _aligned_rounds(self, cur, slope_passes: int, candidates: list) -> None:
        """Rounds of: gridpoints moved onto the switches of the binding limits (where sdd has a
        kink), and passes whose sdd follows the binding limits' envelope, slope and curvature
        (switches.py): a third-order time law away from the switches. The passes before a round's
        last only bring the shapes closer; the last is planned and checked in full (and where it
        fails its checks, as on coarse grids it can, the pass before it); each round's plan joins
        ``candidates`` where it is shorter than the last."""
        for _ in range(ALIGN_ROUNDS):
            x_c, w_c, v_c, un_c = cur
            moved = [
                aligned_grid(g, np.concatenate([switch_points(un, x, w, v), rev]))
                for g, un, x, w, v, rev in zip(self.grids, un_c, x_c, w_c, v_c, self.reversals)
            ]
            if any(not np.array_equal(a, b) for a, b in zip(moved, self.grids)):
                self.rows = [
                    r if np.array_equal(a, b) else stage_rows(jp, a, self.subdivisions, self.limits, at)
                    for (jp, _), r, a, b, at in zip(self.pieces, self.rows, moved, self.grids, self.linear_at)
                ]
                self.grids, self.structures = moved, [_structure(r) for r in self.rows]
                un_c = self.rows  # x and shapes carried over to the moved grid (the same intervals)
            got = None
            earlier = None  # the shapes of the last pass that planned
            for p in range(slope_passes - 1):
                shapes = [
                    binding_shapes(un, x, w, v, _slopes(g, x))
                    for un, x, w, v, g in zip(un_c, x_c, w_c, v_c, self.grids)
                ]
                w_c, v_c = [sh[0] for sh in shapes], [sh[1] for sh in shapes]
                if p < slope_passes - 2:
                    try:
                        x_c, un_c = self.plain(w_c, v_c), self.rows
                        earlier = w_c, v_c
                    except InfeasibleError:
                        break
                else:
                    got = self.attempt(w_c, v_c)
                    if got is None and earlier is not None:
                        w_c, v_c = earlier
                        got = self.attempt(w_c, v_c)
            if got is None or (candidates and not got[1] < candidates[-1][0]):
                return
            candidates.append((got[1], self.grids, got[0], w_c, v_c))
            # The next round's shapes come from this refined x against the untightened rows (the
            # refinement tightens them by little more than the planning margin).
            cur = got[0], w_c, v_c, self.rows


def _check_rests(grids, xs, period: float) -> None:
    """Inside a segment the optimum never rests (every velocity bound is positive there: the path
    keeps off singular points). A plan at rest there is the greedy pass's artifact: a velocity limit
    that falls steeply over a coarse interval, whose x, linear there, can only follow it by dropping
    to rest at the interval's start (a higher x_i forcing a lower x_i+1). Passing through rest, the
    motion goes on (a warning); at rest over a whole interval, or where shaped x would dip to rest
    inside one, it never gets to the end (:class:`_CoarseGrid`)."""
    for k, (g, x) in enumerate(zip(grids, xs)):
        top = float(np.max(x))
        if not top > 0.0:
            raise _CoarseGrid(_coarse_message(grids, f"the profile cannot leave rest on segment {k}"))
        still = x <= STUCK * top
        resting = np.nonzero(still[:-1] & still[1:])[0]  # intervals at rest at both ends
        if len(resting) or not math.isfinite(period):
            at = f" at s = {float(g[resting[0]]):.6g}" if len(resting) else ""
            raise _CoarseGrid(
                _coarse_message(grids, f"the profile comes to rest inside segment {k}{at} and never reaches its end")
            )
        inside = np.nonzero(still[1:-1])[0]
        if len(inside):
            _log.warning(
                "time-optimal profile: segment %d comes to rest at s = %.6g and moves on (%s)",
                k,
                float(g[1 + inside[0]]),
                _coarse_message(grids, "a stop the optimum does not make"),
            )


#: Solves whose x the viscous friction's torque is linearised at, each on the rows of the one
#: before (the first on rows with the viscous torque at its largest): with friction and torque limits.
FRICTION_ROUNDS = 2

#: The shape passes start from the first-order problem's exact optimum
#: (:func:`~irb140.planning.topp.reachability.chain_optimum`), not the greedy pass's x: there the
#: greedy loses up to 27 % on coarse grids (vc under torque limits at 16 intervals) and up to
#: 2.8e-3 on fine ones (hc under low torque limits with friction at 150 intervals), and its
#: unrefined period bounds the first-order plan's from below (the default is never the slower):
#: about 1.5 ms a plan at 200 intervals. A first-order plan (``slope_passes = 0``) is that optimum.
#: Rounds of moving gridpoints onto the binding limits' switches, each followed by the shape
#: passes (a second round places them about 6x closer, for 1.5x less period error at 2x the time).
ALIGN_ROUNDS = 1

#: Re-plans of a shape pass whose dense check found a limit above its bound (rows tightened there;
#: each cut takes the excess down about tenfold: on hc under torque limits at 50 intervals the
#: fourth plan passes where two retries fell back to the first-order profile).
DENSE_RETRIES = 4

#: Points per interval of the dense check a profile must pass (the rows' three-point model of each
#: limit is not exact between sub-samples, nor where x is not linear there).
SLOPE_CHECK_POINTS = 16

#: Points of the dense check per path at the least: on a grid coarser than ``CHECK_POINTS_TOTAL /
#: SLOPE_CHECK_POINTS`` (50) intervals each interval takes more, for the model between them to stay
#: as close (on vc under torque limits at 12 intervals a joint velocity peaked 1.7e-6 above its
#: bound between points 0.033 rad apart, where the quadratic through them saw it below).
CHECK_POINTS_TOTAL = 800


def _check_points(intervals: int) -> int:
    """Points per interval of the dense check on a grid of ``intervals`` intervals (at least
    :data:`SLOPE_CHECK_POINTS`, and :data:`CHECK_POINTS_TOTAL` on the whole grid)."""
    return max(SLOPE_CHECK_POINTS, -(-CHECK_POINTS_TOTAL // intervals))


def _dense_excess(jp, prof: OptimalProfile, limits: PathLimits, cache: dict | None = None) -> np.ndarray | None:
    """Per interval, how far the limits rise above ``1 - MARGIN`` of their true values (a fraction
    of them) where some limit comes within a tenth of :data:`MARGIN` of its true value, on
    :func:`_check_points` + 1 points per interval, its ends included, and between them: each
    limit's ratio is modelled through every three consecutive points by their quadratic
    (:func:`_interval_peaks`; on the four benchmark cases at 50 to 200 intervals it finds the
    largest ratio of a grid 25 times finer to 1.1e-7, where the points alone missed up to 1.1e-4);
    None where every limit holds. ``cache`` keeps the path's derivatives at those points per grid
    (a check repeated on one grid samples the path once)."""
    from irb140.planning.topp.limit_ratios import ratio_table

    g = np.asarray(prof.grid)
    points = _check_points(len(g) - 1)
    s = _dense_points(g, points)
    key = (id(jp), g.tobytes())
    entry = None if cache is None else cache.get(key)
    if entry is None:
        derivatives = jp.sample3(s) if limits.smooth else jp.sample(s)
        # The torques' path coefficients depend on the path alone: kept with the derivatives.
        dynamics = np.stack(path_dynamics(jp.params, *derivatives[:3])) if limits.tau_max is not None else None
        entry = derivatives, dynamics
        if cache is not None:
            cache[key] = entry
    derivatives, dynamics = entry
    per = _interval_peaks(ratio_table(jp, prof, limits, s, derivatives, dynamics)[1], points)
    if not per.max() > 1.0 - 0.1 * MARGIN:
        return None
    return np.where(per > 1.0 - 0.1 * MARGIN, per - (1.0 - MARGIN), 0.0)


def _interval_peaks(ratios: np.ndarray, points: int) -> np.ndarray:
    """Per interval, the largest of the limits' ratios (shape (limits, intervals (points + 1)), each
    interval's points consecutive) at the points and between them: through every three consecutive
    points of one limit in one interval, the quadratic they define, its vertex where that is a
    maximum between the outer two (the error is third order in the spacing; sdd jumps at the
    gridpoints, so the model stays inside each interval; the numeric core's). Shape (intervals,)."""
    ratios = np.ascontiguousarray(ratios, dtype=float)
    out = np.empty(ratios.shape[1] // (points + 1))
    core.interval_peaks(ratios, points, out)
    return out


def _dense_points(grid: np.ndarray, points: int) -> np.ndarray:
    """``points + 1`` path coordinates in every interval of ``grid``, its ends included: the last a
    hair (1e-12 of the interval, and at least the next float down) inside it, so that the profile
    is evaluated there on that interval (sdd jumps at a gridpoint), and the first 1e-9 of it inside
    (Coulomb friction's torque jumps where a joint reverses, which may be a gridpoint), shape
    ``(n (points + 1),)``."""
    g = np.asarray(grid, dtype=float)
    frac = np.linspace(0.0, 1.0, points + 1)
    frac[0] = 1e-9  # inside too: at a joint's reversal on a gridpoint, the interval's own sign of friction
    frac[-1] = 1.0 - 1e-12
    s = g[:-1, None] + diff1(g)[:, None] * frac[None, :]
    # On a fine grid 1e-12 of an interval is below the spacing of floats there: the point would
    # round onto the next gridpoint and take the next interval's sdd.
    s[:, -1] = np.minimum(s[:, -1], np.nextafter(g[1:], -np.inf))
    return s.ravel()


def _slopes(grid: np.ndarray, x: np.ndarray) -> np.ndarray:
    """Per interval, the slope of sdd in s: van Leer's harmonic mean of the differences of the
    intervals' mean sdd with their neighbours (zero where they differ in sign); the two end
    intervals take the difference with their one neighbour.

    The ends matter most: a profile starting (or ending) at rest has ``x = sd^2`` of the order of
    the first interval's length there, so a zero slope in the first interval is a first-order
    *relative* error of x, carried along the whole acceleration arc that follows (on sl it was
    nearly all of the period error: 1.6e-4 with zero end slopes, 3.6e-6 without, at 200 intervals).
    """
    d = diff1(grid)
    u = diff1(x) / (2.0 * d)
    gaps = 0.5 * (d[1:] + d[:-1])
    diff = diff1(u) / gaps
    w = np.zeros(len(u))
    p, q = diff[:-1], diff[1:]
    with np.errstate(divide="ignore", invalid="ignore"):
        w[1:-1] = np.where(p * q > 0.0, 2.0 * p * q / (p + q), 0.0)
    if len(diff):
        w[0], w[-1] = diff[0], diff[-1]
    return w


#: An interior gridpoint with x at most this fraction of the segment's largest x counts as at rest.
STUCK = 1e-12


class _CoarseGrid(ProfileError):
    """The plan failed on this grid where a finer one would not (see :func:`_coarse_message`)."""


def _coarse_message(grids, what: str) -> str:
    """The one-line reason of a :class:`_CoarseGrid`: what failed, and the remedy."""
    return (
        f"{what} on this grid of {len(grids[0]) - 1} intervals, where a limit changes too steeply over an "
        f"interval (near a singular point of the path, or on too coarse a grid): plan on more intervals"
    )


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
    e = np.empty(rows.a.shape)
    if not core.excess(
        rows.a,
        rows.b,
        np.ascontiguousarray(rows.c),
        rows.scale,
        rows.limit,
        np.ascontiguousarray(x, dtype=float),
        rows.grid,
        rows.samples,
        rows.blocks,
        MARGIN,
        e,
    ):
        return None
    return e


@dataclass(frozen=True)
class _Steps:
    """What the passes need beside the rows: ``2 (s_i+1 - s_i)`` per interval (the rows' ``a`` and
    ``b``, which the refinement and the slopes leave alone, are classified by the passes)."""

    two_d: np.ndarray


def _structure(rows: StageRows) -> _Steps:
    """The interval steps of the rows' grid."""
    return _Steps(2.0 * diff1(rows.grid))


def _solve_rows(structures, rows, grids, caps, scales, junctions, start, end, previous=None, changed=None, exact=False):
    """x at the gridpoints of every piece (backward controllable sets, then the greedy forward
    pass; with ``exact``, then the first-order problem's optimum on each piece, its ends held:
    :func:`~irb140.planning.topp.reachability.chain_optimum`) and the passes used (the rows
    themselves: the core's passes read them; ``previous`` and ``changed``, what a looser c's
    passes were and where c changed, are not needed)."""
    passes, run_backward, run_forward = list(rows), backward, forward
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
            sets[k] = run_backward(passes[k], end_set, grids[k])
        except InfeasibleError:
            raise InfeasibleError(
                f"end velocity {_velocity_label(end)} cannot be reached: no feasible profile on segment {k}"
            ) from None
    k0_lo, k0_hi = float(sets[0][0][0]), float(sets[0][1][0])
    if start == "zero":
        x0 = 0.0
        if k0_lo > REST:
            raise InfeasibleError(
                f"start velocity 0 is infeasible: the smallest feasible value is {math.sqrt(k0_lo):.6g}"
            )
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
        xs.append(run_forward(p, structures[k].two_d, lo, hi, x0))
    if exact:
        xs = [chain_optimum(p, x) for p, x in zip(passes, xs)]
    return xs, passes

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
  bound (:class:`Tangents`; any tangent point is safe, so the others stay). With viscous friction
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

import numpy as np

from irb140.errors import InfeasibleError, ProfileError
from irb140.path.joint_path import JointPath
from irb140.planning.topp.jerk_program import Program, Trust
from irb140.planning.topp.optimal import OptimalProfile, PathLimits
from irb140.planning.topp.optimal import solve as solve_second_order
from irb140.tolerances import JERK_MARGIN as MARGIN

__all__ = [
    "CHECK_POINTS",
    "CUT_BRACKET",
    "DEFAULT_INTERVALS",
    "DEFAULT_SUBDIVISIONS",
    "REFINEMENTS",
    "seven_phase_period",
    "solve",
]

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

#: Re-solves with cuts where a limit peaks above its bound between samples, and the points per
#: interval of that check.
REFINEMENTS = 5
CHECK_POINTS = 16
#: A cut is imposed at a peak and this many check-point spacings on either side of it: the
#: re-solved profile peaks beside a single cut.
CUT_BRACKET = 0.5

#: At a rest end the grid is graded geometrically, from GRADING_SMALLEST of an interval D, each
#: interval ``1 + GRADING_SCALE / sqrt(N)`` times the last (1.25 at the default 100 intervals)
#: until it reaches D: from rest sd grows as s^(2/3) under a jerk limit, and a shaped interval
#: (:func:`_shape`) follows it the better the closer its ends' sd are. On the jerk-limited arc the
#: period's excess over the closed form halves from N = 100 to 400 (1.6e-4, 0.8e-4).
GRADING_SMALLEST = 2.0**-12
GRADING_SCALE = 2.5


def seven_phase_period(distance: float, v_max: float, a_max: float, j_max: float) -> float:
    """Rest-to-rest time of the jerk-limited double integrator that reaches both limits (the classic
    seven-phase profile): the optimum on a path whose Φ is linear in s with one joint binding.

    Parameters
    ----------
    distance : float
        Path length, rad (or m).
    v_max, a_max, j_max : float
        Velocity (rad/s), acceleration (rad/s²) and jerk (rad/s³) limits of the path coordinate.

    Returns
    -------
    float
        The period, s: two ramps ``v/a + a/j`` long and a cruise at ``v_max``.

    Raises
    ------
    ValueError
        Where the profile does not reach ``a_max`` (``a²/j > v``) or does not cruise.
    """
    if a_max * a_max / j_max > v_max:
        raise ValueError(f"a_max^2 / j_max = {a_max * a_max / j_max:g} > v_max = {v_max:g}: a_max is never reached")
    ramp = v_max / a_max + a_max / j_max  # 0 -> v: jerk up, constant a, jerk down
    if v_max * ramp > distance:
        raise ValueError(f"distance {distance:g} is shorter than the two ramps' {v_max * ramp:g}: it never cruises")
    return 2.0 * ramp + (distance - v_max * ramp) / v_max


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
        program = Program(jp, grid, subdivisions, limits, (rest0, rest1), upper, kappa)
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
    if program.solve(Trust(), weights, (x0, x1)) is not None:
        return x0, x1
    return (
        _largest(program, grid, 0, (x0, x1)) if start == "boundary" else x0,
        _largest(program, grid, 1, (x0, x1)) if end == "boundary" else x1,
    )


def _sequence(program: Program, grid: np.ndarray, base, ends):
    """The sequence of linear programs from the jerk-free optimum: the shortest iterate, its
    period and trust region; ``(None, inf, None)`` when the first program is infeasible."""
    first = Trust()
    z = program.solve(first, _time_weights(grid, np.asarray(base(grid)) ** 2), ends)
    if z is None:
        return None, math.inf, None
    best, best_t, trust = z, program.period(z), first
    delta, programs = TRUST_START, 1
    while delta >= TRUST_END and programs < MAX_PROGRAMS:
        around = Trust(best, delta)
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


def _refine(jp, program: Program, z, trust: Trust, grid, limits, ends):
    """Impose every limit also where one peaks above its bound between the samples, and re-solve;
    :class:`~irb140.errors.ProfileError` where a limit still exceeds its true value after
    :data:`REFINEMENTS` re-solves (a plan never breaks a limit)."""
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
    raise ProfileError(
        f"jerk-limited profile: a limit still exceeds its true value by {worst - 1.0:.2g} of it between the "
        f"samples after {REFINEMENTS} refinements on this grid of {n} intervals: plan on more intervals"
    )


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


def _largest(program: Program, grid: np.ndarray, which: int, ends: tuple[float, float]) -> float:
    """The largest feasible x at end ``which`` (0 start, 1 end), the other end as given, by bisection
    on the programs (below ``ends[which]``; 0 when even that is infeasible)."""

    def feasible(value):
        trial = (value, ends[1]) if which == 0 else (ends[0], value)
        return program.solve(Trust(), np.ones(len(grid)), trial) is not None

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
        if program.solve(Trust(), np.ones(len(grid)), other) is None:
            continue  # the other end is the trouble
        top = _largest(program, grid, which, (x0, x1))
        return InfeasibleError(
            f"{label} velocity {math.sqrt(value):.6g} is infeasible under the jerk and torque-rate limits: "
            f"the largest feasible is {math.sqrt(top):.6g}"
        )
    return InfeasibleError(
        "the limits cannot be met along this path (even at rest: the static torques or their rates exceed them)"
    )

"""Our time-optimal planner beside toppra, like for like: period error against compute time.

For hc, vc and sl with q'' <= 20 rad/s^2 and zero ends (and rigid-body torque limits):

* the converged period: Richardson extrapolation of our first-order periods (constant sdd per
  interval, ``slope_passes=0``) at 4000 and 8000 intervals
  (both planners are first order, error ~ C / N), checked against toppra's own extrapolation;
* both planners on the **same pre-evaluated path** (Phi, Phi', Phi'' computed once on each
  planner's grid before the clock starts; only the solve is timed) and on the **whole planning**
  (path evaluation included; toppra's grid proposal included at its default grid), at matched
  grids and at each one's default (ours 200 intervals, toppra its own proposal);
* a sweep of grid sizes for both, printed and drawn as period error against compute time
  (log-log), ``docs/topp-error-vs-time.png``; where ours is within 1e-4 already at N = 50 it runs on
  coarser grids (halving N, down to 6 intervals) to bracket that accuracy; where toppra has not reached a 1e-4 error by N = 3200 it
  runs on alone, doubling N, to 25600;
* the compute time each needs for a period error of 1e-4, interpolated on that sweep;
* the worst limit ratio of each default profile on a grid 100 times finer than its own (ours
  holds every limit between gridpoints; toppra imposes them at its gridpoints only);
* "limits held": toppra with its limits shrunk until its profile holds the true ones on that
  finer grid (our guarantee), on 200, 800 and 3200 intervals, and the ratio of its time to a 1e-4
  error to ours (a lower bound where it does not get there by 3200).

toppra runs with each of its discretisations (:data:`SCHEMES`): its defaults (joint accelerations
interpolated, torques collocated) and its documented interpolation scheme on every second-order
constraint, which reaches a given accuracy on far fewer gridpoints under torque limits.

Times are the best of ``--repeat`` runs on this machine. toppra is optional (``pip install -e
".[bench]"``); without it only our numbers are printed.

    python benchmarks/topp_fair.py [--repeat K] [--plot FILE.png] [--docs docs/generated]
"""

from __future__ import annotations

import argparse
import dataclasses
import logging
import math
import pathlib
import sys

import numpy as np

from irb140 import IRB140
from irb140.path.joint_path import JointPath
from irb140.path.paths import preset
from irb140.planning.topp.optimal import DEFAULT_INTERVALS, DEFAULT_SUBDIVISIONS, OptimalProfile, PathLimits, solve

# The toppra side and the timing, shared with benchmarks/optimal.py (run from this folder).
sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
from doctables import TIMED, docs_argument, table, write  # noqa: E402
from optimal import best_time, toppra_constraints, toppra_path, worst  # noqa: E402

QD = (3.4907, 3.4907, 4.5379)
CASES = {
    "hc qdd 20": ("hc", (-math.pi, math.pi), PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))),
    "vc qdd 20": ("vc", (-math.pi, math.pi), PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))),
    "sl qdd 20": ("sl", (0.45, 0.65), PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))),
    "hc torque": ("hc", (-math.pi, math.pi), PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=False)),
}
SWEEP = (50, 100, 200, 400, 800, 1600, 3200)
#: Where toppra has not reached a 1e-4 period error by the sweep's end, it runs on, doubling N, to here.
TOPPRA_BEYOND = 25600
#: Where ours is within 1e-4 already at the sweep's first grid, it runs on coarser grids, halving N, to here.
OURS_BELOW = 6


class PreEvaluated:
    """A JointPath whose ``sample`` answers from a table made before timing (same arrays, same values)."""

    def __init__(self, jp: JointPath, grids):
        self._jp, self.params, self.path, self.elbow = jp, jp.params, jp.path, jp.elbow
        self._table = {}
        for grid in grids:
            grid = np.asarray(grid, dtype=float)
            self._table[grid.tobytes()] = jp.sample(grid)

    def sample(self, s_values):
        s = np.atleast_1d(np.asarray(s_values, dtype=float))
        hit = self._table.get(s.tobytes())
        return hit if hit is not None else self._jp.sample(s)

    def evaluate(self, s):
        return self._jp.evaluate(s)


#: The command that writes this benchmark's page of the docs.
COMMAND = "python benchmarks/topp_fair.py --docs docs/generated"


def ours(jp, s_range, limits, intervals, pre: bool, repeat: int):
    """Our profile and its time, on a pre-evaluated path or the whole planning."""
    path = jp
    if pre:
        m = DEFAULT_SUBDIVISIONS
        path = PreEvaluated(jp, [np.linspace(*s_range, intervals * m + 1), [s_range[1]]])
    return best_time(lambda: solve(path, s_range, limits, "zero", "zero", intervals=intervals), repeat)


def toppra_default_grid(jp, s_range, limits, scheme: str) -> np.ndarray:
    """The grid toppra proposes for this path (computed once, outside any timing)."""
    import toppra.algorithm

    algo = toppra.algorithm.TOPPRA(toppra_constraints(limits, scheme), toppra_path(jp, s_range, None))
    return np.asarray(algo.problem_data.gridpoints, dtype=float)


def toppra_solve(jp, s_range, limits, grid, pre: bool, repeat: int, scheme: str = "default"):
    """toppra's profile (an OptimalProfile) and its time; ``grid`` None: its own proposal, timed."""
    import toppra.algorithm

    cache = None
    if pre:
        g = np.asarray(grid, dtype=float)
        q, dq, ddq = jp.sample(g)
        cache = {g.tobytes(): (q, dq, ddq)}

    def run():
        algo = toppra.algorithm.TOPPRA(
            toppra_constraints(limits, scheme), toppra_path(jp, s_range, cache), gridpoints=grid
        )
        _, sd, _ = algo.compute_parameterization(0.0, 0.0)
        if sd is None:
            return None
        return OptimalProfile(tuple(algo.problem_data.gridpoints), tuple(np.maximum(sd, 0.0) ** 2))

    return best_time(run, repeat)


def toppra_held(jp, s_range, limits, n: int, repeat: int, scheme: str):
    """toppra on ``n`` intervals with every limit shrunk until its profile holds the true limits on
    a grid 100 times finer (offset from its gridpoints): what it takes for toppra to give our
    guarantee. ``(profile, time of the last solve, shrink)``; the shrink is found by at most
    :data:`HOLD_ROUNDS` re-solves, each dividing the limits by the profile's worst ratio."""
    grid = np.linspace(*s_range, n + 1)
    shrink = 1.0
    for _ in range(HOLD_ROUNDS):
        scaled = dataclasses.replace(
            limits,
            qd_max=tuple(v * shrink for v in limits.qd_max),
            qdd_max=None if limits.qdd_max is None else tuple(v * shrink for v in limits.qdd_max),
            tau_max=None if limits.tau_max is None else tuple(v * shrink for v in limits.tau_max),
        )
        prof, t = toppra_solve(jp, s_range, scaled, grid, True, repeat, scheme)
        ratio = worst(jp, prof, limits, 100, 0.37)
        if ratio <= 1.0:
            break
        shrink /= ratio
    return prof, t, shrink


#: Re-solves toppra_held may take to find the shrink (three sufficed on the four cases).
HOLD_ROUNDS = 5
#: Grids of the "limits held" comparison.
HELD_SWEEP = (200, 800, 3200)


def at_accuracy(points: list[tuple[float, float]], target: float) -> float:
    """Compute time at which the error falls to ``target``, log-log interpolated (nan if never)."""
    points = sorted(points)
    for (t0, e0), (t1, e1) in zip(points[:-1], points[1:]):
        if e0 >= target >= e1 > 0.0:
            f = (math.log(target) - math.log(e0)) / (math.log(e1) - math.log(e0))
            return math.exp(math.log(t0) + f * (math.log(t1) - math.log(t0)))
    return math.nan


#: toppra's discretisations: its defaults (joint accelerations interpolated, torques collocated)
#: and its documented interpolation scheme on every second-order constraint.
SCHEMES = ("default", "interpolation")


def _ms(seconds: float) -> str:
    return "–" if not math.isfinite(seconds) else f"{seconds * 1e3:.1f}"


def sections(repeat: int = 5, use_toppra: bool = True) -> tuple[list[str], dict]:
    """The tables as Markdown sections and the curves of the plot (``repeat=0``: one untimed call
    each, the timed columns then meaningless). Without toppra (not installed, or ``use_toppra``
    false: its side takes nine tenths of the time) its cells are "–"."""
    logging.disable(logging.WARNING)
    try:
        import toppra  # noqa: F401
    except ImportError:
        use_toppra = False
    robot = IRB140()
    paths = {label: JointPath(robot.params, preset(name)) for label, (name, _, _) in CASES.items()}
    converged, refs = _converged(paths, use_toppra)
    sweep, curves, time_rows = _our_sweep(paths, refs, repeat)
    held = _toppra_sweeps(paths, refs, curves, time_rows, repeat, use_toppra)
    header = ["case", f"ours (ms){TIMED}"]
    for scheme in SCHEMES:
        header += [f"toppra {scheme}, own limits / ours{TIMED}", f"toppra {scheme}, limits held / ours{TIMED}"]
    reach = (
        "### Time to a 1e-4 period error\n\n"
        'Interpolated (log-log) on each planner\'s sweep of grids, on the same pre-evaluated path; "> x" where '
        f"toppra with its limits held has not reached 1e-4 at N = {HELD_SWEEP[-1]} (its time there bounds the "
        "ratio).\n\n" + table(header, time_rows)
    )
    return [converged, _at_defaults(paths, refs, repeat, use_toppra), sweep, held, reach], curves


def _converged(paths, use_toppra: bool) -> tuple[str, dict]:
    """The converged period of each case (the reference of every error) and its section."""
    rows, refs = [], {}
    for label, (_, rng, limits) in CASES.items():
        jp = paths[label]
        t4, t8 = (solve(jp, rng, limits, "zero", "zero", intervals=n, slope_passes=0).period() for n in (4000, 8000))
        refs[label] = 2.0 * t8 - t4
        row = [label, f"{refs[label]:.9f}", "–", "–"]
        if use_toppra:
            p4, p8 = (
                toppra_solve(jp, rng, limits, np.linspace(*rng, n + 1), True, 0)[0].period() for n in (4000, 8000)
            )
            row[2:] = [f"{2.0 * p8 - p4:.9f}", f"{(2.0 * p8 - p4) / refs[label] - 1:+.1e}"]
        rows.append(row)
    return (
        "### The converged period\n\n"
        "Richardson extrapolation 2 T(8000) − T(4000) of each planner's first-order periods (both are first "
        "order, error ~ C / N): the reference of every error below.\n\n"
        + table(["case", "ours T_ref (s)", "toppra T_ref (s)", "difference"], rows)
    ), refs


def _at_defaults(paths, refs: dict, repeat: int, use_toppra: bool) -> str:
    """Each planner at its default grid: error, worst ratio, times."""
    rows = []
    for label, (_, rng, limits) in CASES.items():
        jp = paths[label]
        prof, t_pre = ours(jp, rng, limits, DEFAULT_INTERVALS, True, repeat)
        _, t_whole = ours(jp, rng, limits, DEFAULT_INTERVALS, False, repeat)
        err = prof.period() / refs[label] - 1
        row = [label, f"{err:.1e}", f"{worst(jp, prof, limits, 100):.6f}", _ms(t_pre), _ms(t_whole)]
        for scheme in SCHEMES:
            if not use_toppra:
                row += ["–"] * 5
                continue
            grid = toppra_default_grid(jp, rng, limits, scheme)
            tp, tp_pre = toppra_solve(jp, rng, limits, grid, True, repeat, scheme)
            _, tp_whole = toppra_solve(jp, rng, limits, None, False, repeat, scheme)
            row += [
                str(len(grid) - 1),
                f"{tp.period() / refs[label] - 1:.1e}",
                f"{worst(jp, tp, limits, 100):.4f}",
                _ms(tp_pre),
                _ms(tp_whole),
            ]
        rows.append(row)
    header = [
        "case",
        f"ours at {DEFAULT_INTERVALS}: error",
        "worst ratio, 100×",
        f"pre-evaluated (ms){TIMED}",
        f"whole (ms){TIMED}",
    ]
    for scheme in SCHEMES:
        header += [
            f"toppra {scheme}: intervals",
            "error",
            "worst ratio, 100×",
            f"pre-evaluated (ms){TIMED}",
            f"whole (ms){TIMED}",
        ]
    return (
        "### Each planner at its default grid\n\n"
        "Ours on 200 intervals; toppra on the grid it proposes, with its default discretisation (joint "
        "accelerations interpolated, torques collocated) and with its interpolation scheme on every "
        'second-order constraint. "Pre-evaluated": Φ, Φ′, Φ″ computed before the clock starts; '
        '"whole": the whole planning.\n\n' + table(header, rows)
    )


def _our_sweep(paths, refs: dict, repeat: int) -> tuple[str, dict, list]:
    """Our period error over the grids (its section), the curves of the plot and the rows of the
    time to 1e-4 (ours so far; :func:`_toppra_sweeps` adds toppra's)."""
    half = max(1, repeat // 2) if repeat else 0
    curves, err_rows, time_rows = {}, [], []
    for label, (_, rng, limits) in CASES.items():
        jp = paths[label]
        mine, grids = [], list(SWEEP)
        for n in SWEEP:
            prof, t = ours(jp, rng, limits, n, True, half)
            mine.append((t, abs(prof.period() / refs[label] - 1)))
        n = SWEEP[0]
        while min(e for _, e in mine) <= 1e-4 and not _brackets(mine) and n > OURS_BELOW:
            n //= 2  # already within 1e-4 on the sweep's coarsest grid: coarser grids, to bracket it
            prof, t = ours(jp, rng, limits, n, True, repeat)
            mine.insert(0, (t, abs(prof.period() / refs[label] - 1)))
            grids.insert(0, n)
        curves[label] = (mine, {})
        by_n = dict(zip(grids, mine))
        err_rows.append([label] + [f"{by_n[n][1]:.1e}" for n in SWEEP])
        time_rows.append([label, _ms(at_accuracy(mine, 1e-4))])
    section = "### Our period error against the grid\n\n" + table(["case"] + [f"N = {n}" for n in SWEEP], err_rows)
    return section, curves, time_rows


def _toppra_sweeps(paths, refs: dict, curves: dict, time_rows: list, repeat: int, use_toppra: bool) -> str:
    """toppra's sweeps with its own limits and with them held (its section); its curves go into
    ``curves``, its times to 1e-4 over ours into ``time_rows``."""
    half = max(1, repeat // 2) if repeat else 0
    held_rows = []
    for scheme in SCHEMES:
        for row, (label, (_, rng, limits)) in zip(time_rows, CASES.items()):
            if not use_toppra:
                held_rows.append([label, scheme] + ["–"] * (2 * len(HELD_SWEEP)))
                row += ["–", "–"]
                continue
            jp = paths[label]
            theirs, n = [], SWEEP[0]
            for n in SWEEP:
                tp, tt = toppra_solve(jp, rng, limits, np.linspace(*rng, n + 1), True, half, scheme)
                theirs.append((tt, abs(tp.period() / refs[label] - 1)))
            while not _brackets(theirs) and n < TOPPRA_BEYOND:
                n *= 2  # beyond the sweep until it reaches 1e-4 (it is first order: about C / N)
                tp, tt = toppra_solve(jp, rng, limits, np.linspace(*rng, n + 1), True, min(1, repeat), scheme)
                theirs.append((tt, abs(tp.period() / refs[label] - 1)))
            curves[label][1][scheme] = theirs
            held, cells = [], [label, scheme]
            for n in HELD_SWEEP:
                tp, tt, shrink = toppra_held(jp, rng, limits, n, half, scheme)
                held.append((tt, abs(tp.period() / refs[label] - 1)))
                cells += [f"{shrink:.5f}", f"{held[-1][1]:.1e}"]
            held_rows.append(cells)
            mine_t = at_accuracy(curves[label][0], 1e-4)
            value = at_accuracy(held, 1e-4)
            if not math.isfinite(value):  # its time only grows with N: the last grid's bounds the ratio
                held_text = f"> {held[-1][0] / mine_t:.1f}×" if repeat else "–"
            else:
                held_text = f"{value / mine_t:.1f}×" if repeat else "–"
            own = at_accuracy(theirs, 1e-4)
            row += [f"{own / mine_t:.1f}×" if repeat else "–", held_text]
    return (
        "### toppra with the limits held\n\n"
        "toppra imposes its limits at its gridpoints only. Here every limit is shrunk (by re-solving, "
        f"at most {HOLD_ROUNDS} times) until its profile holds the true limits on a grid 100× finer, which "
        "is what our plans guarantee: the shrink factor and the period error, per grid.\n\n"
        + table(["case", "scheme"] + [c for n in HELD_SWEEP for c in (f"N = {n}: limits ×", "error")], held_rows)
    )


def _brackets(points) -> bool:
    return math.isfinite(at_accuracy(points, 1e-4))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timing runs, the best is kept")
    parser.add_argument(
        "--plot", default=str(pathlib.Path(__file__).resolve().parent.parent / "docs" / "topp-error-vs-time.png")
    )
    docs_argument(parser)
    args = parser.parse_args()
    parts, curves = sections(args.repeat)
    print("\n\n".join(parts))
    if args.docs:
        print(f"wrote {write(args.docs, 'topp-fair', COMMAND, parts)}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import matplotlib.ticker

    fig, axes = plt.subplots(1, len(curves), figsize=(4.2 * len(curves), 3.8), squeeze=False)
    for ax, (label, (mine, theirs)) in zip(axes[0], curves.items()):
        ax.loglog([t * 1e3 for t, _ in mine], [e for _, e in mine], "o-", color="tab:red", label="ours")
        for (scheme, points), style in zip(theirs.items(), ("s--", "^:")):
            ax.loglog(
                [t * 1e3 for t, _ in points], [e for _, e in points], style, color="0.3", label=f"toppra, {scheme}"
            )
        ax.axhline(1e-4, color="0.6", lw=0.8, ls=":")
        ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
        ax.set_xlabel("compute time (ms)")
        ax.set_ylabel("relative period error")
        ax.set_title(label)
        ax.grid(alpha=0.3, which="both")
        ax.legend(fontsize=8)
    fig.suptitle(
        "Period error against compute time, same pre-evaluated path (N = 50 ... 3200; coarser or finer to bracket 1e-4)"
    )
    fig.tight_layout()
    fig.savefig(args.plot, dpi=110)
    print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

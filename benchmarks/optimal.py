"""Time-optimal profiles: optimality, constraint satisfaction and speed, beside toppra.

Prints, per path and limit set:

* velocity limits only, boundary ends: our period / the lower bound integral ds / sd_max(s);
* acceleration limits (20, 40, 80 rad/s^2) and torque limits, zero ends: our period / toppra's
  at 2000 gridpoints; the worst constraint ratio of each profile on a grid ten times finer than
  its planner's grid and, for ours, on a grid a hundred times finer offset from every sample;
  and our compute time / toppra's at its default grid.

Both planners get the same vectorised path evaluation (``JointPath.sample``); both times are the
whole planning (toppra: constructing the algorithm, which proposes its grid and evaluates the
constraints, plus ``compute_parameterization``; ours: ``solve``), best of ``--repeat`` runs.
toppra (``pip install -e ".[bench]"``) is optional: without it only our numbers are printed.
The torque comparison is rigid-body (no friction), since toppra has no viscous friction.

    python benchmarks/optimal.py [--intervals N] [--repeat K] [--docs docs/generated]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from doctables import TIMED, docs_argument, table, write
from scipy.integrate import quad

from irb140 import IRB140
from irb140.path.joint_path import JointPath
from irb140.path.paths import CircleArc, Line, preset
from irb140.planning.profiles import bound_curve
from irb140.planning.topp.limit_ratios import constraint_ratios
from irb140.planning.topp.optimal import DEFAULT_INTERVALS, OptimalProfile, PathLimits, solve

QD = (3.4907, 3.4907, 4.5379)
TAU = (300.0, 600.0, 150.0)  # our choice of torque limits for the comparison (N m)

PATHS = {
    "hc": (preset("hc"), (-math.pi, math.pi)),
    "vc": (preset("vc"), (-math.pi, math.pi)),
    "sl": (preset("sl"), (0.45, 0.65)),
    "diagonal line": (Line((0.4, -0.3, 0.5), (0.6, 0.3, 0.2)), None),
    "tilted arc": (CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0)), None),
}


#: Least wall time (s) the calls of one timing span: a short call is repeated beyond ``repeat``
#: until they do, so that a best-of spans more than one of the machine's speed phases (which
#: last up to about a second) whatever the call's length. The same rule for both planners.
MIN_SPAN = 0.3


#: The command that writes this benchmark's page of the docs.
COMMAND = "python benchmarks/optimal.py --docs docs/generated"


def best_time(run, repeat: int):
    """(result, best wall time in s) of ``run()`` over ``repeat`` calls, and more while the calls
    span less than :data:`MIN_SPAN` seconds (at most 200); ``repeat=0``: one call, timed 0."""
    if repeat <= 0:  # untimed: one call
        return run(), 0.0
    best, out = math.inf, None
    start = time.perf_counter()
    calls = 0
    while calls < repeat or (time.perf_counter() - start < MIN_SPAN and calls < 200):
        t0 = time.perf_counter()
        out = run()
        best = min(best, time.perf_counter() - t0)
        calls += 1
    return out, best


def toppra_path(jp, s_range, cache: dict | None = None):
    """Our path as a toppra geometric path: the same vectorised evaluation as ours (``JointPath.sample``),
    or, for grids in ``cache`` (array bytes -> (q, q', q'')), values computed before the clock started."""
    import toppra

    class Path(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, ss, order=0):
            if np.ndim(ss) == 0:
                return np.array(jp.evaluate(float(ss))[order])
            ss = np.asarray(ss, dtype=float)
            if cache is not None and ss.tobytes() in cache:
                return cache[ss.tobytes()][order]
            return jp.sample(ss)[order]

        @property
        def dof(self):
            return 3

        @property
        def path_interval(self):
            return np.array(s_range)

        @property
        def waypoints(self):
            return None

    return Path()


def toppra_constraints(limits: PathLimits, scheme: str = "default") -> list:
    """Our limits as toppra constraints (torques rigid-body: toppra has no viscous friction).

    ``scheme``: "default" keeps toppra's own discretisation of each constraint (interpolation for
    joint accelerations, collocation for torques); "interpolation" or "collocation" sets it on both.
    """
    import toppra.constraint

    kinds = {
        "interpolation": toppra.constraint.DiscretizationType.Interpolation,
        "collocation": toppra.constraint.DiscretizationType.Collocation,
    }
    out = [toppra.constraint.JointVelocityConstraint(np.column_stack([-np.array(limits.qd_max), limits.qd_max]))]
    second = []
    if limits.qdd_max is not None:
        a = np.array(limits.qdd_max)
        second.append(toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])))
    if limits.tau_max is not None:
        robot = IRB140()
        t = np.array(limits.tau_max)
        second.append(
            toppra.constraint.JointTorqueConstraint(
                lambda q, qd, qdd: robot.inverse_dynamics(q, qd, qdd), np.column_stack([-t, t]), np.zeros(3)
            )
        )
    if scheme != "default":
        for c in second:
            c.set_discretization_type(kinds[scheme])
    return out + second


def toppra_run(jp, s_range, limits: PathLimits, gridpoints: int | None, sd_start: float = 0.0):
    """toppra's profile as an OptimalProfile (None when it fails)."""
    import toppra.algorithm

    grid = None if gridpoints is None else np.linspace(*s_range, gridpoints)
    algo = toppra.algorithm.TOPPRA(toppra_constraints(limits), toppra_path(jp, s_range), gridpoints=grid)
    _, sd, _ = algo.compute_parameterization(sd_start, 0.0)
    if sd is None:
        return None
    return OptimalProfile(tuple(algo.problem_data.gridpoints), tuple(np.maximum(sd, 0.0) ** 2))


def worst(jp, prof: OptimalProfile, limits: PathLimits, factor: int = 10, offset: float = 0.0) -> float:
    """Largest constraint ratio on a grid ``factor`` times finer than the profile's, shifted by ``offset``."""
    fine = np.linspace(prof.s_start, prof.s_end, factor * (len(prof.grid) - 1) + 1)
    if offset:
        fine = fine[:-1] + offset * np.diff(fine)
    return max(constraint_ratios(jp, prof, limits, fine).values())


def _toppra():
    """toppra's module, or None when it is not installed."""
    try:
        import toppra
    except ImportError:
        return None
    toppra.setup_logging("WARNING") if hasattr(toppra, "setup_logging") else None
    return toppra


def sections(intervals: int = DEFAULT_INTERVALS, repeat: int = 7) -> list[str]:
    """The benchmark's tables and findings as Markdown sections (``repeat=0``: one untimed call each)."""
    robot = IRB140()
    tp = _toppra()
    return [
        _velocity_only(robot, intervals, repeat),
        _zero_ends(robot, tp, intervals, repeat),
        _boundary_start(robot, tp, intervals),
    ]


def _velocity_only(robot, intervals: int, repeat: int) -> str:
    """Velocity limits only, boundary ends: our period against the bound curve's integral."""
    rows = []
    for name, (path, rng) in PATHS.items():
        rng = rng or path.s_range
        jp = JointPath(robot.params, path)
        prof, t_ours = best_time(
            lambda: solve(jp, rng, PathLimits(QD), "boundary", "boundary", intervals=intervals), repeat
        )
        lower = quad(lambda s: 1.0 / bound_curve(jp, [s], QD).sd_max[0], *rng, limit=400, epsrel=1e-10)[0]
        rows.append(
            [
                name,
                f"{prof.period():.5f}",
                f"{lower:.5f}",
                f"{prof.period() / lower:.5f}",
                f"{worst(jp, prof, PathLimits(QD)):.7f}",
                f"{worst(jp, prof, PathLimits(QD), 100, 0.37):.7f}",
                f"{t_ours * 1000:.1f}",
            ]
        )
    return f"### Velocity limits only, boundary ends ({intervals} intervals)\n\n" + table(
        [
            "path",
            "T (s)",
            "∫ds/ṡ_max (s)",
            "ratio",
            "worst ratio, 10× grid",
            "worst ratio, 100× grid",
            f"ours (ms){TIMED}",
        ],
        rows,
    )


def _zero_ends(robot, tp, intervals: int, repeat: int) -> str:
    """Acceleration and torque limits, zero ends: ours beside toppra at 2000 points and its default grid."""
    cases = [(f"q̈ ≤ {a:g}", PathLimits(QD, qdd_max=(a, a, a))) for a in (20.0, 40.0, 80.0)]
    cases.append(("τ ≤ (300, 600, 150) N m", PathLimits(QD, tau_max=TAU, friction=False)))
    rows, ratios, ours_worst, tp_torque, speed = [], [], [], [], []
    for name in ("hc", "vc", "sl"):
        path, rng = PATHS[name]
        jp = JointPath(robot.params, path)
        for label, limits in cases:
            ours, t_ours = best_time(lambda: solve(jp, rng, limits, "zero", "zero", intervals=intervals), repeat)
            w10, w100 = worst(jp, ours, limits), worst(jp, ours, limits, 100, 0.37)
            ours_worst.append(w100)
            row = [f"{name}, {label}", f"{ours.period():.5f}"]
            if tp is None:
                rows.append(row + ["–", "–", f"{w10:.7f}", f"{w100:.7f}", "–", "–", f"{t_ours * 1000:.2f}", "–", "–"])
                continue
            fine = toppra_run(jp, rng, limits, 2000)
            default, t_default = best_time(lambda: toppra_run(jp, rng, limits, None), repeat)
            tw_fine, tw_default = worst(jp, fine, limits), worst(jp, default, limits)
            ratios.append(ours.period() / fine.period())
            if limits.tau_max is not None:
                tp_torque.append((tw_fine, tw_default))
            speed.append(t_ours / t_default if t_default else 0.0)
            rows.append(
                row
                + [
                    f"{fine.period():.5f}",
                    f"{ratios[-1]:.5f}",
                    f"{w10:.7f}",
                    f"{w100:.7f}",
                    f"{tw_fine:.5f}",
                    f"{tw_default:.5f}",
                    f"{t_ours * 1000:.2f}",
                    f"{t_default * 1000:.2f}",
                    f"{speed[-1]:.2f}",
                ]
            )
    findings = [
        f"- Every limit holds on a grid 100× finer than ours, offset from every sample: the worst ratio is "
        f"{max(ours_worst):.7f} (the planner keeps 1e-5 inside every limit)."
    ]
    if tp is not None:
        findings += [
            f"- At {intervals} intervals our periods are within {max(abs(r - 1) for r in ratios):.1e} of toppra's at "
            f"2000 gridpoints (whose own error is first order in the spacing).",
            f"- toppra imposes its limits at its gridpoints only: between them its profiles exceed the torque limits "
            f"by up to {max(f for f, _ in tp_torque) - 1:.2%} at 2000 points and "
            f"{max(d for _, d in tp_torque) - 1:.2%} at its default grid.",
            f"- {TIMED} Our whole planning took {min(speed):.2f}–{max(speed):.2f}× toppra's time at its default grid.",
        ]
    return (
        f"### Zero ends: ours at {intervals} intervals, toppra at 2000 gridpoints and at its default grid\n\n"
        + table(
            [
                "case",
                "ours T (s)",
                "toppra@2000 T (s)",
                "ratio",
                "ours worst, 10×",
                "ours worst, 100×",
                "toppra@2000 worst",
                "toppra default worst",
                f"ours (ms){TIMED}",
                f"toppra default (ms){TIMED}",
                f"time ratio{TIMED}",
            ],
            rows,
        )
        + "\n\n"
        + "\n".join(findings)
    )


def _boundary_start(robot, tp, intervals: int) -> str:
    """A start at the velocity bound: ours from the largest feasible velocity, toppra asked for the bound."""
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    rows = []
    for name in ("hc", "vc", "sl"):
        path, rng = PATHS[name]
        jp = JointPath(robot.params, path)
        ours = solve(jp, rng, limits, "boundary", "zero", intervals=intervals)
        bound = float(bound_curve(jp, [rng[0]], QD).sd_max[0])
        theirs = "–"
        if tp is not None:
            other = toppra_run(jp, rng, limits, None, bound)
            theirs = (
                "no profile, no reason"
                if other is None
                else f"T = {other.period():.5f} s, worst {worst(jp, other, limits):.5f}"
            )
        rows.append(
            [
                name,
                f"{bound:.5f}",
                f"{math.sqrt(ours.x[0]):.5f}",
                f"{ours.period():.5f}",
                f"{worst(jp, ours, limits, 100, 0.37):.7f}",
                theirs,
            ]
        )
    return (
        "### Starting at the velocity bound (q̈ ≤ 20 rad/s², zero end)\n\n"
        'Ours with `start = "boundary"` starts at the largest feasible velocity; toppra is asked to start at the '
        "bound.\n\n"
        + table(
            [
                "path",
                "velocity bound at the start (rad/s)",
                "ours starts at (rad/s)",
                "ours T (s)",
                "ours worst, 100×",
                "toppra",
            ],
            rows,
        )
    )


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=DEFAULT_INTERVALS)
    parser.add_argument("--repeat", type=int, default=7, help="timing runs, the best is kept")
    docs_argument(parser)
    args = parser.parse_args()
    if _toppra() is None:
        print("toppra not installed: printing our numbers only")
    parts = sections(args.intervals, args.repeat)
    print("\n\n".join(parts))
    if args.docs:
        print(f"wrote {write(args.docs, 'optimal', COMMAND, parts)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

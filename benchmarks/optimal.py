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

    python benchmarks/optimal.py [--intervals N] [--repeat K]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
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


def best_time(run, repeat: int):
    """(result, best wall time in s) of ``run()`` over ``repeat`` calls, and more while the calls
    span less than :data:`MIN_SPAN` seconds (at most 200)."""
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


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=DEFAULT_INTERVALS)
    parser.add_argument("--repeat", type=int, default=7, help="timing runs, the best is kept")
    args = parser.parse_args()
    robot = IRB140()
    try:
        import toppra

        toppra.setup_logging("WARNING") if hasattr(toppra, "setup_logging") else None
        have_toppra = True
    except ImportError:
        have_toppra = False
        print("toppra not installed: printing our numbers only")

    print(f"velocity limits only, boundary ends ({args.intervals} intervals): our period / lower bound (goal <= 1.005)")
    print(f"  {'path':14s} {'T (s)':>8s} {'bound':>8s} {'ratio':>8s} {'worst 10x':>10s} {'worst 100x':>10s} {'ms':>6s}")
    for name, (path, rng) in PATHS.items():
        rng = rng or path.s_range
        jp = JointPath(robot.params, path)
        prof, t_ours = best_time(
            lambda: solve(jp, rng, PathLimits(QD), "boundary", "boundary", intervals=args.intervals), args.repeat
        )
        lower = quad(lambda s: 1.0 / bound_curve(jp, [s], QD).sd_max[0], *rng, limit=400, epsrel=1e-10)[0]
        print(
            f"  {name:14s} {prof.period():8.5f} {lower:8.5f} {prof.period() / lower:8.5f} "
            f"{worst(jp, prof, PathLimits(QD)):10.7f} {worst(jp, prof, PathLimits(QD), 100, 0.37):10.7f} "
            f"{t_ours * 1000:6.1f}"
        )

    print(
        "zero ends: our period / toppra's at 2000 gridpoints (goal <= 1.005); worst ratios (goal <= 1 + 1e-6 "
        "for ours); compute time / toppra's at its default grid (goal <= 1)"
    )
    print(
        f"  {'case':14s} {'ours T':>8s} {'toppra T':>8s} {'T ratio':>8s} {'ours 10x':>10s} {'ours 100x':>10s} "
        f"{'tp 2000':>8s} {'tp dflt':>8s} {'ours ms':>8s} {'tp ms':>6s} {'t ratio':>8s}"
    )
    cases = [(f"qdd {a:g}", PathLimits(QD, qdd_max=(a, a, a))) for a in (20.0, 40.0, 80.0)]
    cases.append(("torque", PathLimits(QD, tau_max=TAU, friction=False)))
    for name in ("hc", "vc", "sl"):
        path, rng = PATHS[name]
        jp = JointPath(robot.params, path)
        for label, limits in cases:
            ours, t_ours = best_time(
                lambda: solve(jp, rng, limits, "zero", "zero", intervals=args.intervals), args.repeat
            )
            line = f"  {name + ' ' + label:14s} {ours.period():8.5f} "
            w10, w100 = worst(jp, ours, limits), worst(jp, ours, limits, 100, 0.37)
            if have_toppra:
                fine = toppra_run(jp, rng, limits, 2000)
                default, t_default = best_time(lambda: toppra_run(jp, rng, limits, None), args.repeat)
                line += (
                    f"{fine.period():8.5f} {ours.period() / fine.period():8.5f} {w10:10.7f} {w100:10.7f} "
                    f"{worst(jp, fine, limits):8.5f} {worst(jp, default, limits):8.5f} "
                    f"{t_ours * 1000:8.2f} {t_default * 1000:6.2f} {t_ours / t_default:8.2f}"
                )
            else:
                line += f"{'':8s} {'':8s} {w10:10.7f} {w100:10.7f} {'':8s} {'':8s} {t_ours * 1000:8.2f}"
            print(line)

    print(
        "start at the boundary velocity, q'' <= 20 rad/s^2, zero end: ours ('boundary' = the largest feasible "
        "start) and toppra asked to start at the velocity bound"
    )
    limits = PathLimits(QD, qdd_max=(20.0, 20.0, 20.0))
    for name in ("hc", "vc", "sl"):
        path, rng = PATHS[name]
        jp = JointPath(robot.params, path)
        ours = solve(jp, rng, limits, "boundary", "zero", intervals=args.intervals)
        bound = float(bound_curve(jp, [rng[0]], QD).sd_max[0])
        line = (
            f"  {name}: velocity bound at the start {bound:.5f}, ours starts at {math.sqrt(ours.x[0]):.5f}, "
            f"T = {ours.period():.5f} s (worst {worst(jp, ours, limits, 100, 0.37):.7f})"
        )
        if have_toppra:
            tp = toppra_run(jp, rng, limits, None, bound)
            line += " | toppra: " + (
                "no profile (returns None)"
                if tp is None
                else f"T = {tp.period():.5f} s, worst {worst(jp, tp, limits):.5f}"
            )
        print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

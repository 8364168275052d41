"""Time-optimal profiles: optimality, constraint satisfaction and speed, beside toppra.

Prints, per path and limit set:
* velocity limits only, boundary ends: our period / the lower bound integral ds / sd_max(s);
* acceleration limits (20, 40, 80 rad/s^2) and torque limits, zero ends: our period / toppra's at
  2000 gridpoints, our worst constraint ratio and toppra's on a grid ten times finer than each
  planner's grid, and our compute time / toppra's at its default grid.

toppra (``pip install -e ".[bench]"``) is optional: without it only our numbers are printed.
The torque comparison is rigid-body (no friction), since toppra has no viscous friction.

    python benchmarks/optimal.py [--intervals N]
"""

from __future__ import annotations

import argparse
import math
import time

import numpy as np
from scipy.integrate import quad

from irb140 import IRB140
from irb140.joint_path import JointPath
from irb140.optimal import OptimalProfile, PathLimits, constraint_ratios, solve
from irb140.paths import CircleArc, Line, preset
from irb140.profiles import bound_curve

QD = (3.4907, 3.4907, 4.5379)
TAU = (300.0, 600.0, 150.0)  # our choice of torque limits for the comparison (N m)

PATHS = {
    "hc": (preset("hc"), (-math.pi, math.pi)),
    "vc": (preset("vc"), (-math.pi, math.pi)),
    "sl": (preset("sl"), (0.45, 0.65)),
    "diagonal line": (Line((0.4, -0.3, 0.5), (0.6, 0.3, 0.2)), None),
    "tilted arc": (CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0)), None),
}


def toppra_run(jp, s_range, limits: PathLimits, gridpoints: int | None):
    import toppra
    import toppra.algorithm
    import toppra.constraint

    class Path(toppra.interpolator.AbstractGeometricPath):
        def __call__(self, ss, order=0):
            if np.ndim(ss) == 0:
                return np.array(jp.evaluate(float(ss))[order])
            return jp.sample(ss)[order]  # the same vectorised evaluation as ours

        @property
        def dof(self):
            return 3

        @property
        def path_interval(self):
            return np.array(s_range)

        @property
        def waypoints(self):
            return None

    constraints = [toppra.constraint.JointVelocityConstraint(np.column_stack([-np.array(limits.qd_max), limits.qd_max]))]
    if limits.qdd_max is not None:
        a = np.array(limits.qdd_max)
        constraints.append(toppra.constraint.JointAccelerationConstraint(np.column_stack([-a, a])))
    if limits.tau_max is not None:
        robot = IRB140()
        t = np.array(limits.tau_max)
        constraints.append(toppra.constraint.JointTorqueConstraint(
            lambda q, qd, qdd: robot.inverse_dynamics(q, qd, qdd), np.column_stack([-t, t]), np.zeros(3)))
    grid = None if gridpoints is None else np.linspace(*s_range, gridpoints)
    algo = toppra.algorithm.TOPPRA(constraints, Path(), gridpoints=grid)
    t0 = time.perf_counter()
    sdd, sd, _ = algo.compute_parameterization(0.0, 0.0)
    elapsed = time.perf_counter() - t0
    if sd is None:
        return None, elapsed
    grid = algo.problem_data.gridpoints
    return OptimalProfile(tuple(grid), tuple(np.maximum(sd, 0.0) ** 2)), elapsed


def worst(jp, prof: OptimalProfile, limits: PathLimits) -> float:
    fine = np.linspace(prof.s_start, prof.s_end, 10 * (len(prof.grid) - 1) + 1)
    return max(constraint_ratios(jp, prof, limits, fine).values())


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--intervals", type=int, default=400)
    args = parser.parse_args()
    robot = IRB140()
    try:
        import toppra  # noqa: F401

        have_toppra = True
    except ImportError:
        have_toppra = False
        print("toppra not installed: printing our numbers only")
    print("velocity limits only, boundary ends: our period / lower bound (goal <= 1.005)")
    for name, (path, rng) in PATHS.items():
        rng = rng or path.s_range
        jp = JointPath(robot.params, path)
        prof = solve(jp, rng, PathLimits(QD), "boundary", "boundary", intervals=args.intervals)
        lower = quad(lambda s: 1.0 / bound_curve(jp, [s], QD).sd_max[0], *rng, limit=400, epsrel=1e-10)[0]
        print(f"  {name:14s} T = {prof.period():.5f} s, bound {lower:.5f} s, ratio {prof.period() / lower:.5f}, "
              f"worst ratio {worst(jp, prof, PathLimits(QD)):.7f}, {prof.compute_time * 1000:.0f} ms")
    print("zero ends: ours vs toppra (2000 gridpoints); compute time vs toppra at its default grid")
    cases = [(f"qdd {a:g}", PathLimits(QD, qdd_max=(a, a, a))) for a in (20.0, 40.0, 80.0)]
    cases.append(("torque", PathLimits(QD, tau_max=TAU, friction=False)))
    for name in ("hc", "vc", "sl"):
        path, rng = PATHS[name]
        jp = JointPath(robot.params, path)
        for label, limits in cases:
            ours = solve(jp, rng, limits, "zero", "zero", intervals=args.intervals)
            line = f"  {name} {label:9s} ours T = {ours.period():.5f} s (worst {worst(jp, ours, limits):.7f}, {ours.compute_time * 1000:.0f} ms)"
            if have_toppra:
                fine, _ = toppra_run(jp, rng, limits, 2000)
                default, t_default = toppra_run(jp, rng, limits, None)
                if fine is not None and default is not None:
                    line += (f" | toppra T = {fine.period():.5f} s, ratio {ours.period() / fine.period():.5f}, "
                             f"toppra worst {worst(jp, fine, limits):.5f} (default grid {worst(jp, default, limits):.5f}), "
                             f"time ratio {ours.compute_time / t_default:.1f}")
            print(line)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

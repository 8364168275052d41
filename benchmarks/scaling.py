"""Planning time at scale: a 20-segment pick-and-place chain, and time against grid size.

* ``scenarios/optimal/pick-and-place.toml`` (four moves: lift, carry, lower; 12 lines and 8
  rounded corners planned with them as four chains): the time to read and plan the scenario (the
  optimal profiles, :func:`irb140.scenario.load_scenario`) and to plan and check it as
  ``irb140 plan`` does (:func:`irb140.planning.plans.plan` adds every segment's bound check);
  best of ``--repeat``.
* The time-optimal planner on hc under q'' <= 20 rad/s^2 (and, second, under torque limits
  with friction), rest to rest, on N = 100 ... 100 000 intervals: planning time and time per
  interval, and the exponent p of time ~ N^p fitted (least squares on log-log) from N = 1000 up.
  Linear time is p = 1.

    python benchmarks/scaling.py [--repeat K] [--largest N] [--plot FILE.png]
"""

from __future__ import annotations

import argparse
import logging
import math
import pathlib
import sys
import time

import numpy as np

from irb140 import IRB140
from irb140.path.joint_path import JointPath
from irb140.path.paths import preset
from irb140.planning.plans import plan
from irb140.planning.topp.optimal import PathLimits, solve
from irb140.scenario import SHIPPED, load_scenario

ROOT = pathlib.Path(__file__).resolve().parents[1]
CHAIN = SHIPPED / "optimal" / "pick-and-place.toml"
QD = (3.4907, 3.4907, 4.5379)
CASES = {
    "hc, q'' <= 20": PathLimits(QD, qdd_max=(20.0, 20.0, 20.0)),
    "hc, torque + friction": PathLimits(QD, tau_max=(300.0, 600.0, 150.0), friction=True),
}
#: The fit's smallest grid: below it fixed costs (Python calls, the path's set-up) dominate.
FIT_FROM = 1000


def best(fn, repeat: int) -> float:
    """The smallest wall time of ``repeat`` calls (s)."""
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def grid_sizes(largest: int) -> list[int]:
    """100, 300, 1000, 3000, ... up to ``largest``."""
    out, n = [], 100
    while n <= largest:
        out.append(n)
        n = 3 * n if str(n).startswith("1") else (10 * n) // 3
    return out


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timing runs, the best is kept")
    parser.add_argument("--largest", type=int, default=100_000, help="the largest grid (intervals)")
    parser.add_argument("--plot", default=str(pathlib.Path(__file__).with_name("scaling.png")))
    args = parser.parse_args()
    logging.disable(logging.WARNING)

    scenario = load_scenario(CHAIN)
    t_load = best(lambda: load_scenario(CHAIN), args.repeat)
    t_plan = best(lambda: plan(load_scenario(CHAIN)), args.repeat)
    kinds = [seg.path_label for seg in scenario.segments]
    result = plan(scenario)
    print(
        f"{CHAIN.relative_to(SHIPPED.parent)}: {len(kinds)} segments ({kinds.count('line')} lines, "
        f"{kinds.count('transition')} rounded corners), period {result.period:.4f} s"
    )
    print(
        f"  read and plan (the optimal profiles): {t_load * 1e3:.1f} ms; with every segment's bound check "
        f"(irb140 plan): {t_plan * 1e3:.1f} ms; goal <= 100 ms: {'met' if t_load <= 0.1 else 'NOT met'}"
    )

    robot = IRB140()
    jp = JointPath(robot.params, preset("hc"))
    sizes = grid_sizes(args.largest)
    curves = {}
    print("\nplanning time against grid intervals N (hc, rest to rest):")
    for label, limits in CASES.items():
        rows = []
        for n in sizes:
            repeat = max(1, min(args.repeat, int(2e5 // n)))
            t = best(lambda n=n: solve(jp, (-math.pi, math.pi), limits, "zero", "zero", intervals=n), repeat)
            rows.append((n, t))
            print(f"  {label:22s} N = {n:6d}: {t * 1e3:9.1f} ms, {t / n * 1e6:6.2f} us per interval")
        fit = [(n, t) for n, t in rows if n >= FIT_FROM]
        p = (
            float(np.polyfit(np.log([n for n, _ in fit]), np.log([t for _, t in fit]), 1)[0])
            if len(fit) >= 2
            else math.nan
        )
        curves[label] = (rows, p)
        print(f"  {label:22s} fitted exponent (N >= {FIT_FROM}): time ~ N^{p:.3f}")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.4, 4.4))
    for (label, (rows, p)), style in zip(curves.items(), ("o-", "s--")):
        ax.loglog([n for n, _ in rows], [t * 1e3 for _, t in rows], style, label=f"{label}: ~ N^{p:.2f}")
    n = np.array([rows[0][0] for rows, _ in curves.values()][:1] + [sizes[-1]], dtype=float)
    first_rows = next(iter(curves.values()))[0]
    ax.loglog(n, first_rows[-1][1] * 1e3 * n / sizes[-1], ":", color="0.5", label="linear")
    ax.set_xlabel("grid intervals N")
    ax.set_ylabel("planning time (ms)")
    ax.set_title("Time-optimal planning time on hc, rest to rest")
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(args.plot, dpi=110)
    plt.close(fig)
    print(f"\nplot: {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

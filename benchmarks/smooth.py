"""Jerk-limited time-optimal profiles: periods against the jerk-free optimum, and compute times.

Run ``python benchmarks/smooth.py`` (2-core machine: about a minute). Prints, for hc, vc and sl
with q̈ ≤ 20 rad/s² and zero ends, the jerk-free period, the jerk-limited period under loose
(5000, 2000 rad/s³) and the shipped (500 rad/s³) jerk limits with their ratios, the share of the
motion's time during which the jerk is within 2 % of its limit, and the planning times (best of
five); writes the period-vs-jerk-limit curve of hc to ``docs/period-vs-jerk.png``.
"""

from __future__ import annotations

import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from irb140.model.parameters import QD_MAX, RobotParameters  # noqa: E402
from irb140.path.joint_path import JointPath  # noqa: E402
from irb140.path.paths import preset  # noqa: E402
from irb140.planning.topp import jerk  # noqa: E402
from irb140.planning.topp.limit_ratios import constraint_ratios, joint_ratios  # noqa: E402
from irb140.planning.topp.optimal import PathLimits, solve  # noqa: E402

QDD = (20.0, 20.0, 20.0)


def timed(fn, repeat: int = 3):
    best, out = float("inf"), None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return out, best


def binding_time(jp: JointPath, prof, limits: PathLimits, within: float = 0.02) -> float:
    """Fraction of the motion's time during which some joint's jerk is within ``within`` of its limit
    (16 points per planning interval, the graded rest pieces included)."""
    grid = np.asarray(prof.grid)
    theta = (np.arange(16) + 0.5) / 16
    mid = (grid[:-1, None] + np.diff(grid)[:, None] * theta[None, :]).ravel()
    edges = np.concatenate(
        [(grid[:-1, None] + np.diff(grid)[:, None] * (np.arange(16) / 16)[None, :]).ravel(), grid[-1:]]
    )
    times = np.array([prof.period(a, b) for a, b in zip(edges[:-1], edges[1:])])
    ratios = joint_ratios(jp, prof, limits, mid)
    jerk_ratio = np.max([ratios[f"jerk {i}"] for i in (1, 2, 3)], axis=0)
    return float(np.sum(times[jerk_ratio >= 1.0 - within]) / np.sum(times))


def main() -> None:
    params = RobotParameters()
    print(
        "path  jerk limit  T jerk-free (s)  T jerk-limited (s)  ratio    jerk binding (time)  plan jerk-free (ms)  "
        "plan jerk-limited (ms)  time ratio  worst limit ratio (100x grid)"
    )
    for name in ("hc", "vc", "sl"):
        path = preset(name)
        jp = JointPath(params, path)
        free, t_free = timed(lambda: solve(jp, path.s_range, PathLimits(QD_MAX, QDD)), repeat=5)
        for j_max in (5000.0, 2000.0, 500.0):
            limits = PathLimits(QD_MAX, QDD, qddd_max=(j_max,) * 3)
            prof, t_jerk = timed(lambda: jerk.solve(jp, path.s_range, limits), repeat=5)
            s = np.linspace(*path.s_range, 100 * (len(prof.grid) - 1) + 1)
            worst = max(constraint_ratios(jp, prof, limits, s).values())
            print(
                f"{name:4s}  {j_max:10.0f}  {free.period():15.6f}  {prof.period():18.6f}  {prof.period() / free.period():.4f}"
                f"   {100 * binding_time(jp, prof, limits):17.1f} %  {1000 * t_free:18.1f}  {1000 * t_jerk:21.1f}"
                f"  {t_jerk / t_free:10.1f}  {worst:.7f}"
            )
    path = preset("hc")
    jp = JointPath(params, path)
    free = solve(jp, path.s_range, PathLimits(QD_MAX, QDD)).period()
    limits_list = [50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0]
    periods = [jerk.solve(jp, path.s_range, PathLimits(QD_MAX, QDD, qddd_max=(j,) * 3)).period() for j in limits_list]
    print("\nhc period against the jerk limit (q̈ ≤ 20 rad/s², zero ends):")
    for j, t in zip(limits_list, periods):
        print(f"  {j:6.0f} rad/s^3: T = {t:.4f} s ({t / free:.4f} x the jerk-free {free:.4f} s)")
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.semilogx(limits_list, periods, "o-", color="tab:red", label="jerk-limited (SLP)")
    ax.axhline(free, color="0.35", ls=":", label=f"jerk-free optimum, {free:.4f} s")
    ax.set_xlabel("joint jerk limit (rad/s³), every joint")
    ax.set_ylabel("period T (s)")
    ax.set_title("hc, q̈ ≤ 20 rad/s², zero ends")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    out = pathlib.Path(__file__).resolve().parent.parent / "docs" / "period-vs-jerk.png"
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()

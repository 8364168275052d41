"""Jerk-limited time-optimal profiles: periods against the jerk-free optimum, and compute times.

Run ``python benchmarks/smooth.py`` (2-core machine: about a minute). Prints, for hc, vc and sl
with q̈ ≤ 20 rad/s² and zero ends, the jerk-free period, the jerk-limited period under loose
(5000, 2000 rad/s³) and the shipped (500 rad/s³) jerk limits with their ratios, the share of the
motion's time during which the jerk is within 2 % of its limit, and the planning times (best of
five), the approach to the seven-phase closed form on an arc where Phi is linear in s, and the
period-vs-jerk-limit curve of hc (drawn to ``docs/period-vs-jerk.png``). ``--docs DIR`` also
writes the tables to ``DIR/bench-smooth.md``.
"""

from __future__ import annotations

import argparse
import pathlib
import time

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from doctables import TIMED, docs_argument, table, write  # noqa: E402

from irb140.model.parameters import QD_MAX, RobotParameters  # noqa: E402
from irb140.path.joint_path import JointPath  # noqa: E402
from irb140.path.paths import CircleArc, preset  # noqa: E402
from irb140.planning.topp import jerk  # noqa: E402
from irb140.planning.topp.limit_ratios import constraint_ratios, joint_ratios  # noqa: E402
from irb140.planning.topp.optimal import PathLimits, solve  # noqa: E402

QDD = (20.0, 20.0, 20.0)


#: The command that writes this benchmark's page of the docs.
COMMAND = "python benchmarks/smooth.py --docs docs/generated"


def timed(fn, repeat: int = 3):
    """(result, best wall time in s) over ``repeat`` calls; ``repeat=0``: one call, timed 0."""
    if repeat <= 0:
        return fn(), 0.0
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


#: The arc centred on joint 1's axis (q1 = s, q2 and q3 fixed: Phi linear in s), where the
#: seven-phase closed form is the optimum.
ARC = CircleArc(
    center=(0.0, 0.0, 0.5), radius=0.6, normal=(0.0, 0.0, 1.0), zero_direction=(1.0, 0.0, 0.0), s_range=(-2.5, 2.5)
)


def sections(repeat: int = 5) -> tuple[list[str], list[float], list[float], float]:
    """The tables as Markdown sections, and the hc period-vs-jerk curve (limits, periods, jerk-free
    period); ``repeat=0``: one untimed call each."""
    params = RobotParameters()
    rows = []
    for name in ("hc", "vc", "sl"):
        path = preset(name)
        jp = JointPath(params, path)
        free, t_free = timed(lambda: solve(jp, path.s_range, PathLimits(QD_MAX, QDD)), repeat)
        for j_max in (5000.0, 2000.0, 500.0):
            limits = PathLimits(QD_MAX, QDD, qddd_max=(j_max,) * 3)
            prof, t_jerk = timed(lambda: jerk.solve(jp, path.s_range, limits), repeat)
            s = np.linspace(*path.s_range, 100 * (len(prof.grid) - 1) + 1)
            worst = max(constraint_ratios(jp, prof, limits, s).values())
            rows.append(
                [
                    name,
                    f"{j_max:.0f}",
                    f"{free.period():.5f}",
                    f"{prof.period():.5f}",
                    f"{prof.period() / free.period():.4f}",
                    f"{100 * binding_time(jp, prof, limits):.1f} %",
                    f"{worst:.5f}",
                    f"{1000 * t_free:.1f}",
                    f"{1000 * t_jerk:.0f}",
                ]
            )
    out = [
        "### Jerk-limited periods (q̈ ≤ 20 rad/s², zero ends)\n\n"
        "\"Jerk binding\" is the share of the motion's time during which some joint's jerk is within 2 % of its "
        "limit; the worst ratio is the largest |q̇|, |q̈|, |q⃛| over its limit on a grid 100× finer than the "
        "plan's.\n\n"
        + table(
            [
                "path",
                "q⃛ ≤ (rad/s³)",
                "jerk-free T (s)",
                "T (s)",
                "ratio",
                "jerk binding",
                "worst ratio, 100× grid",
                f"plan jerk-free (ms){TIMED}",
                f"plan jerk-limited (ms){TIMED}",
            ],
            rows,
        )
    ]
    arc = JointPath(params, ARC)
    v, a, j_max = QD_MAX[0], 20.0, 200.0
    exact = jerk.seven_phase_period(ARC.s_range[1] - ARC.s_range[0], v, a, j_max)
    limits = PathLimits(QD_MAX, qdd_max=(a,) * 3, qddd_max=(j_max,) * 3)
    rows = []
    for n in (100, 200, 400, 800):
        prof, t_plan = timed(
            lambda: jerk.solve(arc, ARC.s_range, limits, intervals=n), max(1, repeat // 2) if repeat else 0
        )
        rows.append([str(n), f"{prof.period() / exact - 1.0:.2e}", f"{t_plan:.2f}"])
    out.append(
        f"### Against the seven-phase closed form\n\n"
        f"On the arc centred on joint 1's axis (Φ linear in s, q⃛ ≤ {j_max:g} rad/s³, q̈ ≤ {a:g} rad/s²) the optimum "
        f"is the classic seven-phase profile, T = {exact:.6f} s (`jerk.seven_phase_period`):\n\n"
        + table(["intervals", "T / closed form − 1", f"planning (s){TIMED}"], rows)
    )
    path = preset("hc")
    jp = JointPath(params, path)
    free = solve(jp, path.s_range, PathLimits(QD_MAX, QDD)).period()
    limits_list = [50.0, 100.0, 200.0, 500.0, 1000.0, 2000.0, 5000.0]
    periods = [jerk.solve(jp, path.s_range, PathLimits(QD_MAX, QDD, qddd_max=(j,) * 3)).period() for j in limits_list]
    out.append(
        f"### hc: period against the jerk limit\n\n"
        f"Jerk-free optimum {free:.4f} s (q̈ ≤ 20 rad/s², zero ends).\n\n"
        + table(
            ["q⃛ ≤ (rad/s³)", "T (s)", "T / jerk-free"],
            [[f"{j:.0f}", f"{t:.4f}", f"{t / free:.4f}"] for j, t in zip(limits_list, periods)],
        )
    )
    return out, limits_list, periods, free


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5, help="timing runs, the best is kept")
    docs_argument(parser)
    args = parser.parse_args()
    parts, limits_list, periods, free = sections(args.repeat)
    print("\n\n".join(parts))
    if args.docs:
        print(f"wrote {write(args.docs, 'smooth', COMMAND, parts)}")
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

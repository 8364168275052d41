"""``irb140 reproduce --only optimal``: the time-optimal and jerk-limited profiles beside the
thesis's splines, in closed loop through the FMUs."""

from __future__ import annotations

from irb140.cli.report import Gallery, Section, Table, flat_rows
from irb140.cli.reproduce_parts import CASE_NAMES, Run, case_gallery, pct, simulate_cases
from irb140.scenario import shipped_scenario_text

#: The columns of the optimal part's tables.
OPTIMAL_COLUMNS = (
    "case",
    "spline T (s)",
    "spline max h/ṡ_max",
    "optimal limits",
    "optimal T (s)",
    "vs spline",
    "worst ratio (100× grid)",
    "plan (ms)",
    "closed loop T (s)",
    "max joint error (rad)",
    "peak |τ| (N m)",
    "status",
)
SMOOTH_COLUMNS = (
    "case",
    "profile",
    "planned T (s)",
    "closed loop T (s)",
    "plan (ms)",
    "peak |τ| (N m)",
    "peak |τ̇| (N m/s)",
    "off reversals (N m/s)",
    "max joint error (rad)",
    "max deviation (mm)",
    "status",
)


def optimal(run: Run) -> Section:
    """The twelve cases with the thesis's splines and with time-optimal profiles, in closed loop."""
    runs = simulate_cases({name: name for name in CASE_NAMES}, run, "optimal", scenarios="optimal", figures=())
    results = _optimal_results(run, runs)
    rows = _optimal_rows(results)
    notes = _optimal_notes(results)
    smooth, smooth_rows, smooth_notes = _smooth_cases(run, runs)
    results["smooth"] = smooth
    notes += smooth_notes
    header, csv_rows = flat_rows({k: v for k, v in results.items() if k != "smooth"})
    return Section(
        "optimal",
        "Time-optimal profiles against the thesis's splines (closed loop through the FMUs)",
        "Beyond the thesis: for each case, the time-optimal profile under the scenario's limits (reachability "
        "analysis on 200 intervals, limits imposed on whole intervals and checked densely) beside the thesis's "
        "spline, then simulated in closed loop.",
        results,
        tables=[
            Table("", OPTIMAL_COLUMNS, rows, timed=("plan (ms)",)),
            Table(
                "Jerk-limited (q⃛ ≤ 500 rad/s³) against bang-bang profiles, closed loop through the FMUs",
                SMOOTH_COLUMNS,
                smooth_rows,
                timed=("plan (ms)",),
            ),
        ],
        notes=notes,
        galleries=(
            [
                case_gallery(
                    "Optimal profile (red) and the thesis's spline (grey) under the bound curves",
                    lambda n: f"optimal/{n}/plan.png",
                ),
                Gallery(
                    "Jerk-limited profiles (red) and the bang-bang ones (grey)",
                    ["plan"],
                    [(n, [(n, f"smooth/{n}/plan.png")]) for n in SMOOTH_CASES],
                ),
            ]
            if run.out
            else []
        ),
        csv={
            "optimal.csv": (header, csv_rows),
            "smooth.csv": flat_rows({f"{n}/{kind}": r for n, pair in smooth.items() for kind, r in pair.items()}),
        },
        failed=[
            f"{k} ({r['status']})"
            for k, r in results.items()
            if k != "smooth" and not (r["completed"] or r["velocity_only_overshoot"])
        ]
        + [
            f"smooth/{n}/{kind} ({r['status']})"
            for n, pair in smooth.items()
            for kind, r in pair.items()
            if r["status"] != "completed"
        ],
    )


def _optimal_results(run: Run, runs: dict) -> dict:
    """Per case: the spline's and the optimal profile's periods and bounds, the plan's limits and
    worst ratio on a grid 100x finer, and the closed loop's outcome."""
    import numpy as np

    from irb140.planning.plans import plan
    from irb140.planning.topp.limit_ratios import constraint_ratios
    from irb140.scenario import loads_scenario

    results: dict = {}
    for name in CASE_NAMES:
        d, planned = runs[name]
        spline = plan(loads_scenario(shipped_scenario_text(name), name))
        seg = planned.segments[0]
        prof = seg.segment.profile
        dense = np.linspace(prof.s_start, prof.s_end, 100 * (len(prof.grid) - 1) + 1)
        lim = prof.limits
        results[name] = {
            "spline_period_s": spline.period,
            "spline_max_bound_ratio": spline.segments[0].bounds.max_ratio,
            "optimal_period_s": planned.period,
            "qdd_max": list(lim.qdd_max) if lim.qdd_max else None,
            "tau_max": list(lim.tau_max) if lim.tau_max else None,
            "compute_time_s": prof.compute_time,
            "intervals": len(prof.grid) - 1,
            "worst_ratio_100x": max(constraint_ratios(seg.joint_path, prof, lim, dense).values()),
            "period_s": d["period_s"],
            "status": d["status"],
            "completed": d["completed"],
            "as_planned": d["as_planned"],
            "max_joint_error_rad": d["max_joint_error_rad"],
            "max_task_error_m": d["max_task_error_m"],
            "peak_torque_Nm": max(d["peak_torque_Nm"]),
            "peak_joint_speed_ratio": d["peak_joint_speed_ratio"],
            # Under velocity limits alone the profile is the bound curve, kinks included: the arm
            # cannot take a kink within 5 % of the speed limit (an accepted outcome, in a note).
            "velocity_only_overshoot": (
                lim.qdd_max is None
                and lim.tau_max is None
                and d["status"] == "limits_exceeded"
                and (d.get("limit_excess") or {}).get("quantity") == "joint speed"
            ),
        }
        if run.out is not None:
            from irb140.plotting import plot_plan

            plot_plan(planned, run.out / "optimal" / name / "plan.png", compare=spline)
    return results


def _optimal_rows(results: dict) -> list:
    """The optimal part's table rows."""
    rows = []
    for name, r in results.items():
        limit = "velocity only" if r["qdd_max"] is None else f"q̈ ≤ {r['qdd_max'][0]:g} rad/s²"
        rows.append(
            [
                name,
                f"{r['spline_period_s']:.4f}",
                f"{r['spline_max_bound_ratio']:.4f}",
                limit,
                f"{r['optimal_period_s']:.4f}",
                pct(r["optimal_period_s"] / r["spline_period_s"] - 1),
                f"{r['worst_ratio_100x']:.7f}",
                f"{r['compute_time_s'] * 1000:.1f}",
                f"{r['period_s']:.4f}",
                f"{r['max_joint_error_rad']:.1e}",
                f"{r['peak_torque_Nm']:.0f}",
                r["status"],
            ]
        )
    return rows


def _optimal_notes(results: dict) -> list[str]:
    """One sentence per finding of the optimal part."""
    velocity_only = [n for n, r in results.items() if r["qdd_max"] is None]
    gains = [r["optimal_period_s"] / r["spline_period_s"] - 1 for n, r in results.items() if n in velocity_only]
    done = sum(r["completed"] for r in results.values())
    notes = [
        f"Every limit holds between the gridpoints too: the worst constraint ratio on a grid 100× finer than "
        f"the planning grid is {max(r['worst_ratio_100x'] for r in results.values()):.7f}.",
        f"{done} of {len(results)} optimal profiles complete in closed loop through the FMUs.",
    ]
    kinked = [n for n, r in results.items() if r["velocity_only_overshoot"]]
    if kinked:
        notes.append(
            f"{', '.join(kinked)} (velocity limits only) end limits_exceeded: the profile is the velocity "
            "bound curve itself, with its kinks, and the arm overshoots the joint speed limit there, to "
            f"{max(results[n]['peak_joint_speed_ratio'] for n in kinked):.3f} times it; acceleration "
            "limits (the s, v and r cases) leave the loop the room it needs."
        )
    if gains:
        notes.insert(
            0,
            f"Under the velocity limits alone (the thesis's), the time-optimal profiles take "
            f"{-100 * max(gains):.0f}–{-100 * min(gains):.0f} % less time than the thesis's hand-tuned splines "
            f"({', '.join(velocity_only)}); the other cases add acceleration limits the splines ignore.",
        )
    return notes


#: The cases planned with a jerk limit too (``scenarios/smooth/``).
SMOOTH_CASES = ("hc-s", "hc-r", "vc-s", "sl-s")


def _smooth_cases(run: Run, bang_bang: dict) -> tuple[dict, list, list]:
    """The jerk-limited cases beside their bang-bang runs: results, table rows and notes."""
    runs = simulate_cases({n: n for n in SMOOTH_CASES}, run, "smooth", scenarios="smooth", figures=())
    results, rows = {}, []
    for name in SMOOTH_CASES:
        pair = {}
        for kind, (d, planned) in (("bang-bang", bang_bang[name]), ("jerk-limited", runs[name])):
            prof = planned.segments[0].segment.profile
            pair[kind] = {
                "planned_period_s": planned.period,
                "period_s": d["period_s"],
                "compute_time_s": prof.compute_time,
                "peak_torque_Nm": max(d["peak_torque_Nm"]),
                "peak_torque_rate_Nm_s": max(d["peak_torque_rate_Nm_s"]),
                "peak_torque_rate_off_reversals_Nm_s": max(d["peak_torque_rate_off_reversals_Nm_s"]),
                "max_joint_error_rad": d["max_joint_error_rad"],
                "max_deviation_m": d["max_deviation_from_original_path_m"],
                "status": d["status"],
            }
            r = pair[kind]
            rows.append(
                [
                    name,
                    kind,
                    f"{r['planned_period_s']:.4f}",
                    f"{r['period_s']:.4f}",
                    f"{r['compute_time_s'] * 1000:.0f}",
                    f"{r['peak_torque_Nm']:.0f}",
                    f"{r['peak_torque_rate_Nm_s']:.0f}",
                    f"{r['peak_torque_rate_off_reversals_Nm_s']:.0f}",
                    f"{r['max_joint_error_rad']:.1e}",
                    f"{r['max_deviation_m'] * 1e3:.2g}",
                    r["status"],
                ]
            )
        results[name] = pair
        if run.out is not None:
            from irb140.plotting import plot_plan

            plot_plan(runs[name][1], run.out / "smooth" / name / "plan.png", compare=bang_bang[name][1])
    slower = [r["jerk-limited"]["planned_period_s"] / r["bang-bang"]["planned_period_s"] - 1 for r in results.values()]

    def fall(key):
        return ", ".join(f"{n} {r['bang-bang'][key] / r['jerk-limited'][key]:.1f}×" for n, r in results.items())

    notes = [
        f"With the jerk limited to 500 rad/s³ the planned periods are {100 * min(slower):.1f}–{100 * max(slower):.1f} % "
        f"longer than the bang-bang optimum. In closed loop the peak commanded torque rate falls by "
        f"{fall('peak_torque_rate_Nm_s')}; away from the joints' velocity reversals by "
        f"{fall('peak_torque_rate_off_reversals_Nm_s')}. At a reversal Coulomb friction (the compensation's "
        f"sign and the plant's own, with the loop's answer to it) steps the torque within one 4 ms step "
        f"whatever the profile; hc-r's start from rest onto a moving reference sets its peak for both profiles."
    ]
    return results, rows, notes


# -- Robustness -------------------------------------------------------------------------------

"""``irb140 reproduce [--only PART] [--json] [--out DIR]``: the thesis's results beside ours."""

from __future__ import annotations

import argparse
import csv
import importlib.resources
import pathlib

from irb140.reference import CASES, CHAPTER_6, CHAPTER_7, CHAPTER_7_RADII, PATHS, TABLE_5_1, TABLE_5_2
from irb140.cli.output import output_dir, print_json, progress, table

PARTS = ("table5.1", "table5.2", "chapter6", "chapter7", "optimal", "robustness")

#: Chapter 6 keys -> shipped scenario files.
CHAPTER_6_FILES = {
    f"{a}+{b}/{kind}": f"chapter6/{a}-{b}-{kind}"
    for a, b in (("hc", "sl"), ("vc", "sl"), ("hc", "vc"))
    for kind in ("zero", "boundary")
}
CHAPTER_7_FILES = {f"r_t={r}": f"chapter7/hc-sl-rt{r}" for r in CHAPTER_7_RADII} | {
    "r_t=0.04/boundary": "chapter7/hc-sl-rt0.04-boundary"
}


def add_parser(sub) -> None:
    """Register the ``reproduce`` command."""
    p = sub.add_parser("reproduce", help="reproduce the thesis's tables and compare")
    p.add_argument("--only", metavar="PART[,PART...]",
                   help=f"run these parts only, comma-separated: {', '.join(PARTS)}")
    p.add_argument("--cases", metavar="CASE[,CASE...]",
                   help="robustness: only these of the twelve cases, e.g. sl-s,hc-f (default: all)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument("--out", metavar="DIR", help="write CSV tables and figures to DIR")
    p.add_argument("--engine", choices=("fmu", "direct"), default="fmu", help="co-simulation engine (table5.2)")
    p.add_argument("--fmu-dir", default=None, help="where FMUs are built/reused (default: user cache)")
    p.add_argument("--workers", type=int, default=None,
                   help="worker processes for the robustness study (default: one per core)")
    p.set_defaults(execute=execute)


def shipped_scenario_text(case: str, folder: str = "thesis") -> str:
    """Text of a shipped scenario, e.g. ``shipped_scenario_text("hc-f")`` or ``("hc-s", "optimal")``."""
    res = importlib.resources.files("irb140") / "scenarios" / folder / f"{case}.toml"
    return res.read_text(encoding="utf-8")


def optimal_cases(out: pathlib.Path | None, engine: str, fmu_dir) -> dict:
    """The twelve Table 5.1 cases with the thesis's splines and with time-optimal profiles.

    For each case: the spline's planned period and its largest h/sd_max on the true path; the
    optimal profile's period, limits, compute time and worst constraint ratio on a grid a
    hundred times finer than its planning grid; and the optimal profile in closed loop through
    the co-simulation (period, tracking error, peak torque).
    """
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario

    import numpy as np

    from irb140.planning.topp.limit_ratios import constraint_ratios

    names = [f"{path}-{case}" for path in PATHS for case in CASES]
    runs = simulate_cases({name: name for name in names}, out, "optimal", engine, fmu_dir, scenarios="optimal")
    results: dict = {}
    for name in names:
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
            "max_joint_error_rad": d["max_joint_error_rad"],
            "max_task_error_m": d["max_task_error_m"],
            "peak_torque_Nm": max(d["peak_torque_Nm"]),
        }
        if out is not None:
            from irb140.plotting import plot_plan

            plot_plan(planned, out / "optimal" / name / "plan.png", compare=spline)
    return results


def table_5_1(out: pathlib.Path | None) -> dict:
    """Plan the twelve Table 5.1 cases; returns ``{path: {case: period}}`` and per-case details."""
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario

    periods: dict = {}
    details = []
    for path in PATHS:
        periods[path] = {}
        for case in CASES:
            name = f"{path}-{case}"
            result = plan(loads_scenario(shipped_scenario_text(name), name))
            periods[path][case] = result.period
            b = result.segments[0].bounds
            details.append((path, case, result.period, b))
            if out is not None:
                from irb140.plotting import plot_plan

                plot_plan(result, out / f"plan-{name}.png")
    return {"periods": periods, "details": details}


def table_5_2(out: pathlib.Path | None, engine: str, fmu_dir) -> dict:
    """Simulate the twelve single-segment cases in closed loop; returns per-case summaries."""
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario

    from irb140.cli.cosim import SimOptions, simulate, summary, write_results

    results: dict = {}
    for path in PATHS:
        results[path] = {}
        for case in CASES:
            name = f"{path}-{case}"
            text = shipped_scenario_text(name)
            planned = plan(loads_scenario(text, name))
            sim = simulate(text, planned, SimOptions(engine=engine), fmu_dir)
            data = summary(sim, planned)
            results[path][case] = data
            if out is not None:
                case_dir = out / "table5.2" / name
                case_dir.mkdir(parents=True, exist_ok=True)
                write_results(case_dir, sim)
                from irb140.plotting import plot_simulation

                plot_simulation(sim.trace, planned.segments[0].joint_path.params, name, case_dir)
    return results


#: Actuator torque limits (N m) of the Chapter 6 runs with limited actuators (the limits of the optimal study).
ACTUATOR_LIMITS = (300.0, 600.0, 150.0)


def simulate_cases(files: dict, out: pathlib.Path | None, folder: str, engine: str, fmu_dir,
                   scenarios: str = "thesis", overrides: tuple = ()) -> dict:
    """Simulate shipped scenarios (of ``scenarios/<scenarios>/``) by key; returns ``{key: (summary, planned)}``."""
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario

    from irb140.cli.cosim import SimOptions, simulate, summary, write_results

    results = {}
    for key, name in files.items():
        text = shipped_scenario_text(name, scenarios)
        planned = plan(loads_scenario(text, name))
        sim = simulate(text, planned, SimOptions(engine=engine, overrides=overrides), fmu_dir)
        results[key] = (summary(sim, planned), planned)
        if out is not None:
            case_dir = out / folder / key.replace("/", "-").replace("=", "")
            case_dir.mkdir(parents=True, exist_ok=True)
            write_results(case_dir, sim)
            from irb140.plotting import plot_simulation

            plot_simulation(sim.trace, planned.segments[0].joint_path.params, key, case_dir)
    return results


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    out = output_dir(args.out) if args.out else None
    parts = _parts(args.only)
    cases = _cases(args.cases)
    results: dict = {}
    if "table5.1" in parts:
        t51 = table_5_1(out)
        results["table5.1"] = t51["periods"]
        rows = []
        for path, case, ours, b in t51["details"]:
            thesis = TABLE_5_1[path][case]
            rows.append([f"{path}-{case}", f"{thesis:.10f}", f"{ours:.10f}", f"{ours / thesis - 1:+.2e}",
                         f"{b.max_ratio:.4f} (joint {b.joint}, s={b.s:.4f})"])
        if out is not None:
            with open(out / "table5.1.csv", "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["case", "thesis_period_s", "our_period_s", "relative_difference",
                            "max_bound_ratio", "binding_joint", "at_s"])
                for path, case, ours, b in t51["details"]:
                    thesis = TABLE_5_1[path][case]
                    w.writerow([f"{path}-{case}", thesis, ours, ours / thesis - 1, b.max_ratio, b.joint, b.s])
        if not args.json:
            print("Table 5.1: planned periods T = integral ds / h(s) (natural cubic spline through the thesis points)")
            print(table(["case", "thesis (s)", "ours (s)", "rel. diff", "max h/sd_max on the true path"], rows))
    if "table5.2" in parts:
        fmu_dir = pathlib.Path(args.fmu_dir) if args.fmu_dir else None
        t52 = table_5_2(out, args.engine, fmu_dir)
        results["table5.2"] = {
            path: {
                case: {
                    "period_s": d["period_s"],
                    "planned_period_s": d["planned_period_s"],
                    "max_joint_error_rad": d["max_joint_error_rad"],
                    "max_task_error_m": d["max_task_error_m"],
                    "status": d["status"],
                    "completed": d["completed"],
                    "real_time_factor": d["real_time_factor"],
                }
                for case, d in row.items()
            }
            for path, row in t52.items()
        }
        rows = []
        for path, row in t52.items():
            for case, d in row.items():
                thesis = TABLE_5_2[path][case]
                rows.append([f"{path}-{case}", f"{thesis:.2f}", f"{d['period_s']:.4f}", f"{d['period_s'] / thesis - 1:+.1%}",
                             f"{d['planned_period_s']:.4f}", f"{d['period_s'] / d['planned_period_s'] - 1:+.2%}",
                             f"{d['max_joint_error_rad']:.2e}", f"{d['real_time_factor']:.1f}x"])
        if out is not None:
            with open(out / "table5.2.csv", "w", newline="") as fh:
                w = csv.writer(fh)
                w.writerow(["case", "thesis_period_s", "our_period_s", "our_planned_period_s", "max_joint_error_rad",
                            "max_task_error_m", "real_time_factor"])
                for path, row in t52.items():
                    for case, d in row.items():
                        w.writerow([f"{path}-{case}", TABLE_5_2[path][case], d["period_s"], d["planned_period_s"],
                                    d["max_joint_error_rad"], d["max_task_error_m"], d["real_time_factor"]])
        if not args.json:
            print(f"\nTable 5.2: simulated periods, closed loop at 4 ms ({args.engine} engine)")
            print(table(["case", "thesis (s)", "ours (s)", "vs thesis", "our plan (s)", "vs plan",
                         "max |q - Phi(Pr q)| (rad)", "real time"], rows))
    fmu_dir = pathlib.Path(args.fmu_dir) if args.fmu_dir else None
    report: list[str] = []
    if "chapter6" in parts:
        ch6 = simulate_cases(CHAPTER_6_FILES, out, "chapter6", args.engine, fmu_dir)
        limited = tuple(("plant", f"tau_max{i + 1}", repr(v)) for i, v in enumerate(ACTUATOR_LIMITS))
        ch6_limited = simulate_cases(CHAPTER_6_FILES, None, "chapter6", args.engine, fmu_dir, overrides=limited)
        results["chapter6"] = {
            key: {
                "period_s": d["period_s"],
                "planned_period_s": d["planned_period_s"],
                "max_joint_error_rad": d["max_joint_error_rad"],
                "max_task_error_m": d["max_task_error_m"],
                "tracking_failed": d["tracking_failed"],
                "status": d["status"],
                "corner_angle_deg": d["connections"][0]["corner_angle_deg"],
                "peak_torque_Nm": d["peak_torque_Nm"],
                "actuator_limited": {k: ch6_limited[key][0][k] for k in
                                     ("status", "period_s", "max_joint_error_rad", "max_task_error_m")},
            }
            for key, (d, _) in ch6.items()
        }
        rows = [[key, f"{CHAPTER_6[key]['simulated']:.3f}", f"{r['period_s']:.4f}", f"{CHAPTER_6[key]['planned']:.3f}",
                 f"{r['planned_period_s']:.4f}", f"{r['corner_angle_deg']:.1f}", f"{r['max_joint_error_rad']:.2e}",
                 r["status"], CHAPTER_6[key]["tracking"], f"{max(r['peak_torque_Nm']):.0f}",
                 f"{r['actuator_limited']['status']} ({r['actuator_limited']['max_task_error_m'] * 1e3:.1f} mm)"]
                for key, r in results["chapter6"].items()]
        headers = ["case", "thesis T (s)", "ours T (s)", "thesis plan (s)", "our plan (s)", "corner (deg)",
                   "max joint error (rad)", "ours", "thesis", "peak |tau| (N m)",
                   "ours, torques limited to 300/600/150 N m"]
        report.append(markdown_table("Chapter 6: connected segments", headers, rows))
        if not args.json:
            print("\n" + report[-1])
    if "chapter7" in parts:
        ch7 = simulate_cases(CHAPTER_7_FILES, out, "chapter7", args.engine, fmu_dir)
        results["chapter7"] = {
            key: {
                "period_s": d["period_s"],
                "planned_period_s": d["planned_period_s"],
                "max_task_deviation_m": d["max_deviation_from_original_path_m"],
                "geometric_deviation_m": d["transitions"][0]["geometric_deviation_m"],
                "max_joint_error_rad": d["max_joint_error_rad"],
                "tracking_failed": d["tracking_failed"],
            }
            for key, (d, _) in ch7.items()
        }
        rows = []
        for key, r in results["chapter7"].items():
            ref = CHAPTER_7.get(key, {})
            rows.append([key, f"{ref['simulated']:.4f}" if "simulated" in ref else "-", f"{r['period_s']:.4f}",
                         f"{r['planned_period_s']:.4f}",
                         f"{ref['task_space_deviation_m']:.3f}" if "task_space_deviation_m" in ref else "-",
                         f"{r['max_task_deviation_m']:.4f}", f"{r['geometric_deviation_m']:.4f}",
                         f"{r['max_joint_error_rad']:.2e}"])
        headers = ["case", "thesis T (s)", "ours T (s)", "our plan (s)", "thesis deviation (m)",
                   "our deviation (m)", "arc vs corner (m)", "max joint error (rad)"]
        report.append(markdown_table("Chapter 7: corner transitions (hc -> arc -> sl)", headers, rows))
        if not args.json:
            print("\n" + report[-1])
        if out is not None:
            from irb140.plotting import plot_tradeoff

            plot_tradeoff(
                [float(k.split("=")[1]) for k in results["chapter7"] if "/" not in k],
                [r["period_s"] for k, r in results["chapter7"].items() if "/" not in k],
                [r["max_task_deviation_m"] for k, r in results["chapter7"].items() if "/" not in k],
                out / "chapter7_tradeoff.png",
            )
    if "optimal" in parts:
        opt = optimal_cases(out, args.engine, fmu_dir)
        results["optimal"] = opt
        rows = []
        for name, r in opt.items():
            limit = "velocity only" if r["qdd_max"] is None else f"qdd <= {r['qdd_max'][0]:g} rad/s^2"
            rows.append([name, f"{r['spline_period_s']:.4f}", f"{r['spline_max_bound_ratio']:.4f}", limit,
                         f"{r['optimal_period_s']:.4f}", f"{r['optimal_period_s'] / r['spline_period_s'] - 1:+.1%}",
                         f"{r['worst_ratio_100x']:.7f}", f"{r['compute_time_s'] * 1000:.1f}", f"{r['period_s']:.4f}",
                         f"{r['max_joint_error_rad']:.1e}", f"{r['peak_torque_Nm']:.0f}"])
        headers = ["case", "spline T (s)", "spline max h/sd_max", "optimal limits", "optimal T (s)", "vs spline",
                   "worst ratio (100x grid)", "plan (ms)", "closed loop T (s)", "max joint error (rad)",
                   "peak |tau| (N m)"]
        report.append(markdown_table("Time-optimal profiles against the thesis's splines (closed loop through the FMUs)",
                               headers, rows))
        if not args.json:
            print("\n" + report[-1])
        if out is not None:
            with open(out / "optimal.csv", "w", newline="") as fh:
                w = csv.writer(fh)
                keys = list(next(iter(opt.values())))
                w.writerow(["case"] + keys)
                for name, r in opt.items():
                    w.writerow([name] + [r[k] for k in keys])
    if "robustness" in parts:
        from irb140.cli import reproduce_robustness as robustness

        if args.workers is not None and args.workers < 1:
            from irb140.errors import IRB140Error

            raise IRB140Error(f"--workers {args.workers}: must be at least 1")
        from irb140.cli.cosim import default_fmu_dir

        runs = robustness.run_study(args.engine, fmu_dir or default_fmu_dir(), args.workers, _progress, cases)
        results["robustness"] = {"cases": robustness.nested(runs), "worst": robustness.worst_cases(runs)}
        report.append(robustness.markdown(runs))
        if not args.json:
            print("\n" + report[-1])
        if out is not None:
            robustness.write_csv(out, runs)
            _plot_robustness(runs, out / "robustness.png")
    if out is not None:
        write_report(out, results, report)
    if args.json:
        print_json(results)
    return 0


def _parts(text: str | None) -> list[str]:
    """The parts named by ``--only`` (all by default)."""
    from irb140.errors import IRB140Error

    if not text:
        return list(PARTS)
    parts = [p.strip() for p in text.split(",") if p.strip()]
    for part in parts:
        if part not in PARTS:
            raise IRB140Error(f"--only {text!r}: unknown part {part!r} (parts: {', '.join(PARTS)})")
    return parts


def _cases(text: str | None) -> tuple[str, ...] | None:
    """The cases named by ``--cases`` (None: all twelve)."""
    from irb140.errors import IRB140Error

    if not text:
        return None
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    valid = [f"{p}-{c}" for p in PATHS for c in CASES]
    for name in names:
        if name not in valid:
            raise IRB140Error(f"--cases {text!r}: unknown case {name!r} (cases: {', '.join(valid)})")
    return names


def _progress(done: int, total: int) -> None:
    progress("robustness", done, total)


def _plot_robustness(runs: list[dict], file: pathlib.Path) -> None:
    from irb140.plotting import plot_robustness
    from irb140.cli.reproduce_robustness import CONTROLLERS, PERTURBATIONS

    cases = list(dict.fromkeys(r["case"] for r in runs))
    labels = list(PERTURBATIONS)
    deviations = {c: {} for c in CONTROLLERS}
    statuses = {c: {} for c in CONTROLLERS}
    for r in runs:
        if r["perturbation"] in PERTURBATIONS:
            deviations[r["controller"]][(r["case"], r["perturbation"])] = r.get("max_task_error_m")
            statuses[r["controller"]][(r["case"], r["perturbation"])] = r["status"]
    plot_robustness(cases, labels, deviations, statuses, file)


def markdown_table(title: str, headers, rows) -> str:
    """A markdown table with a title (a ``|`` inside a cell is escaped)."""

    def cell(value) -> str:
        return str(value).replace("|", "\\|")

    lines = [f"### {title}", "", "| " + " | ".join(cell(h) for h in headers) + " |", "|" + "---|" * len(headers)]
    lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
    return "\n".join(lines)


def write_report(out: pathlib.Path, results: dict, sections: list[str]) -> pathlib.Path:
    """``report.md``: each thesis table beside ours, with the figures."""
    lines = ["# Reproduction of Røv (NTNU 2014), Chapters 4-7", ""]
    t51 = results.get("table5.1", {})
    if t51:
        rows = [[f"{p}-{c}", f"{TABLE_5_1[p][c]:.10f}", f"{t51[p][c]:.10f}", f"{t51[p][c] / TABLE_5_1[p][c] - 1:+.1e}"]
                for p in PATHS for c in CASES]
        lines += [markdown_table("Table 5.1: planned periods", ["case", "thesis (s)", "ours (s)", "rel. diff"], rows), ""]
        lines += ["Bound curves and profiles: `plan-<case>.png`.", ""]
    t52 = results.get("table5.2", {})
    if t52:
        rows = [[f"{p}-{c}", f"{TABLE_5_2[p][c]:.2f}", f"{t52[p][c]['period_s']:.4f}",
                 f"{t52[p][c]['planned_period_s']:.4f}", f"{t52[p][c]['max_joint_error_rad']:.2e}"]
                for p in PATHS for c in CASES]
        lines += [markdown_table("Table 5.2: simulated periods (closed loop, 4 ms, FMUs)",
                           ["case", "thesis (s)", "ours (s)", "our plan (s)", "max joint error (rad)"], rows), ""]
        lines += ["Per case: `table5.2/<case>/{results.csv,joints.png,errors.png,task_space.png}`.", ""]
    for section in sections:
        lines += [section, ""]
    if "chapter7" in results:
        lines += ["![deviation against period](chapter7_tradeoff.png)", ""]
    if "robustness" in results:
        lines += ["![deviation per case and perturbation](robustness.png)", ""]
    lines += ["Tracking counts as failed when the end is not reached or a joint error exceeds 0.01 rad.", ""]
    file = out / "report.md"
    file.write_text("\n".join(lines))
    return file

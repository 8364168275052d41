"""``irb140 reproduce [--only PART] [--json] [--out DIR]``: the thesis's results beside ours."""

from __future__ import annotations

import argparse
import csv
import importlib.resources
import pathlib

from ..planning import plan
from ..reference import CASES, PATHS, TABLE_5_1
from ..scenario import loads_scenario
from .output import output_dir, print_json, table

PARTS = ("table5.1",)


def add_parser(sub) -> None:
    """Register the ``reproduce`` command."""
    p = sub.add_parser("reproduce", help="reproduce the thesis's tables and compare")
    p.add_argument("--only", choices=PARTS, help="run one part only")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument("--out", metavar="DIR", help="write CSV tables and figures to DIR")
    p.set_defaults(execute=execute)


def thesis_scenario_text(case: str) -> str:
    """Text of a shipped thesis scenario, e.g. ``thesis_scenario_text("hc-f")``."""
    res = importlib.resources.files("irb140") / "scenarios" / "thesis" / f"{case}.toml"
    return res.read_text(encoding="utf-8")


def table_5_1(out: pathlib.Path | None) -> dict:
    """Plan the twelve Table 5.1 cases; returns ``{path: {case: period}}`` and per-case details."""
    periods: dict = {}
    details = []
    for path in PATHS:
        periods[path] = {}
        for case in CASES:
            name = f"{path}-{case}"
            result = plan(loads_scenario(thesis_scenario_text(name), name))
            periods[path][case] = result.period
            b = result.segments[0].bounds
            details.append((path, case, result.period, b))
            if out is not None:
                from ..plotting import plot_plan

                plot_plan(result, out / f"plan-{name}.png")
    return {"periods": periods, "details": details}


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    out = output_dir(args.out) if args.out else None
    parts = [args.only] if args.only else list(PARTS)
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
    if args.json:
        print_json(results)
    return 0

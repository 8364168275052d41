"""``irb140 build-fmus --out DIR``: write plant.fmu, controller.fmu, trajectory.fmu, pd_controller.fmu."""

from __future__ import annotations

import argparse

from irb140.cli.output import output_dir, print_json


def add_parser(sub) -> None:
    """Register the ``build-fmus`` command."""
    p = sub.add_parser("build-fmus", help="build the co-simulation units as FMI 2.0 FMUs")
    p.add_argument("--out", required=True, metavar="DIR", help="destination folder")
    p.add_argument("--validate", action="store_true", help="run fmpy's validation on each FMU")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140_fmus.build import build_all

    out = output_dir(args.out)
    built = build_all(out)
    report = {}
    for name, path in built.items():
        problems = []
        if args.validate:
            from fmpy.validation import validate_fmu

            problems = list(validate_fmu(str(path)))
        report[name] = {"fmu": str(path), "problems": problems}
    if args.json:
        print_json(report)
    else:
        for name, r in report.items():
            status = "" if not args.validate else (" (valid)" if not r["problems"] else f" ({len(r['problems'])} problems)")
            print(f"{name}: {r['fmu']}{status}")
            for prob in r["problems"]:
                print(f"  {prob}")
    return 1 if any(r["problems"] for r in report.values()) else 0

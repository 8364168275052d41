"""``irb140 build-fmus --out DIR [--native [--scenario FILE]]``: write the co-simulation units.

The Python units (the default, as the project's design asks): plant, sensor, controller,
pd_controller and trajectory, pythonfmu FMUs over the domain package. With ``--native``, the
same five units over the numeric core with no Python at run time (linux64 and, with mingw-w64,
win64 binaries); the native trajectory unit plays a plan made here, so it needs ``--scenario``
(without it, the other four are written). The model descriptions of both flavours are the same
(names, value references, causality, units, start values): a system swaps one for the other.
"""

from __future__ import annotations

import argparse
import pathlib

from irb140.cli.output import output_dir, print_json


def add_parser(sub) -> None:
    """Register the ``build-fmus`` command."""
    p = sub.add_parser("build-fmus", help="build the co-simulation units as FMI 2.0 FMUs")
    p.add_argument("--out", required=True, metavar="DIR", help="destination folder")
    p.add_argument(
        "--native",
        action="store_true",
        help="the native units: the numeric core and the FMI layer, no Python at run time",
    )
    p.add_argument(
        "--scenario",
        metavar="FILE",
        default=None,
        help="with --native: the scenario (TOML) the trajectory unit is built for (its plan is made here)",
    )
    p.add_argument("--validate", action="store_true", help="run fmpy's validation on each FMU")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def _native(args: argparse.Namespace, out: pathlib.Path) -> dict[str, pathlib.Path]:
    from irb140.control.motion import segments_of
    from irb140.cosim import default_fmu_dir
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario
    from irb140_fmus.build import UNITS, build_native_unit, ensure_built

    cache = default_fmu_dir()
    python = ensure_built(cache)
    text = plan_blob = None
    if args.scenario is not None:
        planned = plan(load_scenario(args.scenario))
        text = pathlib.Path(args.scenario).read_text(encoding="utf-8")
        plan_blob = segments_of(planned).plan
    names = [n for n in UNITS if n != "trajectory" or text is not None]
    return {name: build_native_unit(name, python[name], out, cache, text, plan_blob) for name in names}


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140.errors import ArgumentError

    if args.scenario is not None and not args.native:
        raise ArgumentError(
            f"--scenario {args.scenario}: only the native trajectory unit is built for a scenario "
            "(give --native); the Python one plans the scenario it is given at run time"
        )
    out = output_dir(args.out)
    if args.native:
        built = _native(args, out)
    else:
        from irb140_fmus.build import build_all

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
            status = (
                "" if not args.validate else (" (valid)" if not r["problems"] else f" ({len(r['problems'])} problems)")
            )
            print(f"{name}: {r['fmu']}{status}")
            for prob in r["problems"]:
                print(f"  {prob}")
        if args.native and args.scenario is None:
            print("trajectory: not built (the native trajectory unit plays a plan made at export: give --scenario)")
    return 1 if any(r["problems"] for r in report.values()) else 0

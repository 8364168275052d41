"""``irb140 export-ssp SCENARIO.toml --out DIR``: the closed loop as an SSP 1.0 package.

The package holds the FMUs (``resources/``) and ``SystemStructure.ssd``: the
units, their connections, every parameter the master sets (the plant's
initial state, the scenario as text, the controller's gains), the default
experiment (stop time; the 4 ms step as the OSP fixed-step annotation) and the
master's timing. Gauss–Seidel and Jacobi masters need different gains; the
default is ``--mode jacobi``, the timing of SSP tools (libcosim's and fmpy's
algorithms are Jacobi-type), and the controller's ``timing`` parameter in the
package says which timing its gains assume. ``irb140 simulate FILE.ssp`` runs
a package in our master with the same numbers as the scenario run it was
exported from.
"""

from __future__ import annotations

import argparse
import pathlib

from irb140.cli.output import output_dir, print_json
from irb140.packages import export


def add_parser(sub) -> None:
    """Register the ``export-ssp`` command."""
    from irb140.cli.simulate import add_loop_options

    p = sub.add_parser("export-ssp", help="write the closed loop of a scenario as an SSP 1.0 package")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for <scenario name>.ssp")
    add_loop_options(p, mode_default="jacobi")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140.cli.simulate import loop_options

    options = loop_options(args, engine="fmu")
    out = output_dir(args.out)
    path, system, planned = export(args.scenario, options, out, pathlib.Path(args.fmu_dir) if args.fmu_dir else None)
    data = {
        "ssp": str(path),
        "scenario": planned.scenario.name,
        "mode": system["mode"],
        "units": [u["name"] for u in system["units"]],
        "connections": len(system["connections"]),
        "step_s": system["step"],
        "stop_time_s": system["stop_time"],
        "planned_period_s": planned.period,
        "native": options.native,
    }
    if args.json:
        print_json(data)
    else:
        print(
            f"wrote {path}: units {', '.join(data['units'])}, {data['connections']} connections, "
            f"step {data['step_s']:g} s, stop time {data['stop_time_s']:.3f} s, gains for {data['mode']} timing"
            + (", native units" if options.native else "")
        )
    return 0

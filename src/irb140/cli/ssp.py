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
import re

from typing import TYPE_CHECKING

from irb140.errors import IRB140Error
from irb140.cli.output import output_dir, print_json

if TYPE_CHECKING:
    from irb140.planning.plans import Plan
    from irb140.cli.cosim import SimOptions

#: The resource a package's trajectory unit carries its scenario in (the unit plans it when neither
#: its ``scenario`` nor its ``scenario_file`` parameter is set).
PACKAGED_SCENARIO = "scenario.toml"

def add_parser(sub) -> None:
    """Register the ``export-ssp`` command."""
    from irb140.cli.simulate import add_loop_options

    p = sub.add_parser("export-ssp", help="write the closed loop of a scenario as an SSP 1.0 package")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--out", required=True, metavar="DIR", help="folder for <scenario name>.ssp")
    add_loop_options(p, mode_default="jacobi")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def export(scenario_path: str | pathlib.Path, options: "SimOptions", out: pathlib.Path,
           fmu_dir: pathlib.Path | None = None) -> tuple[pathlib.Path, dict, "Plan"]:
    """Plan a scenario, build its closed loop and write it as ``out/<name>.ssp``.

    The trajectory unit in the package carries the scenario in its resources (``scenario.toml``),
    not as a String parameter (which some tools drop); every value the package sets is first
    checked by the units themselves (instantiated, set and initialised once).

    Returns
    -------
    path : pathlib.Path
        The package.
    system : dict
        The system description it holds.
    plan : Plan

    Raises
    ------
    IRB140Error, irb140_orchestrator.OrchestratorError
        A scenario that does not plan, a bad option, or a value a unit refuses.
    """
    import tempfile

    from irb140_fmus.build import with_resource
    from irb140_orchestrator import check_units, system_from_dict
    from irb140_orchestrator.ssp import write_ssp

    from irb140 import __version__
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario
    from irb140.cli.cosim import build_system, unit_fmus

    scenario = load_scenario(scenario_path)
    planned = plan(scenario)
    text = pathlib.Path(scenario_path).read_text(encoding="utf-8")
    fmus = unit_fmus(text, planned, options, fmu_dir)
    system = build_system(text, planned, fmus, options)
    timing = "Jacobi" if options.mode == "jacobi" else "Gauss-Seidel"
    description = (f"IRB140 closed loop of scenario {scenario.name} at 4 ms: "
                   f"{', '.join(u['name'] for u in system['units'])}; controller gains for {timing} timing"
                   + ("; native units (no Python at run time)" if options.native else ""))
    with tempfile.TemporaryDirectory(prefix="irb140-export-") as tmp:
        trajectory = next(u for u in system["units"] if u["name"] == "trajectory")
        del trajectory["parameters"]["scenario"]
        if not options.native:  # (a native trajectory unit carries its scenario and plan already)
            trajectory["fmu"] = str(with_resource(pathlib.Path(trajectory["fmu"]), PACKAGED_SCENARIO, text.encode(),
                                                  pathlib.Path(tmp) / "trajectory.fmu"))
        spec = system_from_dict(system)
        check_units(spec)
        path = write_ssp(spec, out / f"{package_stem(scenario.name)}.ssp", scenario.name, description,
                         f"irb140-topp {__version__}")
    return path, system, planned


def package_stem(name: str) -> str:
    """The package's file name (without ``.ssp``) for a scenario name: every character other than
    letters, digits, ``.``, ``_`` and ``-`` becomes ``-`` (``smooth/hc-s`` -> ``smooth-hc-s``)."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "-", name).strip(".")
    return stem or "scenario"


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
        print(f"wrote {path}: units {', '.join(data['units'])}, {data['connections']} connections, "
              f"step {data['step_s']:g} s, stop time {data['stop_time_s']:.3f} s, gains for {data['mode']} timing"
              + (", native units" if options.native else ""))
    return 0


def reject_loop_options(args: argparse.Namespace) -> None:
    """A package fixes the system: refuse every loop option given (even at its default value).

    Raises
    ------
    IRB140Error
        Naming the first such option.
    """
    from irb140.cli.simulate import given_loop_options

    given = given_loop_options(args)
    if given:
        raise IRB140Error(f"{given[0]}: an .ssp package fixes the system; give loop options with a scenario file")


def load_package(path: str | pathlib.Path, extract_to: pathlib.Path, engine: str) -> tuple[dict, "Plan", "SimOptions"]:
    """Read a package exported by :func:`export`: its system, the plan of its scenario, and run options.

    Raises
    ------
    IRB140Error, irb140_orchestrator.SystemError_
        A package that is not SSP, or whose trajectory unit carries no scenario.
    """
    import zipfile

    from irb140_orchestrator.ssp import read_ssp
    from irb140_orchestrator.units import read_description

    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario
    from irb140.cli.cosim import SimOptions

    package = read_ssp(path, extract_to)
    system = package.system
    units = {u["name"]: u for u in system["units"]}
    for needed in ("trajectory", "controller", "plant"):
        if needed not in units:
            raise IRB140Error(f"{path}: the package has no unit named {needed!r} (units: {', '.join(units)})")
    text = units["trajectory"]["parameters"].get("scenario", "")
    source = f"{path}: trajectory.scenario"
    if not (isinstance(text, str) and text.strip()):
        try:
            with zipfile.ZipFile(units["trajectory"]["fmu"]) as fmu:
                text = fmu.read(f"resources/{PACKAGED_SCENARIO}").decode("utf-8")
            source = f"{path}: the trajectory unit's resources/{PACKAGED_SCENARIO}"
        except (KeyError, OSError, zipfile.BadZipFile, UnicodeDecodeError):
            raise IRB140Error(f"{path}: the trajectory unit carries no scenario (neither the parameter 'scenario' "
                              f"nor resources/{PACKAGED_SCENARIO})") from None
    name = package.name or pathlib.Path(path).stem
    planned = plan(loads_scenario(text, name=name, source=source))
    controller = read_description(pathlib.Path(units["controller"]["fmu"]), "controller")
    kind = "pd" if "kp1" in controller.variables else "orbital"
    from irb140_fmus.build import native_record

    native = all(native_record(u["fmu"]) is not None for u in system["units"])
    if native and engine != "fmu":
        raise IRB140Error(f"{path}: the package's units are native; the {engine} engine runs Python units "
                          "in-process: use --engine fmu")
    options = SimOptions(engine=engine, mode=system.get("mode", "gauss-seidel"), controller=kind, native=native)
    return system, planned, options

"""SSP packages of the closed loop: export a planned scenario's system, read one back.

A package holds the FMUs (``resources/``) and ``SystemStructure.ssd``: the units, their
connections, every parameter the master sets, the default experiment and the master's timing;
the trajectory unit carries the scenario in its resources (:data:`PACKAGED_SCENARIO`).
The FMI side (writing and reading SSP) is :mod:`irb140_orchestrator.ssp`'s.
"""

from __future__ import annotations

import pathlib
import re
from typing import TYPE_CHECKING

from irb140.errors import IRB140Error

if TYPE_CHECKING:
    from irb140.cosim import SimOptions
    from irb140.planning.plans import Plan

#: The resource a package's trajectory unit carries its scenario in (the unit plans it when neither
#: its ``scenario`` nor its ``scenario_file`` parameter is set).
PACKAGED_SCENARIO = "scenario.toml"


def export(
    scenario_path: str | pathlib.Path, options: "SimOptions", out: pathlib.Path, fmu_dir: pathlib.Path | None = None
) -> tuple[pathlib.Path, dict, "Plan"]:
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

    from irb140 import __version__
    from irb140.cosim import build_system, unit_fmus
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario, shipped_path
    from irb140_fmus.build import with_resource
    from irb140_orchestrator import check_units, system_from_dict
    from irb140_orchestrator.ssp import write_ssp

    scenario = load_scenario(scenario_path)
    planned = plan(scenario)
    text = shipped_path(scenario_path).read_text(encoding="utf-8")
    fmus = unit_fmus(text, planned, options, fmu_dir)
    system = build_system(text, planned, fmus, options)
    timing = "Jacobi" if options.mode == "jacobi" else "Gauss-Seidel"
    description = (
        f"IRB140 closed loop of scenario {scenario.name} at 4 ms: "
        f"{', '.join(u['name'] for u in system['units'])}; controller gains for {timing} timing"
        + ("; native units (no Python at run time)" if options.native else "")
    )
    with tempfile.TemporaryDirectory(prefix="irb140-export-") as tmp:
        trajectory = next(u for u in system["units"] if u["name"] == "trajectory")
        del trajectory["parameters"]["scenario"]
        if not options.native:  # (a native trajectory unit carries its scenario and plan already)
            trajectory["fmu"] = str(
                with_resource(
                    pathlib.Path(trajectory["fmu"]),
                    PACKAGED_SCENARIO,
                    text.encode(),
                    pathlib.Path(tmp) / "trajectory.fmu",
                )
            )
        spec = system_from_dict(system)
        check_units(spec)
        path = write_ssp(
            spec, out / f"{package_stem(scenario.name)}.ssp", scenario.name, description, f"irb140-topp {__version__}"
        )
    return path, system, planned


def package_stem(name: str) -> str:
    """The package's file name (without ``.ssp``) for a scenario name: every character other than
    letters, digits, ``.``, ``_`` and ``-`` becomes ``-`` (``smooth/hc-s`` -> ``smooth-hc-s``)."""
    stem = re.sub(r"[^A-Za-z0-9._-]", "-", name).strip(".")
    return stem or "scenario"


def load_package(path: str | pathlib.Path, extract_to: pathlib.Path, engine: str) -> tuple[dict, "Plan", "SimOptions"]:
    """Read a package exported by :func:`export`: its system, the plan of its scenario, and run options.

    Raises
    ------
    IRB140Error, irb140_orchestrator.SystemError_
        A package that is not SSP, or whose trajectory unit carries no scenario.
    """
    import zipfile

    from irb140.cosim import SimOptions
    from irb140.planning.plans import plan
    from irb140.scenario import loads_scenario
    from irb140_orchestrator.ssp import read_ssp
    from irb140_orchestrator.units import read_description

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
            raise IRB140Error(
                f"{path}: the trajectory unit carries no scenario (neither the parameter 'scenario' "
                f"nor resources/{PACKAGED_SCENARIO})"
            ) from None
    name = package.name or pathlib.Path(path).stem
    planned = plan(loads_scenario(text, name=name, source=source))
    controller = read_description(pathlib.Path(units["controller"]["fmu"]), "controller")
    kind = "pd" if "kp1" in controller.variables else "orbital"
    from irb140_fmus.build import native_record

    native = all(native_record(u["fmu"]) is not None for u in system["units"])
    if native and engine != "fmu":
        raise IRB140Error(
            f"{path}: the package's units are native; the {engine} engine runs Python units "
            "in-process: use --engine fmu"
        )
    options = SimOptions(engine=engine, mode=system.get("mode", "gauss-seidel"), controller=kind, native=native)
    return system, planned, options

"""Write the C host's system file (and the extracted FMUs) for a scenario or a system description.

    python tests/fmus/c_host/system_file.py SCENARIO.toml --out DIR [--fmu-dir DIR]

writes ``DIR/<unit>/`` (each FMU extracted), ``DIR/trajectory.toml`` (the scenario text, which
the host sets as the trajectory's ``scenario_file``) and ``DIR/system.txt`` (the format is in
``fmi2_host.c``): the Gauss–Seidel closed loop at 4 ms that ``irb140 simulate`` runs, recording
``plant.q1..3`` and ``plant.qd1..3`` and stopping on ``trajectory.done``. Then::

    cc -O1 -o DIR/fmi2_host tests/fmus/c_host/fmi2_host.c -ldl
    env -i PATH=/usr/bin:/bin HOME=$HOME DIR/fmi2_host DIR/system.txt > DIR/recording.txt
"""

from __future__ import annotations

import argparse
import pathlib
import zipfile

from irb140_orchestrator.units import read_description

#: What the closed-loop host records and where it stops.
RECORD = [("plant", f"q{i}") for i in (1, 2, 3)] + [("plant", f"qd{i}") for i in (1, 2, 3)]
STOP = ("trajectory", "done")
ORDER = ["trajectory", "controller", "plant"]


def host_system(
    system: dict, work: pathlib.Path, order: list[str], record: list[tuple[str, str]], stop: tuple[str, str] | None
) -> pathlib.Path:
    """The C host's system file for one of our system descriptions (FMUs extracted into ``work``)."""
    lines, descriptions = [], {}
    for unit in system["units"]:
        folder = work / unit["name"]
        with zipfile.ZipFile(unit["fmu"]) as z:
            z.extractall(folder)
        desc = descriptions[unit["name"]] = read_description(pathlib.Path(unit["fmu"]), unit["name"])
        lines.append(f"unit {unit['name']} {folder} {desc.model_identifier} {desc.guid}")
    for unit in system["units"]:
        variables = descriptions[unit["name"]].variables
        for name, value in unit["parameters"].items():
            if name == "scenario":  # the host reads one line per value: the text goes through a file
                file = work / f"{unit['name']}.toml"
                file.write_text(value)
                lines.append(f"string {unit['name']} {variables['scenario_file'].vr} {file}")
                continue
            var = variables[name]
            convert = {
                "Real": lambda v: repr(float(v)),
                "Integer": lambda v: str(int(v)),
                "Boolean": lambda v: str(int(bool(v))),
                "String": str,
            }[var.type]
            lines.append(f"{var.type.lower()} {unit['name']} {var.vr} {convert(value)}")
    for conn in system["connections"]:
        (su, sv), (du, dv) = (side.strip().split(".") for side in conn.split("->"))
        lines.append(f"connect {su} {descriptions[su].variables[sv].vr} {du} {descriptions[du].variables[dv].vr}")
    lines.append("order " + " ".join(order))
    for unit, var in record:
        lines.append(f"record {unit} {descriptions[unit].variables[var].vr}")
    if stop:
        lines.append(f"stop {stop[0]} {descriptions[stop[0]].variables[stop[1]].vr}")
    lines += [f"step {system['step']!r}", f"steps {int(system['stop_time'] / system['step'])}"]
    file = work / "system.txt"
    file.write_text("\n".join(lines) + "\n")
    return file


def scenario_system(scenario: pathlib.Path, fmu_dir: pathlib.Path | None = None, native: bool = False) -> dict:
    """The Gauss–Seidel closed loop of a scenario, as ``irb140 simulate`` builds it (``native``: of the
    native units, as ``irb140 simulate --native`` does)."""
    from irb140.cosim import SimOptions, build_system, unit_fmus
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario

    planned = plan(load_scenario(scenario))
    text = scenario.read_text(encoding="utf-8")
    options = SimOptions(native=native)
    return build_system(text, planned, unit_fmus(text, planned, options, fmu_dir), options)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", type=pathlib.Path)
    parser.add_argument("--out", type=pathlib.Path, required=True)
    parser.add_argument("--fmu-dir", type=pathlib.Path, default=None)
    parser.add_argument("--native", action="store_true", help="the native units (no Python at run time)")
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    system = scenario_system(args.scenario, args.fmu_dir, args.native)
    print(host_system(system, args.out.resolve(), ORDER, RECORD, STOP))


if __name__ == "__main__":
    main()

"""The units in a host that is not Python: a small C program, compiled here with the system compiler.

It loads the FMUs' binaries with ``dlopen`` (no LD_PRELOAD, no PYTHONPATH: the units find the
Python library and the build environment's packages themselves), runs the closed loop in
Gauss–Seidel order at 4 ms, terminates and frees every instance and exits with status 0.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import zipfile

import numpy as np
import pytest

from irb140.cli.cosim import SimOptions, build_system
from irb140.planning import plan
from irb140.scenario import load_scenario
from orchestrator import run, system_from_dict
from orchestrator.units import read_description

HOST_SOURCE = pathlib.Path(__file__).resolve().parent / "c_host" / "fmi2_host.c"
THESIS = pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "thesis"


@pytest.fixture(scope="module")
def c_host(tmp_path_factory) -> pathlib.Path:
    """The host, compiled with the system C compiler (this machine has one: the test does not skip)."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    assert cc, "the C host test needs a C compiler (cc or gcc)"
    exe = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    done = subprocess.run([cc, "-O1", "-o", str(exe), str(HOST_SOURCE), "-ldl"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return exe


def host_system(system: dict, work: pathlib.Path, order: list[str], record: list[tuple[str, str]],
                stop: tuple[str, str] | None) -> pathlib.Path:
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
            convert = {"Real": lambda v: repr(float(v)), "Integer": lambda v: str(int(v)),
                       "Boolean": lambda v: str(int(bool(v))), "String": str}[var.type]
            text = convert(value)
            lines.append(f"{var.type.lower()} {unit['name']} {var.vr} {text}")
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


def bare_environment() -> dict:
    """No LD_PRELOAD, no PYTHONPATH, no virtual environment on the PATH: what a C host has."""
    return {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}


@pytest.mark.parametrize("case", ["hc-s", "vc-s", "sl-s"])
def test_the_c_host_runs_the_closed_loop_like_our_master_and_exits_cleanly(c_host, fmu_dir, tmp_path, case):
    scenario = THESIS / f"{case}.toml"
    planned = plan(load_scenario(scenario))
    fmus = {n: fmu_dir / f"{n}.fmu" for n in ("plant", "trajectory", "controller", "pd_controller", "sensor")}
    system = build_system(scenario.read_text(), planned, fmus, SimOptions())
    ours = run(system_from_dict(system), engine="fmu")
    assert ours.completed
    record = [("plant", f"q{i}") for i in (1, 2, 3)] + [("plant", f"qd{i}") for i in (1, 2, 3)]
    file = host_system(system, tmp_path, ["trajectory", "controller", "plant"], record, ("trajectory", "done"))
    done = subprocess.run([str(c_host), str(file)], capture_output=True, text=True, env=bare_environment(),
                          timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "0 failed calls" in done.stderr
    theirs = np.loadtxt(done.stdout.splitlines())
    mine = np.array([[row[0]] + [row[ours.names.index(f"plant.{v}")] for _, v in record] for row in ours.rows])
    assert theirs.shape == mine.shape
    assert np.abs(theirs[:, 1:4] - mine[:, 1:4]).max() <= 1e-9
    assert np.abs(theirs[:, 4:] - mine[:, 4:]).max() <= 1e-7


def test_a_wrong_guid_is_refused_and_a_nan_input_is_an_error_in_the_c_host(c_host, fmu_dir, tmp_path):
    system = {
        "step": 0.004, "stop_time": 0.008,
        "units": [{"name": "plant", "fmu": str(fmu_dir / "plant.fmu"), "parameters": {"q0_2": 0.5}}],
        "connections": [],
    }
    file = host_system(system, tmp_path, ["plant"], [("plant", "q2")], None)
    text = file.read_text()
    desc = read_description(fmu_dir / "plant.fmu", "plant")
    wrong = tmp_path / "wrong_guid.txt"
    wrong.write_text(text.replace(desc.guid, "not-the-guid"))
    refused = subprocess.run([str(c_host), str(wrong)], capture_output=True, text=True, env=bare_environment())
    assert refused.returncode == 3
    assert f"GUID not-the-guid does not match this FMU's {desc.guid}" in refused.stderr
    nan = tmp_path / "nan.txt"
    nan.write_text(text + f"real plant {desc.variables['tau1'].vr} nan\n")
    failed = subprocess.run([str(c_host), str(nan)], capture_output=True, text=True, env=bare_environment())
    assert failed.returncode == 1  # fmi2SetReal returned fmi2Error; the host carried on and exited
    assert "tau1 = nan is not a finite number" in failed.stderr
    assert "fmi2SetReal of plant returned status 3" in failed.stderr

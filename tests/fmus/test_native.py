"""The native units: the numeric core and its FMI layer, with no Python at run time.

They must step in lockstep with the Python units (the same core under the same contract), carry
the same model descriptions, load in a process with no Python library, and refuse what they
cannot do with one line.
"""

from __future__ import annotations

import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from irb140.control.motion import segments_of
from irb140.cosim import SimOptions, build_system, run_system
from irb140.planning.plans import plan_text
from irb140.scenario import SHIPPED
from irb140_fmus.build import PLATFORMS, UNITS, ensure_native, native_compiler, native_record

ROOT = SHIPPED

#: The thesis's twelve cases, Chapter 6 and 7, and the time-optimal and jerk-limited cases.
CASES = sorted(str(p.relative_to(ROOT).with_suffix("")) for p in ROOT.glob("*/*.toml")) + sorted(
    str(p.relative_to(ROOT).with_suffix("")) for p in ROOT.glob("thesis/chapter*/*.toml")
)


def closed_loop(fmu_dir, case: str, options: SimOptions) -> dict[str, np.ndarray]:
    """The plant's joint angles at every sample, through the Python units and the native ones."""
    text = (ROOT / f"{case}.toml").read_text(encoding="utf-8")
    planned = plan_text(text, case)
    native = ensure_native(fmu_dir, text, segments_of(planned).plan)
    python = {name: fmu_dir / f"{name}.fmu" for name in UNITS}
    out = {}
    for flavour, fmus in (("python", python), ("native", native)):
        sim = run_system(build_system(text, planned, fmus, options), planned, options)
        rows = np.asarray(sim.result.rows)
        out[flavour] = rows[:, [sim.result.names.index(f"plant.q{i}") for i in (1, 2, 3)]]
        out[f"{flavour}_status"] = sim.status
    return out


@pytest.mark.parametrize("case", CASES)
def test_native_and_python_units_step_in_lockstep(fmu_dir, case):
    """Every case, Gauss-Seidel (Jacobi on the Chapter 7 corners): joint angles within 1e-12 rad at
    every sample, and the same outcome."""
    mode = "jacobi" if "chapter7" in case else "gauss-seidel"
    got = closed_loop(fmu_dir, case, SimOptions(mode=mode))
    assert got["python"].shape == got["native"].shape and len(got["python"]) > 20
    assert np.abs(got["python"] - got["native"]).max() <= 1e-12
    assert got["python_status"] == got["native_status"]


@pytest.mark.parametrize(
    "overrides",
    [
        (
            ("sensor", "noise_q", "1e-5"),
            ("sensor", "noise_qd", "1e-3"),
            ("sensor", "delay_steps", "2"),
            ("sensor", "seed", "7"),
        ),
        (("sensor", "resolution", "1e-5"), ("sensor", "differenced", "true")),
        (("plant", "payload", "6"), ("plant", "mass_scale2", "1.2"), ("plant", "inertia_scale", "0.9")),
        (("controller", "position_filter", "0.4"), ("plant", "tau_max2", "120")),
    ],
)
@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_the_sensor_payload_and_limits_run_in_lockstep_too(fmu_dir, overrides, mode):
    got = closed_loop(fmu_dir, "thesis/hc-s", SimOptions(mode=mode, overrides=overrides))
    assert np.abs(got["python"] - got["native"]).max() <= 1e-12


def test_the_pd_controller_runs_in_lockstep(fmu_dir):
    got = closed_loop(fmu_dir, "thesis/vc-s", SimOptions(controller="pd"))
    assert np.abs(got["python"] - got["native"]).max() <= 1e-12


def _variables(description: bytes) -> list[tuple]:
    root = ET.fromstring(description)
    out = []
    for sv in root.find("ModelVariables"):
        kind = sv[0]
        out.append(
            (
                sv.get("name"),
                sv.get("valueReference"),
                sv.get("causality"),
                sv.get("variability"),
                sv.get("initial"),
                kind.tag,
                kind.get("unit"),
                kind.get("start"),
                sv.get("description"),
            )
        )
    structure = ET.tostring(root.find("ModelStructure"))
    return out + [structure, root.find("CoSimulation").get("modelIdentifier")]


def test_model_descriptions_are_the_python_units_and_fmpy_finds_no_problem(fmu_dir):
    from fmpy.validation import validate_fmu

    text = (ROOT / "thesis/sl-s.toml").read_text()
    native = ensure_native(fmu_dir, text, segments_of(plan_text(text)).plan)
    for name in UNITS:
        with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as zp, zipfile.ZipFile(native[name]) as zn:
            python, ours = zp.read("modelDescription.xml"), zn.read("modelDescription.xml")
        assert _variables(python) == _variables(ours), name
        assert ET.fromstring(python).get("guid") != ET.fromstring(ours).get("guid")
        assert list(validate_fmu(str(native[name]))) == [], name
        assert native_record(native[name])["platforms"] == [p for p in PLATFORMS if native_compiler(p)]


def test_the_linux_binaries_hold_no_python_and_export_only_the_fmi_functions(fmu_dir, tmp_path):
    fmus = ensure_native(fmu_dir)
    for name, fmu in fmus.items():
        with zipfile.ZipFile(fmu) as z:
            binary = next(n for n in z.namelist() if n.startswith("binaries/linux64/"))
            path = tmp_path / f"{name}.so"
            path.write_bytes(z.read(binary))
        linked = subprocess.run(["ldd", str(path)], capture_output=True, text=True).stdout
        assert "python" not in linked.lower(), linked
        exported = subprocess.run(["nm", "-D", "--defined-only", str(path)], capture_output=True, text=True).stdout
        symbols = {line.split()[-1] for line in exported.splitlines() if " T " in line}
        assert symbols and all(s.startswith("fmi2") for s in symbols), sorted(symbols)[:10]
        assert "fmi2DoStep" in symbols and not any("Py" in line for line in exported.splitlines())


@pytest.mark.skipif(native_compiler("win64") is None, reason="mingw-w64 is not installed (.ci/run installs it)")
def test_the_win64_binaries_import_only_the_windows_runtime(fmu_dir, tmp_path):
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    assert objdump, "mingw-w64's objdump comes with its compiler"
    with zipfile.ZipFile(ensure_native(fmu_dir)["plant"]) as z:
        binary = next(n for n in z.namelist() if n.startswith("binaries/win64/"))
        (tmp_path / "plant.dll").write_bytes(z.read(binary))
    dump = subprocess.run([objdump, "-p", str(tmp_path / "plant.dll")], capture_output=True, text=True).stdout
    imports = {line.split(":")[1].strip().lower() for line in dump.splitlines() if "DLL Name" in line}
    assert imports <= {"kernel32.dll", "msvcrt.dll"}, imports
    assert "fmi2DoStep" in dump


def test_the_native_trajectory_unit_refuses_another_scenario(fmu_dir):
    from fmpy import simulate_fmu

    text = (ROOT / "thesis/sl-s.toml").read_text()
    fmu = ensure_native(fmu_dir, text, segments_of(plan_text(text)).plan, names=("trajectory",))["trajectory"]
    messages = []
    with pytest.raises(Exception):
        simulate_fmu(
            str(fmu),
            stop_time=0.008,
            output_interval=0.004,
            start_values={"scenario": text + "\n# edited"},
            logger=lambda *a: messages.append(a[-1].decode() if isinstance(a[-1], bytes) else str(a[-1])),
        )
    assert any("is not the scenario this native unit was exported with" in m for m in messages), messages
    # the scenario it carries is accepted as a parameter (the master sets it so)
    result = simulate_fmu(str(fmu), stop_time=0.008, output_interval=0.004, start_values={"scenario": text})
    assert len(result) >= 2


def test_a_native_unit_without_its_description_fails_to_instantiate_with_one_line(fmu_dir, tmp_path):
    from fmpy import simulate_fmu

    broken = tmp_path / "plant.fmu"
    with zipfile.ZipFile(ensure_native(fmu_dir)["plant"]) as zin, zipfile.ZipFile(broken, "w") as zout:
        for item in zin.infolist():
            if not item.filename.endswith("irb140_native.txt"):
                zout.writestr(item, zin.read(item.filename))
    messages = []
    with pytest.raises(Exception):
        simulate_fmu(str(broken), stop_time=0.008, logger=lambda *a: messages.append(str(a[-1])))
    assert any("irb140_native.txt" in m for m in messages), messages


def test_the_command_line_builds_simulates_and_exports_the_native_units(fmu_dir, tmp_path, monkeypatch):
    from tests.helpers import run

    scenario = str(ROOT / "thesis/sl-s.toml")
    monkeypatch.setenv("IRB140_FMU_DIR", str(fmu_dir))
    built = run("build-fmus", "--native", "--scenario", scenario, "--out", str(tmp_path / "fmus"), "--validate")
    assert built.returncode == 0, built.stderr
    assert sorted(p.name for p in (tmp_path / "fmus").glob("*.fmu")) == sorted(f"{n}.fmu" for n in UNITS)
    python = run("simulate", scenario, "--out", str(tmp_path / "py"), "--no-plots", "--json")
    native = run("simulate", scenario, "--native", "--out", str(tmp_path / "nat"), "--no-plots", "--json")
    assert python.returncode == native.returncode == 0, native.stderr
    a = np.genfromtxt(tmp_path / "py" / "results.csv", delimiter=",", names=True)
    b = np.genfromtxt(tmp_path / "nat" / "results.csv", delimiter=",", names=True)
    assert np.abs(a["q1"] - b["q1"]).max() <= 1e-12 and len(a) == len(b)
    exported = run("export-ssp", scenario, "--native", "--out", str(tmp_path / "ssp"), "--json")
    assert exported.returncode == 0, exported.stderr
    package = next((tmp_path / "ssp").glob("*.ssp"))
    again = run("simulate", str(package), "--out", str(tmp_path / "again"), "--no-plots")
    assert again.returncode == 0, again.stderr
    refused = run("simulate", scenario, "--native", "--engine", "direct", "--out", str(tmp_path / "x"))
    assert refused.returncode == 2 and "the native units need --engine fmu" in refused.stderr
    assert refused.stderr.count("\n") == 1

"""The units in a host that is not Python: a small C program, compiled here with the system compiler.

It loads the FMUs' binaries with ``dlopen`` (no LD_PRELOAD, no PYTHONPATH: the Python units find
the Python library and the build environment's packages themselves; the native ones need none),
runs the closed loop in Gauss–Seidel order at 4 ms, terminates and frees every instance and exits
with status 0. The same host cross-compiled for Windows (mingw-w64) runs the native units' win64
binaries under wine.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

from irb140.scenario import SHIPPED
from irb140_orchestrator import run, system_from_dict
from irb140_orchestrator.units import read_description

from .c_host.system_file import ORDER, RECORD, STOP, host_system, scenario_system
from .conftest import HOST_SOURCE

THESIS = SHIPPED / "thesis"


def bare_environment() -> dict:
    """No LD_PRELOAD, no PYTHONPATH, no virtual environment on the PATH: what a C host has."""
    return {"PATH": "/usr/bin:/bin", "HOME": os.environ.get("HOME", "/root")}


@pytest.mark.parametrize("native", [False, True], ids=["python", "native"])
@pytest.mark.parametrize("case", ["hc-s", "vc-s", "sl-s"])
def test_the_c_host_runs_the_closed_loop_like_our_master_and_exits_cleanly(c_host, fmu_dir, tmp_path, case, native):
    system = scenario_system(THESIS / f"{case}.toml", fmu_dir, native)
    ours = run(system_from_dict(system), engine="fmu")
    assert ours.completed
    file = host_system(system, tmp_path, ORDER, RECORD, STOP)
    done = subprocess.run([str(c_host), str(file)], capture_output=True, text=True, env=bare_environment(), timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    assert " 0 failed calls" in done.stderr
    theirs = np.loadtxt(done.stdout.splitlines())
    mine = np.array([[row[0]] + [row[ours.names.index(f"plant.{v}")] for _, v in RECORD] for row in ours.rows])
    assert theirs.shape == mine.shape
    assert np.abs(theirs[:, 1:4] - mine[:, 1:4]).max() <= 1e-9
    assert np.abs(theirs[:, 4:] - mine[:, 4:]).max() <= 1e-7


def test_a_wrong_guid_is_refused_and_a_nan_input_is_an_error_in_the_c_host(c_host, fmu_dir, tmp_path):
    system = {
        "step": 0.004,
        "stop_time": 0.008,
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


def test_the_readme_commands_for_the_c_host(c_host, fmu_dir, tmp_path):
    # README, "A C host": write the system file with the helper script, run the host bare.
    import sys

    script = HOST_SOURCE.parent / "system_file.py"
    made = subprocess.run(
        [sys.executable, str(script), str(THESIS / "sl-s.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir)],
        capture_output=True,
        text=True,
    )
    assert made.returncode == 0, made.stderr
    assert made.stdout.strip() == str(tmp_path / "system.txt")
    done = subprocess.run(
        [str(c_host), str(tmp_path / "system.txt")], capture_output=True, text=True, env=bare_environment(), timeout=300
    )
    assert done.returncode == 0 and " 0 failed calls" in done.stderr, done.stderr[-2000:]
    rows = np.loadtxt(done.stdout.splitlines())
    assert rows.shape[1] == 7 and rows[-1, 0] > 0.3  # time, q1..3, qd1..3 to the end of the line


WINE = shutil.which("wine64") or next((p for p in ("/usr/lib/wine/wine64",) if os.path.exists(p)), None)
MINGW = shutil.which("x86_64-w64-mingw32-gcc")


@pytest.fixture(scope="module")
def windows_host(tmp_path_factory) -> pathlib.Path:
    """The same host for Windows, cross-compiled with mingw-w64 (to run under wine)."""
    if not (WINE and MINGW):
        pytest.skip("mingw-w64 or wine64 is not installed (.ci/run installs the Debian packages)")
    exe = tmp_path_factory.mktemp("win_host") / "fmi2_host.exe"
    done = subprocess.run([MINGW, "-O1", "-o", str(exe), str(HOST_SOURCE)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return exe


def under_wine(host: pathlib.Path, system_txt: pathlib.Path, prefix: pathlib.Path) -> subprocess.CompletedProcess:
    """The win64 host under wine, in the wine prefix ``prefix`` (made at its first run, seconds)."""
    env = bare_environment() | {"WINEDEBUG": "-all", "WINEPREFIX": str(prefix)}
    return subprocess.run([WINE, str(host), str(system_txt)], capture_output=True, text=True, env=env, timeout=600)


def test_the_win64_plant_and_loop_run_under_wine_like_our_master(windows_host, fmu_dir, tmp_path):
    """The native units' win64 binaries (mingw-w64, msvcrt's libm) in a win64 host under wine: the
    plant alone under held torques, then the closed loop of hc-s, within 1e-9 rad of our master."""
    from irb140_fmus.build import ensure_native

    plant_fmu = ensure_native(fmu_dir, names=("plant",))["plant"]
    alone = {
        "step": 0.004,
        "stop_time": 0.8,
        "connections": [],
        "units": [
            {
                "name": "plant",
                "fmu": str(plant_fmu),
                "parameters": {"q0_2": 0.5, "tau1": 40.0, "tau2": 250.0, "tau3": 60.0},
            }
        ],
    }
    system = scenario_system(THESIS / "hc-s.toml", fmu_dir, native=True)
    for name, spec, order, stop in (("plant", alone, ["plant"], None), ("loop", system, ORDER, STOP)):
        work = tmp_path / name
        work.mkdir()
        ours = run(system_from_dict(spec), engine="fmu")
        file = host_system(spec, work, order, RECORD, stop)
        done = under_wine(windows_host, file, tmp_path / "wineprefix")
        assert done.returncode == 0 and " 0 failed calls" in done.stderr, done.stderr[-2000:]
        theirs = np.loadtxt(done.stdout.splitlines())
        mine = np.array([[row[0]] + [row[ours.names.index(f"plant.{v}")] for _, v in RECORD] for row in ours.rows])
        assert theirs.shape == mine.shape and len(mine) > 100, name
        assert np.abs(theirs[:, 1:4] - mine[:, 1:4]).max() <= 1e-9, name

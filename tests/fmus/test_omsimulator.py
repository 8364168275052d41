"""The exported SSP packages, as written, in OMSimulator (OpenModelica's FMI/SSP tool).

OMSimulator shares no code with fmpy, libcosim or our master. The tests find it through the
environment variable ``OMSIMULATOR_HOME`` (``.ci/run`` sets it to the build in
``../shared/tools/omsimulator``) and skip, saying so, where it is absent.

OMSimulator's command line sets the stop time to its ``--stopTime`` (1 s by default) whatever the
package's ``DefaultExperiment`` says: the runs below give the package's own stop time.
"""

from __future__ import annotations

import csv
import os
import pathlib
import subprocess
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest

from tests.helpers import SCENARIOS, export_package, run

HOME = os.environ.get("OMSIMULATOR_HOME", "")
EXECUTABLE = pathlib.Path(HOME) / "bin" / "OMSimulator" if HOME else None

pytestmark = pytest.mark.skipif(
    EXECUTABLE is None or not EXECUTABLE.is_file(),
    reason="OMSimulator not found: set OMSIMULATOR_HOME to its install (.ci/run sets it to ../shared/tools/omsimulator)",
)


def omsimulator(package: pathlib.Path, *flags: str) -> tuple[subprocess.CompletedProcess, dict[str, np.ndarray]]:
    """Run the OMSimulator command line on a package; its result file's columns by the last two
    parts of their names (``plant.q1``), one row per communication point (its last value)."""
    result = package.with_suffix(".mat")
    proc = subprocess.run(
        [str(EXECUTABLE), f"--resultFile={result.name}", *flags, package.name],
        cwd=package.parent,
        capture_output=True,
        text=True,
        timeout=600,
    )
    columns = read_mat_result(result)
    keep = np.append(np.diff(columns["time"]) > 1e-12, True)  # a point is written before and after its inputs
    return proc, {".".join(name.split(".")[-2:]): values[keep] for name, values in columns.items()}


def read_mat_result(file: pathlib.Path) -> dict[str, np.ndarray]:
    """The signals of a Modelica result file (MAT v4, ``Aclass`` = ``Atrajectory 1.1 binTrans``, what
    OMSimulator writes for ``.mat``: its doubles exactly, where its CSV rounds them to ten digits, some
    5e-10 rad on hc-s, half the 1e-9 rad the tests allow): ``name`` and ``dataInfo`` hold one column per signal, ``dataInfo``
    row 0 the matrix (1: ``data_1``, constants; 2 or 0: ``data_2``, one column per sample) and row 1
    the signed, 1-based row of the signal in it (negative: the signal is that row negated)."""
    import scipy.io

    mat = scipy.io.loadmat(file, chars_as_strings=False)
    assert "".join(mat["Aclass"][3]).strip("\x00 ") == "binTrans", mat["Aclass"]
    names = ["".join(chars).rstrip("\x00 ") for chars in mat["name"].T]
    info, samples = mat["dataInfo"], mat["data_2"].shape[1]
    out = {}
    for k, name in enumerate(names):
        which, row = int(info[0, k]), int(info[1, k])
        values = mat["data_1" if which == 1 else "data_2"][abs(row) - 1] * np.sign(row)
        out[name] = np.full(samples, values[0]) if which == 1 else values
    return out


def stop_time(package: pathlib.Path) -> str:
    with zipfile.ZipFile(package) as zf:
        root = ET.fromstring(zf.read("SystemStructure.ssd"))
    return root.find("{http://ssp-standard.org/SSP1/SystemStructureDescription}DefaultExperiment").get("stopTime")


def ours(package: pathlib.Path, out: pathlib.Path) -> dict[str, np.ndarray]:
    proc = run("simulate", str(package), "--out", str(out), "--no-plots", "--json")
    assert proc.returncode in (0, 1), proc.stderr
    with open(out / "recording.csv", newline="") as fh:
        rows = list(csv.DictReader(fh))
    return {key: np.array([float(r[key]) for r in rows]) for key in rows[0]}


@pytest.mark.parametrize("native", [False, True], ids=["python", "native"])
@pytest.mark.parametrize("case", ["hc-s", "vc-s", "sl-s", "chapter7/hc-sl-rt0.04"])
@pytest.mark.parametrize("mode", ["gauss-seidel", "jacobi"])
def test_an_exported_package_runs_as_written_in_omsimulator_as_in_our_master(fmu_dir, tmp_path, case, mode, native):
    proc = export_package(SCENARIOS / f"{case}.toml", tmp_path, mode, fmu_dir, *(["--native"] if native else []))
    assert proc.returncode == 0, proc.stderr
    package = next(tmp_path.glob("*.ssp"))
    done, theirs = omsimulator(package, f"--stopTime={stop_time(package)}")
    assert done.returncode == 0 and "error" not in done.stdout.lower(), done.stdout[-2000:]
    mine = ours(package, tmp_path / "ours")
    # Every sample of our run (which stops when the motion is done) is in theirs, at the same time.
    k = np.searchsorted(theirs["time"], mine["time"] - 1e-9)
    assert np.allclose(theirs["time"][k], mine["time"], atol=1e-9)
    worst = max(float(np.abs(theirs[f"plant.q{i}"][k] - mine[f"plant.q{i}"]).max()) for i in (1, 2, 3))
    assert worst <= 1e-9, worst
    # After the end the reference holds the end point: the arm rests there until the stop time.
    assert float(theirs["trajectory.done"][-1]) == 1.0
    assert max(abs(float(theirs[f"plant.qd{i}"][-1])) for i in (1, 2, 3)) < 1e-3


def test_two_threads_and_the_command_line_default_stop_time_give_the_same_angles(fmu_dir, tmp_path):
    assert (
        run("export-ssp", str(SCENARIOS / "hc-s.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir)).returncode
        == 0
    )
    package = tmp_path / "hc-s.ssp"
    one, serial = omsimulator(package)
    two, parallel = omsimulator(package, "--numProcs=2")
    assert one.returncode == two.returncode == 0
    assert serial["time"][-1] == pytest.approx(1.0)  # OMSimulator's own default, not the package's
    mine = ours(package, tmp_path / "ours")
    for theirs in (serial, parallel):
        k = np.searchsorted(mine["time"], theirs["time"] - 1e-9)
        assert max(float(np.abs(theirs[f"plant.q{i}"] - mine[f"plant.q{i}"][k]).max()) for i in (1, 2, 3)) <= 1e-9

"""``irb140 sweep`` and ``irb140 robustness`` on Dask: results kept as they finish, resumable, refused before running when wrong."""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.helpers import THESIS, assert_one_line_error, rows_of, run

CH7 = THESIS / "chapter7" / "hc-sl-rt0.04.toml"
RADIUS = "segments[0].transition.radius"


def test_a_sweep_runs_its_grid_as_dask_tasks_and_writes_every_result(fmu_dir, tmp_path):
    proc = run(
        "sweep",
        str(CH7),
        "--param",
        f"{RADIUS}=0.03,0.04,0.08",
        "--workers",
        "2",
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(tmp_path),
        "--json",
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    # The thesis's hc-v spline into the arc asks joint 3 for more than its speed limit: as planned.
    assert out["workers"] == 2 and out["ran"] == 3 and out["counts"] == {"limits_exceeded": 3} and out["missing"] == []
    assert all(c["as_planned"] for c in out["cases"])
    by_r = {c[RADIUS]: c for c in out["cases"]}
    assert set(by_r) == {0.03, 0.04, 0.08}
    # The trade-off of Section 7.2.2: a larger arc is faster and deviates more.
    assert by_r[0.08]["period_s"] < by_r[0.03]["period_s"]
    assert by_r[0.08]["max_deviation_from_original_path_m"] > by_r[0.03]["max_deviation_from_original_path_m"]
    assert len(rows_of(tmp_path / "sweep.csv")) == 3
    assert (tmp_path / "sweep.png").stat().st_size > 10_000
    assert json.loads((tmp_path / "study.json").read_text())["kind"] == "sweep"
    pq = pytest.importorskip("pyarrow.parquet")
    assert pq.read_table(tmp_path / "sweep.parquet").num_rows == 3


def test_nested_indexes_are_swept_and_a_failed_case_gives_exit_1(fmu_dir, tmp_path):
    # Point 6 of hc-s's spline is (0, 10): its velocity swept; with joint 2's drive limited to
    # 60 N m the arm cannot follow, and the text output counts it.
    proc = run(
        "sweep",
        str(THESIS / "hc-s.toml"),
        "--param",
        "segments[0].profile.points[6][1]=9.5,10",
        "--set",
        "plant.tau_max2=60",
        "--workers",
        "1",
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(tmp_path),
    )
    assert proc.returncode == 1, proc.stderr
    rows = rows_of(tmp_path / "sweep.csv")
    assert sorted(r["segments[0].profile.points[6][1]"] for r in rows.values()) == ["10", "9.5"]
    assert all(r["status"] != "completed" for r in rows.values())
    summary = [line for line in proc.stdout.splitlines() if line.startswith("2 of 2 cases:")]
    assert summary and "completed" not in summary[0].split(";")[0], proc.stdout  # e.g. "2 tracking failed"


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--param", "nosuchkey=1,2"], ["--param nosuchkey=1", "unknown key"]),
        (["--param", "limits.qd_max[2]=4"], ["--param limits.qd_max[2]", "limits does not exist in the scenario"]),
        (["--param", "segments[3].elbow=up"], ["segments[3] does not exist (the list has 1 items)"]),
        (["--param", "segments[0].profile.points[6][1]=fast"], ["points[6][1]=fast"]),
        (["--param", "no value"], ["--param no value: expected KEY=V1,V2"]),
        (["--param", "segments[0].elbow=up", "--set", "plant.bogus=1"], ["unit plant has no parameter 'bogus'"]),
        (["--param", "segments[0].elbow=up", "--workers", "0"], ["--workers 0: must be at least 1"]),
    ],
)
def test_a_bad_study_fails_before_any_case_runs(fmu_dir, tmp_path, args, needles):
    proc = run("sweep", str(THESIS / "hc-s.toml"), *args, "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "out"))
    assert_one_line_error(proc, *needles)
    assert not (tmp_path / "out" / "study.json").exists() and not (tmp_path / "out" / "sweep.csv").exists()


#: Twenty transition radii (m): enough cases that some are always left when Ctrl-C arrives, even
#: when a loaded machine (the suite's other worker) holds the test back for seconds (with ten, a
#: CI run once saw the sweep finish first).
CASES = 20
RADII = ",".join(f"{0.03 + 0.0015 * k:.4f}" for k in range(CASES))  # 0.0300 ... 0.0585


def interrupted_sweep(fmu_dir, out, after_rows: int):
    """A sweep sent Ctrl-C (SIGINT to its process group, as a terminal does) once it has ``after_rows`` rows."""
    cmd = [
        sys.executable,
        "-m",
        "irb140.cli.main",
        "sweep",
        str(CH7),
        "--param",
        f"{RADIUS}={RADII}",
        "--workers",
        "1",
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(out),
    ]
    # Started as a terminal starts it: with SIGINT's default action, whatever the test runner's.
    proc = subprocess.Popen(
        cmd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        start_new_session=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )
    deadline = time.monotonic() + 120
    csv_file = out / "sweep.csv"
    while time.monotonic() < deadline and proc.poll() is None:
        if csv_file.exists() and csv_file.read_text().count("\n") - 1 >= after_rows:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    return proc.returncode, stderr


def test_ctrl_c_keeps_the_finished_cases_and_resume_runs_exactly_the_missing_ones(fmu_dir, tmp_path):
    for attempt in range(3):
        cut = tmp_path / ("cut" if attempt == 0 else f"cut{attempt}")
        code, stderr = interrupted_sweep(fmu_dir, cut, after_rows=2)
        if not (code == 0 and len(rows_of(cut / "sweep.csv")) == CASES):
            break
        # The sweep finished before Ctrl-C reached it (the test held back on a loaded machine):
        # no case was left to interrupt, so that attempt says nothing; plan it again.
    if cut.name != "cut":
        (tmp_path / "cut").rename(tmp_path / "void")
        cut.rename(tmp_path / "cut")
    assert code == 130, stderr
    kept = rows_of(tmp_path / "cut" / "sweep.csv")
    assert 2 <= len(kept) < CASES
    message = stderr.strip().splitlines()[-1]
    assert f"interrupted: {len(kept)} of {CASES} cases finished and kept" in message and "--resume" in message
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    again = run(
        "sweep",
        str(CH7),
        "--param",
        f"{RADIUS}={RADII}",
        "--workers",
        "1",
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(tmp_path / "cut"),
        "--resume",
        "--json",
    )
    assert again.returncode == 0, again.stderr
    out = json.loads(again.stdout)
    assert out["resumed"] == len(kept) and out["ran"] == CASES - len(kept)
    final = rows_of(tmp_path / "cut" / "sweep.csv")
    assert sorted(final, key=int) == [str(i) for i in range(CASES)]
    assert all(final[k] == v for k, v in kept.items())  # the kept rows were not rerun
    whole = run(
        "sweep",
        str(CH7),
        "--param",
        f"{RADIUS}={RADII}",
        "--workers",
        "2",
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(tmp_path / "whole"),
    )
    assert whole.returncode == 0, whole.stderr
    assert rows_of(tmp_path / "whole" / "sweep.csv") == final  # the same numbers as an uninterrupted run
    # Without --resume the folder's study is not overwritten.
    assert_one_line_error(
        run("sweep", str(CH7), "--param", f"{RADIUS}=0.03", "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "cut")),
        f"holds a study ({CASES} cases done)",
        "--resume",
    )


def test_a_monte_carlo_study_is_the_same_on_one_and_two_workers(fmu_dir, tmp_path):
    results = {}
    for workers in ("1", "2"):
        proc = run(
            "robustness",
            str(THESIS / "sl-s.toml"),
            "--samples",
            "6",
            "--seed",
            "11",
            "--workers",
            workers,
            "--fmu-dir",
            str(fmu_dir),
            "--out",
            str(tmp_path / workers),
            "--json",
        )
        assert proc.returncode in (0, 1), proc.stderr
        results[workers] = json.loads(proc.stdout)
    assert rows_of(tmp_path / "1" / "robustness.csv") == rows_of(tmp_path / "2" / "robustness.csv")
    one = results["1"]
    assert set(one) >= {"samples", "success_rate", "period_s", "max_task_error_m", "peak_torque_nm", "worst"}
    assert one["samples"] == 6 and 0.0 <= one["success_rate"] <= 1.0
    for key in ("period_s", "max_task_error_m", "peak_torque_nm"):
        q = one[key]
        assert q["p50"] <= q["p95"] <= q["max"]
        assert q == results["2"][key]
    worst = one["worst"][0]
    assert {"sample", "payload_kg", "coulomb1_Nm", "status", "max_task_error_m"} <= set(worst)
    assert json.loads((tmp_path / "1" / "robustness.json").read_text())["samples"] == 6
    assert (tmp_path / "1" / "robustness.png").stat().st_size > 10_000


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--samples", "0"], ["--samples 0: must be at least 1"]),
        (["--uncertainty", "missing.toml"], ["uncertainty file 'missing.toml': not found"]),
    ],
)
def test_bad_monte_carlo_studies(fmu_dir, tmp_path, args, needles):
    proc = run("robustness", str(THESIS / "sl-s.toml"), *args, "--fmu-dir", str(fmu_dir), "--out", str(tmp_path))
    assert_one_line_error(proc, *needles)


def test_a_bad_uncertainty_table_in_the_scenario_is_refused(fmu_dir, tmp_path):
    scenario = tmp_path / "s.toml"
    scenario.write_text((THESIS / "sl-s.toml").read_text() + "\n[uncertainty]\npayload = [3.0, 1.0]\n")
    proc = run("robustness", str(scenario), "--fmu-dir", str(fmu_dir), "--out", str(tmp_path / "out"))
    assert_one_line_error(proc, "uncertainty.payload = [3.0, 1.0]: low must not exceed high")


def test_a_resumed_monte_carlo_study_equals_an_uninterrupted_one_row_for_row(fmu_dir, tmp_path):
    """A robustness study cut after two of five samples (its CSV holding only those, as a crash
    leaves it) and resumed runs exactly the three missing samples: no sample twice, no blank
    line, and every row as the uninterrupted study's."""
    common = ["--samples", "5", "--seed", "3", "--workers", "1", "--fmu-dir", str(fmu_dir), "--no-plots", "--json"]
    whole = run("robustness", str(THESIS / "sl-s.toml"), *common, "--out", str(tmp_path / "whole"))
    assert whole.returncode == 0, whole.stderr
    cut = tmp_path / "cut"
    assert run("robustness", str(THESIS / "sl-s.toml"), *common, "--out", str(cut)).returncode == 0
    lines = (cut / "robustness.csv").read_text().splitlines(keepends=True)
    (cut / "robustness.csv").write_text("".join(lines[:3]))  # the header and two samples
    again = run("robustness", str(THESIS / "sl-s.toml"), *common, "--out", str(cut), "--resume")
    assert again.returncode == 0, again.stderr
    text = (cut / "robustness.csv").read_text()
    assert "\n\n" not in text.replace("\r\n", "\n")
    with open(cut / "robustness.csv", newline="") as fh:
        cases = [r["case"] for r in csv.DictReader(fh)]
    assert sorted(cases, key=int) == ["0", "1", "2", "3", "4"]  # each sample once
    assert rows_of(cut / "robustness.csv") == rows_of(tmp_path / "whole" / "robustness.csv")

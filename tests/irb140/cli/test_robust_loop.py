"""The closed loop under model error, sensing and limits, through the FMUs: statuses, overrides, strict JSON.

Most tests call the command's entry function in-process (``main``), which is what the
installed ``irb140`` script runs.
"""

from __future__ import annotations

import json
import math

import pytest

from irb140.cli.main import main
from irb140.model.parameters import COULOMB
from irb140.scenario import SHIPPED
from tests.helpers import THESIS, assert_docs_current

OPTIMAL = SHIPPED / "optimal"


def strict(text: str):
    """Parse JSON refusing NaN and Infinity."""

    def refuse(name):
        raise ValueError(f"non-standard JSON constant {name}")

    return json.loads(text, parse_constant=refuse)


def simulate(capsys, fmu_dir, out, scenario, *args):
    code = main(
        ["simulate", str(scenario), "--out", str(out), "--fmu-dir", str(fmu_dir), "--no-plots", "--json", *args]
    )
    captured = capsys.readouterr()
    return code, (strict(captured.out) if captured.out.strip() else None), captured.err


def test_a_nominal_run_completes_without_the_sensor_unit(capsys, fmu_dir, tmp_path):
    code, out, _ = simulate(capsys, fmu_dir, tmp_path, THESIS / "sl-s.toml")
    assert code == 0 and out["status"] == "completed" and out["completed"] and out["message"] == ""
    assert out["units"] == ["trajectory", "controller", "plant"]
    assert out["period_s"] == pytest.approx(out["planned_period_s"], rel=1e-3)
    assert strict((tmp_path / "summary.json").read_text())["status"] == "completed"


def test_a_sensor_parameter_adds_the_sensor_unit(capsys, fmu_dir, tmp_path):
    code, out, _ = simulate(
        capsys,
        fmu_dir,
        tmp_path,
        THESIS / "sl-s.toml",
        "--set",
        "sensor.noise_q=1e-4",
        "--set",
        "sensor.resolution=6e-6",
    )
    assert code == 0 and out["status"] == "completed"
    assert out["units"][-1] == "sensor" and out["order"][0] == "sensor"
    assert out["parameters"]["sensor"] == {"noise_q": 1e-4, "resolution": 6e-6, "timing": 0}
    # The errors are those of the true arm, a noise-free 0.005 mm nominally.
    assert 1e-5 < out["max_task_error_m"] < 5e-4


def test_a_run_stopped_before_the_end_is_not_reached_with_null_period(capsys, fmu_dir, tmp_path):
    code, out, err = simulate(capsys, fmu_dir, tmp_path, THESIS / "sl-s.toml", "--stop-time", "0.1")
    assert code == 1 and out["status"] == "not_reached" and not out["completed"]
    assert out["period_s"] is None  # strict JSON: NaN is written as null
    assert "did not reach the end of the path by t = 0.096 s" in out["message"]
    assert len(err.strip().splitlines()) == 1 and "not_reached" in err
    assert strict((tmp_path / "summary.json").read_text())["period_s"] is None


def test_a_joint_stop_ends_the_run_naming_the_joint_and_the_time(capsys, fmu_dir, tmp_path):
    # Joint 2 moves from 0.425 to 0.791 rad along the line: a stop at 0.6 rad is reached.
    code, out, _ = simulate(capsys, fmu_dir, tmp_path, THESIS / "sl-s.toml", "--set", "plant.q_max2=0.6")
    assert code == 1 and out["status"] == "joint_limit"
    assert out["message"].startswith("joint 2 reached its upper limit 0.6 rad at t = ")
    import csv

    rows = list(csv.DictReader(open(tmp_path / "recording.csv")))
    assert float(rows[-1]["plant.at_limit"]) == 1.0 and float(rows[-1]["plant.limit_joint"]) == 2.0
    assert all(float(r["plant.q2"]) <= 0.6 for r in rows)
    stop_time = float(out["message"].split("t = ")[1].split(" s")[0])
    assert stop_time == pytest.approx(float(rows[-1]["time"]), abs=1e-9)


def test_a_run_that_loses_the_path_reports_tracking_failed(capsys, fmu_dir, tmp_path):
    # PD without the model feed-forward, on the boundary-start optimal circle: about 15 mm off.
    code, out, _ = simulate(capsys, fmu_dir, tmp_path, OPTIMAL / "hc-f.toml", "--controller", "pd")
    assert code == 1 and out["status"] == "tracking_failed" and out["reached_end"]
    assert out["max_joint_error_rad"] > 0.01 and "above the 0.01 rad tracking threshold" in out["message"]


def test_a_diverging_run_exits_3_and_keeps_its_samples(capsys, fmu_dir, tmp_path):
    code, out, err = simulate(capsys, fmu_dir, tmp_path, THESIS / "sl-s.toml", "--gain-scale", "30")
    assert code == 3 and out["status"] == "diverged" and "diverged at t = " in out["message"]
    assert len(err.strip().splitlines()) == 1
    assert (tmp_path / "results.csv").read_text().count("\n") == out["steps"] + 1


def test_a_failing_unit_is_its_own_status():
    """A unit whose step fails (not a divergence) maps to unit_failed, exit 3."""
    from irb140.cosim import EXIT_CODES
    from irb140.sim.analysis import Status, run_status

    assert run_status("unit", 0, False, False) is Status.UNIT_FAILED
    assert run_status("divergence", 2, True, True) is Status.DIVERGED
    assert run_status("", -3, True, False) is Status.JOINT_LIMIT
    assert EXIT_CODES[Status.UNIT_FAILED] == EXIT_CODES[Status.DIVERGED] == 3


@pytest.mark.parametrize("scale", [1.3, 0.7])
def test_the_arm_breaks_away_and_follows_with_30_percent_coulomb_error(capsys, fmu_dir, tmp_path, scale):
    sets = [a for i, c in enumerate(COULOMB) for a in ("--set", f"plant.coulomb{i + 1}={c * scale!r}")]
    code, out, _ = simulate(capsys, fmu_dir, tmp_path, THESIS / "hc-s.toml", *sets)
    # The thesis's hc spline asks joint 3 for 1.058 times its speed limit: limits_exceeded, as planned.
    assert code == 1 and out["status"] == "limits_exceeded" and out["as_planned"]
    assert out["limit_excess"]["quantity"] == "joint speed" and out["limit_excess"]["joint"] == 3
    assert out["period_s"] == pytest.approx(out["planned_period_s"], rel=0.01)
    assert out["max_task_error_m"] < 1e-3


def test_without_the_phase_window_an_arm_stuck_by_friction_never_starts(capsys, fmu_dir, tmp_path):
    """The thesis's law s* = Pr(q), with joint 1's Coulomb friction 10 % above the model's."""
    code, out, _ = simulate(
        capsys,
        fmu_dir,
        tmp_path,
        THESIS / "hc-s.toml",
        "--set",
        "trajectory.phase_window=0",
        "--set",
        f"plant.coulomb1={1.1 * COULOMB[0]!r}",
        "--stop-time",
        "1.0",
    )
    assert code == 1 and out["status"] == "not_reached" and out["period_s"] is None


@pytest.mark.parametrize(
    "override, needle",
    [
        ("nosuch.x=1", "--set nosuch.x=1: no unit 'nosuch'"),
        ("plant.bogus=1", "--set plant.bogus=1: unit plant has no parameter 'bogus'"),
        ("plant.q1=1", "unit plant has no parameter 'q1'"),  # an output, not a parameter
        ("plant.payload=heavy", "--set plant.payload=heavy: 'heavy' is not a number"),
        ("plant.payload=nan", "--set plant.payload=nan: must be a finite number"),
        ("plant.substeps=1.5", "'1.5' is not a whole number"),
        ("plant.friction=maybe", "'maybe' is not true or false"),
        ("plant.payload", "expected UNIT.NAME=VALUE"),
        ("plant.payload=-2", "payload = -2.0 must be a non-negative mass in kg"),
        ("sensor.velocity=guessed", "unit sensor has no parameter 'velocity'"),
        ("sensor.differenced=maybe", "'maybe' is not true or false"),
        ("controller.timing=2", "timing = 2: must be 0 (Gauss-Seidel) or 1 (Jacobi)"),
        ("controller.wd1=-5", "feedback gains wd must be non-negative"),
    ],
)
def test_every_bad_override_is_one_line_exit_2_and_runs_nothing(capsys, fmu_dir, tmp_path, override, needle):
    code, out, err = simulate(capsys, fmu_dir, tmp_path, THESIS / "sl-s.toml", "--set", override)
    assert code == 2 and out["status"] == "error" and needle in out["message"]  # --json: one object
    lines = err.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0], err
    assert not (tmp_path / "results.csv").exists()


def test_the_scenario_torque_limits_are_the_actuators_and_a_margin_keeps_the_loop_on_the_path(
    capsys, fmu_dir, tmp_path
):
    from irb140.cli.reproduce_robustness import TORQUE_LIMITS, torque_limited_text

    scenario = tmp_path / "hc-s-tau.toml"
    scenario.write_text(torque_limited_text("hc-s", 0.9))
    code, out, _ = simulate(capsys, fmu_dir, tmp_path / "run", scenario)
    assert code == 0 and out["status"] == "completed"
    assert [out["parameters"]["plant"][f"tau_max{i}"] for i in (1, 2, 3)] == list(TORQUE_LIMITS)
    assert out["max_task_error_m"] < 1e-3


STRESS = {
    "Jacobi, 9 kg, undeclared sensor delay": (
        "vc-s",
        [
            "--mode",
            "jacobi",
            "--set",
            "plant.payload=9",
            "--set",
            "sensor.delay_steps=2",
            "--set",
            "controller.delay_steps=0",
        ],
    ),
    "gains x3": ("sl-s", ["--gain-scale", "3"]),
    "gains x3, Jacobi": ("vc-s", ["--gain-scale", "3", "--mode", "jacobi"]),
    "actuators weaker than the model knows": (
        "sl-s",
        [
            "--set",
            "plant.tau_max2=200",
            "--set",
            "plant.tau_max3=80",
            "--set",
            "controller.tau_max2=0",
            "--set",
            "controller.tau_max3=0",
        ],
    ),
    "inertia x2 unknown": ("vc-s", ["--set", "plant.inertia_scale=2"]),
    "undeclared 3 samples": ("sl-s", ["--set", "sensor.delay_steps=3", "--set", "controller.delay_steps=0"]),
}


@pytest.mark.parametrize("name", sorted(STRESS))
def test_a_run_built_to_break_the_loop_never_reports_completed_beyond_its_limits(capsys, fmu_dir, tmp_path, name):
    case, args = STRESS[name]
    code, out, _ = simulate(capsys, fmu_dir, tmp_path, THESIS / f"{case}.toml", *args)
    if out["status"] == "completed":
        assert code == 0 and out["peak_joint_speed_ratio"] <= 1.05
        limits = [out["parameters"]["plant"].get(f"tau_max{i}", 0.0) for i in (1, 2, 3)]
        assert all(t <= 1.05 * m for t, m in zip(out["peak_torque_Nm"], limits) if m)
    else:
        assert code != 0 and out["message"]


def test_the_robustness_tables_in_the_docs_are_a_fresh_runs(capsys, fmu_dir, tmp_path):
    """The whole study (360 runs through the FMUs) writes the tables the robustness guide includes."""
    args = ["reproduce", "--only", "robustness", "--docs", str(tmp_path), "--fmu-dir", str(fmu_dir), "--workers", "2"]
    assert main(args) == 0
    capsys.readouterr()
    assert_docs_current(tmp_path, ["robustness"])


def test_the_robustness_study_on_one_case(capsys, fmu_dir, tmp_path):
    code = main(
        [
            "reproduce",
            "--only",
            "robustness",
            "--cases",
            "sl-s",
            "--json",
            "--out",
            str(tmp_path),
            "--fmu-dir",
            str(fmu_dir),
            "--workers",
            "2",
        ]
    )
    from irb140.cli.reproduce_robustness import TORQUE_LIMITS

    out = strict(capsys.readouterr().out)["robustness"]
    assert code == 0
    cases = out["cases"]
    assert set(cases) == {"thesis/sl-s", "optimal/sl-s"}
    for case in cases.values():
        orbital = case["orbital"]
        assert set(orbital) >= {
            "nominal",
            "payload 6 kg",
            "inertia x0.8",
            "inertia x1.25",
            "Coulomb +30%",
            "Coulomb -30%",
            "encoder + noise",
        }
        for label, run in orbital.items():
            assert run["status"] == "completed", label
            if "sensor delay" not in label:
                assert run["max_task_error_m"] <= 1e-3, label
            elif "payload" not in label:  # a declared delay with the model right: the undelayed loop, later
                assert run["max_task_error_m"] <= 0.1e-3, label
            else:  # the unknown payload's start, held for the loop delay before the fit sees it
                assert run["max_task_error_m"] <= 2e-3, label
        assert orbital["nominal"]["max_task_error_m"] <= 0.5e-3
        assert orbital["encoder + noise"]["peak_torque_Nm"] <= 1.6 * orbital["nominal"]["peak_torque_Nm"]
        assert case["pd"]["nominal"]["max_task_error_m"] > 10 * orbital["nominal"]["max_task_error_m"]
        for controller in ("orbital", "pd"):  # a completed run kept within 1.05 x its limits
            for label, run in case[controller].items():
                if run["status"] == "completed":
                    assert run["peak_joint_speed_ratio"] <= 1.05, (controller, label)
                    if label.startswith("tau-limited"):
                        assert all(t <= 1.05 * m for t, m in zip(run["peak_torque_by_joint_Nm"], TORQUE_LIMITS))
    worst = {(w["controller"], w["perturbation"]): w for w in out["worst"]}
    assert worst[("orbital", "nominal")]["not_completed"] == 0
    delays = 2 * 2 * 4  # thesis/sl-s: two masters, four sensor delays, without and with the payload
    assert set(cases["thesis/sl-s"]["orbital"]) >= {
        "jacobi, sensor delay 3, payload 6 kg",
        "gauss-seidel, sensor delay 0",
    }
    assert (tmp_path / "robustness.csv").read_text().count("\n") == 2 * 2 * 7 + 2 + delays + 1
    assert "### Loop delay" in (tmp_path / "report.md").read_text()
    assert (tmp_path / "robustness.png").stat().st_size > 10_000
    report = (tmp_path / "report.md").read_text()
    assert "## Robustness" in report and "### The worst case per perturbation" in report
    assert "![Max deviation from the path per case and perturbation](robustness.png)" in report


@pytest.mark.parametrize(
    "args, needle",
    [
        (["--only", "table5.1,nonsense"], "unknown part 'nonsense'"),
        (["--only", "robustness", "--cases", "hc-x"], "unknown case 'hc-x'"),
        (["--only", "robustness", "--workers", "0"], "--workers 0: must be at least 1"),
    ],
)
def test_bad_reproduce_options(capsys, args, needle):
    assert main(["reproduce", *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and needle in err[0]


def test_nan_never_reaches_json():
    from irb140.cli.output import dumps

    text = dumps({"a": math.nan, "b": [math.inf, 1.0], "c": {"d": -math.inf}})
    assert strict(text) == {"a": None, "b": [None, 1.0], "c": {"d": None}}


@pytest.mark.parametrize("engine", ["fmu", "direct"])
def test_ctrl_c_during_a_run_is_interrupted_exit_130_keeping_what_was_recorded(fmu_dir, tmp_path, engine):
    import os
    import signal
    import subprocess
    import sys
    import time

    import psutil  # distributed's dependency

    # An arm held by friction that never starts (no phase window): it would run to its stop time.
    args = [
        sys.executable,
        "-m",
        "irb140.cli.main",
        "simulate",
        str(THESIS / "hc-s.toml"),
        "--out",
        str(tmp_path),
        "--fmu-dir",
        str(fmu_dir),
        "--engine",
        engine,
        "--no-plots",
        "--json",
        "--stop-time",
        "36000",  # ten hours: at the direct engine's ~90x no wait below reaches it
        "--set",
        "trajectory.phase_window=0",
        "--set",
        f"plant.coulomb1={1.1 * COULOMB[0]!r}",
    ]
    # The run prints nothing before its end, so the test waits for the CPU time its start takes
    # (imports, plan, gains, units: some 2.5 s, however loaded the machine, where a wall-clock
    # wait would depend on the suite's other worker). An interrupt that came before the loop is
    # refused in one line too; then the test waits for twice as much.
    for cpu_s in (4.0, 8.0, 16.0):
        proc = subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        used = psutil.Process(proc.pid)
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and proc.poll() is None and sum(used.cpu_times()[:2]) < cpu_s:
            time.sleep(0.05)
        proc.send_signal(signal.SIGINT)
        out, err = proc.communicate(timeout=120)
        assert proc.returncode == 130, err
        data = strict(out)
        assert data["status"] == "interrupted" and data["message"].startswith("interrupted by the user"), data
        if data["message"].startswith("interrupted by the user at t = "):
            break
    assert data["message"].startswith("interrupted by the user at t = "), data
    assert data["steps"] > 10 and "Traceback" not in err and len(err.strip().splitlines()) == 1
    rows = (tmp_path / "results.csv").read_text().strip().splitlines()
    assert len(rows) == data["steps"] + 1 and strict((tmp_path / "summary.json").read_text())["status"] == "interrupted"
    assert os.path.getsize(tmp_path / "recording.csv") > 0


def test_a_commanded_torque_beyond_the_actuators_limit_is_limits_exceeded(capsys, fmu_dir, tmp_path):
    # The plant's joint 2 limited to 150 N m, the controller not told (it saturates at nothing): it
    # commands what it wants, the actuator gives what it can.
    code, out, err = simulate(
        capsys, fmu_dir, tmp_path, THESIS / "sl-s.toml", "--set", "plant.tau_max2=150", "--set", "controller.tau_max2=0"
    )
    assert code == 1 and out["status"] == "limits_exceeded" and not out["completed"] and not out["as_planned"]
    excess = out["limit_excess"]
    assert excess["quantity"] == "torque" and excess["joint"] == 2 and excess["ratio"] > 1.05
    assert (
        out["message"].startswith("joint 2's torque reached ") and "times its limit 150 N m, at t = " in out["message"]
    )
    assert out["peak_torque_Nm"][1] == pytest.approx(excess["peak"]) and out["peak_applied_torque_Nm"][1] <= 150.0
    # Told its actuators' limits (the default), the controller saturates at them: within the limits.
    code, out, _ = simulate(capsys, fmu_dir, tmp_path / "told", THESIS / "sl-s.toml", "--set", "plant.tau_max2=150")
    assert out["peak_torque_Nm"][1] <= 150.0 + 1e-9 and out["limit_excess"] is None


def test_a_run_faster_than_a_joint_allows_is_limits_exceeded(capsys, fmu_dir, tmp_path):
    # The thesis's hc-f spline asks joint 3 for 1.085 times its speed limit on the true circle.
    code, out, _ = simulate(capsys, fmu_dir, tmp_path, THESIS / "hc-f.toml")
    assert code == 1 and out["status"] == "limits_exceeded" and out["as_planned"]
    assert out["limit_excess"]["quantity"] == "joint speed" and out["limit_excess"]["joint"] == 3
    assert out["peak_joint_speed_ratio"] == pytest.approx(out["limit_excess"]["ratio"])
    assert out["peak_joint_speed_ratio"] == pytest.approx(out["planned_max_bound_ratio"], rel=0.01)

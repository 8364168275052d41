"""The library API for scripts (``irb140.plan``, ``irb140.simulate``, ``irb140.export_ssp``),
against the command line's own run of the same scenario."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

import irb140
from irb140.errors import IRB140Error
from tests.helpers import run as run_command

SCRIPT = """
import irb140
plan = irb140.plan("optimal/sl-s")                    # a shipped scenario, from any folder
run = irb140.simulate("optimal/sl-s", mode="jacobi")  # through the FMUs, in our master
figures = run.plot("figures")                          # joints, tool path, errors (PNG)
print(run.status, plan.period, run.summary["max_task_error_m"])
"""


def test_a_ten_line_script_plans_simulates_and_plots(tmp_path):
    assert len(SCRIPT.strip().splitlines()) <= 10
    proc = subprocess.run([sys.executable, "-c", SCRIPT], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr
    status, period, error = proc.stdout.split()
    assert status == "completed" and float(period) > 0.0 and float(error) < 1e-3
    assert sorted(p.name for p in (tmp_path / "figures").iterdir()) == ["errors.png", "joints.png", "task_space.png"]
    # The same run from the command line (its entry function, in this process): the same numbers.
    cli = run_command(
        "simulate", "optimal/sl-s", "--mode", "jacobi", "--json", "--no-plots", "--out", str(tmp_path / "cli")
    )
    assert cli.returncode == 0, cli.stderr
    assert json.loads(cli.stdout)["max_task_error_m"] == pytest.approx(float(error), rel=1e-12)


def test_the_run_exposes_its_recording_and_summary():
    run = irb140.simulate("optimal/sl-s", engine="direct", set={"plant.payload": 2.0})
    assert run.status == "completed" and run.message == ""
    frame = run.frame
    assert frame.dtype.names == tuple(run.names) and len(frame) == len(run.simulation.result.rows)
    assert np.array_equal(run.column("plant.q2"), frame["plant.q2"])
    assert np.allclose(np.diff(frame["time"]), 0.004)
    assert run.summary["status"] == "completed"
    assert run.summary["max_joint_error_rad"] == pytest.approx(run.simulation.metrics.max_joint_error)


def test_export_ssp_and_run_the_package(tmp_path):
    path = irb140.export_ssp("optimal/sl-s", tmp_path)
    assert path.name == "optimal-sl-s.ssp" and path.is_file()
    packaged = irb140.simulate(path)
    direct = irb140.simulate("optimal/sl-s", mode="jacobi")
    assert packaged.status == "completed"
    assert np.array_equal(packaged.frame["plant.q1"], direct.frame["plant.q1"])
    with pytest.raises(IRB140Error, match="mode: an .ssp package fixes the system"):
        irb140.simulate(path, mode="jacobi")


@pytest.mark.parametrize(
    "options, message",
    [
        ({"mode": "fast"}, "mode 'fast' must be one of gauss-seidel, jacobi"),
        ({"engine": "gpu"}, "engine 'gpu' must be one of fmu, direct"),
        ({"set": {"plant": 1.0}}, "plant"),
    ],
)
def test_bad_options_are_one_line_errors(options, message):
    with pytest.raises(IRB140Error, match=message) as err:
        irb140.simulate("optimal/sl-s", **options)
    assert "\n" not in str(err.value)


def test_a_missing_scenario_names_the_file():
    with pytest.raises(IRB140Error, match="no/such.toml.*file not found"):
        irb140.plan("no/such.toml")

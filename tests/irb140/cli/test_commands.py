"""The ``irb140`` command: outputs, JSON shapes and one-line errors with exit code 2."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from tests.helpers import ROOT, THESIS, assert_one_line_error, run, run_subprocess  # noqa: F401


def test_a_plan_that_cannot_reach_the_end_on_its_grid_fails_in_one_line(tmp_path, monkeypatch):
    """An arc ending 2.6 mm from the base axis, on 200 intervals: from the greedy pass's start the
    plan came to rest near its end for good and was reported feasible (period null); now plan and
    simulate fail in one line that names the reason and the remedy. On 400 intervals it plans.
    (The planner starts from the first-order problem's exact optimum, which plans this grid: the
    greedy start is put back here to hold the failure path.)"""
    from irb140.planning.topp import optimal

    monkeypatch.setattr(optimal, "chain_optimum", lambda rows, x: x)
    scenario = tmp_path / "axis.toml"
    text = """name = "axis"
[limits]
qd_max = [3.4907, 3.4907, 4.5379]
tool_speed_max = 0.5
tool_acceleration_max = 2.0
[[segments]]
[segments.path]
kind = "circle"
points = [[-0.0984, -0.1253, 1.1168], [-0.0052, -0.1986, 1.1212], [0.0009, 0.0024, 1.1381]]
[segments.profile]
method = "optimal"
start = "zero"
end = "zero"
intervals = {n}
"""
    scenario.write_text(text.format(n=200))
    for command in ("plan", "simulate"):
        extra = ("--out", str(tmp_path / "out")) if command == "simulate" else ()
        assert_one_line_error(
            run(command, str(scenario), *extra),
            "segments[0].profile",
            "never reaches its end",
            "plan on more intervals",
        )
    scenario.write_text(text.format(n=400))
    proc = run("plan", str(scenario), "--json")
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["planned_period_s"] > 0.0


def test_plan_json_reports_the_thesis_spline_violation_on_the_true_circle(tmp_path):
    png = tmp_path / "hc-f.png"
    proc = run("plan", str(THESIS / "hc-f.toml"), "--json", "--plot", str(png))
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)  # exactly one JSON object
    assert out["planned_period_s"] == pytest.approx(0.9178941914, rel=1e-6)
    seg = out["segments"][0]
    assert set(seg) >= {"planned_period_s", "max_bound_ratio", "binding_joint", "at_s"}
    assert seg["max_bound_ratio"] > 1.08 and seg["binding_joint"] == 3
    assert abs(abs(seg["at_s"]) - 2.1154) < 1e-3
    assert png.stat().st_size > 10_000


def test_plan_optimal_reports_binding_limits_and_compares_with_the_spline(tmp_path):
    optimal = THESIS.parent / "optimal"
    png = tmp_path / "hc-s.png"
    proc = run("plan", str(optimal / "hc-s.toml"), "--json", "--plot", str(png), "--compare", str(THESIS / "hc-s.toml"))
    assert proc.returncode == 0, proc.stderr
    seg = json.loads(proc.stdout)["segments"][0]
    assert seg["method"] == "optimal" and seg["intervals"] == 200 and 0.0 < seg["compute_time_s"] < 1.0
    names = {run_["constraint"] for run_ in seg["binding"]}
    assert {"acceleration 1", "acceleration 3", "velocity 3"} <= names  # accelerate, ride joint 3, brake
    assert seg["binding"][0]["s_from"] == pytest.approx(-3.14159265) and seg["binding"][-1]["s_to"] == pytest.approx(
        3.14159265
    )
    assert png.stat().st_size > 10_000
    bad = run(
        "plan",
        str(optimal / "hc-s.toml"),
        "--plot",
        str(png),
        "--compare",
        str(THESIS / "chapter6" / "hc-sl-zero.toml"),
    )
    assert_one_line_error(bad, "--compare", "has 2 segments")
    assert bad.stdout == ""  # nothing printed before the error


def test_plan_infeasible_optimal_start_is_one_line_naming_the_largest_value(tmp_path):
    text = (THESIS.parent / "optimal" / "hc-s.toml").read_text().replace('start = "zero"', "start = 9.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    proc = run("plan", str(bad))
    assert_one_line_error(
        proc, "segments[0].profile", "start velocity 9 is infeasible", "largest value that can still be braked is 4.910"
    )


def test_plan_table_is_readable():
    proc = run("plan", str(THESIS / "sl-s.toml"))
    assert proc.returncode == 0, proc.stderr
    assert "planned period 0.3807147146 s" in proc.stdout and "ok" in proc.stdout


def test_reproduce_human_table():
    proc = run("reproduce", "--only", "table5.1")
    assert proc.returncode == 0 and "hc-f  0.9178941914  0.9178941914" in proc.stdout


def test_reproduce_exits_1_naming_a_case_that_should_complete_and_did_not(monkeypatch):
    from irb140.cli import reproduce_parts

    real = reproduce_parts.simulate_cases

    def one_stops(files, run_, folder, *args, **kwargs):  # the real runs, with hc-r's turned into a stop
        runs = real(files, run_, folder, *args, **kwargs)
        summary, planned = runs["hc-r"]
        runs["hc-r"] = ({**summary, "status": "stopped", "completed": False, "as_planned": False}, planned)
        return runs

    monkeypatch.setattr(reproduce_parts, "simulate_cases", one_stops)
    proc = run("reproduce", "--only", "table5.2", "--engine", "direct", "--json")
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert lines == ["irb140 reproduce: 1 case(s) that should complete did not: table5.2/hc-r (stopped)"]
    out = json.loads(proc.stdout)["table5.2"]  # everything is still printed
    assert out["hc"]["r"]["status"] == "stopped" and out["hc"]["s"]["as_planned"]
    # The thesis's hc splines exceed joint 3's speed limit on the true circle: as planned, not completed.
    assert out["hc"]["s"]["status"] == "limits_exceeded" and out["sl"]["s"]["completed"]


BAD = {
    "unknown key": ('colour = "red"\n[[segments]]\npath = "sl"\n', ["colour", "unknown key"]),
    "malformed": ("[[segments]\n", ["not valid TOML"]),
    "outside workspace": (
        '[[segments]]\npath = { kind = "line", start = [0.5, 0.0, 0.3], end = [1.5, 0.0, 0.3] }\n'
        '[segments.profile]\nmethod = "spline"\npoints = [[0.0, 0.5], [1.0, 0.5]]\n',
        ["segments[0].path", "leaves the workspace"],
    ),
    "joint limit": (
        '[[segments]]\npath = { kind = "line", start = [0.45, 0.0, 0.3], end = [-0.1, 0.0, 0.3] }\n'
        '[segments.profile]\nmethod = "spline"\npoints = [[0.0, 0.5], [0.55, 0.5]]\n',
        ["segments[0].path", "joint limit", "joint 3"],
    ),
    "not increasing": (
        '[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "spline"\npoints = [[0.45, 1.0], [0.45, 1.0], [0.65, 1.0]]\n',
        ["segments[0].profile.points", "strictly increasing"],
    ),
    "profile <= 0": (
        '[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "spline"\n'
        "points = [[0.45, 0.001], [0.46, 0.001], [0.48, 2.0], [0.65, 2.0]]\n",
        ["segments[0].profile.points", "<= 0"],
    ),
    "negative limit": (
        '[limits]\nqd_max = [1.0, -2.0, 1.0]\n[[segments]]\npath = "sl"\n',
        ["limits.qd_max[1] = -2.0", "must be positive"],
    ),
    "an end velocity that is a word": (
        '[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "optimal"\nstart = "fast"\n',
        ["segments[0].profile.start = 'fast'", "must be 'zero', 'boundary' or a velocity"],
    ),
    "a spline end that is a word": (
        '[[segments]]\npath = "sl"\n[segments.profile]\nmethod = "spline"\npoints = [[0.45, 1.0], [0.65, 1.0]]\n'
        'end = "slow"\n',
        ["segments[0].profile.end = 'slow'", "must be 'zero', 'boundary' or a positive number"],
    ),
}


@pytest.mark.parametrize("kind", sorted(BAD))
def test_bad_scenario_gives_one_line_and_exit_code_2(tmp_path, kind):
    text, needles = BAD[kind]
    file = tmp_path / "bad.toml"
    file.write_text(text)
    assert_one_line_error(run("plan", str(file)), *needles)


def test_missing_scenario_file(tmp_path):
    # Through a real process: the one-line error and the exit code are what a shell sees.
    assert_one_line_error(run_subprocess("plan", str(tmp_path / "missing.toml")), "missing.toml", "file not found")


def test_a_refused_command_leaves_no_output_folder_behind(tmp_path):
    """export-ssp given a package (not a scenario) says so in one line; the --out folder it would
    have written is not left behind, nor its missing parents."""
    package = tmp_path / "loop.ssp"
    package.write_bytes(b"PK\x03\x04\x14\x00\x00\x00\x08\x00\x8f\xff binary")
    out = tmp_path / "new" / "out"
    proc = run("export-ssp", str(package), "--out", str(out))
    assert_one_line_error(proc, "loop.ssp", "is not a scenario (TOML): an SSP package (run it with irb140 simulate)")
    assert not (tmp_path / "new").exists()
    kept = tmp_path / "kept"
    kept.mkdir()
    assert_one_line_error(run("export-ssp", str(package), "--out", str(kept)), "is not a scenario")
    assert kept.is_dir()  # a folder the user had is never removed


def test_progress_off_a_terminal_is_plain_lines(capsys):
    from irb140.cli.output import progress

    for done in range(0, 51):
        progress("sweep", done, 50)
    err = capsys.readouterr().err
    assert "\r" not in err
    lines = err.splitlines()
    assert lines[0] == "sweep: 0/50" and lines[-1] == "sweep: 50/50" and len(lines) == 11


def test_compare_needs_a_plot_and_the_same_paths(tmp_path):
    optimal = THESIS.parent / "optimal"
    alone = run("plan", str(optimal / "hc-s.toml"), "--compare", str(THESIS / "hc-s.toml"))
    assert_one_line_error(alone, "--compare", "needs --plot")
    png = tmp_path / "x.png"
    other_path = run("plan", str(THESIS / "sl-s.toml"), "--plot", str(png), "--compare", str(THESIS / "hc-s.toml"))
    assert_one_line_error(other_path, "--compare", "segment 0 is on path 'hc'", "'sl'", "same path")
    assert other_path.stdout == "" and not png.exists()  # refused before anything is printed or drawn


def test_strict_exits_1_when_a_bound_is_exceeded():
    loose = run("plan", str(THESIS / "hc-f.toml"))
    assert loose.returncode == 0 and "EXCEEDS by 8.54%" in loose.stdout
    strict = run("plan", str(THESIS / "hc-f.toml"), "--strict", "--json")
    assert strict.returncode == 1
    assert json.loads(strict.stdout)["feasible"] is False  # the results are printed all the same
    assert strict.stderr.strip().splitlines() == [
        "irb140 plan: --strict: segment 0 exceeds joint 3's velocity bound by 8.54% at s = -2.11537"
    ]
    assert run("plan", str(THESIS / "sl-s.toml"), "--strict").returncode == 0


def test_unwritable_plot_keeps_the_printed_results(tmp_path):
    proc = run("plan", str(THESIS / "sl-s.toml"), "--json", "--plot", str(tmp_path / "no" / "dir" / "x.png"))
    assert_one_line_error(proc, "cannot write plot")
    assert json.loads(proc.stdout)["planned_period_s"] == pytest.approx(0.3807147146, rel=1e-9)


def test_every_option_of_every_command_has_help_text():
    import argparse

    from irb140.cli.main import build_parser

    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    missing = []
    for name, command in sub.choices.items():
        for action in command._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            if not action.help:
                missing.append(f"{name} {'/'.join(action.option_strings) or action.dest}")
    assert not missing, missing


def test_an_optimal_profile_that_would_exceed_a_limit_between_its_gridpoints_is_refused(monkeypatch, tmp_path):
    # Without the between-sample refinement the first-order plan exceeds the acceleration limit on
    # the circle between sub-samples (tests/irb140/planning/topp; the slope passes and the dense
    # check's re-plans, which would keep the limits, are switched off too): plan refuses it in one
    # line naming the field, the excess and the remedy (a plan never breaks a limit).
    import irb140.planning.plans as plans
    from irb140.planning.topp import optimal

    monkeypatch.setattr(optimal, "REFINEMENTS", 0)
    monkeypatch.setattr(optimal, "DENSE_RETRIES", 0)
    monkeypatch.setattr(optimal, "SLOPE_PASSES", 0)
    monkeypatch.setattr(plans, "_PLANS", type(plans._PLANS)())  # no plan cached from other tests
    scenario = tmp_path / "hc.toml"  # a text no other test plans, so nothing is cached
    scenario.write_text((THESIS.parent / "optimal" / "hc-s.toml").read_text() + "\n# refinement off\n")
    proc = run("plan", str(scenario), "--strict", "--json")
    assert proc.returncode == 2, proc.stderr
    assert json.loads(proc.stdout)["status"] == "error"
    (line,) = proc.stderr.strip().splitlines()
    assert line.startswith("irb140 plan: error: segments[0].profile = ")
    assert "above its true value between the sub-samples" in line and line.endswith("plan on more intervals")


def test_a_reader_closing_the_pipe_stops_the_command_quietly():
    """`irb140 plan ... | head -0`: no traceback when the reader has gone before the command
    writes (it plans for a second first), and the shell's exit code for it (128 + SIGPIPE)."""
    proc = subprocess.Popen(
        [sys.executable, "-m", "irb140.cli.main", "plan", str(THESIS / "hc-f.toml")],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    proc.stdout.close()  # the reader leaves at once
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 141
    assert "Traceback" not in err and err.strip() == ""


def test_a_scenario_file_set_beside_the_scenario_text_is_an_error_not_ignored(tmp_path):
    """The system gives the trajectory unit its scenario as text; a ``scenario_file`` set as
    well was ignored without a word. Now the unit refuses the pair, naming both."""
    out = tmp_path / "run"
    proc = run(
        "simulate",
        "optimal/sl-s",
        "--engine",
        "direct",
        "--no-plots",
        "--out",
        str(out),
        "--set",
        "trajectory.scenario_file=other.toml",
    )
    assert_one_line_error(proc, "scenario_file = 'other.toml'", "set one of them")
    assert not out.exists()


@pytest.mark.parametrize("part", ["chapter6", "chapter7"])
def test_every_reproduce_part_exits_1_naming_its_case_that_did_not_complete(monkeypatch, part):
    """In each part that runs closed loops, the first case made to stop: the command exits 1 and
    its one stderr line names that case (a part that forgot to list its failures exits 0; Table
    5.2's is the test above)."""
    from irb140.cli import reproduce_parts

    real = reproduce_parts.simulate_cases
    stopped = []

    def first_stops(files, run_, folder, *args, **kwargs):
        runs = real(files, run_, folder, *args, **kwargs)
        key = next(iter(runs))
        summary, planned = runs[key]
        runs[key] = ({**summary, "status": "stopped", "completed": False, "as_planned": False}, planned)
        stopped.append(key)
        return runs

    monkeypatch.setattr(reproduce_parts, "simulate_cases", first_stops)
    proc = run("reproduce", "--only", part, "--engine", "direct", "--json")
    assert proc.returncode == 1, proc.stderr
    (line,) = proc.stderr.strip().splitlines()
    # (chapter 6 runs its cases twice, with unlimited and with limited actuators: both stop)
    assert line.startswith(f"irb140 reproduce: {len(stopped)} case(s) that should complete did not: ")
    assert f"{part}/{stopped[0]}" in line and "(stopped)" in line

"""``irb140 simulate``, ``build-fmus``, ``gains`` and ``reproduce --only table5.2``."""

from __future__ import annotations

import csv
import json

import pytest

from tests.helpers import THESIS, assert_docs_current, assert_one_line_error, run, run_subprocess

SIM_KEYS = {
    "period_s",
    "max_joint_error_rad",
    "max_task_error_m",
    "segments",
    "sim_time_s",
    "wall_time_s",
    "steps",
    "completed",
}


def test_simulate_writes_results_figures_and_json(fmu_dir, tmp_path):
    # The one closed-loop command run as a separate process, as a user's shell runs it.
    proc = run_subprocess(
        "simulate", str(THESIS / "sl-s.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir), "--json"
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert SIM_KEYS <= set(out) and out["completed"] and out["reached_end"]
    assert out["segments"][0]["period_s"] == pytest.approx(out["period_s"])
    assert out["period_s"] == pytest.approx(out["planned_period_s"], rel=0.03)
    rows = list(csv.DictReader(open(tmp_path / "results.csv")))
    assert len(rows) == out["steps"]
    for column in ("time", "q1", "qd3", "q_ref2", "qd_ref1", "qdd_ref3", "tau1", "s", "sd", "segment"):
        assert column in rows[0]
    for png in ("joints.png", "errors.png", "task_space.png"):
        assert (tmp_path / png).stat().st_size > 10_000
    assert json.loads((tmp_path / "summary.json").read_text())["steps"] == out["steps"]


def test_simulate_engines_write_identical_results(fmu_dir, tmp_path):
    outs = []
    for engine in ("fmu", "direct"):
        d = tmp_path / engine
        proc = run(
            "simulate",
            str(THESIS / "sl-r.toml"),
            "--out",
            str(d),
            "--fmu-dir",
            str(fmu_dir),
            "--engine",
            engine,
            "--no-plots",
        )
        assert proc.returncode == 0, proc.stderr
        outs.append((d / "results.csv").read_text())
    assert outs[0] == outs[1]


def test_diverging_simulation_keeps_its_samples_and_exits_3(fmu_dir, tmp_path):
    proc = run(
        "simulate",
        str(THESIS / "sl-s.toml"),
        "--out",
        str(tmp_path),
        "--fmu-dir",
        str(fmu_dir),
        "--gain-scale",
        "30",
        "--json",
    )
    assert proc.returncode == 3
    out = json.loads(proc.stdout)
    assert not out["completed"] and "diverged at t = " in out["message"]
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert len(list(csv.DictReader(open(tmp_path / "results.csv")))) == out["steps"] >= 1


@pytest.mark.parametrize(
    "args, needles",
    [
        (["--gain-scale", "-1"], ["--gain-scale -1.0"]),
        (["--model-scale", "0"], ["--model-scale 0.0"]),
    ],
)
def test_simulate_bad_options(fmu_dir, tmp_path, args, needles):
    proc = run("simulate", str(THESIS / "sl-s.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir), *args)
    assert_one_line_error(proc, *needles)


def test_simulate_missing_scenario(tmp_path):
    assert_one_line_error(run("simulate", str(tmp_path / "no.toml"), "--out", str(tmp_path)), "file not found")


def test_build_fmus_validates(tmp_path):
    proc = run("build-fmus", "--out", str(tmp_path), "--validate", "--json")
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert set(out) == {"plant", "controller", "trajectory", "pd_controller", "sensor"}
    assert all(not r["problems"] for r in out.values())
    assert all((tmp_path / f"{n}.fmu").exists() for n in out)


def test_gains_command_reports_the_spectral_radii_along_the_path():
    out = json.loads(run("gains", str(THESIS / "hc-s.toml"), "--json", "--samples", "21").stdout)
    assert out["design_max_abs_pole"] < 0.9 and out["max_spectral_radius"] <= 0.9
    assert out["loop_delay_steps"] == 0 and 0.9 < out["max_spectral_radius_one_sample_more"] < 0.97
    jacobi = json.loads(
        run(
            "gains", str(THESIS / "hc-s.toml"), "--timing", "jacobi", "--delay-steps", "2", "--samples", "21", "--json"
        ).stdout
    )
    assert jacobi["loop_delay_steps"] == 3 and jacobi["unit_parameters"]["delay_steps"] == 2
    assert jacobi["max_spectral_radius"] < 0.97 and jacobi["max_spectral_radius_one_sample_more"] < 0.97
    assert jacobi["gains"]["wp_per_s2"][0] < out["gains"]["wp_per_s2"][0]  # slowed for its longer delay
    # Given weights are used as given: today's fast weights lose their stability to one sample more.
    fast = json.loads(run("gains", str(THESIS / "hc-s.toml"), "--y-max", "3e-5", "--samples", "21", "--json").stdout)
    assert fast["time_scale"] is None and fast["max_spectral_radius_one_sample_more"] > 1.2
    pd = json.loads(run("gains", str(THESIS / "hc-s.toml"), "--controller", "pd", "--json", "--samples", "21").stdout)
    assert pd["max_spectral_radius"] <= 0.95 and pd["max_spectral_radius_one_sample_more"] <= 0.98
    assert min(pd["gains"]["kp_Nm_per_rad"]) > 1000.0
    assert run("gains", str(THESIS / "hc-s.toml"), "--delay-steps", "9").returncode == 2


def assert_period_close(simulated: float, planned: float, zero_start: bool) -> None:
    """A zero start follows the planned time law; a start from rest at the boundary velocity v costs
    about v / (2 a), a = 100 m/s^2 (the feedback's tool acceleration along the path is limited to it):
    at most 8 ms on these paths (1.6 m/s), 12 ms allowed with the settling."""
    if zero_start:
        assert simulated == pytest.approx(planned, rel=1e-3)
    else:
        assert planned - 1e-3 <= simulated <= planned + 0.012


#: The five thesis parts (every part but the robustness study, whose own tests run it).
PARTS = "table5.1,table5.2,chapter6,chapter7,optimal"


@pytest.fixture(scope="module")
def reproduction(fmu_dir, tmp_path_factory):
    """``irb140 reproduce --only PARTS --json --out DIR --docs DIR/docs`` through the FMUs, run once
    for the tests of its parts: its folder and its JSON output."""
    folder = tmp_path_factory.mktemp("reproduction")
    proc = run(
        "reproduce",
        "--only",
        PARTS,
        "--json",
        "--out",
        str(folder),
        "--docs",
        str(folder / "docs"),
        "--fmu-dir",
        str(fmu_dir),
    )
    assert proc.returncode == 0, proc.stderr
    return folder, json.loads(proc.stdout)


#: The tests of the one reproduction run on one xdist worker (``--dist loadgroup``): it runs once.
ON_THE_REPRODUCTION = pytest.mark.xdist_group("reproduction")


@ON_THE_REPRODUCTION
def test_reproduce_table_5_1_json_matches_the_thesis(reproduction, thesis):
    folder, out = reproduction
    for path, row in thesis.TABLE_5_1.items():
        for case, value in row.items():
            assert out["table5.1"][path][case] == pytest.approx(value, rel=1e-6), (path, case)
    assert (folder / "table5.1.csv").read_text().count("\n") == 13
    assert (folder / "plan-hc-f.png").exists()


@ON_THE_REPRODUCTION
def test_reproduce_table_5_2_through_the_fmus(reproduction, thesis):
    table = reproduction[1]["table5.2"]
    for path, row in thesis.TABLE_5_2.items():
        for case, value in row.items():
            got = table[path][case]
            # The thesis's hc splines ask joint 3 for more than its speed limit (erratum 1): those
            # runs end limits_exceeded, as planned; the others complete.
            expected = "limits_exceeded" if path == "hc" else "completed"
            assert got["as_planned"] and got["status"] == expected, (path, case)
            # Zero starts follow the planned time law; a start from rest at the boundary
            # velocity costs a few milliseconds (the feedback's tool acceleration along the path
            # is limited to 100 m/s^2).
            assert_period_close(got["period_s"], got["planned_period_s"], zero_start=case in ("s", "v"))
            assert got["period_s"] == pytest.approx(value, rel=0.15), (path, case)
        # Zero start and zero end: the goal of 1e-3 rad (the thesis reports 2e-4 on hc-s).
        assert table[path]["s"]["max_joint_error_rad"] <= 1e-3


@ON_THE_REPRODUCTION
def test_reproduce_everything_writes_the_report(reproduction):
    tmp_path, out = reproduction
    assert set(out) == set(PARTS.split(","))
    assert_docs_current(tmp_path / "docs", PARTS.split(","))
    ch6 = out["chapter6"]
    assert set(ch6) == {f"{p}/{k}" for p in ("hc+sl", "vc+sl", "hc+vc") for k in ("zero", "boundary")}
    for key, r in ch6.items():
        assert {"period_s", "planned_period_s", "max_joint_error_rad", "tracking_failed"} <= set(r)
        assert r["period_s"] == pytest.approx(r["planned_period_s"], rel=0.03), key
    # The thesis's findings: 90-degree corners at boundary velocity are where tracking breaks
    # down (joint 1 worst): with unlimited torque our loop forces the turn, with actuators limited
    # to 300/600/150 N m it loses the path; the smooth hc -> vc connection keeps its velocity.
    for corner in ("hc+sl", "vc+sl"):
        boundary, zero = ch6[f"{corner}/boundary"], ch6[f"{corner}/zero"]
        assert boundary["max_joint_error_rad"] > 10 * zero["max_joint_error_rad"]
        # forcing the turn takes several times joint 1's 300 N m
        assert max(boundary["peak_torque_Nm"]) == boundary["peak_torque_Nm"][0] > 3 * 300.0
        assert boundary["actuator_limited"]["status"] == "tracking_failed"
        # (the hc spline asks joint 3 for more than its speed limit: limits_exceeded, as planned)
        assert zero["actuator_limited"]["as_planned"] and zero["as_planned"]
    assert ch6["hc+vc/boundary"]["actuator_limited"]["as_planned"]
    assert ch6["hc+vc/boundary"]["max_joint_error_rad"] < 1e-3
    assert not any(ch6[f"{p}/zero"]["tracking_failed"] for p in ("hc+sl", "vc+sl", "hc+vc"))
    ch7 = out["chapter7"]
    for r_t in ("0.03", "0.035", "0.04", "0.08"):
        r = ch7[f"r_t={r_t}"]
        assert {"period_s", "max_task_deviation_m", "max_joint_error_rad"} <= set(r)
        assert not r["tracking_failed"]
    deviations = [ch7[f"r_t={r}"]["max_task_deviation_m"] for r in ("0.03", "0.035", "0.04", "0.08")]
    assert deviations == sorted(deviations)
    # The transition beats stopping at the corner (hc+sl/zero).
    assert ch7["r_t=0.04"]["period_s"] < ch6["hc+sl/zero"]["period_s"]
    opt = dict(out["optimal"])
    smooth = opt.pop("smooth")
    assert len(opt) == 12
    for name, pair in smooth.items():  # jerk-limited beside bang-bang, both through the FMUs
        bang, soft = pair["bang-bang"], pair["jerk-limited"]
        assert soft["status"] == "completed", name
        assert bang["planned_period_s"] <= soft["planned_period_s"] <= 1.15 * bang["planned_period_s"], name
        # Away from the joints' velocity reversals (Coulomb steps) the profile sets the torque rate.
        if name != "hc-r":  # hc-r's start from rest onto a moving reference sets it for both
            # (3.9x on vc-s with the jerk planner that rides its limit closer, issue 29, 4.4x before;
            # 7.9x on hc-s, 18x on sl-s with the delay-tolerant gains; the faster gains before them
            # amplified the bang-bang jumps more)
            assert soft["peak_torque_rate_off_reversals_Nm_s"] * 3.5 <= bang["peak_torque_rate_off_reversals_Nm_s"], (
                name
            )
    assert (tmp_path / "smooth" / "hc-s" / "plan.png").stat().st_size > 10_000
    for name, r in opt.items():
        assert r["worst_ratio_100x"] <= 1.0 + 1e-6, name  # every limit holds between the gridpoints too
        # Velocity limits alone give the bound curve with its kinks, which the arm overshoots (hc-f).
        assert r["completed"] or (r["velocity_only_overshoot"] and name == "hc-f"), name
        assert_period_close(r["period_s"], r["optimal_period_s"], zero_start=name[-1] in "sv")
        if name.endswith("-f"):  # velocity limits only: a feasible spline cannot be faster
            assert (r["optimal_period_s"] <= r["spline_period_s"]) or r["spline_max_bound_ratio"] > 1.0, name
    assert opt["hc-f"]["spline_max_bound_ratio"] > 1.08  # the thesis's hc spline breaks joint 3's limit
    assert (tmp_path / "optimal" / "hc-s" / "plan.png").stat().st_size > 10_000
    check_report(tmp_path, out)


def check_report(folder, out) -> None:
    """report.md holds every section's table, notes and figures, and every figure it names exists."""
    import re

    report = (folder / "report.md").read_text()
    for title in ("## Table 5.1", "## Table 5.2", "## Chapter 6", "## Chapter 7", "## Time-optimal profiles"):
        assert title in report
    # It opens with what wrote it and a verdict: one line per part, how close it came.
    from irb140 import __version__

    head = report.split("\n## ", 1)[0]
    assert f"irb140-topp {__version__}, commit " in head and " UTC)" in head
    assert "**Verdict.** Every part reproduced." in head
    assert "- **Table 5.1: planned periods**: Our planned periods agree with the thesis's to" in head
    # Table 5.1 keeps the max h/sd_max column: the 8.5 % finding, in bold where a bound is exceeded.
    assert "max h/ṡ_max on the true path" in report and "| hc-f | 0.9178941914 | 0.9178941914 |" in report
    assert "**1.0854** (joint 3, s = -2.1154)" in report
    # One unit per column and mm for every length: no table header in metres.
    rows = [line for line in report.splitlines() if line.startswith("|")]
    assert any("(mm)" in line for line in rows) and not any("(m)" in line for line in rows)
    figures = re.findall(r"!\[[^\]]*\]\(([^)]+)\)", report)
    assert len(figures) >= 12 + 12 + 6 + 2 + 12
    for figure in figures:
        assert (folder / figure).stat().st_size > 10_000, figure
    # and the run drew no figure the report does not show (each takes a quarter of a second)
    drawn = {str(p.relative_to(folder)) for p in folder.rglob("*.png")}
    assert drawn == set(figures)
    for part in ("table5.1", "table5.2", "chapter6", "chapter7", "optimal"):
        assert f"`{part}.csv`" in report and (folder / f"{part}.csv").exists()
    # Each difference is explained in a sentence carrying our measured numbers.
    assert f"{out['chapter7']['r_t=0.04']['period_s']:.4f} s" in report
    assert "erroneous inverse kinematics" in report and "below its own plans" in report
    # The CSV holds what the JSON says, row by row.
    import csv

    rows = {r["case"]: r for r in csv.DictReader(open(folder / "chapter6.csv"))}
    assert set(rows) == set(out["chapter6"])
    for key, r in out["chapter6"].items():
        assert float(rows[key]["period_s"]) == r["period_s"]
        assert rows[key]["actuator_limited.status"] == r["actuator_limited"]["status"]
        assert float(rows[key]["peak_torque_Nm_1"]) == r["peak_torque_Nm"][0]
    rows = {r["case"]: r for r in csv.DictReader(open(folder / "chapter7.csv"))}
    assert float(rows["r_t=0.04"]["max_task_deviation_m"]) == out["chapter7"]["r_t=0.04"]["max_task_deviation_m"]


def test_reproduce_prints_plain_tables_not_markdown(fmu_dir):
    proc = run("reproduce", "--only", "table5.1")
    assert proc.returncode == 0, proc.stderr
    assert "|" not in proc.stdout and "**" not in proc.stdout
    assert "hc-f  0.9178941914  0.9178941914" in proc.stdout and "1.0854 (joint 3" in proc.stdout


def test_simulate_animate_writes_the_gif_and_names_it_in_the_summary(fmu_dir, tmp_path):
    proc = run(
        "simulate",
        str(THESIS / "sl-s.toml"),
        "--out",
        str(tmp_path),
        "--fmu-dir",
        str(fmu_dir),
        "--engine",
        "direct",
        "--no-plots",
        "--animate",
        "--json",
    )
    assert proc.returncode == 0, proc.stderr
    out = json.loads(proc.stdout)
    assert out["animation"] == str(tmp_path / "motion.gif")
    from PIL import Image

    with Image.open(tmp_path / "motion.gif") as gif:  # one frame per 40 ms of the run, both ends
        assert gif.n_frames == round(out["sim_time_s"] * 25) + 1
    assert not (tmp_path / "joints.png").exists()  # --no-plots still skips the PNGs

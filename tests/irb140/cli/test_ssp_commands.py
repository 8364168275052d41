"""``irb140 export-ssp`` and ``irb140 simulate FILE.ssp``: a package runs as the scenario it came from."""

from __future__ import annotations

import json
import re
import zipfile

import pytest

from tests.helpers import THESIS, assert_one_line_error, export_package, run


@pytest.mark.parametrize("scenario, mode", [("hc-s", "jacobi"), ("sl-s", "gauss-seidel")])
def test_a_package_runs_bit_identically_to_its_scenario(fmu_dir, tmp_path, scenario, mode):
    proc = export_package(THESIS / f"{scenario}.toml", tmp_path, mode, fmu_dir)
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    package = tmp_path / f"{scenario}.ssp"
    assert info["ssp"] == str(package) and info["mode"] == mode and info["step_s"] == 0.004
    # Fig. 5.1's 24 connections and the 9 of the feed-forward reference.
    assert info["units"] == ["trajectory", "controller", "plant"] and info["connections"] == 33
    from_package = run("simulate", str(package), "--out", str(tmp_path / "ssp"), "--no-plots", "--json")
    from_scenario = run(
        "simulate",
        str(THESIS / f"{scenario}.toml"),
        "--out",
        str(tmp_path / "toml"),
        "--mode",
        mode,
        "--fmu-dir",
        str(fmu_dir),
        "--no-plots",
        "--json",
    )
    # hc-s: the thesis's spline exceeds joint 3's speed limit on the true circle (limits_exceeded, 1).
    expected = 1 if scenario == "hc-s" else 0
    assert from_package.returncode == from_scenario.returncode == expected, from_package.stderr + from_scenario.stderr
    for name in ("results.csv", "recording.csv"):
        assert (tmp_path / "ssp" / name).read_bytes() == (tmp_path / "toml" / name).read_bytes()
    a, b = json.loads(from_package.stdout), json.loads(from_scenario.stdout)
    for key in ("wall_time_s", "real_time_factor"):
        a.pop(key), b.pop(key)
    assert a == b  # the same summary: scenario name, mode, controller, gains, parameters
    assert a["scenario"] == scenario and a["mode"] == mode and a["as_planned"]


def test_a_scenario_named_with_a_slash_is_packaged_under_a_file_name(fmu_dir, tmp_path):
    # The shipped optimal/, smooth/ and tool/ scenarios are named "smooth/hc-s" and so on.
    from irb140.packages import package_stem

    assert package_stem("smooth/hc-s") == "smooth-hc-s" and package_stem("../x y") == "-x-y"
    proc = run(
        "export-ssp",
        str(THESIS.parent / "smooth" / "sl-s.toml"),
        "--out",
        str(tmp_path),
        "--fmu-dir",
        str(fmu_dir),
        "--json",
    )
    assert proc.returncode == 0, proc.stderr
    info = json.loads(proc.stdout)
    assert info["ssp"] == str(tmp_path / "smooth-sl-s.ssp") and info["scenario"] == "smooth/sl-s"
    sim = run("simulate", info["ssp"], "--out", str(tmp_path / "run"), "--no-plots", "--json")
    assert sim.returncode == 0, sim.stderr
    assert json.loads(sim.stdout)["completed"]


def test_the_package_carries_the_gains_of_its_timing(fmu_dir, tmp_path):
    for mode in ("jacobi", "gauss-seidel"):
        proc = run(
            "export-ssp",
            str(THESIS / "vc-s.toml"),
            "--out",
            str(tmp_path / mode),
            "--mode",
            mode,
            "--fmu-dir",
            str(fmu_dir),
        )
        assert proc.returncode == 0, proc.stderr
        assert f"gains for {mode} timing" in proc.stdout
        with zipfile.ZipFile(tmp_path / mode / "vc-s.ssp") as zf:
            ssd = zf.read("SystemStructure.ssd").decode()
            assert "resources/scenario.toml" in zipfile.ZipFile(zf.open("resources/trajectory.fmu")).namelist()
        # Integers only (OMSimulator drops String parameters): the timing, on every unit with inputs.
        timing = re.findall(r'<ssv:Parameter name="timing">\s*<ssv:(\w+) value="(\w+)"', ssd)
        assert timing == [("Integer", str(int(mode == "jacobi")))] * 2  # the trajectory and the controller
        assert "ssv:String" not in ssd
        assert '<ssd:System name="vc_s"' in ssd and 'description="oms-ma" stepSize="0.004"' in ssd


def test_export_uses_the_loop_options(fmu_dir, tmp_path):
    proc = run(
        "export-ssp",
        str(THESIS / "sl-s.toml"),
        "--out",
        str(tmp_path),
        "--controller",
        "pd",
        "--set",
        "sensor.noise_q=1e-4",
        "--fmu-dir",
        str(fmu_dir),
        "--json",
    )
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["units"] == ["trajectory", "controller", "plant", "sensor"]
    sim = run("simulate", str(tmp_path / "sl-s.ssp"), "--out", str(tmp_path / "run"), "--no-plots", "--json")
    out = json.loads(sim.stdout)
    assert out["controller"] == "pd" and out["units"] == ["trajectory", "controller", "plant", "sensor"]
    assert out["parameters"]["sensor"] == {"noise_q": 1e-4, "timing": 1} and set(out["gains"]) == {"kp", "kd"}


@pytest.mark.parametrize("option", [["--mode", "jacobi"], ["--set", "plant.payload=6"], ["--stop-time", "1"]])
def test_loop_options_are_refused_with_a_package(fmu_dir, tmp_path, option):
    assert (
        run("export-ssp", str(THESIS / "sl-s.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir)).returncode == 0
    )
    proc = run("simulate", str(tmp_path / "sl-s.ssp"), "--out", str(tmp_path / "run"), *option)
    assert_one_line_error(proc, f"{option[0]}: an .ssp package fixes the system")


def test_bad_packages_and_scenarios_give_one_line_errors(fmu_dir, tmp_path):
    (tmp_path / "junk.ssp").write_text("junk")
    assert_one_line_error(
        run("simulate", str(tmp_path / "junk.ssp"), "--out", str(tmp_path / "a")), "junk.ssp", "not a zip archive"
    )
    assert_one_line_error(run("simulate", str(tmp_path / "none.ssp"), "--out", str(tmp_path / "b")), "file not found")
    (tmp_path / "bad.toml").write_text("[[segments]]\npath = 'spiral'\n")
    assert_one_line_error(
        run("export-ssp", str(tmp_path / "bad.toml"), "--out", str(tmp_path / "c"), "--fmu-dir", str(fmu_dir)),
        "segments[0].profile",
    )
    assert not (tmp_path / "c" / "bad.ssp").exists()


@pytest.mark.parametrize(
    "override, needle",
    [
        ("controller.wp1=-1", "feedback gains wp must be non-negative"),
        ("plant.q0_2=5", "initial q2 = 5.0 rad lies outside the joint limits"),
        ("controller.timing=3", "timing = 3: must be 0"),
    ],
)
def test_export_checks_every_value_it_writes_as_simulate_does(fmu_dir, tmp_path, override, needle):
    proc = run(
        "export-ssp",
        str(THESIS / "sl-s.toml"),
        "--out",
        str(tmp_path),
        "--set",
        override,
        "--fmu-dir",
        str(fmu_dir),
        "--json",
    )
    assert_one_line_error(proc, needle)
    assert json.loads(proc.stdout) == {"status": "error", "message": proc.stderr.split("error: ", 1)[1].strip()}
    assert not list(tmp_path.glob("*.ssp"))


def test_a_loop_option_given_at_its_default_value_is_still_refused_with_a_package(fmu_dir, tmp_path):
    assert (
        run("export-ssp", str(THESIS / "sl-s.toml"), "--out", str(tmp_path), "--fmu-dir", str(fmu_dir)).returncode == 0
    )
    for option in (["--mode", "gauss-seidel"], ["--controller", "orbital"], ["--gain-scale", "1"]):
        proc = run("simulate", str(tmp_path / "sl-s.ssp"), "--out", str(tmp_path / "run"), *option)
        assert_one_line_error(proc, f"{option[0]}: an .ssp package fixes the system")


def _damaged(package, out, drop: str | None = None, replace: tuple[str, bytes] | None = None):
    """A copy of ``package`` without the member ``drop`` or with one member's bytes replaced."""
    with zipfile.ZipFile(package) as src, zipfile.ZipFile(out, "w") as dst:
        for name in src.namelist():
            if name == drop:
                continue
            dst.writestr(name, replace[1] if replace and replace[0] == name else src.read(name))
    return out


def test_a_damaged_package_is_named_by_its_own_path_not_a_temporary_one(fmu_dir, tmp_path):
    """The FMUs of a package are extracted to a temporary folder to run: an error names the file
    as the user knows it, ``PACKAGE:resources/unit.fmu``."""
    assert export_package(THESIS / "sl-s.toml", tmp_path, "jacobi", fmu_dir).returncode == 0
    package = tmp_path / "sl-s.ssp"
    cases = [
        (_damaged(package, tmp_path / "a.ssp", drop="resources/plant.fmu"), "resources/plant.fmu' not found"),
        (
            _damaged(package, tmp_path / "b.ssp", replace=("resources/controller.fmu", b"junk")),
            "resources/controller.fmu' as an FMU",
        ),
    ]
    for damaged, needle in cases:
        proc = run("simulate", str(damaged), "--out", str(tmp_path / "out"), "--no-plots")
        assert_one_line_error(proc, f"'{damaged}:", needle)
        assert "irb140-ssp-" not in proc.stderr
    assert not (tmp_path / "out").exists()

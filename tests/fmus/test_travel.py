"""A Python unit that travels: built in one environment, run from another after the first is gone.

The unit finds its interpreter itself (IRB140_PYTHON, the build's if it still exists, the python3
on the PATH), and where none will do it says so in one fmi2Error line; the FMU cache is keyed on
the environment as well as the sources.
"""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess
import sys
import sysconfig

import pytest

from .c_host.system_file import host_system

REPO = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def moved(tmp_path_factory) -> pathlib.Path:
    """The plant unit built in a virtual environment made for the purpose (its packages the
    project's, through a site directory), which is then deleted."""
    work = tmp_path_factory.mktemp("travel")
    env = work / "first-environment"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(env)], check=True)
    python = env / "bin" / "python"
    purelib = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.strip()
    ours = sysconfig.get_paths()["purelib"]
    pathlib.Path(purelib, "project.pth").write_text(f"import site; site.addsitedir({ours!r})\n")
    out = work / "fmus"
    built = subprocess.run(
        [str(python), "-c", f"from irb140_fmus.build import build_all; build_all({str(out)!r}, names=('plant',))"],
        capture_output=True,
        text=True,
        cwd=work,
    )
    assert built.returncode == 0, built.stderr[-2000:]
    shutil.rmtree(env)
    assert not env.exists()
    return out / "plant.fmu"


def run_host(c_host, fmu: pathlib.Path, work: pathlib.Path, env: dict) -> subprocess.CompletedProcess:
    system = {
        "step": 0.004,
        "stop_time": 0.04,
        "connections": [],
        "units": [{"name": "plant", "fmu": str(fmu), "parameters": {"q0_2": 0.5, "tau2": 250.0}}],
    }
    work.mkdir()
    file = host_system(system, work, ["plant"], [("plant", "q2")], None)
    return subprocess.run([str(c_host), str(file)], capture_output=True, text=True, env=env, timeout=300)


def test_a_python_unit_runs_from_another_environment_once_its_own_is_deleted(c_host, moved, tmp_path):
    bin_dir = str(pathlib.Path(sys.executable).parent)  # this environment's python3 first on the PATH
    done = run_host(c_host, moved, tmp_path / "path", {"PATH": f"{bin_dir}:/usr/bin:/bin", "HOME": str(tmp_path)})
    assert done.returncode == 0 and " 0 failed calls" in done.stderr, done.stderr[-2000:]
    assert len(done.stdout.splitlines()) == 10
    # IRB140_PYTHON comes first, whatever the PATH holds
    empty = tmp_path / "empty"
    empty.mkdir()
    named = run_host(c_host, moved, tmp_path / "named", {"PATH": str(empty), "IRB140_PYTHON": sys.executable})
    assert named.returncode == 0 and " 0 failed calls" in named.stderr, named.stderr[-2000:]
    assert named.stdout == done.stdout


def test_without_a_suitable_python_the_unit_says_what_is_missing_in_one_error_line(c_host, moved, tmp_path):
    empty = tmp_path / "empty"
    empty.mkdir()
    done = run_host(c_host, moved, tmp_path / "none", {"PATH": str(empty)})
    assert done.returncode == 3  # the host: fmi2Instantiate returned NULL
    lines = [line for line in done.stderr.splitlines() if "fmi2Instantiate:" in line]
    assert len(lines) == 1 and "(status 3)" in lines[0], done.stderr
    assert "no Python 3." in lines[0] and "IRB140_PYTHON" in lines[0]
    assert "the build's interpreter" in lines[0] and "is gone" in lines[0]
    assert "python3 on the PATH (python3) does not run" in lines[0]


def test_a_python_without_the_packages_is_named_with_what_it_lacks(c_host, moved, tmp_path):
    bare = tmp_path / "bare-environment"
    subprocess.run([sys.executable, "-m", "venv", "--without-pip", str(bare)], check=True)
    done = run_host(
        c_host, moved, tmp_path / "bare", {"PATH": "/nonexistent", "IRB140_PYTHON": str(bare / "bin" / "python")}
    )
    assert done.returncode == 3
    line = next(line for line in done.stderr.splitlines() if "fmi2Instantiate:" in line)
    assert "lacks numpy scipy pythonfmu" in line, line


def test_the_fmu_cache_is_keyed_on_the_environment():
    from irb140.cosim import default_fmu_dir
    from irb140_fmus.build import build_digest, environment, environment_key

    env = environment()
    assert env["python"] == sys.executable and env["numpy"]
    assert environment_key() in str(default_fmu_dir()) or os.environ.get("IRB140_FMU_DIR")
    # another interpreter (the same sources) gives another digest
    other = subprocess.run(
        [
            sys.executable,
            "-I",
            "-c",
            "import sys; sys.executable = '/elsewhere/python'; "
            f"sys.path[:0] = {sys.path!r}; from irb140_fmus.build import build_digest; "
            "print(build_digest())",
        ],
        capture_output=True,
        text=True,
    )
    assert other.returncode == 0, other.stderr
    assert other.stdout.strip() != build_digest()

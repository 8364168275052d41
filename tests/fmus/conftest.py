"""Fixtures of the FMU tests: the C host, compiled once per session with the system compiler."""

from __future__ import annotations

import os
import pathlib
import shutil
import subprocess

import pytest

HOST_SOURCE = pathlib.Path(__file__).resolve().parent / "c_host" / "fmi2_host.c"


@pytest.fixture(scope="session")
def c_host(tmp_path_factory) -> pathlib.Path:
    """``tests/fmus/c_host/fmi2_host.c`` compiled for this machine (it has a compiler: no skip)."""
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    assert cc, "the C host tests need a C compiler (cc or gcc)"
    exe = tmp_path_factory.mktemp("c_host") / "fmi2_host"
    done = subprocess.run([cc, "-O1", "-o", str(exe), str(HOST_SOURCE), "-ldl"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return exe

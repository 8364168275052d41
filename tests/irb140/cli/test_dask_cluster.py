"""A study on a real ``dask.distributed`` cluster: a scheduler and two workers started here as
separate processes on the loopback interface (as on two machines, README "Studies on a cluster"),
stopped by the test. The workers start with an empty FMU cache: they build the FMUs themselves,
once, one of them waiting for the other."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import pytest

from tests.helpers import THESIS, rows_of, run

CH7 = THESIS / "chapter7" / "hc-sl-rt0.04.toml"
PARAM = "segments[0].transition.radius=0.03,0.04,0.06,0.08"


@pytest.fixture
def cluster(tmp_path):
    """``tcp://127.0.0.1:PORT`` of a scheduler with two single-threaded workers (separate processes)."""
    from distributed import Client

    file = tmp_path / "scheduler.json"
    env = os.environ | {"IRB140_FMU_DIR": str(tmp_path / "worker-fmus")}  # an empty cache: the workers build
    logs = open(tmp_path / "cluster.log", "w")
    procs = [
        subprocess.Popen(
            [
                sys.executable,
                "-m",
                "dask",
                "scheduler",
                "--host",
                "127.0.0.1",
                "--port",
                "0",
                "--no-dashboard",
                "--scheduler-file",
                str(file),
            ],
            stdout=logs,
            stderr=logs,
            env=env,
        )
    ]
    try:
        deadline = time.monotonic() + 60
        while not file.exists() and time.monotonic() < deadline:
            time.sleep(0.1)
        address = json.loads(file.read_text())["address"]
        for _ in range(2):
            procs.append(
                subprocess.Popen(
                    [
                        sys.executable,
                        "-m",
                        "dask",
                        "worker",
                        address,
                        "--nworkers",
                        "1",
                        "--nthreads",
                        "1",
                        "--no-dashboard",
                    ],
                    stdout=logs,
                    stderr=logs,
                    env=env,
                )
            )
        with Client(address, timeout="30s") as client:
            client.wait_for_workers(2, timeout=60)
            blas = client.run(lambda: os.environ.get("OPENBLAS_NUM_THREADS"))
        yield address, blas
    finally:
        # The scheduler closes its workers and itself (some 2.5 s); a SIGTERM on top of that close
        # makes a nanny wait 8 s for its worker before killing it: only what is left is stopped.
        left = procs
        if file.exists():
            try:
                with Client(json.loads(file.read_text())["address"], timeout="5s") as client:
                    client.shutdown()
                deadline = time.monotonic() + 15
                while any(p.poll() is None for p in procs) and time.monotonic() < deadline:
                    time.sleep(0.1)
                left = [p for p in procs if p.poll() is None]
            except Exception:  # noqa: BLE001 - stopped below in any case
                pass
        for p in reversed(left):
            p.terminate()
        for p in left:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                p.kill()
        logs.close()


def test_a_sweep_on_a_remote_cluster_equals_the_local_run(cluster, fmu_dir, tmp_path):
    address, blas = cluster
    assert address.startswith("tcp://127.0.0.1:")
    assert set(blas.values()) == {"1"}  # BLAS pinned to one thread in each worker
    remote = run(
        "sweep",
        str(CH7),
        "--param",
        PARAM,
        "--scheduler",
        address,
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(tmp_path / "remote"),
        "--json",
    )
    assert remote.returncode == 0, remote.stderr
    out = json.loads(remote.stdout)
    assert out["workers"] == 2 and out["counts"] == {"limits_exceeded": 4}  # hc-v: as planned (erratum 1)
    local = run(
        "sweep",
        str(CH7),
        "--param",
        PARAM,
        "--workers",
        "1",
        "--fmu-dir",
        str(fmu_dir),
        "--out",
        str(tmp_path / "local"),
    )
    assert local.returncode == 0, local.stderr
    assert rows_of(tmp_path / "remote" / "sweep.csv") == rows_of(tmp_path / "local" / "sweep.csv")
    # The workers built their FMUs in their own cache (not the client's).
    assert sorted(p.name for p in (tmp_path / "worker-fmus").glob("*.fmu")) == [
        "controller.fmu",
        "pd_controller.fmu",
        "plant.fmu",
        "sensor.fmu",
        "trajectory.fmu",
    ]


def test_an_unreachable_scheduler_is_a_one_line_error(fmu_dir, tmp_path):
    import dask

    with dask.config.set({"irb140.connect-timeout": "1s"}):  # the documented knob, 5 s by default
        proc = run(
            "sweep",
            str(CH7),
            "--param",
            PARAM,
            "--scheduler",
            "tcp://127.0.0.1:9",
            "--fmu-dir",
            str(fmu_dir),
            "--out",
            str(tmp_path),
        )
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "--scheduler tcp://127.0.0.1:9: cannot connect" in lines[0]

"""The units' extracted folders: made once per process, removed by the process that made them."""

from __future__ import annotations

import multiprocessing
import pathlib
import shutil
from multiprocessing import forkserver

import pytest

from irb140_orchestrator.units import extracted


def _extract_and_report(fmu: str, queue) -> None:
    queue.put(str(extracted(pathlib.Path(fmu), "sensor")))


@pytest.mark.parametrize("method", ["fork", "forkserver", "spawn"])
def test_a_multiprocessing_child_removes_what_it_extracted_and_not_its_parents(fmu_dir, tmp_path, method):
    """A study's Dask workers are multiprocessing children: they end with ``os._exit``, past
    ``atexit``, and left every unit they had extracted in the temporary folder."""
    mine = extracted(fmu_dir / "plant.fmu", "plant")  # a forked child inherits the table of it
    fresh = shutil.copy(fmu_dir / "sensor.fmu", tmp_path / "sensor.fmu")  # not extracted by this process
    ctx = multiprocessing.get_context(method)
    server = forkserver._forkserver
    had_server = server._forkserver_pid is not None
    queue = ctx.Queue()
    child = ctx.Process(target=_extract_and_report, args=(str(fresh), queue))
    try:
        child.start()
        theirs = pathlib.Path(queue.get(timeout=120))
        child.join(timeout=120)
    finally:
        if method == "forkserver" and not had_server:
            # The forkserver is one per process: a study later in this process starts its own, with
            # the modules its workers preload (tests/irb140/study/test_runner.py checks them).
            server._stop()
    assert child.exitcode == 0
    assert theirs != mine and not theirs.exists()
    assert (mine / "modelDescription.xml").is_file()

"""The units' extracted folders: made once per process, removed by the process that made them."""

from __future__ import annotations

import multiprocessing
import pathlib
import shutil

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
    queue = ctx.Queue()
    child = ctx.Process(target=_extract_and_report, args=(str(fresh), queue))
    child.start()
    theirs = pathlib.Path(queue.get(timeout=120))
    child.join(timeout=120)
    assert child.exitcode == 0
    assert theirs != mine and not theirs.exists()
    assert (mine / "modelDescription.xml").is_file()

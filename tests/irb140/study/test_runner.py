"""The Dask runner on a real local cluster: results as they arrive, a raising case is a failed
result, a case that kills its worker is reported missing (for --resume), the others finish."""

from __future__ import annotations

import contextlib
import os
import subprocess
import sys

import dask
import distributed  # noqa: F401 - its config defaults load now, not inside a test's dask.config.set (which would drop them on exit)
import pytest

from irb140.errors import StudyError
from irb140.study.runner import run_cases


def square_or_die(x: int) -> dict:
    if x == 4:
        os._exit(1)  # the worker process dies: as a machine lost mid-study
    if x == 2:
        raise ValueError("a case that raises")
    return {"value": x * x, "pid": os.getpid()}


def test_results_arrive_and_a_case_that_raises_is_a_failed_result():
    got: dict[int, dict] = {}
    progress = []
    outcome = run_cases(
        square_or_die,
        [(i, i) for i in range(4)],
        got.__setitem__,
        workers=2,
        progress=lambda done, total: progress.append((done, total)),
    )
    assert outcome.workers == 2 and not outcome.interrupted and outcome.missing == [] and outcome.finished == 4
    assert [got[i]["value"] for i in (0, 1, 3)] == [0, 1, 9]
    assert got[2]["failed"] and got[2]["status"] == "error" and "ValueError: a case that raises" in got[2]["message"]
    assert progress[0] == (0, 4) and progress[-1] == (4, 4)
    assert os.getpid() not in {r.get("pid") for r in got.values()}  # the cases ran in worker processes


def test_a_case_whose_worker_dies_is_reported_missing():
    got: dict[int, dict] = {}
    # No retries on other workers (Dask's default retries a case whose worker died three times).
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        outcome = run_cases(square_or_die, [(7, 4)], got.__setitem__, workers=1)
    assert got == {} and outcome.missing == [7] and "lost with its worker" in outcome.lost[7]


def test_a_worker_with_another_library_stops_the_study_before_any_case():
    got: dict[int, dict] = {}
    with pytest.raises(
        StudyError, match=r"runs another irb140 \(library digest 0123456789ab, this client's fedcba987654\)"
    ):
        run_cases(
            square_or_die,
            [(0, 0)],
            got.__setitem__,
            workers=1,
            warm_up=lambda: "0123456789abcdef",
            expect="fedcba9876543210",
        )
    assert got == {}


def test_two_studies_at_once_do_not_compete_for_a_port():
    """The local cluster starts no dashboard, and its scheduler's HTTP server takes a free port:
    with the default port 8787 taken (another study, or a Dask dashboard), a study runs without
    Dask's "port already in use" warning."""
    import socket
    import warnings

    with socket.socket() as taken:
        try:
            taken.bind(("127.0.0.1", 8787))
        except OSError:
            pass  # already taken by someone else: the same situation
        else:
            taken.listen()
        got: dict[int, dict] = {}
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            outcome = run_cases(abs, [(0, -3)], got.__setitem__, workers=1)
    assert outcome.finished == 1 and got == {0: 3}
    assert not [w for w in caught if "already in use" in str(w.message)]


def what_a_worker_has(name: str) -> dict:
    import sys

    return {
        "env": os.environ.get(name),
        "control": "control" in sys.modules,
        "threads": os.environ.get("OMP_NUM_THREADS"),
    }


@pytest.mark.skipif(os.name != "posix", reason="workers are spawned where multiprocessing has no forkserver")
def test_workers_come_with_the_library_imported_and_the_clients_environment_now(monkeypatch):
    """The local cluster's workers are forked from a server that imported a case's modules once
    (python-control among them: a spawned worker imports only what unpickling a task needs), and
    each sees the client's environment as it is when its study starts, not when the server did."""
    for mark in ("first", "second"):
        monkeypatch.setenv("IRB140_TEST_MARK", mark)
        got: dict[int, dict] = {}
        run_cases(what_a_worker_has, [(0, "IRB140_TEST_MARK")], got.__setitem__, workers=1)
        assert got[0] == {"env": mark, "control": True, "threads": "1"}


def test_a_study_from_a_script_on_standard_input_is_refused_in_one_line():
    """``python -`` gives ``__main__`` the file name ``<stdin>``, which a local cluster's workers
    would run again: refused before any worker starts."""
    script = (
        "from irb140.errors import StudyError\n"
        "from irb140.study.runner import run_cases\n"
        "try:\n"
        "    run_cases(abs, [(0, -1.0)], lambda i, r: None, workers=1)\n"
        "except StudyError as err:\n"
        "    print(err)\n"
    )
    done = subprocess.run([sys.executable, "-"], input=script, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == (
        "a local study's workers run the main script again, and '<stdin>' is not a file: "
        "run the script from a file or with python -c"
    )
    assert "Traceback" not in done.stderr


class _LogsWhenClosing:
    """A worker plugin whose teardown (the worker's close calls it) logs an ERROR from
    ``distributed.worker``, as a heartbeat racing the scheduler's close does, after leaving a mark."""

    def __init__(self, path: str):
        self.path = path

    def teardown(self, worker) -> None:
        import logging

        with open(self.path + ".closed", "w") as fh:
            fh.write(str(worker.status))
        logging.getLogger("distributed.worker").error("Failed to communicate with scheduler during heartbeat.")


def log_while_closing(path: str) -> dict:
    """On the worker: the ERROR records of ``distributed.worker`` go to ``path``, and the worker
    logs one as it closes (:class:`_LogsWhenClosing`)."""
    import logging

    from distributed import get_worker

    handler = logging.FileHandler(path)
    handler.setLevel(logging.ERROR)
    logging.getLogger("distributed.worker").addHandler(handler)
    get_worker().plugins["irb140-test-logs-when-closing"] = _LogsWhenClosing(path)
    return {"pid": os.getpid()}


def test_what_a_local_worker_logs_while_the_cluster_closes_is_not_shown(tmp_path):
    log = tmp_path / "worker.log"
    got: dict[int, dict] = {}
    outcome = run_cases(log_while_closing, [(0, str(log))], got.__setitem__, workers=1)
    assert outcome.finished == 1 and got[0]["pid"] != os.getpid()
    import psutil  # distributed's dependency

    with contextlib.suppress(psutil.NoSuchProcess):
        psutil.Process(got[0]["pid"]).wait(timeout=30)  # the worker has closed: its log is complete
    assert (tmp_path / "worker.log.closed").exists()  # the worker closed and logged its ERROR ...
    assert log.read_text() == ""  # ... which was dropped: below CRITICAL

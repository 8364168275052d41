"""A study's cases as Dask tasks, on a local cluster or an existing ``dask.distributed`` one.

:func:`run_cases` submits one task per case (``client.map``), hands each result to a callback
as it arrives (the caller appends it to its :class:`~irb140.study.store.ResultStore`), and
stops cleanly on Ctrl-C or when the cluster goes away: whatever finished is kept, and the
outcome says how many cases are missing, for ``--resume``.

Default cluster: ``LocalCluster`` with one single-threaded worker process per core (BLAS
pinned to one thread in each, Dask's default for its workers), forked from a server process that
has imported the library once (where multiprocessing has a ``forkserver``: not on Windows). ``scheduler="tcp://HOST:PORT"``
connects to a running cluster instead (``dask scheduler`` and ``dask worker`` on any machines,
or one of Dask's deployments: SSH, Kubernetes, SLURM, clouds); its workers need the installed
package only.
"""

from __future__ import annotations

import logging
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Sequence

from irb140.errors import StudyError

_log = logging.getLogger(__name__)


@dataclass
class Outcome:
    """How a study's run ended.

    Attributes
    ----------
    finished : int
        Cases whose results arrived in this run.
    missing : list of int
        Case indexes that did not finish (interrupted, or lost with their worker).
    interrupted : bool
        Stopped by Ctrl-C.
    lost : dict of int to str
        Cases lost with their worker (or the cluster), and why.
    workers : int
        Workers of the cluster when the study started.
    wall_time_s : float
        From submitting the first case to the last result (s).
    """

    finished: int = 0
    missing: list[int] = field(default_factory=list)
    interrupted: bool = False
    lost: dict[int, str] = field(default_factory=dict)
    workers: int = 0
    wall_time_s: float = 0.0


def local_workers(requested: int | None) -> int:
    """Workers of the default local cluster: ``requested``, else one per core."""
    if requested is not None and requested < 1:
        raise StudyError(f"--workers {requested}: must be at least 1")
    return requested or os.cpu_count() or 1


#: What the process that forks a local cluster's nannies and workers imports once, before forking
#: (a spawned worker imports it again, some 3 s of a core each): a case's modules and python-control.
WORKER_MODULES = (
    "distributed",
    "irb140.study.cases",
    "irb140.cosim",
    "irb140.control.gains",
    "irb140.sim.analysis",
    "irb140_orchestrator.master",
    "control",
)


def _fork_workers_from_a_server() -> None:
    """Have the local cluster's processes forked by a server that has imported :data:`WORKER_MODULES`
    (multiprocessing's ``forkserver``; where it does not exist, Windows, they are spawned).

    The server starts once per process, called where SIGINT is ignored (which its children keep,
    as spawned workers do), with the environment the nannies would give a spawned worker (one BLAS
    thread, Dask's fixed hash seed); each worker sets the client's environment again as it starts.
    """
    import multiprocessing
    from multiprocessing import forkserver
    from unittest import mock

    import dask
    from distributed.utils import get_mp_context

    if "forkserver" not in multiprocessing.get_all_start_methods():  # pragma: no cover - Windows
        return
    dask.config.set({"distributed.worker.multiprocessing-method": "forkserver"})
    context = get_mp_context()  # distributed's own preload set first, replaced here
    env = {k: str(v) for k, v in dask.config.get("distributed.nanny.pre-spawn-environ").items()}
    if env.get("PYTHONHASHSEED") in (None, "0"):
        env["PYTHONHASHSEED"] = "6640"  # what a nanny sets for the workers it spawns
    with mock.patch.dict(os.environ, env):
        context.set_forkserver_preload(list(WORKER_MODULES))
        forkserver.ensure_running()


def _check_main_script() -> None:
    """Refuse a main script that a local cluster's workers cannot run again: multiprocessing
    starts each one by running the client's ``__main__`` from its file, and a script read from
    standard input (``python -``) has none (Dask's nannies then fail with a traceback).

    Raises
    ------
    StudyError
        When ``__main__`` names a file that does not exist.
    """
    main = sys.modules.get("__main__")
    path = getattr(main, "__file__", None)
    if getattr(main, "__spec__", None) is None and path is not None and not os.path.isfile(path):
        raise StudyError(
            f"a local study's workers run the main script again, and {path!r} is not a file: "
            "run the script from a file or with python -c"
        )


def _quiet_at_close() -> None:
    """Run on a local cluster's workers when its study is over: what they log while the cluster
    closes is noise, not news (a heartbeat in flight when the scheduler closes logs "Failed to
    communicate with scheduler during heartbeat" and its traceback: dask/distributed#7192). The
    study's own failures are in its outcome; a remote cluster's workers are left as they are."""
    logging.getLogger("distributed").setLevel(logging.CRITICAL)


#: How long a client waits for an existing scheduler (Dask config ``irb140.connect-timeout`` overrides).
CONNECT_TIMEOUT = "5s"


def _client(scheduler: str | None, workers: int | None):
    import dask
    from distributed import Client, LocalCluster

    # BLAS and OpenMP threads: one per worker process, so that workers do not fight over cores
    # (Dask's default for the processes its nannies spawn; set again in case a site config differs).
    pinned = {"OMP_NUM_THREADS": 1, "MKL_NUM_THREADS": 1, "OPENBLAS_NUM_THREADS": 1}
    dask.config.set({f"distributed.nanny.pre-spawn-environ.{k}": v for k, v in pinned.items()})
    if scheduler:
        try:
            # Dask config ``irb140.connect-timeout`` (env DASK_IRB140__CONNECT_TIMEOUT), 5 s by default.
            return Client(scheduler, timeout=dask.config.get("irb140.connect-timeout", CONNECT_TIMEOUT)), None
        except (OSError, TimeoutError) as err:
            raise StudyError(f"--scheduler {scheduler}: cannot connect ({err})") from None
    n = local_workers(workers)
    _check_main_script()
    # The worker processes inherit an ignored SIGINT: Ctrl-C at the terminal reaches the whole
    # process group, and it is the client that stops the study (the workers are closed by it).
    main = threading.current_thread() is threading.main_thread()
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        _fork_workers_from_a_server()
        # No dashboard, and the scheduler's HTTP server (which it starts anyway) on a free port of
        # the loopback interface: two studies at once would otherwise both ask for port 8787.
        cluster = LocalCluster(
            n_workers=n,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"},
            silence_logs=logging.ERROR,
            env=dict(os.environ),  # a forked worker's environment is the client's now, as a spawned one's
        )
    finally:
        if main:
            signal.signal(signal.SIGINT, previous)
    return Client(cluster), cluster


def run_cases(
    fn: Callable[[Any], dict],
    cases: Sequence[tuple[int, Any]],
    on_result: Callable[[int, dict], None],
    scheduler: str | None = None,
    workers: int | None = None,
    progress: Callable[[int, int], None] | None = None,
    study_key: str = "case",
    warm_up: Callable[[], Any] | None = None,
    expect: Any = None,
) -> Outcome:
    """Run ``fn(payload)`` for each ``(index, payload)`` of ``cases`` as Dask tasks.

    Parameters
    ----------
    fn : callable
        Importable on the workers (a module-level function of this package); returns a dict.
        A case that raises is reported to ``on_result`` as ``{"failed": True, "message": ...}``.
    cases : sequence of (int, object)
        The cases to run, with their study indexes.
    on_result : callable
        ``on_result(index, result)`` in the client as each result arrives.
    scheduler : str, optional
        Address of a running scheduler; default: a local cluster of ``workers`` processes.
    workers : int, optional
        Local cluster size (default: one per core).
    progress : callable, optional
        ``progress(done, total)`` after each result.
    study_key : str
        Prefix of the task keys.
    warm_up : callable, optional
        Run once on every worker before the cases are submitted (imports, FMU builds), so that
        the first cases do not pay for it; not part of ``Outcome.wall_time_s``.
    expect : object, optional
        What ``warm_up`` must return on every worker (e.g. the digest of the library the client
        runs); a worker that answers otherwise stops the study before any case is submitted.

    Raises
    ------
    StudyError
        A cluster that cannot be reached, or a worker whose ``warm_up`` answer is not ``expect``.

    Returns
    -------
    Outcome
    """
    from distributed import KilledWorker, as_completed

    outcome = Outcome(missing=[i for i, _ in cases])
    if not cases:
        return outcome
    client, cluster = _client(scheduler, workers)
    pending = set(outcome.missing)
    try:
        outcome.workers = len(client.scheduler_info().get("workers", {}))
        if warm_up is not None:
            answers = client.run(warm_up)
            odd = {w: a for w, a in answers.items() if expect is not None and a != expect}
            if odd:
                worker, answer = next(iter(odd.items()))
                raise StudyError(
                    f"worker {worker} runs another irb140 (library digest {str(answer)[:12]}, this "
                    f"client's {str(expect)[:12]}): install the same version on every worker"
                )
        start = time.perf_counter()
        keys = [f"{study_key}-{i}-{os.getpid()}-{int(start * 1e3)}" for i, _ in cases]
        futures = client.map(fn, [p for _, p in cases], key=keys, pure=False)
        index_of = {f.key: i for f, (i, _) in zip(futures, cases)}
        total = len(cases)
        if progress:
            progress(0, total)
        try:
            for future in as_completed(futures):
                index = index_of[future.key]
                try:
                    result = future.result()
                except KilledWorker as err:
                    outcome.lost[index] = f"lost with its worker ({err})"
                    continue
                except (OSError, TimeoutError) as err:  # the cluster went away
                    outcome.lost[index] = f"{type(err).__name__}: {err}"
                    break
                except Exception as err:  # noqa: BLE001 - the case raised: a failed result
                    result = {
                        "failed": True,
                        "completed": False,
                        "status": "error",
                        "message": f"{type(err).__name__}: {err}",
                    }
                on_result(index, result)
                pending.discard(index)
                outcome.finished += 1
                if progress:
                    progress(outcome.finished, total)
        except KeyboardInterrupt:
            outcome.interrupted = True
            if progress:
                sys.stderr.write("\n")  # end the progress bar's line
            for future in futures:
                future.cancel()
        outcome.wall_time_s = time.perf_counter() - start
    finally:
        outcome.missing = sorted(pending)
        if cluster is not None:
            try:
                client.run(_quiet_at_close)
            except Exception as err:  # noqa: BLE001 - a worker already gone has nothing to say
                _log.debug("quieting the local workers: %s", err)
        # Closing after an interrupt may race the workers: a failure is logged, never raised over
        # the study's own outcome (its finished cases are already kept).
        try:
            client.close(timeout=5)
        except Exception as err:  # noqa: BLE001 - distributed raises many kinds here
            _log.debug("closing the Dask client: %s", err)
        if cluster is not None:
            try:
                cluster.close(timeout=5)
            except Exception as err:  # noqa: BLE001
                _log.debug("closing the local cluster: %s", err)
    return outcome

"""One BLAS thread for the library's own work (threadpoolctl).

Every matrix the library factors or multiplies is small: the arm's 3 x 3 joint space, the 6 x 6
and 12 x 12 of a sampled loop in a PD design, a plan's few-column least squares. On such sizes a
BLAS thread pool only costs: its threads wake, find nothing worth splitting and spin before they
sleep again, on the cores the work itself needs. The commands and the library's entry functions
(:func:`irb140.plan`, :func:`irb140.simulate`, ...) therefore run with one BLAS thread, and give
the caller's setting back when they return. A study's Dask workers are pinned by Dask itself.

Measured on this project's 2-core machine (``benchmarks/``'s numbers are not involved): the
robustness study's 424 closed-loop runs in one process took 26.4 s of CPU for 21.1 s of wall
time with OpenBLAS's two threads, 17.3 s for 17.3 s with one; the reproduction of Tables 5.1 and
5.2, Chapters 6 and 7 and the optimal plans 28-35 s of CPU with two, 24-25 s with one.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator


@functools.lru_cache(maxsize=1)
def _controller():
    """threadpoolctl's view of the BLAS libraries numpy and scipy load (each wheel has its own
    OpenBLAS), found once per process: finding them takes about a millisecond, limiting them with
    the view kept some 30 us. Both libraries are imported first: a view holds only those loaded."""
    import numpy  # noqa: F401 - loads numpy's BLAS
    import scipy.linalg  # noqa: F401 - loads scipy's
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Limit the BLAS libraries of numpy and scipy to one thread while the block runs; the previous
    limits are restored after it. Usable as a decorator."""
    with _controller().limit(limits=1, user_api="blas"):
        yield

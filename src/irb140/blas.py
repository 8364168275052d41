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
from collections.abc import Iterator


@contextlib.contextmanager
def one_blas_thread() -> Iterator[None]:
    """Limit the BLAS libraries numpy and scipy load (each wheel has its own OpenBLAS) to one
    thread while the block runs; the previous limits are restored after it. Usable as a decorator.

    Both libraries are imported first: threadpoolctl limits only the libraries already loaded.
    """
    import numpy  # noqa: F401 - loads numpy's BLAS
    import scipy.linalg  # noqa: F401 - loads scipy's
    from threadpoolctl import threadpool_limits

    with threadpool_limits(limits=1, user_api="blas"):
        yield

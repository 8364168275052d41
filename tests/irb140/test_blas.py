"""One BLAS thread while the library works (:mod:`irb140.blas`), the caller's setting after."""

from __future__ import annotations

from threadpoolctl import threadpool_info, threadpool_limits

import irb140
from irb140.blas import one_blas_thread
from tests.helpers import run


def blas_threads() -> list[int]:
    return [lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"]


def test_one_thread_in_the_block_and_the_callers_limits_after():
    with threadpool_limits(limits=2, user_api="blas"):
        assert set(blas_threads()) == {2}
        with one_blas_thread():
            threads = blas_threads()
        assert set(blas_threads()) == {2}
    assert len(threads) >= 2 and set(threads) == {1}  # numpy's OpenBLAS and scipy's, both limited


def test_the_commands_and_the_library_entry_functions_run_on_one_thread(monkeypatch):
    from irb140.planning import plans

    seen = []
    real = plans.plan

    def spy(scenario, *args, **kwargs):
        seen.append(blas_threads())
        return real(scenario, *args, **kwargs)

    monkeypatch.setattr(plans, "plan", spy)
    with threadpool_limits(limits=2, user_api="blas"):
        irb140.plan("thesis/hc-s")
        assert run("plan", "thesis/hc-s").returncode == 0
        assert set(blas_threads()) == {2}
    assert len(seen) == 2 and all(set(threads) == {1} for threads in seen)

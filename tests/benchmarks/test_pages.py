"""The benchmarks' pages in docs/generated (bench-*.md) against fresh runs of their untimed part.

Timings (columns marked †) differ run to run and cannot be compared; every other cell is the
benchmark's deterministic output, computed again here.
"""

from __future__ import annotations

import re

import pytest

import irb140
from irb140.study.uncertainty import draw, parse_uncertainty
from tests.helpers import GENERATED, assert_bench_page_current, bench_row, load_benchmark

doctables = load_benchmark("doctables")


def test_untimed_blanks_the_timed_columns_and_lines_and_differences_finds_the_rest():
    page = doctables.page(
        "cmd",
        [doctables.table(["case", "T (s)", "ms†"], [["a", "1.5", "3.2"]]) + "\n\n- 2 found\n- † took 4 s"],
    )
    assert "Measured on " in page and "3.2" in page and "4 s" in page
    text = doctables.untimed(page)
    assert "Measured on " not in text and "3.2" not in text and "4 s" not in text
    assert "1.5" in text and "- 2 found" in text
    other = page.replace("3.2", "9.9").replace("4 s", "5 s")
    assert doctables.differences(other, page) == []  # timings only
    assert doctables.differences(page.replace("| 1.5 |", "| 1.6 |"), page)  # a value
    assert doctables.differences(page.replace("2 found", "3 found"), page)  # a finding
    assert doctables.differences(page.replace("| 1.5 |", "| – |"), page) == []  # a side not run


def test_the_time_optimal_benchmark_page_is_a_fresh_runs():
    pytest.importorskip("toppra")  # the test extra installs it; the cheap comparison runs it too
    optimal = load_benchmark("optimal")
    assert_bench_page_current("optimal", optimal, optimal.sections(repeat=0))


def test_the_jerk_benchmark_page_is_a_fresh_runs():
    smooth = load_benchmark("smooth")
    assert_bench_page_current("smooth", smooth, smooth.sections(repeat=0)[0])


def test_the_like_for_like_page_is_a_fresh_runs_on_our_side():
    # toppra's side of this benchmark (its sweeps to 25,600 points and its limits held) takes nine
    # tenths of its minute: here only our side runs, toppra's cells match anything.
    fair = load_benchmark("topp_fair")
    assert_bench_page_current("topp-fair", fair, fair.sections(repeat=0, use_toppra=False)[0])


def test_the_real_time_page_holds_timings_only():
    text = doctables.untimed((GENERATED / "bench-realtime.md").read_text(encoding="utf-8"))
    rows = [doctables.cells(row) for row in text.splitlines() if row.startswith("|")][2:]  # under the header
    cells = [c for row in rows for c in row[1:]]
    assert cells and not any(re.search(r"\d", c) for c in cells)
    names = [row[0].strip() for row in rows]
    assert names == [n for n in load_benchmark("realtime").LOOP_NAMES.values() if n in names]
    assert len(names) >= 6


@pytest.mark.parametrize("controller", ["orbital", "pd"])
def test_the_monte_carlo_pages_worst_sample_is_its_run(controller, fmu_dir):
    """The study's worst sample of each controller, run alone from its seed and index, gives the
    page's row (the percentiles come from the same 1000 runs of the benchmark)."""
    studies = load_benchmark("studies")
    row = bench_row("studies", controller)  # its first row in the table of the worst samples
    _, sample, status, deviation_mm, payload = row
    drawn = draw(parse_uncertainty(None), 2014, int(sample))
    assert f"{drawn.payload:.3f}" == payload
    given = {f"{unit}.{name}": value for unit, name, value in drawn.overrides()}
    run = irb140.simulate(studies.HC_S, set=given, controller=controller, fmu_dir=fmu_dir).summary
    assert run["status"] == status
    assert f"{run['max_task_error_m'] * 1e3:.4g}" == deviation_mm

"""Helpers the tests share: where the shipped scenarios are, running the command, reading its outputs.

Fixtures (the robot, the thesis numbers, the built units) are in ``conftest.py``; what a test
calls directly is here, in one module, so that no test module imports another.
"""

from __future__ import annotations

import contextlib
import csv
import dataclasses
import io
import pathlib
import subprocess
import sys

import numpy as np

from irb140.cli.main import main
from irb140.scenario import SHIPPED

#: The repository's root, its shipped scenarios, and the thesis's among them.
ROOT = pathlib.Path(__file__).resolve().parents[1]
SCENARIOS = SHIPPED / "thesis"
THESIS = SCENARIOS
#: The tables the documentation includes, written by ``irb140 reproduce --docs``.
GENERATED = ROOT / "docs" / "generated"

#: Every loop in test code has a cap: a bug must fail a test, never hang it.
MAX_DRAWS = 1000

#: Study columns that are wall-clock times: the only ones two runs of a case may differ in.
TIMES = {"loop_time_s", "case_time_s"}


@dataclasses.dataclass(frozen=True)
class Completed:
    """What a command run gave: its exit code and what it printed."""

    returncode: int
    stdout: str
    stderr: str


def run(*args: str) -> Completed:
    """Run ``irb140 ARGS`` in this process, through the entry function the installed script calls."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(list(args))
        except SystemExit as exit_:  # argparse's usage errors
            code = exit_.code if isinstance(exit_.code, int) else 2
    return Completed(code, out.getvalue(), err.getvalue())


def run_subprocess(*args: str) -> subprocess.CompletedProcess:
    """Run ``python -m irb140.cli.main ARGS`` in a new process (a few tests keep the real boundary)."""
    return subprocess.run([sys.executable, "-m", "irb140.cli.main", *args], capture_output=True, text=True, timeout=300)


def assert_one_line_error(proc: Completed | subprocess.CompletedProcess, *needles: str) -> None:
    """The command failed with exit code 2 and one line on stderr holding every needle, no traceback."""
    assert proc.returncode == 2, proc.stderr
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    for needle in needles:
        assert needle in lines[0], lines[0]


def export_package(
    scenario: pathlib.Path, out: pathlib.Path, mode: str, fmu_dir: pathlib.Path, *extra: str
) -> Completed:
    """``irb140 export-ssp SCENARIO --out OUT --mode MODE --fmu-dir FMU_DIR --json EXTRA``."""
    return run(
        "export-ssp", str(scenario), "--out", str(out), "--mode", mode, "--fmu-dir", str(fmu_dir), "--json", *extra
    )


def rows_of(path: pathlib.Path) -> dict[str, dict]:
    """A study CSV's rows by case, without the wall-clock columns."""
    with open(path, newline="") as fh:
        return {r["case"]: {k: v for k, v in r.items() if k not in TIMES} for r in csv.DictReader(fh)}


def random_configuration(rng: np.random.Generator, elbow: str = "up") -> np.ndarray:
    """A joint configuration (rad) inside the limits, away from singularities, for an elbow."""
    for _ in range(MAX_DRAWS):
        q1 = rng.uniform(-3.0, 3.0)
        q2 = rng.uniform(-1.4, 1.8)
        q3 = rng.uniform(-1.45, 0.85) if elbow == "up" else rng.uniform(-3.9, -1.7)
        q = np.array([q1, q2, q3])
        r = 0.070 + 0.360 * np.sin(q2) + 0.445 * np.cos(q2 + q3)
        if r > 0.05 and abs(np.cos(q3)) > 0.05:
            return q
    raise AssertionError(f"no configuration away from singularities in {MAX_DRAWS} draws")


def assert_docs_current(folder, parts) -> None:
    """The documentation's generated tables (docs/generated) are this fresh run's, byte for byte."""
    for part in parts:
        fresh = (folder / f"{part}.md").read_text(encoding="utf-8")
        committed = (GENERATED / f"{part}.md").read_text(encoding="utf-8")
        assert fresh == committed, f"docs/generated/{part}.md is stale: run `irb140 reproduce --docs docs/generated`"


#: The benchmark scripts (``benchmarks/``), which write the docs' bench-*.md pages.
BENCHMARKS = ROOT / "benchmarks"


def load_benchmark(name: str):
    """A benchmark script as a module (``benchmarks/`` put on the import path, as when it is run)."""
    import importlib

    if str(BENCHMARKS) not in sys.path:
        sys.path.insert(0, str(BENCHMARKS))
    return importlib.import_module(name)


def assert_bench_page_current(name: str, benchmark, sections: list[str]) -> None:
    """A benchmark's page in docs/generated (``bench-<name>.md``) equals the page of ``sections``, a
    fresh run of ``benchmark``, in every column not timed (a fresh "–", a side the test does not
    run, matches anything)."""
    doctables = load_benchmark("doctables")
    committed = (GENERATED / f"bench-{name}.md").read_text(encoding="utf-8")
    wrong = doctables.differences(doctables.page(benchmark.COMMAND, sections), committed)
    assert not wrong, f"docs/generated/bench-{name}.md is stale: run `{benchmark.COMMAND}`\n" + "\n".join(wrong[:5])


def bench_row(name: str, first_cell: str) -> list[str]:
    """The untimed cells of the row of docs/generated/bench-<name>.md that opens with ``first_cell``."""
    doctables = load_benchmark("doctables")
    text = doctables.untimed((GENERATED / f"bench-{name}.md").read_text(encoding="utf-8"))
    for row in text.splitlines():
        cells = [c.strip() for c in doctables.cells(row)] if row.startswith("|") else []
        if cells and cells[0] == first_cell:
            return cells
    raise AssertionError(f"docs/generated/bench-{name}.md has no row {first_cell!r}")

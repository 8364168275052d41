"""``irb140 reproduce [--only PART] [--json] [--out DIR]``: the thesis's results beside ours.

Each part (:mod:`irb140.cli.reproduce_parts`) gives a section: plain-text tables on stdout (or
one JSON object with ``--json``), and with ``--out`` its CSV files, its figures and its part of
``report.md``, the thesis's results chapter in our numbers. Exit status 1 (one stderr line naming
them) when a case that should complete did not: Table 5.2's, Chapter 7's, the optimal and the
jerk-limited profiles' (Chapter 6's torque-limited connections and the robustness study's PD runs
are expected to fail some), after everything is printed and written.
"""

from __future__ import annotations

import argparse
import pathlib
import sys

from irb140.cli.output import output_dir, print_json, progress
from irb140.cli.reproduce_parts import (  # noqa: F401  (re-exported for the robustness study and tests)
    ACTUATOR_LIMITS,
    CASE_NAMES,
    CHAPTER_6_FILES,
    CHAPTER_7_FILES,
    Run,
    shipped_scenario_text,
    simulate_cases,
)
from irb140.errors import IRB140Error

PARTS = ("table5.1", "table5.2", "chapter6", "chapter7", "optimal", "robustness")


def add_parser(sub) -> None:
    """Register the ``reproduce`` command."""
    p = sub.add_parser("reproduce", help="reproduce the thesis's tables and compare")
    p.add_argument(
        "--only", metavar="PART[,PART...]", help=f"run these parts only, comma-separated: {', '.join(PARTS)}"
    )
    p.add_argument(
        "--cases",
        metavar="CASE[,CASE...]",
        help="robustness: only these of the twelve cases, e.g. sl-s,hc-f (default: all)",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object instead of tables")
    p.add_argument("--out", metavar="DIR", help="write report.md, CSV tables and figures to DIR")
    p.add_argument(
        "--docs",
        metavar="DIR",
        help="write each part's section as the documentation includes it, DIR/<part>.md (no timings)",
    )
    p.add_argument("--engine", choices=("fmu", "direct"), default="fmu", help="co-simulation engine")
    p.add_argument("--fmu-dir", default=None, help="where FMUs are built/reused (default: user cache)")
    p.add_argument(
        "--workers", type=int, default=None, help="worker processes for the robustness study (default: one per core)"
    )
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    """Run the command: every requested part, then the report."""
    from irb140.cli import reproduce_parts as parts
    from irb140.cli.report import print_section, write_csv_files, write_docs, write_report

    chosen = _parts(args.only)
    if args.workers is not None and args.workers < 1:
        raise IRB140Error(f"--workers {args.workers}: must be at least 1")
    run = Run(
        out=output_dir(args.out) if args.out else None,
        engine=args.engine,
        fmu_dir=pathlib.Path(args.fmu_dir) if args.fmu_dir else None,
        workers=args.workers,
        cases=_cases(args.cases),
    )
    docs = output_dir(args.docs) if args.docs else None
    sections = []
    for part in chosen:
        if part == "table5.1":
            section = parts.table_5_1(run)
        elif part == "table5.2":
            section = parts.table_5_2(run)
        elif part == "chapter6":
            section = parts.chapter_6(run)
        elif part == "chapter7":
            earlier = next((s.results for s in sections if s.key == "chapter6"), None)
            section = parts.chapter_7(run, earlier)
        elif part == "optimal":
            from irb140.cli import reproduce_optimal

            section = reproduce_optimal.optimal(run)
        else:
            from irb140.cli import reproduce_robustness

            section = reproduce_robustness.section(run, lambda done, total: progress("robustness", done, total))
        sections.append(section)
        if run.out is not None:
            write_csv_files(run.out, section)  # each part's data is kept as soon as it is done
        if docs is not None:
            write_docs(docs, section)
        if not args.json:
            print_section(section)
    if run.out is not None:
        report = write_report(run.out, sections)
        if not args.json:
            print(f"\nreport in {report}")
    if args.json:
        print_json({s.key: s.results for s in sections})
    failed = [f"{s.key}/{case}" for s in sections for case in s.failed]
    if failed:  # everything is written: a script can still tell that the reproduction fell short
        print(
            f"irb140 reproduce: {len(failed)} case(s) that should complete did not: {', '.join(failed)}",
            file=sys.stderr,
        )
        return 1
    return 0


def _parts(text: str | None) -> list[str]:
    """The parts named by ``--only`` (all by default), in the order given."""
    if not text:
        return list(PARTS)
    parts = [p.strip() for p in text.split(",") if p.strip()]
    for part in parts:
        if part not in PARTS:
            raise IRB140Error(f"--only {text!r}: unknown part {part!r} (parts: {', '.join(PARTS)})")
    return parts


def _cases(text: str | None) -> tuple[str, ...] | None:
    """The cases named by ``--cases`` (None: all twelve)."""
    if not text:
        return None
    names = tuple(c.strip() for c in text.split(",") if c.strip())
    for name in names:
        if name not in CASE_NAMES:
            raise IRB140Error(f"--cases {text!r}: unknown case {name!r} (cases: {', '.join(CASE_NAMES)})")
    return names

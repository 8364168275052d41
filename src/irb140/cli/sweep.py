"""``irb140 sweep SCENARIO.toml --param KEY=V1,V2 [...] --out DIR``: a grid of closed-loop runs on Dask.

``KEY`` is a dotted path into the scenario file with ``[i]`` for list items, nested as deep as
needed (``segments[0].profile.points[6][1]=9,10``); values are TOML (arrays too:
``limits.qd_max=[3,3,4],[3.4,3.4,4.5]``). Every combination is simulated through the FMUs as a
Dask task, on a local cluster (one worker per core, ``--workers N``) or an existing one
(``--scheduler tcp://HOST:PORT``). Before any case runs, every key and value is checked against
the scenario (one-line error, exit 2). Each finished case is appended to ``sweep.csv`` at once;
Ctrl-C keeps them and ``--resume`` runs the missing ones. Writes ``sweep.png`` (deviation from
the original path against the period, the trade-off the thesis tunes by hand in §7.2.2) and,
with pyarrow, ``sweep.parquet``.

Exit codes: 0 every case went as planned (completed, or limits_exceeded only by the joint speed
its own plan asks for); 1 some case did not (tracking failed, not reached, joint
limit, diverged, error); 2 bad input; 3 cases lost with their workers (``--resume``); 130
interrupted.
"""

from __future__ import annotations

import argparse
import sys

from irb140.cli.output import output_dir, print_json, progress, table


def add_study_options(p) -> None:
    """The loop a study runs, where it runs and how it continues (``sweep`` and ``robustness``)."""
    p.add_argument(
        "--engine",
        choices=("fmu", "direct"),
        default="fmu",
        help="fmu: the FMUs through fmpy (default); direct: the same units in-process",
    )
    p.add_argument(
        "--controller",
        choices=("orbital", "pd"),
        default="orbital",
        help="orbital: the thesis's (5.9), default; pd: PD with gravity compensation",
    )
    where = p.add_mutually_exclusive_group()
    where.add_argument(
        "--workers", type=int, default=None, help="worker processes of the local Dask cluster (default: one per core)"
    )
    where.add_argument(
        "--scheduler",
        default=None,
        metavar="tcp://HOST:PORT",
        help="run on an existing dask.distributed cluster (its workers need the package only)",
    )
    again = p.add_mutually_exclusive_group()
    again.add_argument("--resume", action="store_true", help="run only the cases missing from --out")
    again.add_argument("--restart", action="store_true", help="discard the study already in --out")
    p.add_argument("--fmu-dir", default=None, help="where FMUs are built/reused (default: user cache)")


def study_arguments(args: argparse.Namespace, kind: str) -> dict:
    """The library call's keyword arguments from the common options (the output folder made here,
    so that a refused study leaves none behind: the command removes it when left empty)."""
    output_dir(args.out)
    return {
        "engine": args.engine,
        "controller": args.controller,
        "workers": args.workers,
        "scheduler": args.scheduler,
        "resume": args.resume,
        "restart": args.restart,
        "fmu_dir": args.fmu_dir,
        "progress": lambda done, total: progress(kind, done, total),
    }


def add_parser(sub) -> None:
    """Register the ``sweep`` command."""
    p = sub.add_parser("sweep", help="simulate a grid of scenario parameters as Dask tasks")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="KEY=V1,V2,...",
        help="a scenario key and its values (TOML); repeat for a grid",
    )
    p.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="UNIT.NAME=VALUE",
        dest="overrides",
        help="a unit parameter for every case, e.g. plant.payload=6 (repeatable)",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="folder for sweep.csv (a row per finished case), sweep.parquet and sweep.png",
    )
    add_study_options(p)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def report_incomplete(kind: str, study) -> None:
    """One line on stderr for an interrupted or incomplete study."""
    if study.message:
        print(f"irb140 {kind}: {study.message}", file=sys.stderr)


def execute(args: argparse.Namespace) -> int:
    """Run the command: the library's :func:`irb140.studies.sweep`, then its table or JSON."""
    from irb140.cosim import parse_override
    from irb140.studies import sweep

    overrides = [parse_override(text) for text in args.overrides]
    study = sweep(
        args.scenario,
        args.param,
        args.out,
        set={f"{unit}.{name}": value for unit, name, value in overrides},
        **study_arguments(args, "sweep"),
    )
    report_incomplete("sweep", study)
    if args.json:
        print_json(study.summary)
    else:
        _print_table(study)
    return study.exit_code


def _print_table(study) -> None:
    from irb140.study import grid

    def number(value, fmt):
        return "-" if value is None else format(value, fmt)

    keys, rows, data = study.summary["parameters"], study.rows, study.summary
    body = [
        [grid.format_value(r[k]) for k in keys]
        + [
            r.get("status") or "error",
            number(r.get("period_s"), ".4f"),
            number(
                None
                if r.get("max_deviation_from_original_path_m") is None
                else 1e3 * r["max_deviation_from_original_path_m"],
                ".2f",
            ),
            number(r.get("max_joint_error_rad"), ".2e"),
            (r.get("message") or "")[:70],
        ]
        for r in rows
    ]
    print(table(keys + ["status", "period (s)", "deviation (mm)", "max joint error (rad)", "message"], body))
    print(
        f"{len(rows)} of {study.total} cases: "
        + ", ".join(f"{n} {s.replace('_', ' ')}" for s, n in sorted(data["counts"].items()))
        + (f" ({data['resumed']} from the earlier run)" if data["resumed"] else "")
        + f"; {data['workers']} workers, {data['wall_time_s']:.1f} s"
    )
    print(f"results in {data['csv']}" + (f" and {data['parquet']}" if data["parquet"] else ""))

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
import functools
import hashlib
import pathlib
import sys
import tomllib
from dataclasses import dataclass
from typing import Any, Callable

from irb140.cli.output import output_dir, print_json, progress, table


def add_study_options(p) -> None:
    """Where a study runs and how it continues (``sweep`` and ``robustness``)."""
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


def study_fmus(args: argparse.Namespace) -> tuple[dict, str | None]:
    """The client's FMUs (to check overrides), and the folder local workers share (None: remote).

    Also checks ``--workers``, before anything is written.
    """
    from irb140.cosim import default_fmu_dir
    from irb140.study.runner import local_workers
    from irb140_fmus.build import ensure_built

    if args.workers is not None:
        local_workers(args.workers)

    folder = pathlib.Path(args.fmu_dir) if args.fmu_dir else default_fmu_dir()
    fmus = ensure_built(folder)
    return fmus, None if args.scheduler else str(folder)


def counts(rows: list[dict]) -> dict[str, int]:
    """How many rows have each status (``error``: the case raised)."""
    out: dict[str, int] = {}
    for row in rows:
        status = row.get("status") or "error"
        out[status] = out.get(status, 0) + 1
    return out


def report_outcome(kind: str, outcome, store, total: int) -> int | None:
    """One line on stderr for an interrupted or incomplete study; its exit code (None: complete)."""
    done = len(store.done)
    if outcome.interrupted:
        print(
            f"irb140 {kind}: interrupted: {done} of {total} cases finished and kept in {store.csv_path}; "
            f"{total - done} missing: run again with --resume",
            file=sys.stderr,
        )
        return 130
    if done < total:
        why = next(iter(outcome.lost.values()), "")
        print(
            f"irb140 {kind}: {total - done} of {total} cases did not finish ({why}); the {done} finished are "
            f"in {store.csv_path}: run again with --resume",
            file=sys.stderr,
        )
        return 3
    return None


def execute(args: argparse.Namespace) -> int:
    """Run the command: check the whole grid, run the missing cases, report."""
    from irb140.cli.cases import run_closed_loop, warm_up
    from irb140.provenance import source_digest
    from irb140.study.runner import run_cases

    study = _prepare(args)
    store, keys = study.store, study.keys
    try:
        outcome = run_cases(
            run_closed_loop,
            study.todo,
            study.keep,
            args.scheduler,
            args.workers,
            lambda done, total: progress("sweep", done, total),
            study_key="sweep",
            warm_up=functools.partial(warm_up, study.shared),
            expect=source_digest(),
        )
    finally:
        parquet = store.close()
    rows = store.rows()
    _plot(rows, keys, study.out)
    total, resumed = study.total, study.total - len(study.todo)
    code = report_outcome("sweep", outcome, store, total)
    tally = counts(rows)
    if args.json:
        print_json(
            {
                "parameters": keys,
                "cases": rows,
                "counts": tally,
                "missing": outcome.missing,
                "resumed": resumed,
                "ran": outcome.finished,
                "workers": outcome.workers,
                "wall_time_s": outcome.wall_time_s,
                "csv": str(store.csv_path),
                "parquet": str(parquet) if parquet else None,
            }
        )
    else:
        _print_table(rows, keys, total, resumed, tally, outcome, store.csv_path, parquet)
    if code is not None:
        return code
    from irb140.cli.cases import went_as_planned

    return 0 if len(rows) == total and all(went_as_planned(r) for r in rows) else 1


@dataclass(frozen=True)
class _Sweep:
    """A checked sweep: its store, keys, the cases still to run and how a result is kept."""

    store: Any
    keys: list[str]
    total: int
    todo: list
    keep: Callable[[int, dict], None]
    shared: str | None
    out: pathlib.Path


def _prepare(args: argparse.Namespace) -> _Sweep:
    """Everything checked before a case runs: the scenario, every key and value, the overrides, the
    FMUs; then the store (resumed or new) and the cases still to run."""
    import tomli_w

    from irb140.cli.cases import RESULT_COLUMNS, ClosedLoopCase
    from irb140.cosim import SimOptions, overrides_by_unit, parse_override
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario, scenario_from_dict
    from irb140.study import grid
    from irb140.study.store import ResultStore

    base = plan(load_scenario(args.scenario)).scenario  # the base case must plan
    text = pathlib.Path(args.scenario).read_text(encoding="utf-8")
    data = tomllib.loads(text)
    params = [grid.parse_param(p) for p in args.param]
    grid.check(data, params, lambda case: plan(scenario_from_dict(case, base.name)))
    overrides = tuple(parse_override(t) for t in args.overrides)
    options = SimOptions(engine=args.engine, controller=args.controller, overrides=overrides)
    fmus, shared = study_fmus(args)
    overrides_by_unit(options, fmus)  # an unknown unit or parameter fails here, before any case
    keys = [p.key for p in params]
    cases = grid.cases(data, params)
    out = output_dir(args.out)
    description = {
        "scenario": base.name,
        "scenario_sha256": hashlib.sha256(text.encode()).hexdigest(),
        "parameters": [[p.key, [grid.format_value(v) for v in p.values]] for p in params],
        "overrides": [list(o) for o in overrides],
        "engine": args.engine,
        "controller": args.controller,
    }
    store = ResultStore(
        out, "sweep", description, ["case", *keys, *RESULT_COLUMNS], resume=args.resume, restart=args.restart
    )
    todo = [
        (c.index, ClosedLoopCase(tomli_w.dumps(c.data), f"{base.name}[{c.label(keys)}]", options, shared))
        for c in cases
        if c.index not in store.done
    ]
    values = {c.index: c.values for c in cases}

    def keep(index: int, result: dict) -> None:
        store.append({"case": index} | dict(zip(keys, values[index])) | result)

    return _Sweep(store, keys, len(cases), todo, keep, shared, out)


def _print_table(rows, keys, total, resumed, tally, outcome, csv_path, parquet) -> None:
    from irb140.study import grid

    def number(value, fmt):
        return "-" if value is None else format(value, fmt)

    body = [
        [grid.format_value(r[k]) for k in keys]
        + [
            r.get("status") or "error",
            number(r.get("period_s"), ".4f"),
            number(r.get("max_deviation_from_original_path_m"), ".4f"),
            number(r.get("max_joint_error_rad"), ".2e"),
            (r.get("message") or "")[:70],
        ]
        for r in rows
    ]
    print(table(keys + ["status", "period (s)", "deviation (m)", "max joint error (rad)", "message"], body))
    print(
        f"{len(rows)} of {total} cases: "
        + ", ".join(f"{n} {s.replace('_', ' ')}" for s, n in sorted(tally.items()))
        + (f" ({resumed} from the earlier run)" if resumed else "")
        + f"; {outcome.workers} workers, {outcome.wall_time_s:.1f} s"
    )
    print(f"results in {csv_path}" + (f" and {parquet}" if parquet else ""))


def _plot(rows: list[dict], keys: list[str], out: pathlib.Path) -> None:
    from irb140.cli.cases import went_as_planned

    ok = [r for r in rows if went_as_planned(r)]
    if not ok:
        return
    from irb140.plotting import plot_sweep

    plot_sweep(ok, keys, out / "sweep.png")

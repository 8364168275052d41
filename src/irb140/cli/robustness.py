"""``irb140 robustness SCENARIO.toml --samples N --seed K --out DIR``: a Monte Carlo study on Dask.

Each sample draws the plant and sensor the controller does not know (payload, per-link mass,
inertia scale, per-joint friction, encoder noise and quantisation) from the ranges of an
``[uncertainty]`` table (the scenario's, or ``--uncertainty FILE.toml``; defaults in
:mod:`irb140.study.uncertainty`) and runs the closed loop through the FMUs as a Dask task.
Sample ``i`` of seed ``K`` is the same on any number of workers. Writes ``robustness.csv`` (one
row per sample, appended as each finishes: Ctrl-C keeps them, ``--resume`` runs the rest),
``robustness.json`` (success rate, p50/p95/max of the period, the deviation from the path and
the peak torque, the worst samples with their values) and ``robustness.png`` (histograms).

Exit codes: 0 every sample went as planned (completed, or limits_exceeded only by the joint speed
its own plan asks for); 1 some did not; 2 bad input; 3 samples lost with their
workers; 130 interrupted.
"""

from __future__ import annotations

import argparse
import functools
import hashlib
import pathlib
import tomllib

from irb140.cli.output import output_dir, print_json, progress, table
from irb140.errors import StudyError

#: The metrics the summary reports, and their names in the JSON.
METRICS = (("period_s", "period_s"), ("max_task_error_m", "max_task_error_m"), ("peak_torque_Nm", "peak_torque_nm"))


def add_parser(sub) -> None:
    """Register the ``robustness`` command."""
    from irb140.cli.sweep import add_study_options

    p = sub.add_parser("robustness", help="Monte Carlo study of the closed loop under plant uncertainty (Dask)")
    p.add_argument("scenario", help="scenario file (TOML); its [uncertainty] table gives the ranges")
    p.add_argument("--samples", type=int, default=100, help="number of samples (default 100)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (default 0)")
    p.add_argument(
        "--uncertainty",
        default=None,
        metavar="FILE.toml",
        help="a file whose [uncertainty] table replaces the scenario's",
    )
    p.add_argument(
        "--controller",
        choices=("orbital", "pd"),
        default="orbital",
        help="orbital: the thesis's (5.9), default; pd: PD with gravity compensation",
    )
    p.add_argument(
        "--engine",
        choices=("fmu", "direct"),
        default="fmu",
        help="fmu: the FMUs through fmpy (default); direct: the same units in-process",
    )
    p.add_argument(
        "--out",
        required=True,
        metavar="DIR",
        help="folder for robustness.csv (a row per finished sample), robustness.json and robustness.png",
    )
    add_study_options(p)
    p.add_argument("--no-plots", action="store_true", help="skip robustness.png")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def uncertainty_table(scenario_path: str, file: str | None) -> tuple[dict | None, str]:
    """The ``[uncertainty]`` table to use and where it came from.

    Raises
    ------
    StudyError
        A file that cannot be read or has no ``[uncertainty]`` table.
    """
    if file is None:
        data = tomllib.loads(pathlib.Path(scenario_path).read_text(encoding="utf-8"))
        return data.get("uncertainty"), ("the scenario's [uncertainty]" if "uncertainty" in data else "the defaults")
    try:
        data = tomllib.loads(pathlib.Path(file).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise StudyError(f"--uncertainty {file}: file not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise StudyError(f"--uncertainty {file}: cannot be read ({err})") from None
    if "uncertainty" not in data:
        raise StudyError(f"--uncertainty {file}: has no [uncertainty] table")
    return data["uncertainty"], file


def summarise(rows: list[dict], samples: int, worst_count: int = 5) -> dict:
    """The study's numbers from its rows (see the module docstring for the JSON shape)."""
    from irb140.cli.cases import went_as_planned
    from irb140.study.statistics import percentiles, success_rate, worst

    out: dict = {
        "samples": samples,
        "finished": len(rows),
        "success_rate": success_rate([went_as_planned(r) for r in rows]),
    }
    for column, name in METRICS:
        out[name] = percentiles([r.get(column) for r in rows if column != "period_s" or went_as_planned(r)])
    out["counts"] = {}
    for r in rows:
        status = r.get("status") or "error"
        out["counts"][status] = out["counts"].get(status, 0) + 1
    out["worst"] = worst(rows, "max_task_error_m", worst_count)
    return out


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from irb140.cli.cases import RESULT_COLUMNS, ClosedLoopCase, run_closed_loop, warm_up
    from irb140.cli.sweep import report_outcome, study_fmus
    from irb140.cosim import SimOptions, overrides_by_unit
    from irb140.provenance import source_digest
    from irb140.scenario import load_scenario
    from irb140.study.runner import run_cases
    from irb140.study.store import ResultStore
    from irb140.study.uncertainty import draw, parse_uncertainty

    if args.samples < 1:
        raise StudyError(f"--samples {args.samples}: must be at least 1")
    from irb140.planning.plans import plan

    scenario = plan(load_scenario(args.scenario)).scenario  # it must plan before any case runs
    text = pathlib.Path(args.scenario).read_text(encoding="utf-8")
    table_data, source = uncertainty_table(args.scenario, args.uncertainty)
    uncertainty = parse_uncertainty(
        table_data, "uncertainty" if args.uncertainty is None else f"{args.uncertainty}: uncertainty"
    )
    fmus, shared = study_fmus(args)
    samples = [draw(uncertainty, args.seed, i) for i in range(args.samples)]
    overrides_by_unit(SimOptions(controller=args.controller, overrides=samples[0].overrides()), fmus)
    out = output_dir(args.out)
    sample_columns = list(samples[0].as_row())
    description = {
        "scenario": scenario.name,
        "scenario_sha256": hashlib.sha256(text.encode()).hexdigest(),
        "samples": args.samples,
        "seed": args.seed,
        "uncertainty": uncertainty.as_dict(),
        "controller": args.controller,
        "engine": args.engine,
    }
    store = ResultStore(
        out,
        "robustness",
        description,
        ["case", *sample_columns, *RESULT_COLUMNS],
        resume=args.resume,
        restart=args.restart,
    )
    todo = [
        (
            s.index,
            ClosedLoopCase(
                text,
                scenario.name,
                SimOptions(engine=args.engine, controller=args.controller, overrides=s.overrides()),
                shared,
            ),
        )
        for s in samples
        if s.index not in store.done
    ]
    by_index = {s.index: s for s in samples}

    def keep(index: int, result: dict) -> None:
        store.append({"case": index} | by_index[index].as_row() | result)

    try:
        outcome = run_cases(
            run_closed_loop,
            todo,
            keep,
            args.scheduler,
            args.workers,
            lambda done, total: progress("robustness", done, total),
            study_key="robustness",
            warm_up=functools.partial(warm_up, shared),
            expect=source_digest(),
        )
    finally:
        parquet = store.close()
    rows = store.rows()
    data = {
        "scenario": scenario.name,
        "controller": args.controller,
        "seed": args.seed,
        "uncertainty_from": source,
        "uncertainty": uncertainty.as_dict(),
    } | summarise(rows, args.samples)
    data |= {
        "workers": outcome.workers,
        "wall_time_s": outcome.wall_time_s,
        "missing": outcome.missing,
        "csv": str(store.csv_path),
        "parquet": str(parquet) if parquet else None,
    }
    from irb140.cli.output import dumps

    (out / "robustness.json").write_text(dumps(data) + "\n")
    if not args.no_plots and rows:
        _plot(rows, out, f"{scenario.name}, {args.controller} controller: {len(rows)} samples, seed {args.seed}")
    code = report_outcome("robustness", outcome, store, args.samples)
    if args.json:
        print_json(data)
    else:
        _print(data, scenario.name, args, len(rows), source)
        print(f"results in {store.csv_path}, {out / 'robustness.json'}")
    if code is not None:
        return code
    from irb140.cli.cases import went_as_planned

    return 0 if len(rows) == args.samples and all(went_as_planned(r) for r in rows) else 1


def _plot(rows: list[dict], out: pathlib.Path, title: str) -> None:
    """Histograms of the period, the deviation and the peak torque over the samples."""
    from irb140.plotting import plot_histograms

    plot_histograms(
        rows,
        [
            (c, label)
            for c, label in (
                ("period_s", "period (s)"),
                ("max_task_error_m", "max deviation from the path (m)"),
                ("peak_torque_Nm", "peak |torque| (N m)"),
            )
        ],
        out / "robustness.png",
        title=title,
    )


def _print(data: dict, name: str, args: argparse.Namespace, count: int, source: str) -> None:
    """The study's outcome as plain text: success rate, the metrics' quantiles, the worst samples."""
    print(
        f"scenario {name}, {args.controller} controller, {count} of {args.samples} samples "
        f"(seed {args.seed}, uncertainty from {source}): success rate "
        + ("-" if data["success_rate"] is None else f"{data['success_rate']:.1%}")
    )
    body = []
    for _, metric in METRICS:
        q = data[metric]
        body.append([metric] + ["-" if q[k] is None else f"{q[k]:.4g}" for k in ("min", "p50", "p95", "max")])
    print(table(["metric", "min", "p50", "p95", "max"], body))
    if data["worst"]:
        print("worst samples:")
        print(
            table(
                ["sample", "status", "deviation (m)", "payload (kg)", "inertia", "message"],
                [
                    [
                        w["sample"],
                        w.get("status") or "error",
                        "-" if w.get("max_task_error_m") is None else f"{w['max_task_error_m']:.3g}",
                        f"{w['payload_kg']:.2f}",
                        f"{w['inertia_scale']:.3f}",
                        (w.get("message") or "")[:60],
                    ]
                    for w in data["worst"]
                ],
            )
        )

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

from irb140.cli.output import print_json, table
from irb140.studies import METRICS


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
        "--out",
        required=True,
        metavar="DIR",
        help="folder for robustness.csv (a row per finished sample), robustness.json and robustness.png",
    )
    add_study_options(p)
    p.add_argument("--no-plots", action="store_true", help="skip robustness.png")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def execute(args: argparse.Namespace) -> int:
    """Run the command: the library's :func:`irb140.studies.robustness`, then its summary."""
    from irb140.cli.sweep import report_incomplete, study_arguments
    from irb140.errors import StudyError
    from irb140.studies import robustness

    if args.samples < 1:
        raise StudyError(f"--samples {args.samples}: must be at least 1")
    study = robustness(
        args.scenario,
        args.out,
        samples=args.samples,
        seed=args.seed,
        uncertainty=args.uncertainty,
        plot=not args.no_plots,
        **study_arguments(args, "robustness"),
    )
    report_incomplete("robustness", study)
    if args.json:
        print_json(study.summary)
    else:
        _print(study.summary, args, len(study.rows))
        print(f"results in {study.csv}, {study.csv.parent / 'robustness.json'}")
    return study.exit_code


def _print(data: dict, args: argparse.Namespace, count: int) -> None:
    """The study's outcome as plain text: success rate, the metrics' quantiles, the worst samples."""
    print(
        f"scenario {data['scenario']}, {args.controller} controller, {count} of {args.samples} samples "
        f"(seed {args.seed}, uncertainty from {data['uncertainty_from']}): success rate "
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
                ["sample", "status", "deviation (mm)", "payload (kg)", "inertia", "message"],
                [
                    [
                        w["sample"],
                        w.get("status") or "error",
                        "-" if w.get("max_task_error_m") is None else f"{1e3 * w['max_task_error_m']:.3g}",
                        f"{w['payload_kg']:.2f}",
                        f"{w['inertia_scale']:.3f}",
                        (w.get("message") or "")[:60],
                    ]
                    for w in data["worst"]
                ],
            )
        )

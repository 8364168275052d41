"""``irb140 sweep SCENARIO.toml --param KEY=V1,V2 [...] [--workers N] --out DIR``: a grid of closed-loop runs.

``KEY`` is a dotted path into the scenario file, with ``[i]`` for list items,
e.g. ``segments[0].transition.radius=0.03,0.035,0.04,0.08``. Every
combination of the values is simulated through the FMUs on local processes
(one per core by default); a case that fails (invalid value, diverging run)
is recorded as failed with its message and does not stop the others.
Writes ``sweep.csv`` and ``sweep.png`` (deviation from the original path
against the period, the trade-off the thesis tunes by hand in §7.2.2).
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import copy
import csv
import itertools
import multiprocessing
import os
import pathlib
import re
import tomllib

from ..errors import IRB140Error, ScenarioError
from .output import output_dir, print_json, progress, table

METRICS = ("status", "completed", "reached_end", "tracking_failed", "period_s", "planned_period_s",
           "max_joint_error_rad", "max_task_error_m", "max_deviation_from_original_path_m")

_KEY = re.compile(r"^[A-Za-z_]\w*(\[\d+\])?(\.[A-Za-z_]\w*(\[\d+\])?)*$")


def add_parser(sub) -> None:
    """Register the ``sweep`` command."""
    p = sub.add_parser("sweep", help="simulate a grid of scenario parameters in parallel")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--param", action="append", required=True, metavar="KEY=V1,V2,...",
                   help="a scenario key and its values; repeat for a grid")
    p.add_argument("--workers", type=int, default=None, help="worker processes (default: one per core)")
    p.add_argument("--engine", choices=("fmu", "direct"), default="fmu")
    p.add_argument("--set", action="append", default=[], metavar="UNIT.NAME=VALUE", dest="overrides",
                   help="a unit parameter for every case, e.g. plant.payload=6 (repeatable)")
    p.add_argument("--fmu-dir", default=None, help="where FMUs are built/reused (default: user cache)")
    p.add_argument("--out", required=True, metavar="DIR")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(execute=execute)


def _value(text: str):
    text = text.strip()
    if text.lower() in ("true", "false"):
        return text.lower() == "true"
    try:
        return int(text) if re.fullmatch(r"[+-]?\d+", text) else float(text)
    except ValueError:
        return text


def parse_param(spec: str) -> tuple[str, list]:
    """``"a.b[0].c=1,2"`` -> ``("a.b[0].c", [1, 2])``."""
    key, sep, values = spec.partition("=")
    key = key.strip()
    if not sep or not _KEY.match(key) or not values.strip():
        raise IRB140Error(f"--param {spec!r}: expected KEY=V1,V2,... with KEY like segments[0].transition.radius")
    return key, [_value(v) for v in values.split(",")]


def set_key(data: dict, key: str, value) -> None:
    """Set a dotted key (with ``[i]`` list items) in parsed TOML, creating tables as needed."""
    parts = key.split(".")
    node = data
    for k, part in enumerate(parts):
        name, _, index = part.partition("[")
        last = k == len(parts) - 1
        if index:
            i = int(index.rstrip("]"))
            seq = node.get(name)
            if not isinstance(seq, list) or i >= len(seq):
                raise ScenarioError(key, value, f"{name}[{i}] does not exist in the scenario")
            if last:
                seq[i] = value
            else:
                node = seq[i]
        elif last:
            node[name] = value
        else:
            node = node.setdefault(name, {})
            if not isinstance(node, dict):
                raise ScenarioError(key, value, f"{name} is not a table")


def run_case(args: tuple) -> dict:
    """One grid point (in a worker process): scenario -> plan -> closed loop -> summary."""
    data, name, engine, fmu_dir, overrides = args
    import tomli_w

    from ..planning import plan
    from ..scenario import loads_scenario
    from .cosim import SimOptions, simulate, summary

    try:
        text = tomli_w.dumps(data)
        planned = plan(loads_scenario(text, name))
        sim = simulate(text, planned, SimOptions(engine=engine, overrides=overrides), pathlib.Path(fmu_dir))
        out = summary(sim, planned)
        out["failed"] = not out["completed"]
        return out
    except Exception as err:  # noqa: BLE001 - a failed case is a result, not a crash
        return {"failed": True, "completed": False, "status": "error", "message": f"{type(err).__name__}: {err}"}


def _progress(done: int, total: int) -> None:
    progress("sweep", done, total)


def execute(args: argparse.Namespace) -> int:
    """Run the command."""
    from fmus.build import ensure_built

    from ..scenario import load_scenario
    from .cosim import SimOptions, default_fmu_dir, overrides_by_unit, parse_override

    base = load_scenario(args.scenario)  # the base case must be valid
    data = tomllib.loads(pathlib.Path(args.scenario).read_text(encoding="utf-8"))
    grid = [parse_param(p) for p in args.param]
    if args.workers is not None and args.workers < 1:
        raise IRB140Error(f"--workers {args.workers}: must be at least 1")
    out = output_dir(args.out)
    overrides = tuple(parse_override(text) for text in args.overrides)
    fmu_dir = pathlib.Path(args.fmu_dir) if args.fmu_dir else default_fmu_dir()
    fmus = ensure_built(fmu_dir)
    overrides_by_unit(SimOptions(overrides=overrides), fmus)  # an unknown unit or parameter fails here
    keys = [k for k, _ in grid]
    combos = list(itertools.product(*(values for _, values in grid)))
    results: list[dict | None] = [None] * len(combos)
    jobs = {}
    for k, combo in enumerate(combos):
        case = copy.deepcopy(data)
        try:
            for key, value in zip(keys, combo):
                set_key(case, key, value)
        except ScenarioError as err:  # the key does not exist: this case fails, the others run
            results[k] = {"failed": True, "completed": False, "message": f"ScenarioError: {err}"}
            continue
        label = ",".join(f"{k}={v}" for k, v in zip(keys, combo))
        jobs[k] = (case, f"{base.name}[{label}]", args.engine, str(fmu_dir), overrides)
    workers = args.workers or os.cpu_count() or 1
    done = len(combos) - len(jobs)
    _progress(done, len(combos))
    if jobs:
        with cf.ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=multiprocessing.get_context("spawn")) as pool:
            futures = {pool.submit(run_case, job): k for k, job in jobs.items()}
            for fut in cf.as_completed(futures):
                results[futures[fut]] = fut.result()
                done += 1
                _progress(done, len(combos))
    rows = []
    with open(out / "sweep.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(keys + ["failed", *METRICS, "message"])
        for combo, res in zip(combos, results):
            w.writerow(list(combo) + [res["failed"]] + [res.get(m, "") for m in METRICS] + [res.get("message", "")])
            rows.append((combo, res))
    ok = [(c, r) for c, r in rows if not r["failed"]]
    if ok:
        from ..plotting import plot_tradeoff

        plot_tradeoff(
            [",".join(str(v) for v in c) for c, _ in ok],
            [r["period_s"] for _, r in ok],
            [r["max_deviation_from_original_path_m"] for _, r in ok],
            out / "sweep.png",
            label=", ".join(keys),
        )
    if args.json:
        print_json({"parameters": keys, "cases": [dict(zip(keys, c)) | r for c, r in rows]})
    else:
        def number(r, key, fmt):
            value = r.get(key)
            return "-" if value is None or value != value else format(value, fmt)

        body = [list(c) + [r.get("status", "error"), number(r, "period_s", ".4f"),
                           number(r, "max_deviation_from_original_path_m", ".4f"),
                           number(r, "max_joint_error_rad", ".2e"), r.get("message", "")[:70]]
                for c, r in rows]
        print(table(keys + ["status", "period (s)", "deviation (m)", "max joint error (rad)", "message"], body))
        print(f"results in {out / 'sweep.csv'}")
    return 0

"""Studies for scripts: a grid of closed-loop runs (``irb140.sweep``) and a Monte Carlo study of the
loop under plant uncertainty (``irb140.robustness``), each case a Dask task through the FMUs.

Both check everything before a case runs (the scenario plans, every swept value alone plans,
every unit parameter exists), keep each finished case in ``OUT/<kind>.csv`` as it arrives (an
interrupted study resumes with ``resume=True``), and return a :class:`Study`: its rows, its
table as a numpy structured array, the summary ``irb140 sweep|robustness --json`` prints, and
the exit code the command gives. The commands are layers over these functions.
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import pathlib
import tomllib
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np

from irb140.errors import StudyError
from irb140.study.runner import Outcome

#: The metrics a robustness summary reports, and their names in the JSON.
METRICS = (("period_s", "period_s"), ("max_task_error_m", "max_task_error_m"), ("peak_torque_Nm", "peak_torque_nm"))

#: ``progress(done, total)``, called in the client after each case.
Progress = Callable[[int, int], None]


@dataclass
class Study:
    """A finished (or interrupted) study of :func:`sweep` or :func:`robustness`.

    Attributes
    ----------
    kind : str
        ``"sweep"`` or ``"robustness"``.
    summary : dict
        What the command's ``--json`` prints (the rows, counts, quantiles, where the files are).
    rows : list of dict
        One per finished case, in case order: the swept values or the sample's draws, then the
        case's results (status, period in s, errors in rad and m, peak torque in N·m, …).
    total : int
        Cases the study has (finished or not).
    csv : Path
        The results file, a row per finished case (what ``resume`` continues).
    outcome : Outcome
        How this run of it ended (interrupted, cases lost with their workers, wall time).
    """

    kind: str
    summary: dict
    rows: list[dict]
    total: int
    csv: pathlib.Path
    outcome: Outcome

    @property
    def complete(self) -> bool:
        """Every case finished (in this run or an earlier one resumed)."""
        return len(self.rows) == self.total

    @property
    def as_planned(self) -> bool:
        """Every case finished and did what its plan asked (completed, or only the joint speed
        excess the plan itself asks for)."""
        from irb140.study.cases import went_as_planned

        return self.complete and all(went_as_planned(r) for r in self.rows)

    @property
    def message(self) -> str:
        """Why the study is incomplete ("" when every case finished)."""
        done, total, where = len(self.rows), self.total, self.csv
        if self.outcome.interrupted:
            return (
                f"interrupted: {done} of {total} cases finished and kept in {where}; "
                f"{total - done} missing: run again with --resume"
            )
        if done < total:
            why = next(iter(self.outcome.lost.values()), "")
            return (
                f"{total - done} of {total} cases did not finish ({why}); the {done} finished are "
                f"in {where}: run again with --resume"
            )
        return ""

    @property
    def exit_code(self) -> int:
        """What the command exits with: 0 every case as planned, 1 some not, 3 cases lost with
        their workers, 130 interrupted."""
        if self.outcome.interrupted:
            return 130
        if not self.complete:
            return 3
        return 0 if self.as_planned else 1

    @functools.cached_property
    def frame(self) -> np.ndarray:
        """The rows as a numpy structured array, one field per column (``study.frame["period_s"]``):
        numbers as float (a missing value is NaN), flags as bool, text as str; a list-valued
        column (a swept array, a per-joint value) is left out (it is in :attr:`rows`)."""
        return _structured(self.rows)

    def column(self, name: str) -> np.ndarray:
        """One column over the cases (its unit is in its name: ``_s``, ``_m``, ``_rad``, ``_Nm``)."""
        return self.frame[name]


def _structured(rows: list[dict]) -> np.ndarray:
    columns: list[str] = []
    for row in rows:
        columns += [c for c in row if c not in columns]
    fields, cells = [], []
    for name in columns:
        values = [row.get(name) for row in rows]
        given = [v for v in values if v is not None]
        if any(isinstance(v, (list, tuple, dict)) for v in given):
            continue
        if given and all(isinstance(v, bool) for v in given):
            fields.append((name, bool))
            cells.append([bool(v) for v in values])
        elif all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in given):
            fields.append((name, float))
            cells.append([np.nan if v is None else float(v) for v in values])
        else:
            text = ["" if v is None else str(v) for v in values]
            fields.append((name, f"U{max([1, *map(len, text)])}"))
            cells.append(text)
    return np.array(list(zip(*cells)) if cells else [()] * len(rows), dtype=fields)


def _loop_options(options: dict):
    """The loop's options for every case, checked (an unknown name is refused in one line)."""
    import inspect

    from irb140.runs import loop_options

    known = list(inspect.signature(loop_options).parameters)
    for name in options:
        if name not in known:
            raise StudyError(f"{name}: not an option of the loop (one of {', '.join(known)})")
    return loop_options(**options)


def _prepared_fmus(fmu_dir, workers: int | None, scheduler: str | None) -> tuple[dict, str | None]:
    """The client's FMUs (to check overrides) and the folder local workers share (None: remote);
    ``workers`` checked first, before anything is written."""
    from irb140.cosim import default_fmu_dir
    from irb140.study.runner import local_workers
    from irb140_fmus.build import ensure_built

    if workers is not None:
        local_workers(workers)
    folder = pathlib.Path(fmu_dir) if fmu_dir else default_fmu_dir()
    return ensure_built(folder), None if scheduler else str(folder)


def _run(
    kind: str, store, todo: list, keep, shared, workers, scheduler, progress: Progress | None
) -> tuple[Outcome, pathlib.Path | None]:
    """Run the cases still to do; the outcome and the Parquet file written at the end (None without pyarrow)."""
    from irb140.provenance import source_digest
    from irb140.study.cases import run_closed_loop, warm_up
    from irb140.study.runner import run_cases

    try:
        outcome = run_cases(
            run_closed_loop,
            todo,
            keep,
            scheduler,
            workers,
            progress,
            study_key=kind,
            warm_up=functools.partial(warm_up, shared),
            expect=source_digest(),
        )
    finally:
        parquet = store.close()
    return outcome, parquet


def _params(params) -> list:
    """``{"key": [values]}`` or ``["KEY=V1,V2", ...]`` as :class:`~irb140.study.grid.Param`."""
    from irb140.study import grid

    if isinstance(params, dict):
        out = []
        for key, values in params.items():
            where = f"params[{key!r}]"
            if isinstance(values, (str, bytes)) or not hasattr(values, "__iter__"):
                raise StudyError(f"{where} = {values!r}: expected a list of values")
            values = tuple(values)
            if not values:
                raise StudyError(f"{where}: no values")
            out.append(grid.Param(key, grid.parse_path(key, where), values))
        return out
    if isinstance(params, str):
        params = [params]
    return [grid.parse_param(p) for p in params]


def counts(rows: list[dict]) -> dict[str, int]:
    """How many rows have each status (``error``: the case raised)."""
    out: dict[str, int] = {}
    for row in rows:
        status = row.get("status") or "error"
        out[status] = out.get(status, 0) + 1
    return out


def sweep(
    scenario: str | pathlib.Path,
    params: dict | list[str] | str,
    out: str | pathlib.Path,
    *,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    restart: bool = False,
    fmu_dir: str | pathlib.Path | None = None,
    progress: Progress | None = None,
    plot: bool = True,
    **options: Any,
) -> Study:
    """Simulate every combination of scenario values as Dask tasks (``irb140 sweep``).

    Parameters
    ----------
    scenario : str or Path
        A scenario file (TOML) or a shipped scenario's name (``"thesis/chapter7/hc-sl-rt0.04"``).
    params : dict or list of str
        The swept keys, dotted paths into the scenario with ``[i]`` for list items, and their
        values: ``{"segments[0].transition.radius": [0.03, 0.05]}``, or as the command writes
        them, ``["segments[0].transition.radius=0.03,0.05"]``. The first key varies slowest.
    out : str or Path
        Folder for ``sweep.csv`` (a row per finished case), ``sweep.parquet`` (with pyarrow) and
        ``sweep.png`` (deviation from the original path against the period).
    workers : int, optional
        Worker processes of a local Dask cluster (default one per core).
    scheduler : str, optional
        ``tcp://HOST:PORT`` of a running ``dask.distributed`` cluster instead.
    resume, restart : bool
        Run only the cases missing from ``out``; or discard the study found there.
    fmu_dir : str or Path, optional
        Where the units' FMUs are built or reused.
    progress : callable, optional
        ``progress(done, total)`` after each case.
    plot : bool
        Write ``sweep.png``.
    **options
        The loop's options for every case, as :func:`irb140.simulate` takes them (``engine``,
        ``controller``, ``mode``, ``set={"plant.payload": 6.0}``, …).

    Returns
    -------
    Study

    Raises
    ------
    IRB140Error
        The scenario, a key or a value, an option or a unit parameter that is wrong, in one line,
        before any case runs.
    """
    import tomli_w

    from irb140.cosim import overrides_by_unit
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario, scenario_from_dict, shipped_path
    from irb140.study import grid
    from irb140.study.cases import RESULT_COLUMNS, ClosedLoopCase
    from irb140.study.store import ResultStore

    loop = _loop_options(options)
    file = shipped_path(scenario)
    base = plan(load_scenario(file)).scenario  # the base case must plan
    text = file.read_text(encoding="utf-8")
    data = tomllib.loads(text)
    parsed = _params(params)
    grid.check(data, parsed, lambda case: plan(scenario_from_dict(case, base.name)))
    fmus, shared = _prepared_fmus(fmu_dir, workers, scheduler)
    overrides_by_unit(loop, fmus)  # an unknown unit or parameter fails here, before any case
    keys = [p.key for p in parsed]
    cases = grid.cases(data, parsed)
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    description = {
        "scenario": base.name,
        "scenario_sha256": hashlib.sha256(text.encode()).hexdigest(),
        "parameters": [[p.key, [grid.format_value(v) for v in p.values]] for p in parsed],
        "overrides": [list(o) for o in loop.overrides],
        "engine": loop.engine,
        "controller": loop.controller,
    } | _other_options(options, ("engine", "controller", "set"))
    store = ResultStore(folder, "sweep", description, ["case", *keys, *RESULT_COLUMNS], resume=resume, restart=restart)
    todo = [
        (c.index, ClosedLoopCase(tomli_w.dumps(c.data), f"{base.name}[{c.label(keys)}]", loop, shared))
        for c in cases
        if c.index not in store.done
    ]
    values = {c.index: c.values for c in cases}

    def keep(index: int, result: dict) -> None:
        store.append({"case": index} | dict(zip(keys, values[index])) | result)

    outcome, parquet = _run("sweep", store, todo, keep, shared, workers, scheduler, progress)
    rows = store.rows()
    if plot:
        _plot_sweep(rows, keys, folder)
    summary = {
        "parameters": keys,
        "cases": rows,
        "counts": counts(rows),
        "missing": outcome.missing,
        "resumed": len(cases) - len(todo),
        "ran": outcome.finished,
        "workers": outcome.workers,
        "wall_time_s": outcome.wall_time_s,
        "csv": str(store.csv_path),
        "parquet": str(parquet) if parquet else None,
    }
    return Study("sweep", summary, rows, len(cases), store.csv_path, outcome)


def _other_options(options: dict, recorded: tuple[str, ...]) -> dict:
    """The loop options given beyond those a study's description always records (a study run
    with them is another study: ``resume`` refuses to mix them)."""
    other = {k: v for k, v in sorted(options.items()) if k not in recorded}
    return {"loop_options": other} if other else {}


def _plot_sweep(rows: list[dict], keys: list[str], out: pathlib.Path) -> None:
    from irb140.study.cases import went_as_planned

    ok = [r for r in rows if went_as_planned(r)]
    if ok:
        from irb140.plotting import plot_sweep

        plot_sweep(ok, keys, out / "sweep.png")


def uncertainty_table(scenario: pathlib.Path, file: str | pathlib.Path | None) -> tuple[dict | None, str]:
    """The ``[uncertainty]`` table to use and where it came from: ``file``'s, else the scenario's,
    else None (the defaults of :mod:`irb140.study.uncertainty`).

    Raises
    ------
    StudyError
        A file that cannot be read or has no ``[uncertainty]`` table.
    """
    if file is None:
        data = tomllib.loads(pathlib.Path(scenario).read_text(encoding="utf-8"))
        return data.get("uncertainty"), ("the scenario's [uncertainty]" if "uncertainty" in data else "the defaults")
    try:
        data = tomllib.loads(pathlib.Path(file).read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise StudyError(f"uncertainty file {str(file)!r}: not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as err:
        raise StudyError(f"uncertainty file {str(file)!r}: cannot be read ({err})") from None
    if "uncertainty" not in data:
        raise StudyError(f"uncertainty file {str(file)!r}: has no [uncertainty] table")
    return data["uncertainty"], str(file)


def summarise(rows: list[dict], samples: int, worst_count: int = 5) -> dict:
    """A robustness study's numbers from its rows: success rate, min/p50/p95/max of the period (s),
    the deviation from the path (m) and the peak torque (N·m), counts by status, the worst samples."""
    from irb140.study.cases import went_as_planned
    from irb140.study.statistics import percentiles, success_rate, worst

    out: dict = {
        "samples": samples,
        "finished": len(rows),
        "success_rate": success_rate([went_as_planned(r) for r in rows]),
    }
    for column, name in METRICS:
        out[name] = percentiles([r.get(column) for r in rows if column != "period_s" or went_as_planned(r)])
    out["counts"] = counts(rows)
    out["worst"] = worst(rows, "max_task_error_m", worst_count)
    return out


def robustness(
    scenario: str | pathlib.Path,
    out: str | pathlib.Path,
    *,
    samples: int = 100,
    seed: int = 0,
    uncertainty: dict | str | pathlib.Path | None = None,
    workers: int | None = None,
    scheduler: str | None = None,
    resume: bool = False,
    restart: bool = False,
    fmu_dir: str | pathlib.Path | None = None,
    progress: Progress | None = None,
    plot: bool = True,
    **options: Any,
) -> Study:
    """A Monte Carlo study of the closed loop under what the controller does not know
    (``irb140 robustness``).

    Each sample draws payload (kg), per-link mass and inertia scale, per-joint friction and the
    encoders' noise and quantisation from the ranges of an ``[uncertainty]`` table; sample ``i``
    of ``seed`` is the same on any number of workers.

    Parameters
    ----------
    scenario : str or Path
        A scenario file (TOML) or a shipped scenario's name.
    out : str or Path
        Folder for ``robustness.csv`` (a row per finished sample), ``robustness.json`` (the
        summary) and ``robustness.png`` (histograms).
    samples : int
        How many samples (at least 1).
    seed : int
        Seed of the samples.
    uncertainty : dict or str or Path, optional
        The ranges: an ``[uncertainty]`` table as a dict, or a TOML file holding one; by default
        the scenario's own table, else the defaults.
    workers, scheduler, resume, restart, fmu_dir, progress, plot
        As for :func:`sweep`.
    **options
        The loop's options, as :func:`irb140.simulate` takes them (``controller``, ``engine``,
        ``mode``, …); ``set`` may not name a parameter the samples draw.

    Returns
    -------
    Study
        Its ``summary`` is ``robustness.json``.

    Raises
    ------
    IRB140Error
        Bad input, in one line, before any sample runs.
    """
    from irb140.cosim import overrides_by_unit
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario, shipped_path
    from irb140.strict_json import dumps
    from irb140.study.cases import RESULT_COLUMNS
    from irb140.study.store import ResultStore
    from irb140.study.uncertainty import draw

    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 1:
        raise StudyError(f"samples = {samples!r}: must be a whole number, at least 1")
    loop = _loop_options(options)
    file = shipped_path(scenario)
    planned = plan(load_scenario(file)).scenario  # it must plan before any case runs
    text = file.read_text(encoding="utf-8")
    ranges, source = _ranges(file, uncertainty)
    drawn = [draw(ranges, seed, i) for i in range(samples)]
    _refuse_drawn_overrides(loop.overrides, drawn[0].overrides())
    fmus, shared = _prepared_fmus(fmu_dir, workers, scheduler)
    overrides_by_unit(dataclasses.replace(loop, overrides=loop.overrides + drawn[0].overrides()), fmus)
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    description = {
        "scenario": planned.name,
        "scenario_sha256": hashlib.sha256(text.encode()).hexdigest(),
        "samples": samples,
        "seed": seed,
        "uncertainty": ranges.as_dict(),
        "controller": loop.controller,
        "engine": loop.engine,
    } | _other_options(options, ("engine", "controller"))
    store = ResultStore(
        folder,
        "robustness",
        description,
        ["case", *drawn[0].as_row(), *RESULT_COLUMNS],
        resume=resume,
        restart=restart,
    )
    todo, keep = _sample_cases(drawn, store, text, planned.name, loop, shared)
    outcome, parquet = _run("robustness", store, todo, keep, shared, workers, scheduler, progress)
    rows = store.rows()
    summary = {
        "scenario": planned.name,
        "controller": loop.controller,
        "seed": seed,
        "uncertainty_from": source,
        "uncertainty": ranges.as_dict(),
    } | summarise(rows, samples)
    summary |= {
        "workers": outcome.workers,
        "wall_time_s": outcome.wall_time_s,
        "missing": outcome.missing,
        "csv": str(store.csv_path),
        "parquet": str(parquet) if parquet else None,
    }
    (folder / "robustness.json").write_text(dumps(summary) + "\n")
    if plot and rows:
        title = f"{planned.name}, {loop.controller} controller: {len(rows)} samples, seed {seed}"
        _plot_robustness(rows, folder, title)
    return Study("robustness", summary, rows, samples, store.csv_path, outcome)


def _sample_cases(drawn: list, store, text: str, name: str, loop, shared: str | None):
    """The samples still to run as closed-loop cases, and how a finished one is kept."""
    from irb140.study.cases import ClosedLoopCase

    todo = [
        (
            s.index,
            ClosedLoopCase(text, name, dataclasses.replace(loop, overrides=loop.overrides + s.overrides()), shared),
        )
        for s in drawn
        if s.index not in store.done
    ]
    by_index = {s.index: s for s in drawn}

    def keep(index: int, result: dict) -> None:
        store.append({"case": index} | by_index[index].as_row() | result)

    return todo, keep


def _ranges(scenario: pathlib.Path, uncertainty: dict | str | pathlib.Path | None):
    """The study's :class:`~irb140.study.uncertainty.Uncertainty` and where it came from."""
    from irb140.study.uncertainty import parse_uncertainty

    if isinstance(uncertainty, dict):
        return parse_uncertainty(uncertainty, "uncertainty"), "the given table"
    table, source = uncertainty_table(scenario, uncertainty)
    field = "uncertainty" if uncertainty is None else f"{uncertainty}: uncertainty"
    return parse_uncertainty(table, field), source


def _refuse_drawn_overrides(given: tuple, drawn: tuple) -> None:
    taken = {(unit, name) for unit, name, _ in drawn}
    for unit, name, _ in given:
        if (unit, name) in taken:
            raise StudyError(f"set {unit}.{name}: drawn by the study's uncertainty; give its range there instead")


def _plot_robustness(rows: list[dict], out: pathlib.Path, title: str) -> None:
    """Histograms of the period, the deviation and the peak torque over the samples."""
    from irb140.plotting import plot_histograms

    plot_histograms(
        rows,
        [
            ("period_s", "period (s)"),
            ("max_task_error_m", "max deviation from the path (m)"),
            ("peak_torque_Nm", "peak |torque| (N m)"),
        ],
        out / "robustness.png",
        title=title,
    )

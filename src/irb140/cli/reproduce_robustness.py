"""The robustness study of ``irb140 reproduce --only robustness``.

The twelve thesis cases (the thesis's splines) and the twelve optimal cases,
each nominal and under each perturbation of :data:`PERTURBATIONS` (one at a
time, set on the plant or the sensor unit and unknown to the controller),
for the orbital controller and the PD controller; and the optimal cases
planned with torque limits, simulated with the plant's actuators limited to
them, with and without a planning margin. Every run goes through the FMUs.
"""

from __future__ import annotations

import functools
import math
import os
import pathlib
import tomllib

from irb140.cli.report import Section
from irb140.cli.reproduce_parts import Run
from irb140.model.parameters import COULOMB
from irb140.reference import CASES, PATHS
from irb140.study.cases import went_as_planned

#: Encoder quantisation of the study: 2 pi / 2^20 rad (a 20-bit encoder on the joint).
ENCODER_RESOLUTION = 2.0 * math.pi / 2**20

#: Perturbation name -> unit parameters (``UNIT.NAME``, value text).
PERTURBATIONS: dict[str, tuple[tuple[str, str, str], ...]] = {
    "nominal": (),
    "payload 6 kg": (("plant", "payload", "6"),),
    "inertia x0.8": (("plant", "inertia_scale", "0.8"),),
    "inertia x1.25": (("plant", "inertia_scale", "1.25"),),
    "Coulomb +30%": tuple(("plant", f"coulomb{i + 1}", repr(1.3 * c)) for i, c in enumerate(COULOMB)),
    "Coulomb -30%": tuple(("plant", f"coulomb{i + 1}", repr(0.7 * c)) for i, c in enumerate(COULOMB)),
    "encoder + noise": (
        ("sensor", "resolution", repr(ENCODER_RESOLUTION)),
        ("sensor", "noise_q", "1e-4"),
        ("sensor", "noise_qd", "1e-2"),
        ("sensor", "seed", "1"),
    ),
}

#: Torque limits of the actuator-limited optimal cases (N m), and the planning margins compared.
TORQUE_LIMITS = (300.0, 600.0, 150.0)
MARGINS = (1.0, 0.9)
CONTROLLERS = ("orbital", "pd")

#: The loop-delay table (orbital controller): cases, masters, the sensor unit's delay (samples)
#: and an unknown payload (kg).
DELAY_CASES = ("thesis/hc-s", "thesis/vc-s", "thesis/sl-s", "optimal/hc-s")
DELAY_MODES = ("gauss-seidel", "jacobi")
DELAY_STEPS = (0, 1, 2, 3)
DELAY_PAYLOADS = (0.0, 6.0)


def delay_label(mode: str, steps: int, payload: float) -> str:
    """The perturbation name of a loop-delay run."""
    return f"{mode}, sensor delay {steps}" + (f", payload {payload:g} kg" if payload else "")


def zero_start(case: str) -> bool:
    """The thesis's s and v columns start from rest (f and r start at the boundary velocity)."""
    return case.rsplit("-", 1)[-1] in ("s", "v")


def _shipped(folder: str, name: str) -> str:
    from irb140.scenario import shipped_scenario_text

    return shipped_scenario_text(name, folder)


def torque_limited_text(name: str, margin: float) -> str:
    """An optimal case's scenario with :data:`TORQUE_LIMITS` (and the margin) added to its limits."""
    import tomli_w

    data = tomllib.loads(_shipped("optimal", name))
    limits = data.setdefault("limits", {})
    limits["tau_max"] = list(TORQUE_LIMITS)
    if margin != 1.0:
        limits["margin"] = margin
    data["name"] = f"{name} tau-limited margin {margin:g}"
    return tomli_w.dumps(data)


def _names(only: tuple[str, ...] | None) -> list[str]:
    return [f"{path}-{case}" for path in PATHS for case in CASES if only is None or f"{path}-{case}" in only]


def study_cases(only: tuple[str, ...] | None = None) -> list[dict]:
    """Every run of the study: case, scenario text, controller, perturbation and its overrides.

    Parameters
    ----------
    only : tuple of str, optional
        Case names (``hc-s``, ...) to keep; all twelve by default.
    """
    runs = []
    for folder in ("thesis", "optimal"):
        for name in _names(only):
            text = _shipped(folder, name)
            for controller in CONTROLLERS:
                for label, overrides in PERTURBATIONS.items():
                    runs.append(
                        {
                            "case": f"{folder}/{name}",
                            "text": text,
                            "controller": controller,
                            "perturbation": label,
                            "overrides": overrides,
                        }
                    )
    names = set(_names(only))
    for case in DELAY_CASES:
        if case.split("/")[1] not in names:
            continue
        text = _shipped(*case.split("/"))
        for mode in DELAY_MODES:
            for payload in DELAY_PAYLOADS:
                for steps in DELAY_STEPS:
                    overrides = (("sensor", "delay_steps", str(steps)),) if steps else ()
                    overrides += (("plant", "payload", f"{payload:g}"),) if payload else ()
                    runs.append(
                        {
                            "case": case,
                            "text": text,
                            "controller": "orbital",
                            "perturbation": delay_label(mode, steps, payload),
                            "overrides": overrides,
                            "mode": mode,
                        }
                    )
    for name in _names(only):
        for margin in MARGINS:
            runs.append(
                {
                    "case": f"optimal/{name}",
                    "text": torque_limited_text(name, margin),
                    "controller": "orbital",
                    "perturbation": f"tau-limited, margin {margin:g}",
                    "overrides": (),
                }
            )
    return runs


def run_study(
    engine: str, fmu_dir: pathlib.Path, workers: int | None = None, progress=None, only: tuple[str, ...] | None = None
) -> list[dict]:
    """Run every case of :func:`study_cases` as Dask tasks on a local cluster; results in the cases' order.

    Raises
    ------
    IRB140Error
        When the study was interrupted or lost cases (nothing partial is reported).
    """
    from irb140.cosim import SimOptions
    from irb140.errors import IRB140Error
    from irb140.provenance import source_digest
    from irb140.study.cases import ClosedLoopCase, run_closed_loop, warm_up
    from irb140.study.runner import run_cases
    from irb140_fmus.build import ensure_built

    ensure_built(fmu_dir)
    jobs = study_cases(only)
    tasks = [
        (
            k,
            ClosedLoopCase(
                job["text"],
                job["case"],
                SimOptions(
                    engine=engine,
                    controller=job["controller"],
                    overrides=job["overrides"],
                    mode=job.get("mode", "gauss-seidel"),
                ),
                str(fmu_dir),
                {key: job[key] for key in ("case", "controller", "perturbation")},
            ),
        )
        for k, job in enumerate(jobs)
    ]
    results: list[dict | None] = [None] * len(jobs)

    def keep(index: int, result: dict) -> None:
        results[index] = result

    outcome = run_cases(
        run_closed_loop,
        tasks,
        keep,
        workers=min(workers or os.cpu_count() or 1, len(jobs)),
        progress=progress,
        study_key="robustness-table",
        warm_up=functools.partial(warm_up, str(fmu_dir)),
        expect=source_digest(),
    )
    if outcome.interrupted or outcome.missing:
        raise IRB140Error(f"the robustness study stopped with {len(outcome.missing)} of {len(jobs)} runs missing")
    return results  # type: ignore[return-value]


def nested(results: list[dict]) -> dict:
    """``{case: {controller: {perturbation: numbers}}}`` for the JSON output."""
    out: dict = {}
    for r in results:
        cell = {k: v for k, v in r.items() if k not in ("case", "controller", "perturbation")}
        out.setdefault(r["case"], {}).setdefault(r["controller"], {})[r["perturbation"]] = cell
    return out


def worst_cases(results: list[dict]) -> list[dict]:
    """Per controller and perturbation: the goals' numbers at their worst over the cases.

    For each: runs that did not complete, the largest deviation from the path on
    zero-start cases, the largest rise of a boundary-start case's deviation over its
    nominal run, the largest period change against the nominal run, and the largest
    peak torque against the nominal run.
    """
    nominal = {(r["case"], r["controller"]): r for r in results if r["perturbation"] == "nominal"}
    rows = []
    for controller in CONTROLLERS:
        labels = [label for label in PERTURBATIONS] + (
            [f"tau-limited, margin {m:g}" for m in MARGINS] if controller == "orbital" else []
        )
        for label in labels:
            runs = [r for r in results if r["controller"] == controller and r["perturbation"] == label]
            if not runs:
                continue
            failed = [r for r in runs if not went_as_planned(r)]
            zero = [r.get("max_task_error_m", math.nan) for r in runs if zero_start(r["case"])]
            rise, period_change, torque_ratio = [], [], []
            for r in runs:
                base = nominal.get((r["case"], controller))
                if base is None or r.get("period_s") is None or base.get("period_s") is None:
                    continue
                if not zero_start(r["case"]) and None not in (r.get("max_task_error_m"), base.get("max_task_error_m")):
                    rise.append(r["max_task_error_m"] - base["max_task_error_m"])
                if label.startswith("tau-limited"):
                    continue
                period_change.append(r["period_s"] / base["period_s"] - 1.0)
                torque_ratio.append(r["peak_torque_Nm"] / base["peak_torque_Nm"])
            rows.append(
                {
                    "controller": controller,
                    "perturbation": label,
                    "runs": len(runs),
                    "not_completed": len(failed),
                    "not_completed_cases": [f"{r['case']} ({r['status']})" for r in failed],
                    "max_zero_start_deviation_m": _max(zero),
                    "max_boundary_start_deviation_rise_m": _max(rise),
                    "max_period_change": _max([abs(v) for v in period_change]),
                    "max_peak_torque_ratio": _max(torque_ratio),
                }
            )
    return rows


def _max(values) -> float:
    finite = [v for v in values if v is not None and math.isfinite(v)]
    return max(finite) if finite else math.nan


def _mm(value) -> str:
    return "-" if value is None or not math.isfinite(value) else f"{value * 1e3:.2f}"


def tables(results: list[dict]) -> list:
    """The study's tables: the worst case per perturbation, then every run's deviation per controller."""
    from irb140.cli.report import Table

    rows = []
    for w in worst_cases(results):
        rows.append(
            [
                w["controller"],
                w["perturbation"],
                f"{w['runs'] - w['not_completed']}/{w['runs']}",
                _mm(w["max_zero_start_deviation_m"]),
                _mm(w["max_boundary_start_deviation_rise_m"]),
                "-" if not math.isfinite(w["max_period_change"]) else f"{w['max_period_change']:.1%}",
                "-" if not math.isfinite(w["max_peak_torque_ratio"]) else f"{w['max_peak_torque_ratio']:.2f}",
            ]
        )
    out = [
        Table(
            "The worst case per perturbation (through the FMUs)",
            [
                "controller",
                "perturbation",
                "completed",
                "zero-start max deviation (mm)",
                "boundary-start rise over nominal (mm)",
                "max period change vs nominal",
                "max peak torque / nominal",
            ],
            rows,
        )
    ]
    labels = list(PERTURBATIONS)
    for controller in CONTROLLERS:
        by_case: dict = {}
        for r in results:
            if r["controller"] == controller and r["perturbation"] in PERTURBATIONS:
                by_case.setdefault(r["case"], {})[r["perturbation"]] = r
        body = []
        for case, cells in by_case.items():
            row = [case]
            for label in labels:
                r = cells.get(label, {})
                text = _mm(r.get("max_task_error_m"))
                row.append(text if r.get("status") == "completed" else f"**{r.get('status', '?')}** {text}")
            body.append(row)
        out.append(Table(f"{controller} controller: max deviation from the path (mm)", ["case"] + labels, body))
    return out + delay_tables(results)


def delay_tables(results: list[dict]) -> list:
    """The loop-delay table: per case and master, the deviation for each sensor delay, without
    and with an unknown payload (a cell in bold where the run did not go as planned)."""
    from irb140.cli.report import Table

    by_label = {(r["case"], r["perturbation"]): r for r in results if r["controller"] == "orbital"}
    body = []
    for case in DELAY_CASES:
        for mode in DELAY_MODES:
            cells = [by_label.get((case, delay_label(mode, d, m))) for m in DELAY_PAYLOADS for d in DELAY_STEPS]
            if not any(cells):
                continue
            row = [case, mode]
            for r in cells:
                text = _mm(None if r is None else r.get("max_task_error_m"))
                planned = r is not None and went_as_planned(r)
                row.append(text if planned else f"**{'?' if r is None else r['status']}** {text}")
            body.append(row)
    if not body:
        return []
    steps = [f"d = {d}" for d in DELAY_STEPS]
    header = ["case", "master", *steps, *(f"{s}, {m:g} kg payload" for m in DELAY_PAYLOADS[1:] for s in steps)]
    return [Table("Loop delay: max deviation from the path (mm), sensor delay d samples", header, body)]


#: Columns of ``robustness.csv``, one row per run.
CSV_KEYS = (
    "case",
    "controller",
    "perturbation",
    "status",
    "as_planned",
    "period_s",
    "planned_period_s",
    "max_task_error_m",
    "max_joint_error_rad",
    "peak_torque_Nm",
    "peak_joint_speed_ratio",
    "message",
)


def csv_table(results: list[dict]) -> tuple[list[str], list[list]]:
    """Header and rows of ``robustness.csv``: one row per run."""
    return list(CSV_KEYS), [[r.get(k, "") for k in CSV_KEYS] for r in results]


def plot(runs: list[dict], file: pathlib.Path) -> None:
    """``robustness.png``: the deviation per case and perturbation, one panel per controller."""
    from irb140.plotting import plot_robustness

    cases = list(dict.fromkeys(r["case"] for r in runs))
    labels = list(PERTURBATIONS)
    deviations: dict = {c: {} for c in CONTROLLERS}
    statuses: dict = {c: {} for c in CONTROLLERS}
    for r in runs:
        if r["perturbation"] in PERTURBATIONS:
            deviations[r["controller"]][(r["case"], r["perturbation"])] = r.get("max_task_error_m")
            statuses[r["controller"]][(r["case"], r["perturbation"])] = r["status"]
    plot_robustness(cases, labels, deviations, statuses, file)


def section(run: Run, progress) -> Section:
    """The robustness study (model error, sensing, limits) as Dask tasks."""
    from irb140.cosim import default_fmu_dir

    runs = run_study(run.engine, run.fmu_dir or default_fmu_dir(), run.workers, progress, run.cases)
    worst = worst_cases(runs)
    made = tables(runs)
    if run.out is not None:
        plot(runs, run.out / "robustness.png")
    notes = []
    for controller in CONTROLLERS:
        mine = [w for w in worst if w["controller"] == controller]
        total = sum(w["runs"] for w in mine)
        failed = sum(w["not_completed"] for w in mine)
        deviations = [w["max_zero_start_deviation_m"] for w in mine if math.isfinite(w["max_zero_start_deviation_m"])]
        notes.append(
            f"{controller}: {total - failed} of {total} runs complete; the largest zero-start deviation over "
            f"every perturbation is {max(deviations) * 1e3:.2f} mm."
            if deviations
            else f"{controller}: {total - failed} of {total} runs complete."
        )
    header, csv_rows = csv_table(runs)
    return Section(
        "robustness",
        "Robustness: model error, sensing and actuator limits",
        "Beyond the thesis: each case under a perturbed plant (payload, inertia, friction), a sensor "
        "(quantisation, noise) and torque limits, for the orbital controller and a PD baseline.",
        {"cases": nested(runs), "worst": worst},
        tables=made,
        notes=notes,
        figures=[("Max deviation from the path per case and perturbation", "robustness.png")] if run.out else [],
        csv={"robustness.csv": (header, csv_rows)},
    )

"""One closed-loop case of a study, as a Dask task runs it on a worker.

A worker builds (or finds current) the FMUs once, in its own cache, and keeps them, their
extracted folders and model descriptions (:mod:`irb140_orchestrator.units`) and the plans of the
scenario texts it has seen (:func:`irb140.planning.plans.plan_text`, which the trajectory unit shares
in-process) for the cases that follow: per case only the loop itself, the unit instances and
the plan of a new scenario text remain.
"""

from __future__ import annotations

import math
import pathlib
import time
from dataclasses import dataclass, field

from irb140.cosim import SimOptions

#: Per worker process: FMU folder -> the FMUs built there.
_FMUS: dict[str, dict[str, pathlib.Path]] = {}


@dataclass(frozen=True)
class ClosedLoopCase:
    """What a worker needs to run one case.

    Attributes
    ----------
    text : str
        The scenario (TOML).
    name : str
        Its name when the text has none.
    options : SimOptions
        Controller, engine, timing and parameter overrides.
    fmu_dir : str or None
        Where the FMUs are (a local cluster shares the client's); None: the worker's own cache
        (``$IRB140_FMU_DIR`` or ``~/.cache/irb140-topp/fmus``), built there once.
    extra : dict
        Returned with the result unchanged (e.g. a Monte Carlo sample's values).
    """

    text: str
    name: str
    options: SimOptions
    fmu_dir: str | None = None
    extra: dict = field(default_factory=dict)


def worker_fmus(fmu_dir: str | None) -> dict[str, pathlib.Path]:
    """The FMUs of a folder, built if needed, once per process."""
    from irb140.cosim import default_fmu_dir
    from irb140_fmus.build import ensure_built

    folder = fmu_dir or str(default_fmu_dir())
    fmus = _FMUS.get(folder)
    if fmus is None or not all(p.exists() for p in fmus.values()):
        fmus = _FMUS[folder] = ensure_built(folder)
    return fmus


def warm_up(fmu_dir: str | None) -> str:
    """Prepare a worker for its cases: the FMUs (built if needed), the modules a case imports.

    Returns
    -------
    str
        The digest of the worker's library sources (:func:`irb140.provenance.source_digest`): a
        study refuses workers whose library differs from the client's.
    """
    from irb140.control.gains import feedback_design
    from irb140.cosim import build_system, run_system, summary  # noqa: F401
    from irb140.model.parameters import SAMPLE_TIME
    from irb140.path import transitions  # noqa: F401
    from irb140.sim import analysis  # noqa: F401
    from irb140_orchestrator.master import run  # noqa: F401
    from irb140_orchestrator.units import extracted, read_description

    for name, fmu in worker_fmus(fmu_dir).items():
        read_description(fmu, name)  # parsed and extracted once per process, kept for every case
        extracted(fmu, name)
    feedback_design(SAMPLE_TIME)  # imports python-control
    from irb140.provenance import source_digest

    return source_digest()


#: The columns a case reports (besides the study's own).
RESULT_COLUMNS = (
    "status",
    "completed",
    "as_planned",
    "reached_end",
    "tracking_failed",
    "period_s",
    "planned_period_s",
    "max_joint_error_rad",
    "max_task_error_m",
    "max_deviation_from_original_path_m",
    "peak_torque_Nm",
    "peak_joint_speed_ratio",
    "steps",
    "loop_time_s",
    "case_time_s",
    "message",
)


def went_as_planned(row: dict) -> bool:
    """A study row's run did what its plan asked (``as_planned``: completed, or only the joint speed
    excess the plan itself asks for; a row written before that column, ``completed``)."""
    return bool(row.get("as_planned", row.get("completed")))


def run_closed_loop(case: ClosedLoopCase) -> dict:
    """Plan, build and run one case; its metrics (a failure is a result: ``status = "error"``)."""
    from irb140.cosim import build_system, run_system, summary
    from irb140.planning.plans import plan_text

    start = time.perf_counter()
    try:
        fmus = worker_fmus(case.fmu_dir)
        planned = plan_text(case.text, case.name)
        sim = run_system(build_system(case.text, planned, fmus, case.options), planned, case.options)
        data = summary(sim, planned)
        out = {key: data.get(key) for key in RESULT_COLUMNS if key in data}
        out["peak_torque_Nm"] = max(data["peak_torque_Nm"])
        out["peak_torque_by_joint_Nm"] = data["peak_torque_Nm"]
        out["loop_time_s"] = data["wall_time_s"]
    except Exception as err:  # noqa: BLE001 - a failed case is a result, not a crash of the study
        out = {"status": "error", "completed": False, "as_planned": False, "message": f"{type(err).__name__}: {err}"}
    out["case_time_s"] = time.perf_counter() - start
    for key, value in list(out.items()):
        if isinstance(value, float) and not math.isfinite(value):
            out[key] = None
    return out | case.extra

"""The IRB140 closed loop as a co-simulation: build the system, run it, keep its results.

This is the application layer: it knows the units' variable names (their
contract) and the domain library, and hands a system description to the
FMI master in :mod:`orchestrator`.
"""

from __future__ import annotations

import csv
import json
import math
import os
import pathlib
from dataclasses import dataclass

import numpy as np

from ..analysis import RunMetrics, Trace, metrics
from ..errors import IRB140Error
from ..gains import GainDesign, gains_for_plan
from ..motion import segments_of, start_configuration
from ..parameters import SAMPLE_TIME
from ..planning import Plan

CONTROLLERS = {"orbital": "controller", "pd": "pd_controller"}
TRAJ_OUT = [f"q_ref{i}" for i in (1, 2, 3)] + [f"qd_ref{i}" for i in (1, 2, 3)] + [f"qdd_ref{i}" for i in (1, 2, 3)]


def default_fmu_dir() -> pathlib.Path:
    """Where built FMUs are cached: ``$IRB140_FMU_DIR`` or ``~/.cache/irb140-topp/fmus``."""
    env = os.environ.get("IRB140_FMU_DIR")
    if env:
        return pathlib.Path(env)
    base = pathlib.Path(os.environ.get("XDG_CACHE_HOME", pathlib.Path.home() / ".cache"))
    return base / "irb140-topp" / "fmus"


def connections() -> list[str]:
    """The thesis's Fig. 5.1 wiring: plant -> trajectory -> controller -> plant."""
    out = []
    for i in (1, 2, 3):
        out += [
            f"plant.q{i} -> trajectory.q{i}",
            f"plant.qd{i} -> trajectory.qd{i}",
            f"plant.q{i} -> controller.q{i}",
            f"plant.qd{i} -> controller.qd{i}",
            f"trajectory.q_ref{i} -> controller.q_ref{i}",
            f"trajectory.qd_ref{i} -> controller.qd_ref{i}",
            f"trajectory.qdd_ref{i} -> controller.qdd_ref{i}",
            f"controller.tau{i} -> plant.tau{i}",
        ]
    return out


@dataclass(frozen=True)
class SimOptions:
    """Options of a closed-loop simulation.

    Attributes
    ----------
    engine : {"fmu", "direct"}
    mode : {"gauss-seidel", "jacobi"}
    controller : {"orbital", "pd"}
    initial_velocity : {"rest", "reference"}
        Start at rest (the thesis) or with the reference velocity.
    friction : bool
        Friction in the plant (and its compensation in the controller).
    model_scale : float
        Scale on the controller's model estimates.
    gain_scale : float
        Scale on the LQR gains (robustness studies).
    stop_time : float or None
        Default: twice the planned period plus one second.
    """

    engine: str = "fmu"
    mode: str = "gauss-seidel"
    controller: str = "orbital"
    initial_velocity: str = "rest"
    friction: bool = True
    model_scale: float = 1.0
    gain_scale: float = 1.0
    stop_time: float | None = None


def build_system(scenario_text: str, plan: Plan, fmus: dict, design: GainDesign, options: SimOptions) -> dict:
    """System description (as a dict for :func:`orchestrator.system_from_dict`)."""
    if options.controller not in CONTROLLERS:
        raise IRB140Error(f"--controller {options.controller!r}: must be one of {', '.join(CONTROLLERS)}")
    if not (options.gain_scale >= 0.0 and options.model_scale > 0.0):
        raise IRB140Error(
            f"--gain-scale {options.gain_scale!r} must be >= 0 and --model-scale {options.model_scale!r} > 0"
        )
    if options.initial_velocity not in ("rest", "reference"):
        raise IRB140Error(f"initial velocity {options.initial_velocity!r}: must be 'rest' or 'reference'")
    q0, qd0 = start_configuration(segments_of(plan))
    if options.initial_velocity == "rest":
        qd0 = (0.0, 0.0, 0.0)
    plant = {f"q0_{i + 1}": q0[i] for i in range(3)} | {f"qd0_{i + 1}": qd0[i] for i in range(3)}
    plant["friction"] = options.friction
    controller: dict = {"friction_compensation": options.friction, "model_scale": options.model_scale}
    if options.controller == "orbital":
        for i in range(3):
            controller[f"kp{i + 1}"] = design.gains.kp[i] * options.gain_scale
            controller[f"kd{i + 1}"] = design.gains.kd[i] * options.gain_scale
    stop = options.stop_time if options.stop_time is not None else 2.0 * plan.period + 1.0
    return {
        "step": SAMPLE_TIME,
        "stop_time": stop,
        "stop_when": "trajectory.done",
        "mode": options.mode,
        "units": [
            {"name": "trajectory", "fmu": str(fmus["trajectory"]), "parameters": {"scenario": scenario_text}},
            {"name": "controller", "fmu": str(fmus[CONTROLLERS[options.controller]]), "parameters": controller},
            {"name": "plant", "fmu": str(fmus["plant"]), "parameters": plant},
        ],
        "connections": connections(),
        "guards": [{"variable": f"plant.q{i}", "abs_max": 50.0} for i in (1, 2, 3)]
        + [{"variable": f"plant.qd{i}", "abs_max": 100.0} for i in (1, 2, 3)],
    }


@dataclass
class Simulation:
    """A finished closed-loop run and its metrics."""

    result: object  # orchestrator.RunResult
    trace: Trace
    metrics: RunMetrics
    design: GainDesign
    system: dict
    options: SimOptions


def trace_of(result) -> Trace:
    """The signals the metrics need, from a master's recording."""
    data = np.array(result.rows, dtype=float) if result.rows else np.zeros((0, len(result.names)))
    col = {name: k for k, name in enumerate(result.names)}

    def cols(names):
        return data[:, [col[n] for n in names]] if len(data) else np.zeros((0, len(names)))

    return Trace(
        time=data[:, col["time"]] if len(data) else np.zeros(0),
        q=cols([f"plant.q{i}" for i in (1, 2, 3)]),
        q_ref=cols([f"trajectory.q_ref{i}" for i in (1, 2, 3)]),
        s=data[:, col["trajectory.s"]] if len(data) else np.zeros(0),
        segment=data[:, col["trajectory.segment"]].astype(int) if len(data) else np.zeros(0, int),
        done=data[:, col["trajectory.done"]] > 0.5 if len(data) else np.zeros(0, bool),
    )


def simulate(scenario_text: str, plan: Plan, options: SimOptions, fmu_dir: pathlib.Path | None = None) -> Simulation:
    """Run the closed loop of a planned scenario through the co-simulation units."""
    from fmus.build import ensure_built
    from orchestrator import run, system_from_dict

    fmus = ensure_built(fmu_dir or default_fmu_dir())
    design = gains_for_plan(plan, SAMPLE_TIME)
    system = build_system(scenario_text, plan, fmus, design, options)
    result = run(system_from_dict(system), engine=options.engine)
    trace = trace_of(result)
    return Simulation(result, trace, metrics(trace, plan), design, system, options)


RESULT_COLUMNS = (
    [("time", "time")]
    + [(f"q{i}", f"plant.q{i}") for i in (1, 2, 3)]
    + [(f"qd{i}", f"plant.qd{i}") for i in (1, 2, 3)]
    + [(n, f"trajectory.{n}") for n in TRAJ_OUT]
    + [(f"tau{i}", f"controller.tau{i}") for i in (1, 2, 3)]
    + [("s", "trajectory.s"), ("sd", "trajectory.sd"), ("segment", "trajectory.segment"), ("done", "trajectory.done")]
)


def write_results(out: pathlib.Path, sim: Simulation) -> None:
    """``results.csv`` (the thesis signals), ``recording.csv`` (every output) and ``summary.json``."""
    res = sim.result
    col = {name: k for k, name in enumerate(res.names)}
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c for c, _ in RESULT_COLUMNS])
        for row in res.rows:
            w.writerow([repr(row[col[src]]) for _, src in RESULT_COLUMNS])
    with open(out / "recording.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(res.names)
        for row in res.rows:
            w.writerow([repr(v) for v in row])


def summary(sim: Simulation, plan: Plan) -> dict:
    """JSON-ready summary of a run."""
    res, m = sim.result, sim.metrics
    sim_time = res.steps * res.step
    return {
        "scenario": plan.scenario.name,
        "completed": res.completed,
        "reached_end": bool(len(sim.trace.done) and sim.trace.done[-1]),
        "message": res.message,
        "period_s": m.period,
        "planned_period_s": plan.period,
        "max_joint_error_rad": m.max_joint_error,
        "max_joint_error_by_joint_rad": list(m.joint_error_by_joint),
        "max_task_error_m": m.max_task_error,
        "max_deviation_from_original_path_m": m.max_original_deviation,
        "tracking_failed": m.tracking_failed(),
        "peak_torque_Nm": _peak_torques(res),
        "connections": [
            {"after_segment": c.after, "corner_angle_deg": math.degrees(c.corner_angle), "gap_m": c.gap, "rounded": c.rounded}
            for c in plan.scenario.connections
        ],
        "transitions": [
            {"radius_m": seg.segment.transition.arc.radius,
             "corner_angle_deg": math.degrees(seg.segment.transition.corner_angle),
             "turn_deg": math.degrees(seg.segment.transition.arc.s_range[1]),
             "geometric_deviation_m": seg.segment.transition.max_deviation}
            for seg in plan.segments if seg.segment.transition is not None
        ],
        "segments": [
            {"index": k, "path": seg.segment.path_label, "s_range": [seg.segment.s_start, seg.segment.s_end],
             "period_s": p, "planned_period_s": seg.period}
            for k, (seg, p) in enumerate(zip(plan.segments, m.segment_periods))
        ],
        "sim_time_s": sim_time,
        "wall_time_s": res.wall_time_s,
        "real_time_factor": sim_time / res.wall_time_s if res.wall_time_s > 0 else None,
        "steps": res.steps,
        "engine": sim.options.engine,
        "mode": sim.options.mode,
        "controller": sim.options.controller,
        "gains": {"kp": list(sim.design.gains.kp), "kd": list(sim.design.gains.kd)},
        "order": res.order,
    }


def _peak_torques(res) -> list[float]:
    """Largest |tau_i| of a recorded run (N m)."""
    cols = [res.names.index(f"controller.tau{i}") for i in (1, 2, 3)]
    return [max((abs(row[c]) for row in res.rows), default=math.nan) for c in cols]


def write_summary(out: pathlib.Path, data: dict) -> None:
    """Write ``summary.json``."""
    (out / "summary.json").write_text(json.dumps(data, indent=2, default=float) + "\n")

"""The IRB140 closed loop as a co-simulation: build the system, run it, keep its results.

This is the application layer: it knows the units' variable names (their
contract) and the domain library, and hands a system description to the
FMI master in :mod:`orchestrator`. The sensor unit enters the system only
when one of its parameters is set (``--set sensor.noise_q=1e-4``): the
nominal loop reads the plant directly.
"""

from __future__ import annotations

import csv
import math
import os
import pathlib
import re
from dataclasses import dataclass

import numpy as np

from irb140.control.controllers import MAX_DELAY_STEPS, TIMINGS
from irb140.control.gains import feedback_design, pd_gains_for_plan
from irb140.control.motion import segments_of, start_configuration
from irb140.errors import IRB140Error
from irb140.model.parameters import Q_MAX, Q_MIN, SAMPLE_TIME
from irb140.planning.plans import Plan
from irb140.sim.analysis import (
    TRACKING_THRESHOLD,
    RunMetrics,
    Status,
    Trace,
    as_planned,
    limit_excess,
    metrics,
    run_status,
)
from irb140.strict_json import dumps

CONTROLLERS = {"orbital": "controller", "pd": "pd_controller"}
TRAJ_OUT = [f"q_ref{i}" for i in (1, 2, 3)] + [f"qd_ref{i}" for i in (1, 2, 3)] + [f"qdd_ref{i}" for i in (1, 2, 3)]

#: Exit codes of ``simulate``.
EXIT_CODES = {
    Status.COMPLETED: 0,
    Status.TRACKING_FAILED: 1,
    Status.NOT_REACHED: 1,
    Status.JOINT_LIMIT: 1,
    Status.LIMITS_EXCEEDED: 1,
    Status.DIVERGED: 3,
    Status.UNIT_FAILED: 3,
    Status.INTERRUPTED: 130,
}

_OVERRIDE = re.compile(r"^\s*([A-Za-z_]\w*)\.([A-Za-z_]\w*)\s*=(.*)$")


def default_fmu_dir() -> pathlib.Path:
    """Where built FMUs are cached: ``$IRB140_FMU_DIR``, or ``~/.cache/irb140-topp/fmus/<environment>``
    (one folder per Python environment: a Python unit records the environment it was built in)."""
    env = os.environ.get("IRB140_FMU_DIR")
    if env:
        return pathlib.Path(env)
    from irb140_fmus.build import environment_key

    base = pathlib.Path(os.environ.get("XDG_CACHE_HOME", pathlib.Path.home() / ".cache"))
    return base / "irb140-topp" / "fmus" / environment_key()


def connections(sensor: bool = False) -> list[str]:
    """The thesis's Fig. 5.1 wiring: plant -> trajectory -> controller -> plant (through the sensor, if
    any), and the feed-forward reference from the trajectory unit to the orbital controller."""
    out = []
    for i in (1, 2, 3):
        q, qd = (f"sensor.q_meas{i}", f"sensor.qd_meas{i}") if sensor else (f"plant.q{i}", f"plant.qd{i}")
        if sensor:
            out += [f"plant.q{i} -> sensor.q{i}", f"plant.qd{i} -> sensor.qd{i}"]
        out += [
            f"{q} -> trajectory.q{i}",
            f"{qd} -> trajectory.qd{i}",
            f"{q} -> controller.q{i}",
            f"{qd} -> controller.qd{i}",
            f"trajectory.q_ref{i} -> controller.q_ref{i}",
            f"trajectory.qd_ref{i} -> controller.qd_ref{i}",
            f"trajectory.qdd_ref{i} -> controller.qdd_ref{i}",
            f"controller.tau{i} -> plant.tau{i}",
        ]
    out += [f"trajectory.{name}{i} -> controller.{name}{i}" for name in ("q_ff", "qd_ff", "qdd_ff") for i in (1, 2, 3)]
    return out


def parse_override(text: str) -> tuple[str, str, str]:
    """``"plant.payload=6"`` -> ``("plant", "payload", "6")``.

    Raises
    ------
    IRB140Error
        When the text is not ``UNIT.NAME=VALUE``.
    """
    match = _OVERRIDE.match(text)
    if not match or not match.group(3).strip():
        raise IRB140Error(f"--set {text!r}: expected UNIT.NAME=VALUE, e.g. plant.payload=6")
    return match.group(1), match.group(2), match.group(3).strip()


def typed_value(text: str, kind: str, where: str):
    """Convert an override's text to the FMI type of its variable.

    Raises
    ------
    IRB140Error
        Naming the override and the value.
    """
    if kind == "Real":
        try:
            value = float(text)
        except ValueError:
            raise IRB140Error(f"--set {where}={text}: {text!r} is not a number") from None
        if not math.isfinite(value):
            raise IRB140Error(f"--set {where}={text}: must be a finite number")
        return value
    if kind == "Integer":
        if not re.fullmatch(r"[+-]?\d+", text):
            raise IRB140Error(f"--set {where}={text}: {text!r} is not a whole number")
        return int(text)
    if kind == "Boolean":
        if text.lower() not in ("true", "false", "1", "0"):
            raise IRB140Error(f"--set {where}={text}: {text!r} is not true or false")
        return text.lower() in ("true", "1")
    return text


@dataclass(frozen=True)
class SimOptions:
    """Options of a closed-loop simulation.

    Attributes
    ----------
    engine : {"fmu", "direct"}
    mode : {"gauss-seidel", "jacobi"}
        Master timing; the controller's gains are designed for it.
    controller : {"orbital", "pd"}
    initial_velocity : {"rest", "reference"}
        Start at rest (the thesis) or with the reference velocity.
    friction : bool
        Friction in the plant (and its compensation in the controller).
    model_scale : float
        Scale on the controller's model estimates.
    gain_scale : float
        Scale on the feedback gains (robustness studies).
    stop_time : float or None
        Default: twice the planned period plus one second.
    overrides : tuple of (unit, name, text)
        Parameter values of any unit (``--set UNIT.NAME=VALUE``), applied last.
    native : bool
        The native units (the numeric core and the FMI layer, no Python at run time) instead of
        the Python ones; the FMU engine only.
    """

    engine: str = "fmu"
    mode: str = "gauss-seidel"
    controller: str = "orbital"
    initial_velocity: str = "rest"
    friction: bool = True
    model_scale: float = 1.0
    gain_scale: float = 1.0
    stop_time: float | None = None
    overrides: tuple[tuple[str, str, str], ...] = ()
    native: bool = False


#: The engines and master timings a run may use.
ENGINES = ("fmu", "direct")
MODES = TIMINGS


def check_options(options: SimOptions) -> None:
    """Refuse an option out of its range, in one line naming it.

    Raises
    ------
    IRB140Error
    """
    for field, value, allowed in (("engine", options.engine, ENGINES), ("mode", options.mode, MODES)):
        if value not in allowed:
            raise IRB140Error(f"{field} {value!r} must be one of {', '.join(allowed)}")
    if options.controller not in CONTROLLERS:
        raise IRB140Error(f"--controller {options.controller!r}: must be one of {', '.join(CONTROLLERS)}")
    if not (options.gain_scale >= 0.0 and options.model_scale > 0.0):
        raise IRB140Error(
            f"--gain-scale {options.gain_scale!r} must be >= 0 and --model-scale {options.model_scale!r} > 0"
        )
    if options.initial_velocity not in ("rest", "reference"):
        raise IRB140Error(f"initial velocity {options.initial_velocity!r}: must be 'rest' or 'reference'")


def unit_fmus(scenario_text: str, plan: Plan, options: SimOptions, fmu_dir: pathlib.Path | None = None) -> dict:
    """The units' FMUs for a run: the Python ones, or with ``options.native`` the native ones
    (the trajectory unit made for this scenario's plan), built or reused under ``fmu_dir``.

    Raises
    ------
    IRB140Error
        For the native units under the direct engine (which runs the Python units in-process).
    """
    from irb140_fmus.build import ensure_built, ensure_native

    folder = fmu_dir or default_fmu_dir()
    if not options.native:
        return ensure_built(folder)
    if options.engine != "fmu":
        raise IRB140Error(
            f"--native: the {options.engine} engine runs the Python units in-process; "
            "the native units need --engine fmu"
        )
    return ensure_native(folder, scenario_text, segments_of(plan).plan)


def controller_parameters(plan: Plan, options: SimOptions, timing: int = 0, delay_steps: int = 0) -> dict:
    """The controller unit's gains for a plan: the shaped LQR design for the loop's timing (0
    Gauss–Seidel, 1 Jacobi) and measurement delay (samples), or the PD design."""
    if options.controller == "orbital":
        gains = feedback_design(SAMPLE_TIME, timing=TIMINGS[timing], delay_steps=delay_steps).gains
        out: dict = {
            "timing": timing,
            "delay_steps": delay_steps,
            "integral_max": gains.integral_max,
            "tangential_max": gains.tangential_max,
            "position_filter": gains.position_filter,
        }
        for name in ("wp", "wd", "wi"):
            for i, v in enumerate(getattr(gains, name)):
                out[f"{name}{i + 1}"] = v * options.gain_scale
        return out
    pd = pd_gains_for_plan(plan, SAMPLE_TIME).gains
    out = {}
    for i in range(3):
        out[f"kp{i + 1}"] = pd.kp[i] * options.gain_scale
        out[f"kd{i + 1}"] = pd.kd[i] * options.gain_scale
    return out


def overrides_by_unit(options: SimOptions, fmus: dict) -> dict[str, dict]:
    """Typed overrides per unit instance, checked against the units' model descriptions.

    Raises
    ------
    IRB140Error
        For an unknown unit, an unknown parameter or a value of the wrong type.
    """
    from irb140_orchestrator.units import read_description

    out: dict[str, dict] = {}
    names = {
        "trajectory": "trajectory",
        "controller": CONTROLLERS[options.controller],
        "plant": "plant",
        "sensor": "sensor",
    }
    for unit, name, text in options.overrides:
        where = f"{unit}.{name}"
        if unit not in names:
            raise IRB140Error(f"--set {where}={text}: no unit {unit!r} (units: {', '.join(names)})")
        desc = read_description(fmus[names[unit]], unit)
        var = desc.variables.get(name)
        if var is None or var.causality != "parameter":
            known = sorted(v.name for v in desc.variables.values() if v.causality == "parameter")
            raise IRB140Error(
                f"--set {where}={text}: unit {unit} has no parameter {name!r} (parameters: {', '.join(known)})"
            )
        out.setdefault(unit, {})[name] = typed_value(text, var.type, where)
    return out


def build_system(scenario_text: str, plan: Plan, fmus: dict, options: SimOptions) -> dict:
    """System description (as a dict for :func:`irb140_orchestrator.system_from_dict`).

    Raises
    ------
    IRB140Error
        On a bad option or override (one line naming it).
    """
    check_options(options)
    overrides = overrides_by_unit(options, fmus)
    q0, qd0 = start_configuration(segments_of(plan))
    if options.initial_velocity == "rest":
        qd0 = (0.0, 0.0, 0.0)
    plant = {f"q0_{i + 1}": q0[i] for i in range(3)} | {f"qd0_{i + 1}": qd0[i] for i in range(3)}
    plant["friction"] = options.friction
    tau_max = plan.scenario.limits.tau_max
    if tau_max is not None:  # the scenario's torque limits are the actuators'
        plant |= {f"tau_max{i + 1}": float(tau_max[i]) for i in range(3)}
    sensor = "sensor" in overrides
    orbital = options.controller == "orbital"
    # The loop's delay as the controller is told it: from the master's timing and the sensor's
    # delay, unless --set gives the controller's own.
    told = overrides.get("controller", {})
    timing = int(told.get("timing", 1 if options.mode == "jacobi" else 0)) if orbital else 0
    delay = int(told.get("delay_steps", measurement_delay(options.mode, overrides.get("sensor") if sensor else None)))
    if timing not in (0, 1):
        raise IRB140Error(f"controller.timing = {timing}: must be 0 (Gauss-Seidel) or 1 (Jacobi)")
    if orbital and not 0 <= delay <= MAX_DELAY_STEPS:
        raise IRB140Error(
            f"controller.delay_steps = {delay}: must be a whole number of samples from 0 to "
            f"{MAX_DELAY_STEPS} (the sensor's delay, plus one under a Jacobi master)"
        )
    controller: dict = {"friction_compensation": options.friction, "model_scale": options.model_scale}
    controller |= (
        controller_parameters(plan, options, timing, delay) if orbital else controller_parameters(plan, options)
    )
    stop = options.stop_time if options.stop_time is not None else 2.0 * plan.period + 1.0
    trajectory: dict = {"scenario": scenario_text}
    units = [
        {"name": "trajectory", "fmu": str(fmus["trajectory"]), "parameters": trajectory},
        {"name": "controller", "fmu": str(fmus[CONTROLLERS[options.controller]]), "parameters": controller},
        {"name": "plant", "fmu": str(fmus["plant"]), "parameters": plant},
    ]
    if sensor:
        units.append({"name": "sensor", "fmu": str(fmus["sensor"]), "parameters": {}})
    for unit in units:
        unit["parameters"] |= overrides.get(unit["name"], {})
    # Under Jacobi timing every unit with inputs computes its outputs at its step and holds them.
    jacobi = 1 if options.mode == "jacobi" else 0
    for unit in units[:1] + units[1:2] * (not orbital) + units[3:]:
        unit["parameters"].setdefault("timing", jacobi)
    if orbital:
        # The feed-forward reference for where the torque acts, and the actuators' limits.
        trajectory.setdefault("lead_steps", timing + delay)
        for i in (1, 2, 3):
            limit = plant.get(f"tau_max{i}", 0.0)
            if limit:
                controller.setdefault(f"tau_max{i}", limit)
    return {
        "step": SAMPLE_TIME,
        "stop_time": stop,
        "stop_when": ["trajectory.done", "plant.at_limit"],
        "mode": options.mode,
        "units": units,
        "connections": connections(sensor),
        "guards": [{"variable": f"plant.q{i}", "abs_max": 50.0} for i in (1, 2, 3)]
        + [{"variable": f"plant.qd{i}", "abs_max": 100.0} for i in (1, 2, 3)],
    }


def measurement_delay(mode: str, sensor: dict | None) -> int:
    """Samples by which the controller's measurement is late in a system: the sensor unit's own
    ``delay_steps``, and under a Jacobi master the sample a unit between the plant and the
    controller adds (it shows its inputs one step later)."""
    if sensor is None:
        return 0
    return int(sensor.get("delay_steps", 0)) + (1 if mode == "jacobi" else 0)


@dataclass
class Simulation:
    """A finished closed-loop run, its metrics and its outcome."""

    result: object  # irb140_orchestrator.RunResult
    trace: Trace
    metrics: RunMetrics
    system: dict
    options: SimOptions
    status: Status
    message: str
    excess: object = None  # irb140.sim.analysis.LimitExcess or None


def trace_of(result) -> Trace:
    """The signals the metrics need, from a master's recording."""
    data = np.array(result.rows, dtype=float) if result.rows else np.zeros((0, len(result.names)))
    col = {name: k for k, name in enumerate(result.names)}

    def cols(names):
        return data[:, [col[n] for n in names]] if len(data) else np.zeros((0, len(names)))

    def optional(name, kind=float):
        return data[:, col[name]].astype(kind) if name in col and len(data) else None

    def optional3(prefix):
        names = [f"{prefix}{i}" for i in (1, 2, 3)]
        return cols(names) if all(n in col for n in names) else None

    return Trace(
        time=data[:, col["time"]] if len(data) else np.zeros(0),
        q=cols([f"plant.q{i}" for i in (1, 2, 3)]),
        q_ref=cols([f"trajectory.q_ref{i}" for i in (1, 2, 3)]),
        s=data[:, col["trajectory.s"]] if len(data) else np.zeros(0),
        segment=data[:, col["trajectory.segment"]].astype(int) if len(data) else np.zeros(0, int),
        done=data[:, col["trajectory.done"]] > 0.5 if len(data) else np.zeros(0, bool),
        limit_joint=optional("plant.limit_joint", int),
        s_ref=optional("trajectory.s_ref"),
        qd=optional3("plant.qd"),
        tau=optional3("controller.tau"),
        qd_ref=optional3("trajectory.qd_ref"),
    )


def _plant_limits(system: dict) -> tuple[tuple[float, ...], tuple[float, ...]]:
    params = next(u for u in system["units"] if u["name"] == "plant")["parameters"]
    lo = tuple(float(params.get(f"q_min{i}", Q_MIN[i - 1])) for i in (1, 2, 3))
    hi = tuple(float(params.get(f"q_max{i}", Q_MAX[i - 1])) for i in (1, 2, 3))
    return lo, hi


def _tau_max(system: dict) -> tuple[float, ...] | None:
    params = next(u for u in system["units"] if u["name"] == "plant")["parameters"]
    limits = tuple(float(params.get(f"tau_max{i}", 0.0)) for i in (1, 2, 3))
    return limits if any(limits) else None


def excess_of(trace: Trace, plan: Plan, system: dict):
    """The run's worst excess of a joint speed or commanded torque limit (:func:`limit_excess`), or None."""
    if trace.qd is None:
        return None
    return limit_excess(trace.time, trace.qd, plan.scenario.limits.qd_max, trace.tau, _tau_max(system), trace.qd_ref)


def outcome(result, trace: Trace, run_metrics: RunMetrics, system: dict, excess=None) -> tuple[Status, str]:
    """The run's status and a one-line explanation (empty for a completed run)."""
    limit = 0
    limit_time = math.nan
    if trace.limit_joint is not None and len(trace.limit_joint):
        hits = np.flatnonzero(trace.limit_joint)
        if hits.size:
            limit = int(trace.limit_joint[hits[0]])
            limit_time = float(trace.time[hits[0]])
    reached = bool(len(trace.done) and trace.done[-1])
    status = run_status(result.error, limit, reached, run_metrics.tracking_failed(), excess is not None)
    if status in (Status.DIVERGED, Status.UNIT_FAILED, Status.INTERRUPTED):
        return status, result.message
    if status is Status.JOINT_LIMIT:
        lo, hi = _plant_limits(system)
        j = abs(limit)
        side, value = ("upper", hi[j - 1]) if limit > 0 else ("lower", lo[j - 1])
        return status, f"joint {j} reached its {side} limit {value:g} rad at t = {limit_time:.3f} s"
    if status is Status.NOT_REACHED:
        end_time = float(trace.time[-1]) if len(trace.time) else 0.0
        return status, f"the arm did not reach the end of the path by t = {end_time:.3f} s (stop time)"
    if status is Status.TRACKING_FAILED:
        return status, (
            f"the joint error reached {run_metrics.max_joint_error:.3g} rad, above the "
            f"{TRACKING_THRESHOLD:g} rad tracking threshold"
        )
    if status is Status.LIMITS_EXCEEDED:
        return status, str(excess)
    return status, ""


def simulate_plan(
    scenario_text: str, plan: Plan, options: SimOptions, fmu_dir: pathlib.Path | None = None
) -> Simulation:
    """Run the closed loop of a planned scenario through the co-simulation units (Python or native)."""
    fmus = unit_fmus(scenario_text, plan, options, fmu_dir)
    return run_system(build_system(scenario_text, plan, fmus, options), plan, options)


def run_system(system: dict, plan: Plan, options: SimOptions) -> Simulation:
    """Run a closed-loop system description (built here or read from an SSP package) of a plan."""
    from irb140_orchestrator import run, system_from_dict

    result = run(system_from_dict(system), engine=options.engine)
    trace = trace_of(result)
    run_metrics = metrics(trace, plan)
    excess = excess_of(trace, plan, system)
    status, message = outcome(result, trace, run_metrics, system, excess)
    return Simulation(result, trace, run_metrics, system, options, status, message, excess)


RESULT_COLUMNS = (
    [("time", "time")]
    + [(f"q{i}", f"plant.q{i}") for i in (1, 2, 3)]
    + [(f"qd{i}", f"plant.qd{i}") for i in (1, 2, 3)]
    + [(n, f"trajectory.{n}") for n in TRAJ_OUT]
    + [(f"tau{i}", f"controller.tau{i}") for i in (1, 2, 3)]
    + [(f"tau_applied{i}", f"plant.tau_applied{i}") for i in (1, 2, 3)]
    + [
        ("s", "trajectory.s"),
        ("s_ref", "trajectory.s_ref"),
        ("sd", "trajectory.sd"),
        ("segment", "trajectory.segment"),
        ("done", "trajectory.done"),
    ]
)


def write_results(out: pathlib.Path, sim: Simulation) -> None:
    """``results.csv`` (the thesis signals) and ``recording.csv`` (every output)."""
    res = sim.result
    col = {name: k for k, name in enumerate(res.names)}
    columns = [(c, src) for c, src in RESULT_COLUMNS if src in col]
    with open(out / "results.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow([c for c, _ in columns])
        for row in res.rows:
            w.writerow([repr(row[col[src]]) for _, src in columns])
    with open(out / "recording.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(res.names)
        for row in res.rows:
            w.writerow([repr(v) for v in row])


def summary(sim: Simulation, plan: Plan) -> dict:
    """JSON-ready summary of a run (non-finite numbers are made null when written)."""
    res, m = sim.result, sim.metrics
    sim_time = res.steps * res.step
    controller = next(u for u in sim.system["units"] if u["name"] == "controller")["parameters"]
    gain_names = ("wp", "wd", "wi") if sim.options.controller == "orbital" else ("kp", "kd")
    q0, _ = start_configuration(segments_of(plan))
    planned_ratio = max(seg.bounds.max_ratio for seg in plan.segments)
    return {
        "scenario": plan.scenario.name,
        "status": sim.status.value,
        "completed": sim.status is Status.COMPLETED,
        "as_planned": as_planned(sim.status, sim.excess, planned_ratio),
        "limit_excess": None
        if sim.excess is None
        else {
            "quantity": sim.excess.quantity,
            "joint": sim.excess.joint,
            "peak": sim.excess.peak,
            "limit": sim.excess.limit,
            "ratio": sim.excess.ratio,
            "time_s": sim.excess.time,
        },
        "planned_max_bound_ratio": planned_ratio,
        "reached_end": bool(len(sim.trace.done) and sim.trace.done[-1]),
        "message": sim.message,
        "period_s": m.period,
        "planned_period_s": plan.period,
        "max_joint_error_rad": m.max_joint_error,
        "max_joint_error_by_joint_rad": list(m.joint_error_by_joint),
        "max_task_error_m": m.max_task_error,
        "max_deviation_from_original_path_m": m.max_original_deviation,
        "tracking_failed": m.tracking_failed(),
        "peak_torque_Nm": _peak_torques(res),
        "peak_applied_torque_Nm": _peak_torques(res, "plant.tau_applied"),
        "peak_torque_rate_Nm_s": _peak_torque_rates(res),
        "peak_torque_rate_off_reversals_Nm_s": _peak_torque_rates(res, REVERSAL_GUARD),
        "peak_joint_speed_ratio": _peak_speed_ratio(res, plan.scenario.limits.qd_max),
        "q0_rad": list(q0),
        "connections": [
            {
                "after_segment": c.after,
                "corner_angle_deg": math.degrees(c.corner_angle),
                "gap_m": c.gap,
                "rounded": c.rounded,
            }
            for c in plan.scenario.connections
        ],
        "transitions": [
            {
                "radius_m": seg.segment.transition.arc.radius,
                "corner_angle_deg": math.degrees(seg.segment.transition.corner_angle),
                "turn_deg": math.degrees(seg.segment.transition.arc.s_range[1]),
                "geometric_deviation_m": seg.segment.transition.max_deviation,
            }
            for seg in plan.segments
            if seg.segment.transition is not None
        ],
        "segments": [
            {
                "index": k,
                "path": seg.segment.path_label,
                "s_range": [seg.segment.s_start, seg.segment.s_end],
                "period_s": p,
                "planned_period_s": seg.period,
            }
            for k, (seg, p) in enumerate(zip(plan.segments, m.segment_periods))
        ],
        "sim_time_s": sim_time,
        "wall_time_s": res.wall_time_s,
        "real_time_factor": sim_time / res.wall_time_s if res.wall_time_s > 0 else None,
        "steps": res.steps,
        "engine": sim.options.engine,
        "native": sim.options.native,
        "mode": sim.options.mode,
        "controller": sim.options.controller,
        "gains": {name: [controller[f"{name}{i}"] for i in (1, 2, 3)] for name in gain_names},
        "units": [u["name"] for u in sim.system["units"]],
        "parameters": {
            u["name"]: {k: v for k, v in u["parameters"].items() if k != "scenario"} for u in sim.system["units"]
        },
        "order": res.order,
    }


def _peak_speed_ratio(res, qd_max) -> float:
    """Largest |qd_i| / qd_max_i of the plant over a recorded run (1: at the limit)."""
    cols = [res.names.index(f"plant.qd{i}") for i in (1, 2, 3)]
    return max((abs(row[c]) / qd_max[i] for row in res.rows for i, c in enumerate(cols)), default=math.nan)


def _peak_torques(res, prefix: str = "controller.tau") -> list[float]:
    """Largest |tau_i| commanded (or, with ``prefix = "plant.tau_applied"``, applied) in a recorded
    run (N m; NaN where not recorded)."""
    if f"{prefix}1" not in res.names:
        return [math.nan] * 3
    cols = [res.names.index(f"{prefix}{i}") for i in (1, 2, 3)]
    return [max((abs(row[c]) for row in res.rows), default=math.nan) for c in cols]


#: Steps on either side of a joint's reference velocity reversal left out of the "off reversals"
#: torque rate: there Coulomb friction (its compensation's sign and the plant's own) steps the
#: torque whatever the velocity profile.
REVERSAL_GUARD = 2


def _peak_torque_rates(res, guard: int | None = None) -> list[float]:
    """Largest |tau_i(k+1) - tau_i(k)| / step commanded in a recorded run (N m/s).

    With ``guard``, the steps within ``guard`` steps of a sign change of joint i's reference
    velocity (``trajectory.qd_ref_i``) are left out for joint i (NaN when none is left).
    """
    out = []
    if guard is not None and any(f"trajectory.qd_ref{i}" not in res.names for i in (1, 2, 3)):
        return [math.nan] * 3  # a system whose trajectory unit does not record the reference velocity
    for i in (1, 2, 3):
        tau_col = res.names.index(f"controller.tau{i}")
        tau = np.array([row[tau_col] for row in res.rows], dtype=float)
        rate = np.abs(np.diff(tau)) / res.step
        if guard is not None and len(rate):
            qd_col = res.names.index(f"trajectory.qd_ref{i}")
            qd = np.array([row[qd_col] for row in res.rows], dtype=float)
            flip = np.flatnonzero(np.sign(qd[1:]) != np.sign(qd[:-1]))
            near = np.zeros(len(rate), dtype=bool)
            for k in range(-guard, guard + 1):
                near[np.clip(flip + k, 0, len(rate) - 1)] = True
            rate = rate[~near]
        out.append(float(rate.max()) if len(rate) else math.nan)
    return out


def write_summary(out: pathlib.Path, data: dict) -> None:
    """Write ``summary.json`` (strict JSON: non-finite numbers as null)."""
    (out / "summary.json").write_text(dumps(data) + "\n")

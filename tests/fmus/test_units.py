"""Each FMU through fmpy directly: set inputs, step, compare with the domain library."""

from __future__ import annotations

import json
import pathlib
import shutil
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

from irb140.control import motion
from irb140.control.controllers import ControllerState, FeedbackGains, orbital_torque
from irb140.control.gains import feedback_design
from irb140.planning.plans import plan
from irb140.scenario import SHIPPED, loads_scenario
from irb140.sim import plant

SCENARIO = SHIPPED / "thesis" / "hc-s.toml"


class Instance:
    """A minimal fmpy driver, independent of the project's master."""

    def __init__(self, fmu: pathlib.Path, name: str):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(
            guid=self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate()

    def set(self, **values):
        for name, value in values.items():
            kind = {float: "Real", int: "Integer", bool: "Boolean", str: "String"}[type(value)]
            getattr(self.fmu, f"set{kind}")([self.vr[name]], [value])

    def init(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def real(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.mark.parametrize("name", ["plant", "trajectory", "controller", "pd_controller", "sensor"])
def test_fmus_validate_without_problems(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


def test_plant_outputs_declare_no_input_dependency(fmu_dir):
    md = read_model_description(str(fmu_dir / "plant.fmu"))
    assert md.outputs and all(out.dependencies == [] for out in md.outputs)
    md = read_model_description(str(fmu_dir / "controller.fmu"))
    assert all(len(out.dependencies) == 24 for out in md.outputs)


def test_plant_fmu_steps_like_the_domain_plant_and_two_instances_are_independent(fmu_dir, robot):
    cfg = plant.PlantConfig(robot.params)
    starts = [(0.1, 0.5, -0.2), (-0.3, 0.8, 0.1)]
    taus = [(40.0, 250.0, 60.0), (-30.0, 200.0, 30.0)]
    units = [Instance(fmu_dir / "plant.fmu", f"arm{k}") for k in range(2)]
    try:
        states = []
        for unit, q0 in zip(units, starts):
            unit.set(**{f"q0_{i + 1}": q0[i] for i in range(3)})
            unit.init()
            states.append(plant.initial_state(cfg, q0, (0, 0, 0)))
        for k in range(20):
            for j, unit in enumerate(units):
                unit.set(**{f"tau{i + 1}": taus[j][i] for i in range(3)})
                unit.fmu.doStep(k * 0.004, 0.004)
                states[j] = plant.step(cfg, states[j], taus[j], 0.004)
                got = unit.real("q1", "q2", "q3", "qd1", "qd2", "qd3")
                assert got == list(states[j].q + states[j].qd)
        assert not np.allclose(units[0].real("q1", "q2", "q3"), units[1].real("q1", "q2", "q3"))
    finally:
        for unit in units:
            unit.close()


def test_fmpy_simulate_fmu_runs_the_plant_like_the_domain_plant(fmu_dir, robot):
    # fmpy's own single-FMU simulator as the host (README, "fmpy"): start values, a held input.
    from fmpy import simulate_fmu

    q0, tau = (0.1, 0.5, -0.2), (40.0, 250.0, 60.0)
    signal = np.array([(0.0, *tau)], dtype=[("time", float), ("tau1", float), ("tau2", float), ("tau3", float)])
    names = ["q1", "q2", "q3", "qd1", "qd2", "qd3"]
    result = simulate_fmu(
        str(fmu_dir / "plant.fmu"),
        stop_time=0.1,
        step_size=0.004,
        output_interval=0.004,
        start_values={f"q0_{i + 1}": q0[i] for i in range(3)},
        input=signal,
        output=names,
    )
    cfg = plant.PlantConfig(robot.params)
    state = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0))
    assert len(result) == 26
    for row in result:
        assert [row[n] for n in names] == pytest.approx(list(state.q + state.qd), rel=1e-12, abs=1e-14)
        state = plant.step(cfg, state, tau, 0.004)


def test_free_and_reinstantiate(fmu_dir):
    for _ in range(3):
        unit = Instance(fmu_dir / "plant.fmu", "again")
        unit.set(q0_1=0.25)
        unit.init()
        assert unit.real("q1") == [0.25]
        unit.close()


def test_trajectory_fmu_gives_the_domain_reference(fmu_dir):
    text = SCENARIO.read_text()
    segs = motion.segments_of(plan(loads_scenario(text)))
    gen = motion.initial_state(segs)
    unit = Instance(fmu_dir / "trajectory.fmu", "traj")
    try:
        unit.set(scenario=text, lead_steps=2)
        unit.init()
        for k, s in enumerate(np.linspace(-3.1, 3.1, 15)):
            q = segs[0].joint_path.q(s)
            unit.set(q1=q[0], q2=q[1], q3=q[2])
            # The outputs of this communication point, from the inputs just set (the time law
            # moves by the step since the last point, none at the first), then the step; the
            # feed-forward reference 2.5 steps ahead on the time law.
            ref, gen = motion.reference(segs, gen, q, 0.004 if k else 0.0, motion.PHASE_WINDOW, 2.5 * 0.004)
            names = [f"{p}{i}" for p in ("q_ref", "qd_ref", "qdd_ref", "q_ff", "qd_ff", "qdd_ff") for i in (1, 2, 3)]
            assert unit.real(*names, "s", "s_ref", "sd") == list(
                ref.q + ref.qd + ref.qdd + ref.q_ff + ref.qd_ff + ref.qdd_ff + (ref.s, ref.s_ref, ref.sd)
            )
            unit.fmu.doStep(k * 0.004, 0.004)
    finally:
        unit.close()


def test_trajectory_fmu_reads_a_scenario_file_from_its_resources(fmu_dir):
    unit = Instance(fmu_dir / "trajectory.fmu", "traj_file")
    try:
        unit.set(scenario_file="irb140/scenarios/thesis/sl-s.toml")
        unit.init()
        unit.set(q1=0.0, q2=0.4249143345308146, q3=0.5985242200301899)  # Phi(0.45) on sl
        assert unit.real("s")[0] == pytest.approx(0.45, abs=1e-9)
    finally:
        unit.close()


INPUT_NAMES = [
    f"{p}{i}" for p in ("q", "qd", "q_ref", "qd_ref", "qdd_ref", "q_ff", "qd_ff", "qdd_ff") for i in (1, 2, 3)
]


@pytest.mark.parametrize("timing, delay", [("gauss-seidel", 0), ("jacobi", 0), ("gauss-seidel", 2), ("jacobi", 1)])
def test_controller_fmu_applies_the_orbital_law_and_keeps_its_memory(fmu_dir, robot, timing, delay):
    gains = FeedbackGains(
        (1000.0, 2000.0, 3000.0),
        (10.0, 20.0, 30.0),
        (5e3, 6e3, 7e3),
        timing,
        delay,
        integral_max=50.0,
        tangential_max=20.0,
        position_filter=0.4,
        tau_max=(300.0, 600.0, 150.0),
        payload=1.5,
        payload_window=0.05,
    )
    unit = Instance(fmu_dir / "controller.fmu", "ctrl")
    memory = ControllerState()
    try:
        unit.set(
            **{f"{name}{i + 1}": getattr(gains, name)[i] for name in ("wp", "wd", "wi", "tau_max") for i in range(3)},
            timing=["gauss-seidel", "jacobi"].index(timing),
            delay_steps=delay,
            integral_max=50.0,
            tangential_max=20.0,
            position_filter=0.4,
            payload=1.5,
            payload_window=0.05,
        )
        unit.init()
        rng = np.random.default_rng(3)
        for k in range(8):
            x = rng.uniform(-1, 1, 24)
            unit.set(**{n: float(v) for n, v in zip(INPUT_NAMES, x)})
            expected, memory = orbital_torque(
                robot.params,
                gains,
                memory,
                x[0:3],
                x[3:6],
                x[6:9],
                x[9:12],
                x[12:15],
                0.004,
                True,
                (x[15:18], x[18:21], x[21:24]),
            )
            if timing == "gauss-seidel":  # the torque of this point, from the inputs just set
                assert unit.real("tau1", "tau2", "tau3") == pytest.approx(list(expected), rel=1e-14, abs=1e-12)
            unit.fmu.doStep(k * 0.004, 0.004)
            # Under Jacobi the torque computed at the step, for the next interval; a Gauss-Seidel unit
            # read after its step (by a Jacobi master) holds the torque of the inputs it stepped with.
            assert unit.real("tau1", "tau2", "tau3") == pytest.approx(list(expected), rel=1e-14, abs=1e-12)
            assert unit.real("payload_estimate") == pytest.approx([memory.payload], rel=1e-14)
        assert any(memory.xi) and any(memory.v) and memory.q_hat is not None
        assert len(memory.history) == gains.loop_delay and len(memory.torques) == gains.loop_delay + 1
    finally:
        unit.close()


def test_jacobi_controller_before_its_first_step_follows_the_initial_inputs(fmu_dir, robot):
    # A Jacobi host (libcosim) exchanges values repeatedly while initialising: the torque of the
    # first interval must be that of the last inputs set, not of the first ones read.
    gains = feedback_design(0.004, timing="jacobi").gains
    unit = Instance(fmu_dir / "controller.fmu", "ctrl")
    try:
        unit.set(
            **{f"{name}{i + 1}": getattr(gains, name)[i] for name in ("wp", "wd", "wi") for i in range(3)},
            timing=1,
            position_filter=gains.position_filter,
        )
        unit.fmu.setupExperiment(startTime=0.0)
        unit.fmu.enterInitializationMode()
        rng = np.random.default_rng(5)
        for _ in range(3):
            x = rng.uniform(-1, 1, 24)
            unit.set(**{n: float(v) for n, v in zip(INPUT_NAMES, x)})
            expected, _ = orbital_torque(
                robot.params,
                gains,
                ControllerState(),
                x[0:3],
                x[3:6],
                x[6:9],
                x[9:12],
                x[12:15],
                0.004,
                True,
                (x[15:18], x[18:21], x[21:24]),
            )
            assert unit.real("tau1", "tau2", "tau3") == pytest.approx(list(expected), rel=1e-12, abs=1e-12)
        unit.fmu.exitInitializationMode()
        assert unit.real("tau1", "tau2", "tau3") == pytest.approx(list(expected), rel=1e-12, abs=1e-12)
    finally:
        unit.close()


def test_default_controller_gains_are_recorded_at_build(fmu_dir):
    md = read_model_description(str(fmu_dir / "controller.fmu"))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    with zipfile.ZipFile(fmu_dir / "controller.fmu") as z:
        info = json.loads(z.read("resources/irb140_build.json"))
    design = feedback_design(0.004).gains
    assert float(start["wp1"]) == pytest.approx(info["controller_defaults"]["wp1"]) == pytest.approx(design.wp[0])
    assert float(start["wi3"]) == pytest.approx(design.wi[2]) and int(start["timing"]) == 0
    assert int(start["delay_steps"]) == 0


def tampered_copy(fmu_dir, tmp_path, name) -> pathlib.Path:
    """A copy of an FMU whose build record claims another library source."""
    src, dst = fmu_dir / f"{name}.fmu", tmp_path / f"{name}.fmu"
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w") as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "resources/irb140_build.json":
                info = json.loads(data)
                info["digest"] = "0" * 64
                data = json.dumps(info).encode()
            zout.writestr(item, data)
    return dst


def test_fmu_refuses_a_library_it_was_not_built_with(fmu_dir, tmp_path):
    from irb140_orchestrator.errors import UnitError
    from irb140_orchestrator.units import FmuUnit, read_description

    fmu = tampered_copy(fmu_dir, tmp_path, "plant")
    unit = FmuUnit("plant", fmu, read_description(fmu, "plant"))
    with pytest.raises(UnitError, match="built with irb140"):
        unit.instantiate()
    unit.close()


@pytest.mark.parametrize(
    "unit_name, params, match",
    [
        ("plant", {"coulomb1": -1.0}, "coulomb1 = -1.0"),
        ("plant", {"substeps": 0}, "substeps"),
        ("controller", {"wd2": -5.0}, "wd must be non-negative"),
        ("controller", {"timing": 2}, "timing = 2: must be 0"),
        ("controller", {"delay_steps": 9}, "delay_steps = 9"),
        ("trajectory", {"lead_steps": -1}, "lead_steps = -1"),
        ("pd_controller", {"kd2": -5.0}, "kd2 = -5.0"),
        (
            "trajectory",
            {"scenario": "[[segments]]\npath = 'zz'\n"},
            r"initialisation failed: fmi2ExitInitializationMode: segments\[0\]",
        ),
        ("trajectory", {}, "scenario"),
    ],
)
def test_bad_parameter_values_fail_initialisation_with_a_clear_message(fmu_dir, unit_name, params, match):
    from irb140_orchestrator.errors import UnitError
    from irb140_orchestrator.units import FmuUnit, read_description

    fmu = fmu_dir / f"{unit_name}.fmu"
    unit = FmuUnit(unit_name, fmu, read_description(fmu, unit_name))
    try:
        unit.instantiate()
        unit.set_parameters(params)
        with pytest.raises(UnitError, match=match):
            unit.initialize(0.0, 1.0)
    finally:
        unit.close()


def held_still(fmu_dir, name, tau, params, steps=10):
    """Largest joint velocity of the frictionless plant FMU held at q0 with a constant torque."""
    q0 = (0.1, 0.5, -0.2)
    unit = Instance(fmu_dir / "plant.fmu", name)
    try:
        unit.set(
            friction=False,
            **{f"q0_{i + 1}": q0[i] for i in range(3)},
            **params,
            **{f"tau{i + 1}": float(tau[i]) for i in range(3)},
        )
        unit.init()
        for k in range(steps):
            unit.fmu.doStep(k * 0.004, 0.004)
        return max(abs(v) for v in unit.real("qd1", "qd2", "qd3"))
    finally:
        unit.close()


def test_a_payloads_static_torque_is_its_weight_times_its_lever_arm(fmu_dir, robot):
    """Independent of the dynamics: m g times the horizontal distance of the tool from each axis."""
    from irb140.model.kinematics import link_frames

    q0, m, g = (0.1, 0.5, -0.2), 6.0, 9.81
    frames = link_frames(robot.params, q0)
    tool = frames[3][:3, 3]
    lever = []
    for axis_frame in frames[:3]:  # joint i turns about z of frame i-1
        axis, origin = axis_frame[:3, 2], axis_frame[:3, 3]
        lever.append(float(np.dot(np.cross(tool - origin, [0.0, 0.0, -m * g]), axis)))
    weight = np.array(robot.gravity(q0)) - np.array(lever)  # the torque that holds the payload's weight
    assert held_still(fmu_dir, "payload", weight, {"payload": m}) < 1e-9
    assert held_still(fmu_dir, "no_payload", robot.gravity(q0), {"payload": m}) > 1e-3
    # The lever arms by hand: joint 2 and 3 hold m g times the tool's horizontal distance from them.
    assert abs(lever[1]) > 10.0 and abs(lever[2]) > 5.0


def test_a_link_mass_scale_scales_that_links_weight(fmu_dir, robot):
    """Independent of the dynamics: the torque that holds link 2 is the gradient of its potential energy."""
    from irb140.model.kinematics import link_frames

    q0 = np.array([0.1, 0.5, -0.2])

    def height_of_com2(q):
        frame = link_frames(robot.params, q)[2]
        return float(
            (frame[:3, :3] @ (np.array(robot.params.com[1]) - [robot.params.a[1], 0.0, 0.0]) + frame[:3, 3])[2]
        )

    grad = np.array([(height_of_com2(q0 + e) - height_of_com2(q0 - e)) / 2e-7 for e in np.eye(3) * 1e-7])
    extra = 0.5 * robot.params.masses[1] * robot.params.gravity * grad  # mass_scale2 = 1.5: half the link again
    tau = np.array(robot.gravity(q0)) + extra
    assert held_still(fmu_dir, "scaled", tau, {"mass_scale2": 1.5}) < 1e-8
    assert held_still(fmu_dir, "unscaled", robot.gravity(q0), {"mass_scale2": 1.5}) > 1e-3


def test_the_sensor_fmu_gives_the_domain_sensors_readings(fmu_dir):
    from irb140.sim.sensor import Sensor, SensorConfig

    config = SensorConfig(resolution=1e-5, noise_q=1e-4, noise_qd=1e-2, seed=5, velocity="differenced", delay_steps=2)
    domain = Sensor(config, 0.004)
    unit = Instance(fmu_dir / "sensor.fmu", "sensor")
    try:
        unit.set(resolution=1e-5, noise_q=1e-4, noise_qd=1e-2, seed=5, differenced=True, delay_steps=2)
        unit.init()
        for k in range(6):
            q, qd = (0.1 * k, 0.2, -0.3 * k), (1.0, 2.0, 3.0)
            unit.set(**{f"q{i + 1}": q[i] for i in range(3)}, **{f"qd{i + 1}": qd[i] for i in range(3)})
            qm, qdm = domain.measure(q, qd)
            names = [f"q_meas{i}" for i in (1, 2, 3)] + [f"qd_meas{i}" for i in (1, 2, 3)]
            assert unit.real(*names) == list(qm + qdm)
            assert unit.real(*names) == list(qm + qdm)  # read again: the same sample
            unit.fmu.doStep(k * 0.004, 0.004)
            # Read after the step, before the next inputs (a Jacobi master): still this point's sample.
            assert unit.real(*names) == list(qm + qdm)
    finally:
        unit.close()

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

from irb140 import motion, plant
from irb140.controllers import ControllerState, FeedbackGains, orbital_torque
from irb140.gains import feedback_design
from irb140.planning import plan
from irb140.scenario import loads_scenario

SCENARIO = pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "thesis" / "hc-s.toml"


class Instance:
    """A minimal fmpy driver, independent of the project's master."""

    def __init__(self, fmu: pathlib.Path, name: str):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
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


@pytest.mark.parametrize("name", ["plant", "trajectory", "controller", "pd_controller"])
def test_fmus_validate_without_problems(fmu_dir, name):
    assert validate_fmu(str(fmu_dir / f"{name}.fmu")) == []


def test_plant_outputs_declare_no_input_dependency(fmu_dir):
    md = read_model_description(str(fmu_dir / "plant.fmu"))
    assert md.outputs and all(out.dependencies == [] for out in md.outputs)
    md = read_model_description(str(fmu_dir / "controller.fmu"))
    assert all(len(out.dependencies) == 15 for out in md.outputs)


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
        unit.set(scenario=text)
        unit.init()
        for k, s in enumerate(np.linspace(-3.1, 3.1, 15)):
            q = segs[0].joint_path.q(s)
            unit.set(q1=q[0], q2=q[1], q3=q[2])
            unit.fmu.doStep(k * 0.004, 0.004)
            ref, gen = motion.reference(segs, gen, q, 0.004, motion.PHASE_WINDOW)
            names = [f"{p}{i}" for p in ("q_ref", "qd_ref", "qdd_ref") for i in (1, 2, 3)] + ["s", "s_ref", "sd"]
            assert unit.real(*names) == list(ref.q + ref.qd + ref.qdd + (ref.s, ref.s_ref, ref.sd))
    finally:
        unit.close()


def test_trajectory_fmu_reads_a_scenario_file_from_its_resources(fmu_dir):
    unit = Instance(fmu_dir / "trajectory.fmu", "traj_file")
    try:
        unit.set(scenario_file="irb140/scenarios/thesis/sl-s.toml")
        unit.init()
        unit.set(q1=0.0, q2=0.4249143345308146, q3=0.5985242200301899)  # Phi(0.45) on sl
        unit.fmu.doStep(0.0, 0.004)
        assert unit.real("s")[0] == pytest.approx(0.45, abs=1e-9)
    finally:
        unit.close()


@pytest.mark.parametrize("timing", ["gauss-seidel", "jacobi"])
def test_controller_fmu_applies_the_orbital_law_and_keeps_its_memory(fmu_dir, robot, timing):
    gains = FeedbackGains((1000.0, 2000.0, 3000.0), (10.0, 20.0, 30.0), (5e3, 6e3, 7e3), (0.3, 0.2, 0.1), timing,
                          integral_max=50.0, tangential_max=20.0)
    unit = Instance(fmu_dir / "controller.fmu", "ctrl")
    memory = ControllerState()
    try:
        unit.set(**{f"{name}{i + 1}": getattr(gains, name)[i] for name in ("wp", "wd", "wi", "wu") for i in range(3)},
                 timing=timing, integral_max=50.0, tangential_max=20.0)
        unit.init()
        rng = np.random.default_rng(3)
        for k in range(5):
            x = rng.uniform(-1, 1, 15)
            names = [f"{p}{i}" for p in ("q", "qd", "q_ref", "qd_ref", "qdd_ref") for i in (1, 2, 3)]
            unit.set(**{n: float(v) for n, v in zip(names, x)})
            unit.fmu.doStep(k * 0.004, 0.004)
            expected, memory = orbital_torque(robot.params, gains, memory, x[0:3], x[3:6], x[6:9], x[9:12], x[12:15], 0.004)
            assert unit.real("tau1", "tau2", "tau3") == pytest.approx(list(expected), rel=1e-14, abs=1e-12)
        assert any(memory.xi) and any(memory.v)
    finally:
        unit.close()


def test_default_controller_gains_are_recorded_at_build(fmu_dir):
    md = read_model_description(str(fmu_dir / "controller.fmu"))
    start = {v.name: v.start for v in md.modelVariables if v.causality == "parameter"}
    with zipfile.ZipFile(fmu_dir / "controller.fmu") as z:
        info = json.loads(z.read("resources/irb140_build.json"))
    design = feedback_design(0.004).gains
    assert float(start["wp1"]) == pytest.approx(info["controller_defaults"]["wp1"]) == pytest.approx(design.wp[0])
    assert float(start["wi3"]) == pytest.approx(design.wi[2]) and start["timing"] == "gauss-seidel"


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
    from orchestrator.errors import UnitError
    from orchestrator.units import FmuUnit, read_description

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
        ("controller", {"timing": "sideways"}, "timing 'sideways'"),
        ("pd_controller", {"kd2": -5.0}, "kd2 = -5.0"),
        ("trajectory", {"scenario": "[[segments]]\npath = 'zz'\n"}, r"ScenarioError: segments\[0\]"),
        ("trajectory", {}, "scenario"),
    ],
)
def test_bad_parameter_values_fail_initialisation_with_a_clear_message(fmu_dir, unit_name, params, match):
    from orchestrator.errors import UnitError
    from orchestrator.units import FmuUnit, read_description

    fmu = fmu_dir / f"{unit_name}.fmu"
    unit = FmuUnit(unit_name, fmu, read_description(fmu, unit_name))
    try:
        unit.instantiate()
        unit.set_parameters(params)
        with pytest.raises(UnitError, match=match):
            unit.initialize(0.0, 1.0)
    finally:
        unit.close()

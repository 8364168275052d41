"""The FMI 2.0 contract of every unit, one test per rule (so a regression names the rule).

The units are driven through fmpy's FMI 2.0 API (the C interface of each FMU), not through our
master: what any host sees. Every rule holds for both flavours: the Python units and the native
ones (the native trajectory unit made for the scenario these tests give it).
"""

from __future__ import annotations

import math
import pathlib
import shutil
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from irb140.scenario import SHIPPED
from irb140.sim import plant

UNITS = ["plant", "trajectory", "controller", "pd_controller", "sensor"]
SCENARIO = SHIPPED / "thesis" / "sl-s.toml"
#: Joint angles on sl at s = 0.45 (Phi(0.45)).
Q_SL = (0.0, 0.4249143345308146, 0.5985242200301899)


class Unit:
    """One FMU instance through fmpy, recording what the FMU logs."""

    def __init__(self, fmu: pathlib.Path, name: str, guid: str | None = None):
        self.md = read_model_description(str(fmu))
        self.dir = extract(str(fmu))
        self.var = {v.name: v for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.fmu = FMU2Slave(
            guid=guid or self.md.guid,
            unzipDirectory=self.dir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=name,
        )
        self.fmu.instantiate(loggingOn=True, callbacks=self._callbacks())

    def _callbacks(self):
        from fmpy.fmi1 import calloc, free
        from fmpy.fmi2 import (
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )

        def log(_env, _name, status, _category, message):
            self.messages.append((status, message.decode() if message else ""))

        callbacks = fmi2CallbackFunctions()
        callbacks.logger = fmi2CallbackLoggerTYPE(log)
        callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._keep = callbacks
        return callbacks

    def set(self, **values):
        for name, value in values.items():
            kind = self.var[name].type
            getattr(self.fmu, f"set{kind}")([self.var[name].valueReference], [value])

    def get(self, *names):
        out = []
        for name in names:
            kind = self.var[name].type
            out.append(getattr(self.fmu, f"get{kind}")([self.var[name].valueReference])[0])
        return out

    def init(self, start=0.0):
        self.fmu.setupExperiment(startTime=start)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def status_of(self, call, *args) -> int:
        """The status an FMI call returns (0 for fmi2OK)."""
        try:
            call(*args)
        except FMICallException as err:
            return err.status
        return 0

    def close(self):
        try:
            self.fmu.terminate()
        except FMICallException:
            pass
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


@pytest.fixture(scope="session")
def native_units(fmu_dir):
    """The native flavour of the five units (the trajectory unit's plan: :data:`SCENARIO`'s)."""
    from irb140.control.motion import segments_of
    from irb140.planning.plans import plan_text
    from irb140_fmus.build import ensure_native

    text = SCENARIO.read_text()
    return ensure_native(fmu_dir, text, segments_of(plan_text(text)).plan)


@pytest.fixture(params=["python", "native"])
def unit(request, fmu_dir):
    made = []
    native = request.getfixturevalue("native_units") if request.param == "native" else None

    def make(name, instance=None, guid=None):
        u = Unit(native[name] if native else fmu_dir / f"{name}.fmu", instance or name, guid)
        made.append(u)
        return u

    yield make
    for u in made:
        u.close()


def ready(unit_factory, name):
    """A unit initialised with working parameters."""
    u = unit_factory(name)
    if name == "trajectory":
        u.set(scenario=SCENARIO.read_text())
    if name in ("trajectory", "controller", "pd_controller", "sensor"):
        u.set(**{f"q{i + 1}": Q_SL[i] for i in range(3)})
    if name in ("controller", "pd_controller"):
        u.set(**{f"q_ref{i + 1}": Q_SL[i] for i in range(3)})
    if name == "plant":
        u.set(**{f"q0_{i + 1}": Q_SL[i] for i in range(3)})
    u.init()
    return u


def model_description(fmu_dir, name) -> ET.Element:
    with zipfile.ZipFile(fmu_dir / f"{name}.fmu") as z:
        return ET.fromstring(z.read("modelDescription.xml"))


@pytest.mark.parametrize("name", UNITS)
def test_rule_outputs_are_calculated_and_initial_unknowns_with_dependencies(fmu_dir, name):
    root = model_description(fmu_dir, name)
    scalars = root.find("ModelVariables").findall("ScalarVariable")
    outputs = {k + 1 for k, sv in enumerate(scalars) if sv.get("causality") == "output"}
    assert outputs and all(scalars[k - 1].get("initial") == "calculated" for k in outputs)
    assert all(scalars[k - 1].find("*").get("start") is None for k in outputs)  # no start on calculated
    initial = root.find("ModelStructure/InitialUnknowns")
    listed = {int(u.get("index")): u.get("dependencies") for u in initial.findall("Unknown")}
    assert set(listed) == outputs
    knowns = {k + 1 for k, sv in enumerate(scalars) if sv.get("causality") in ("input", "parameter")}
    for deps in listed.values():
        assert deps is not None and {int(d) for d in deps.split()} <= knowns


@pytest.mark.parametrize("name", UNITS)
def test_rule_units_on_every_real_variable_with_si_definitions(fmu_dir, name):
    root = model_description(fmu_dir, name)
    defined = {u.get("name") for u in root.find("UnitDefinitions").findall("Unit")}
    for sv in root.find("ModelVariables").findall("ScalarVariable"):
        real = sv.find("Real")
        if real is not None:
            assert real.get("unit") in defined, sv.get("name")
    torque = [u for u in root.find("UnitDefinitions").findall("Unit") if u.get("name") == "N.m"]
    if torque:
        assert torque[0].find("BaseUnit").attrib == {"kg": "1", "m": "2", "s": "-2"}


@pytest.mark.parametrize("name", UNITS)
def test_rule_default_experiment_at_4_ms(fmu_dir, name):
    assert model_description(fmu_dir, name).find("DefaultExperiment").get("stepSize") == "0.004"
    assert read_model_description(str(fmu_dir / f"{name}.fmu")).defaultExperiment.stepSize == "0.004"


def test_rule_outputs_are_right_in_initialization_mode_and_after_it(unit, robot):
    p = unit("plant")
    p.set(**{f"q0_{i + 1}": Q_SL[i] for i in range(3)})
    p.fmu.setupExperiment(startTime=0.0)
    p.fmu.enterInitializationMode()
    assert p.get("q1", "q2", "q3") == list(Q_SL)  # in Initialization Mode already
    p.fmu.exitInitializationMode()
    assert p.get("q1", "q2", "q3") == list(Q_SL)
    t = unit("trajectory")
    t.set(scenario=SCENARIO.read_text(), **{f"q{i + 1}": Q_SL[i] for i in range(3)})
    t.fmu.setupExperiment(startTime=0.0)
    t.fmu.enterInitializationMode()
    assert t.get("s")[0] == pytest.approx(0.45, abs=1e-9)
    assert t.get("q_ref2")[0] == pytest.approx(Q_SL[1], abs=1e-9)
    t.fmu.exitInitializationMode()
    assert t.get("q_ref3")[0] == pytest.approx(Q_SL[2], abs=1e-9)
    c = ready(unit, "pd_controller")
    assert c.get("tau2")[0] == pytest.approx(robot.gravity(Q_SL)[1], rel=1e-12)


@pytest.mark.parametrize("name", ["controller", "pd_controller"])
def test_rule_feedthrough_outputs_follow_an_input_set_at_the_same_instant(unit, name):
    c = ready(unit, name)
    before = c.get("tau1", "tau2", "tau3")
    c.set(q_ref1=Q_SL[0] + 0.01)
    after = c.get("tau1", "tau2", "tau3")
    if name == "pd_controller":  # Kp = 150 N m/rad (the unit's default): 1.5 N m more on joint 1
        assert after[0] - before[0] == pytest.approx(1.5, rel=1e-12) and after[1:] == pytest.approx(before[1:])
    else:  # joint 1 behind its reference: pushed forward at once, M^(q) Lp times the error
        assert after[0] > before[0] + 100.0
    c.set(q_ref1=Q_SL[0])
    assert c.get("tau1", "tau2", "tau3") == pytest.approx(before, abs=1e-9)


@pytest.mark.parametrize("name", ["plant", "controller"])
def test_rule_a_non_finite_parameter_is_an_error_when_set(unit, name):
    u = unit(name)
    parameter = next(v for v in u.md.modelVariables if v.causality == "parameter" and v.type == "Real")
    assert u.status_of(u.fmu.setReal, [parameter.valueReference], [math.nan]) == 3
    assert any(f"{parameter.name} = nan is not a finite number" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf])
def test_rule_a_non_finite_input_is_an_error(unit, name, bad):
    u = ready(unit, name)
    inputs = [v for v in u.md.modelVariables if v.causality == "input"]
    status = u.status_of(u.fmu.setReal, [inputs[0].valueReference], [bad])
    assert status == 3
    assert any(s == 3 and "is not a finite number" in m for s, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
@pytest.mark.parametrize("step", [0.0, -0.004, math.nan])
def test_rule_a_step_size_that_is_not_positive_is_an_error(unit, name, step):
    u = ready(unit, name)
    assert u.status_of(u.fmu.doStep, 0.0, step) == 3
    assert any("step size" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
@pytest.mark.parametrize("start", [math.inf, -math.inf, math.nan])
def test_rule_a_start_time_that_is_not_finite_is_an_error(unit, name, start):
    u = unit(name)
    assert u.status_of(u.fmu.setupExperiment, None, start) == 3
    assert any("start time" in m and "not finite" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
def test_rule_a_communication_point_that_is_not_the_units_time_is_an_error(unit, name):
    u = ready(unit, name)
    assert u.status_of(u.fmu.doStep, 0.0, 0.004) == 0
    assert u.status_of(u.fmu.doStep, 0.004 + 1e-15, 0.004) == 0  # rounding (nanoseconds as doubles)
    assert u.status_of(u.fmu.doStep, 0.1, 0.004) == 3
    assert any("is not the unit's time" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
def test_rule_a_fixed_parameter_cannot_be_set_after_initialisation(unit, name):
    u = ready(unit, name)
    parameter = next(v for v in u.md.modelVariables if v.causality == "parameter" and v.type == "Real")
    assert u.status_of(u.fmu.setReal, [parameter.valueReference], [1.0]) == 3
    assert any("fixed parameter: it cannot be set after initialisation" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
def test_rule_a_variable_is_read_and_set_only_as_its_own_type(unit, name):
    u = ready(unit, name)
    real = next(v for v in u.md.modelVariables if v.causality == "output" and v.type == "Real")
    assert u.status_of(u.fmu.getInteger, [real.valueReference]) == 3
    assert u.status_of(u.fmu.getBoolean, [real.valueReference]) == 3
    parameter = next(v for v in u.md.modelVariables if v.causality == "parameter" and v.type == "Real")
    fresh = unit(name, instance=f"{name}-2")
    assert fresh.status_of(fresh.fmu.setInteger, [parameter.valueReference], [1]) == 3
    said = [m for _, m in u.messages + fresh.messages]
    assert f"fmi2GetInteger: {real.name} (value reference {real.valueReference}) is a Real, not a Integer" in said
    assert f"fmi2GetBoolean: {real.name} (value reference {real.valueReference}) is a Real, not a Boolean" in said
    assert (
        f"fmi2SetInteger: {parameter.name} (value reference {parameter.valueReference}) is a Real, not a Integer"
        in said
    )


@pytest.mark.parametrize("name", UNITS)
@pytest.mark.parametrize("call", ["fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2SetInteger"])
@pytest.mark.parametrize("null", ["references", "values", "both"])
def test_rule_a_null_array_is_an_error_not_a_crash(unit, name, call, null):
    """Called as a C host calls it (ctypes): a NULL value-reference or value array with a nonzero
    count is refused, each alone and both together."""
    import ctypes

    from fmpy.fmi2 import fmi2Integer, fmi2Real, fmi2ValueReference

    u = ready(unit, name)
    kind = "Real" if "Real" in call else "Integer"
    var = next(v for v in u.md.modelVariables if v.type == kind and v.causality in ("input", "output", "parameter"))
    vr = None if null in ("references", "both") else (fmi2ValueReference * 1)(var.valueReference)
    values = None if null in ("values", "both") else ((fmi2Real if kind == "Real" else fmi2Integer) * 1)()
    assert u.status_of(getattr(u.fmu, call), u.fmu.component, vr, ctypes.c_size_t(1), values) == 3
    assert any("a value-reference or value array is NULL" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
def test_rule_an_unknown_value_reference_is_an_error(unit, name):
    u = ready(unit, name)
    unknown = max(v.valueReference for v in u.md.modelVariables) + 1000
    for call in (u.fmu.getReal, u.fmu.getInteger):
        assert u.status_of(call, [unknown]) == 3
    assert u.status_of(u.fmu.setReal, [unknown], [1.0]) == 3
    assert all(m.endswith(f"no variable has the value reference {unknown}") for _, m in u.messages)


def test_rule_an_exception_no_unit_expects_is_an_error_not_a_warning(fmu_dir, monkeypatch):
    """A bug in a Python unit (an exception of no FMI kind, outside the units' own wrappers) is
    fmi2Error with its type and message: the C layer's default, which a host must not take for a
    warning and step on. The unit's module runs in this process, so the bug is placed in it."""
    import sys

    first = Unit(fmu_dir / "plant.fmu", "plant")  # loads the unit's modules into this process
    support = sys.modules["irb140_unit_support"]  # the FMU's own copy, which its C layer calls

    def bug(self):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(support.ContractUnit, "enter_initialization_mode", bug)
    u = Unit(fmu_dir / "plant.fmu", "plant-2")  # its methods bound now: the bug among them
    try:
        u.fmu.setupExperiment(startTime=0.0)
        assert u.status_of(u.fmu.enterInitializationMode) == 3
        assert (3, "fmi2EnterInitializationMode: ZeroDivisionError: a bug") in u.messages
    finally:
        monkeypatch.undo()
        u.close()
        first.close()


def test_rule_a_string_that_is_not_utf8_is_an_error(unit):
    """The scenario String set to bytes that are no UTF-8: fmi2Error, when set or when the unit
    initialises with it (never a unit that runs on a scenario it misread)."""
    import ctypes

    from fmpy.fmi2 import fmi2String, fmi2ValueReference

    u = unit("trajectory")
    var = u.var["scenario"]
    vr = (fmi2ValueReference * 1)(var.valueReference)
    bad = (fmi2String * 1)(b'name = "\xff\xfe"')
    status = u.status_of(u.fmu.fmi2SetString, u.fmu.component, vr, ctypes.c_size_t(1), bad)
    if status == 0:  # a unit may take the bytes: then initialisation refuses the scenario
        u.set(**{f"q{i + 1}": Q_SL[i] for i in range(3)})
        u.fmu.setupExperiment(startTime=0.0)
        u.fmu.enterInitializationMode()
        status = u.status_of(u.fmu.exitInitializationMode)
    assert status == 3, u.messages


@pytest.mark.parametrize("name", UNITS)
def test_rule_an_output_cannot_be_set(unit, name):
    u = unit(name)
    output = next(v for v in u.md.modelVariables if v.causality == "output" and v.type == "Real")
    assert u.status_of(u.fmu.setReal, [output.valueReference], [1.0]) == 3
    assert any("is an output: it cannot be set" in m for _, m in u.messages)


@pytest.mark.parametrize("name", UNITS)
def test_rule_a_wrong_guid_is_refused_at_instantiation(fmu_dir, name):
    messages = []
    with pytest.raises(Exception, match="Failed to instantiate"):
        u = object.__new__(Unit)
        u.md = read_model_description(str(fmu_dir / f"{name}.fmu"))
        u.dir = extract(str(fmu_dir / f"{name}.fmu"))
        u.messages = messages
        try:
            u.fmu = FMU2Slave(
                guid="{00000000-0000-0000-0000-000000000000}",
                unzipDirectory=u.dir,
                modelIdentifier=u.md.coSimulation.modelIdentifier,
                instanceName="wrong",
            )
            u.fmu.instantiate(loggingOn=True, callbacks=u._callbacks())
        finally:
            shutil.rmtree(u.dir, ignore_errors=True)
    assert any(s == 3 and "GUID {00000000-0000-0000-0000-000000000000} does not match" in m for s, m in messages)


@pytest.mark.parametrize(
    "name, params, message",
    [
        ("plant", {"coulomb2": -1.0}, "coulomb2 = -1.0 must be non-negative"),
        ("plant", {"q0_2": 2.5}, "initial q2 = 2.5 rad lies outside the joint limits"),
        ("plant", {"substeps": 0}, "substeps = 0 must be a whole number >= 1"),
        ("controller", {"wd2": -5.0}, "wd must be non-negative"),
        ("controller", {"model_scale": 0.0}, "model_scale = 0.0 must be a positive number"),
        ("pd_controller", {"kp1": -1.0}, "kp1 = -1.0 must be non-negative"),
        ("trajectory", {"scenario": "[[segments]]\npath = 'zz'\n"}, "segments[0]"),
        (
            "trajectory",
            {"scenario": SCENARIO.read_text(), "phase_window": -1.0},
            "phase_window = -1.0 must be non-negative",
        ),
        ("sensor", {"noise_q": -1.0}, "sensor noise_q = -1.0"),
    ],
)
def test_rule_a_bad_parameter_is_an_error_naming_it_and_the_instance_survives(unit, name, params, message):
    u = unit(name)
    u.set(**params)
    u.fmu.setupExperiment(startTime=0.0)
    u.fmu.enterInitializationMode()
    assert u.status_of(u.fmu.exitInitializationMode) == 3  # fmi2Error, not fmi2Fatal
    if "native" in (u.md.generationTool or "") and message == "segments[0]":
        message = "is not the scenario this native unit was exported with"  # it plays its plan, it does not plan
    assert any(s == 3 and message in m for s, m in u.messages), u.messages
    u.fmu.reset()  # the instance is still usable: it can be reset and initialised with good values
    if name == "trajectory":
        u.set(scenario=SCENARIO.read_text())
    if name == "plant":
        u.set(**{f"q0_{i + 1}": Q_SL[i] for i in range(3)})
    u.init()


def test_rule_a_variable_step_keeps_the_plants_accuracy(unit, robot):
    """canHandleVariableCommunicationStepSize: a 10 ms step is integrated in steps of at most 4 ms."""
    p = ready(unit, "plant")
    tau = tuple(np.array(robot.gravity(Q_SL)) + np.array([40.0, 150.0, 30.0]))
    p.set(**{f"tau{i + 1}": tau[i] for i in range(3)})
    p.fmu.doStep(0.0, 0.010)
    got = np.array(p.get("q1", "q2", "q3"))
    # Independent: the domain plant over 10 ms in 100 sub-steps (converged to 1e-12 rad).
    fine = plant.PlantConfig(robot.params, substeps=100)
    expected = plant.step(fine, plant.initial_state(fine, Q_SL, (0.0, 0.0, 0.0)), tau, 0.010).q
    assert np.abs(got - expected).max() < 1e-7
    assert p.md.coSimulation.canHandleVariableCommunicationStepSize


@pytest.mark.parametrize("name", ["trajectory", "plant"])
def test_rule_every_list_of_value_references_reads_its_own_values(unit, name):
    """The C layer keeps the unit's accessor bound to each list of value references it is given
    (twelve at a time, by content): lists in any order, subsets, repeats, more lists than it keeps
    and a list of every Real variable all read the values of their own variables, and a write
    through a kept list lands (a state read after it follows)."""
    u = ready(unit, name)
    vrs = [v.valueReference for v in u.md.modelVariables if v.type == "Real"]  # outputs, inputs, parameters
    whole = u.fmu.getReal(vrs)
    lists = [[vr] for vr in vrs] + [vrs[::-1], vrs[1:4], [vrs[0], vrs[0]]]
    assert len(lists) > 12
    for _ in range(2):
        for vr_list in lists:
            assert u.fmu.getReal(vr_list) == [whole[vrs.index(vr)] for vr in vr_list]
    inputs = [v for v in u.md.modelVariables if v.causality == "input" and v.type == "Real"]
    first = [inputs[0].valueReference]
    for value in (0.25, -0.5):
        u.fmu.setReal(first, [value])
        assert u.fmu.getReal(first) == [value]


@pytest.mark.parametrize("flavour", ["python", "native"])
@pytest.mark.parametrize("name", UNITS)
def test_rule_a_null_guid_is_refused_at_instantiation(request, fmu_dir, name, flavour):
    """fmi2Instantiate with a NULL GUID (a host that read no model description) returns NULL and
    logs an error, in the Python units' C layer and in the native units alike."""
    import ctypes

    fmu = (request.getfixturevalue("native_units")[name]) if flavour == "native" else fmu_dir / f"{name}.fmu"
    u = object.__new__(Unit)
    u.md = read_model_description(str(fmu))
    u.dir = extract(str(fmu))
    u.messages = []
    try:
        slave = FMU2Slave(
            guid=u.md.guid, unzipDirectory=u.dir, modelIdentifier=u.md.coSimulation.modelIdentifier, instanceName="x"
        )
        callbacks = u._callbacks()
        resources = pathlib.Path(u.dir, "resources").as_uri().encode()
        component = slave.fmi2Instantiate(b"null-guid", 1, None, resources, ctypes.byref(callbacks), 0, 1)
        assert not component  # NULL: no instance
        slave.freeLibrary()
    finally:
        shutil.rmtree(u.dir, ignore_errors=True)
    assert any(s == 3 and "GUID (null) does not match" in m for s, m in u.messages), u.messages

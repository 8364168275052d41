"""A stateful fuzz of the FMI calls: random legal and illegal sequences on every unit, both flavours.

hypothesis drives a Python unit and the native unit of the same kind with the same calls
(instantiate, setup, initialisation, values of every type set and read, legal and illegal step
sizes and communication points, terminate, reset, value references that do not exist or have
another type). Every call must return the status the FMI 2.0 standard prescribes in the unit's
state (tracked here as a model of the life cycle), never crash or hang, and both flavours must
return the same status and the same values.
"""

from __future__ import annotations

import ctypes
import math
import os
import shutil

import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st
from hypothesis.stateful import RuleBasedStateMachine, initialize, precondition, rule, run_state_machine_as_test

from irb140.scenario import SHIPPED

OK, ERROR = 0, 3
SCENARIO = SHIPPED / "thesis" / "sl-s.toml"
UNITS = ["plant", "sensor", "controller", "pd_controller", "trajectory"]

REALS = st.one_of(st.floats(-2.0, 2.0), st.sampled_from([0.0, -1.0, 1e3, -1e6, 0.004, math.nan, math.inf, -math.inf]))
INTEGERS = st.one_of(st.integers(-3, 12), st.sampled_from([0, 1, 300, -1]))
STEPS = st.sampled_from([0.004, 0.004, 0.004, 0.002, 0.01, 1e-5, 0.0, -0.004, math.nan, math.inf])
OFFSETS = st.sampled_from([0.0, 0.0, 0.0, 1e-12, 1e-3, -0.004])


@pytest.fixture(scope="module")
def flavours(fmu_dir, tmp_path_factory):
    """Per unit kind, the extracted Python and native FMUs: (model description, folder) each. The
    Python trajectory unit carries the scenario in its resources, as the native one does."""
    from irb140.control.motion import segments_of
    from irb140.planning.plans import plan_text
    from irb140_fmus.build import ensure_native, with_resource

    text = SCENARIO.read_text()
    native = ensure_native(fmu_dir, text, segments_of(plan_text(text)).plan)
    out = {}
    for name in UNITS:
        python = fmu_dir / f"{name}.fmu"
        if name == "trajectory":
            python = with_resource(
                python, "scenario.toml", text.encode(), tmp_path_factory.mktemp("t") / "trajectory.fmu"
            )
        out[name] = [(read_model_description(str(f)), extract(str(f))) for f in (python, native[name])]
    yield out
    for pair in out.values():
        for _, folder in pair:
            shutil.rmtree(folder, ignore_errors=True)


class Instance:
    """One FMU instance, its calls returning their status (no exception)."""

    def __init__(self, md, folder, name):
        self.md = md
        self.fmu = FMU2Slave(
            guid=md.guid, unzipDirectory=folder, modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name
        )
        self.fmu.instantiate(loggingOn=False)

    def call(self, method, *args):
        try:
            got = getattr(self.fmu, method)(*args)
        except FMICallException as err:
            return err.status, None
        return OK, got

    def free(self):
        try:
            self.fmu.freeInstance()
        except Exception:  # (a failed instance is still freed once)
            pass


def values_equal(a, b) -> bool:
    """The same values (NaN equal to NaN); calls that return a status only compare equal."""
    if not isinstance(a, (list, tuple)) or not isinstance(b, (list, tuple)):
        return type(a) is type(b) or a == b
    return len(a) == len(b) and all(
        (x == y) or (isinstance(x, float) and math.isnan(x) and math.isnan(y)) for x, y in zip(a, b)
    )


def machine_for(pair, name):
    (md_py, dir_py), (md_nat, dir_nat) = pair
    variables = md_py.modelVariables
    by_type = {kind: [v for v in variables if v.type == kind] for kind in ("Real", "Integer", "Boolean", "String")}
    settable = [v for v in variables if v.causality in ("input", "parameter")]
    outputs = [v for v in variables if v.causality == "output"]
    text = SCENARIO.read_text()

    class Lockstep(RuleBasedStateMachine):
        @initialize()
        def start(self):
            self.units = [Instance(md_py, dir_py, "python"), Instance(md_nat, dir_nat, "native")]
            self.mode, self.time = "instantiated", 0.0

        def both(self, method, *args):
            (s1, v1), (s2, v2) = (u.call(method, *args) for u in self.units)
            assert s1 == s2, (method, args, s1, s2, self.mode)
            if s1 == OK:
                assert values_equal(v1, v2), (method, args, v1, v2)
            return s1

        @rule(start=st.sampled_from([0.0, 0.5, math.nan, math.inf]))
        def setup_experiment(self, start):
            status = self.both("setupExperiment", None, start, None)
            prescribed = OK if self.mode == "instantiated" and math.isfinite(start) else ERROR
            assert status == prescribed
            if status == OK:
                self.time = start

        @rule()
        def enter_initialization(self):
            status = self.both("enterInitializationMode")
            assert status == (OK if self.mode == "instantiated" else ERROR)
            if status == OK:
                self.mode = "initialization"

        @rule()
        def exit_initialization(self):
            status = self.both("exitInitializationMode")
            if self.mode != "initialization":
                assert status == ERROR
            elif status == OK:
                self.mode = "step"

        @rule(data=st.data())
        def set_value(self, data):
            var = data.draw(st.sampled_from(settable + outputs))
            if var.type == "Real":
                value = data.draw(REALS)
            elif var.type == "Integer":
                value = data.draw(INTEGERS)
            elif var.type == "Boolean":
                value = data.draw(st.booleans())
            else:
                value = data.draw(
                    st.sampled_from(["", text, "   ", "[[segments]]\npath = 'zz'\n", "scenario.toml", "missing.toml"])
                )
            status = self.both(f"set{var.type}", [var.valueReference], [value])
            if self.mode == "terminated" or var.causality == "output":
                assert status == ERROR
            elif var.causality == "parameter" and self.mode not in ("instantiated", "initialization"):
                assert status == ERROR
            elif var.type == "Real" and not math.isfinite(value):
                assert status == ERROR
            else:
                assert status == OK

        @rule(kind=st.sampled_from(["Real", "Integer", "Boolean", "String"]))
        def get_values(self, kind):
            listed = [v.valueReference for v in by_type[kind]]
            if listed:
                self.both(f"get{kind}", listed)  # OK, or the same error in both (a unit that cannot compute)

        @rule(kind=st.sampled_from(["Real", "Integer", "Boolean"]), vr=st.sampled_from([99999, 0]))
        def get_with_a_wrong_reference(self, kind, vr):
            known = {v.valueReference: v.type for v in variables}
            status = self.both(f"get{kind}", [vr])
            if known.get(vr) != kind:
                assert status == ERROR

        @rule(offset=OFFSETS, h=STEPS)
        def do_step(self, offset, h):
            t = self.time + offset
            status = self.both("doStep", t, h)
            legal = (
                self.mode == "step" and math.isfinite(h) and h > 0.0 and abs(offset) <= 1e-9 * max(1.0, abs(self.time))
            )
            if not legal:
                assert status == ERROR
            elif status == OK:
                self.time = t + h
            else:
                self.mode = "error"

        @rule()
        def terminate(self):
            status = self.both("terminate")
            assert status == (OK if self.mode in ("initialization", "step", "error") else ERROR)
            if status == OK:
                self.mode = "terminated"

        @precondition(lambda self: self.mode != "instantiated")
        @rule()
        def reset(self):
            assert self.both("reset") == OK
            self.mode, self.time = "instantiated", 0.0

        def teardown(self):
            for unit in getattr(self, "units", []):
                unit.free()

    Lockstep.__name__ = f"Lockstep_{name}"
    return Lockstep


@pytest.mark.parametrize("name", UNITS)
def test_random_fmi_call_sequences_keep_the_standard_in_both_flavours_alike(flavours, name):
    machine = machine_for(flavours[name], name)
    run_state_machine_as_test(
        machine,
        settings=settings(
            max_examples=int(os.environ.get("IRB140_FUZZ_EXAMPLES", "30")),
            stateful_step_count=30,
            deadline=None,
            suppress_health_check=list(HealthCheck),
        ),
    )


def test_a_ctypes_null_argument_is_an_error_not_a_crash(flavours):
    """NULL value arrays with a count: an error in both flavours (a host's bug must not crash a unit)."""
    for md, folder in flavours["plant"]:
        unit = Instance(md, folder, "null")
        function = unit.fmu.dll.fmi2GetReal
        function.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t, ctypes.c_void_p]
        function.restype = ctypes.c_int
        assert function(unit.fmu.component, None, 3, None) == ERROR
        unit.free()

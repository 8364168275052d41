"""Support shared by the IRB140 co-simulation units (bundled inside every FMU).

* :class:`ContractUnit`: the FMI 2.0 rules every unit keeps, whatever host drives it: the
  life cycle (instantiated, initialisation, stepping, terminated), values set only where the
  standard allows (no outputs; fixed parameters only before initialisation ends; finite Reals),
  outputs computed from the present inputs whenever they are read (``set`` then ``get`` at one
  communication point is exact), step sizes and communication points checked. A broken rule
  raises :class:`FmiError`, which the units' C layer (``fmus/native``) returns as fmi2Error
  with the message logged; :class:`FmiDiscard` is fmi2Discard.
* :func:`check_library`: refuse to run with an ``irb140`` library other than the one the FMU
  was built with (two FMUs in one process share one module).
* :func:`find_environment`: in a host that is not the Python the FMU was built with (a C
  host embedding Python), make numpy, scipy and pythonfmu importable from the build
  environment's site-packages, recorded in the build record.
"""

from __future__ import annotations

import json
import math
import pathlib
import sys
from operator import attrgetter

BUILD_INFO = "irb140_build.json"
#: This module's own source, read at import (the folder it came from may be deleted later).
SOURCE = pathlib.Path(__file__).read_bytes()


def find_environment(resources: pathlib.Path = pathlib.Path(__file__).resolve().parent) -> list[str]:
    """Append the build environment's site-packages to ``sys.path`` if numpy cannot be imported.

    A C host embeds the Python library the FMU was built with, whose own site-packages may not
    hold numpy, scipy and pythonfmu (they were in the build's virtual environment). The build
    record lists that environment's site-packages; nothing is added when they import already.

    Returns
    -------
    list of str
        The folders added.
    """
    import importlib.util

    if importlib.util.find_spec("numpy") is not None and importlib.util.find_spec("pythonfmu") is not None:
        return []
    file = resources / BUILD_INFO
    if not file.exists():
        return []
    added = []
    for folder in json.loads(file.read_text()).get("site_packages", []):
        if folder not in sys.path and pathlib.Path(folder).is_dir():
            sys.path.append(folder)
            added.append(folder)
    return added


find_environment()

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Slave, Fmi2Variability, Integer, Real, String  # noqa: E402
from pythonfmu.default_experiment import DefaultExperiment  # noqa: E402

_CAUSALITY = {
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "parameter": Fmi2Causality.parameter,
}
_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}
_TYPE_NAMES = {Real: "Real", Integer: "Integer", Boolean: "Boolean", String: "String"}
_CONVERT = {Real: float, Integer: int, Boolean: bool, String: str}
_KINDS = {name: kind for kind, name in _TYPE_NAMES.items()}  # the kinds by name (the C layer's)

#: Tolerance on a communication point against the unit's own time (s): libcosim counts time
#: in nanoseconds and passes it as a double.
TIME_TOLERANCE = 1e-9

#: The default experiment of every unit: the ABB controller's 4 ms step.
DEFAULT_EXPERIMENT = DefaultExperiment(start_time=0.0, step_size=0.004)


class FmiError(Exception):
    """A call that breaks an FMI rule or fails: returned to the host as fmi2Error."""

    fmi_status = 3


class FmiDiscard(Exception):
    """A step that cannot be completed: returned as fmi2Discard."""

    fmi_status = 2


class LibraryMismatch(RuntimeError):
    """The irb140 library in this process is not the one the FMU was built with."""

    fmi_status = 3


def build_info(resources) -> dict:
    """The build record stored in the FMU's resources (empty while pythonfmu inspects the class)."""
    if resources is None:
        return {}
    file = pathlib.Path(resources) / BUILD_INFO
    if not file.exists():
        return {}
    return json.loads(file.read_text())


def check_library(resources) -> dict:
    """Raise :class:`LibraryMismatch` unless the imported irb140 is the one built in.

    Returns
    -------
    dict
        The build record (version, digest, defaults).
    """
    info = build_info(resources)
    if not info:
        return info
    import irb140
    from irb140.provenance import source_digest

    digest = source_digest((SOURCE,))
    if irb140.__version__ != info["version"] or digest != info["digest"]:
        raise LibraryMismatch(
            f"this FMU was built with irb140 {info['version']} (source {info['digest'][:12]}), but the process "
            f"imports irb140 {irb140.__version__} (source {digest[:12]}) from {pathlib.Path(irb140.__file__).parent}: "
            "rebuild the FMUs (irb140 build-fmus) or run them in a process without another irb140"
        )
    return info


def vector(prefix: str, n: int = 3) -> list[str]:
    """``[prefix1, prefix2, ...]``, the naming of the units' vector variables."""
    return [f"{prefix}{i}" for i in range(1, n + 1)]


#: One attribute getter per vector (made on first use: the units read their inputs every step).
_VECTOR_GETTERS: dict[tuple[str, int], attrgetter] = {}


def values(slave, prefix: str, n: int = 3) -> tuple:
    """``(slave.<prefix>1, ..., slave.<prefix>n)`` as floats."""
    getter = _VECTOR_GETTERS.get((prefix, n))
    if getter is None:
        getter = _VECTOR_GETTERS[(prefix, n)] = attrgetter(*vector(prefix, n))
    got = getter(slave)
    return (float(got),) if n == 1 else tuple(map(float, got))


def positive(slave, name: str, value: float) -> float:
    """``value`` if it is a positive finite number, else :class:`FmiError` naming the parameter."""
    if not (math.isfinite(value) and value > 0.0):
        raise FmiError(f"parameter {name} = {value!r} must be a positive number")
    return value


def finite(name: str, value: float, non_negative: bool = False) -> float:
    """``value`` if finite (and non-negative when asked), else :class:`FmiError` naming the parameter."""
    if not math.isfinite(value):
        raise FmiError(f"parameter {name} = {value!r} must be a finite number")
    if non_negative and value < 0.0:
        raise FmiError(f"parameter {name} = {value!r} must be non-negative")
    return value


class ContractUnit(Fmi2Slave):
    """Base of the IRB140 units: the FMI 2.0 co-simulation contract.

    Subclasses declare their variables with :meth:`declare` and implement

    * :meth:`setup`: check the parameters and build the unit's configuration and initial state
      (raise an exception with a message naming the parameter and the rule it breaks);
    * :meth:`compute_outputs`: set the outputs from the present inputs and the committed state,
      committing nothing (called whenever an output is read after an input changed);
    * :meth:`advance`: commit one communication step ``[t, t + h]`` with the present inputs.

    Class attributes: ``output_dependencies`` (for each output, the inputs it depends on within
    a step; the build writes them into the model description) and ``default_experiment``.
    """

    output_dependencies: dict[str, list[str]] = {}
    default_experiment = DEFAULT_EXPERIMENT

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self.default_experiment = type(self).default_experiment  # pythonfmu sets None on the instance
        self.build = check_library(self.resources)
        self.var_units: dict[str, str] = {}
        self._mode = "instantiated"
        self._time = 0.0
        self._input_time = 0.0
        self._stale = True
        self._configured = False
        self._error = ""
        self._cache: dict = {}
        # Whether an input set changes the outputs of the present point: not for a unit whose
        # outputs depend on no input within a step (its state, as the plant's).
        self._feedthrough = any(self.output_dependencies.values()) or not self.output_dependencies
        # Under Jacobi timing (declare_timing, timing = 1) the outputs computed right after a step,
        # for the next point, are held until the next step whatever inputs are set meanwhile.
        self._held = False

    # -- declaration -------------------------------------------------------------------------

    def declare(self, names, causality: str, kind=float, unit: str = "", description: str = "") -> None:
        """Register attributes (already set to their start values) as FMI variables.

        Outputs are ``initial="calculated"`` (their value comes from the unit, not from a start
        value); parameters are fixed and exact; inputs continuous (Real) or discrete.
        """
        for name in names:
            var_type = _TYPES[kind]
            kwargs = {"causality": _CAUSALITY[causality], "description": description}
            if causality == "output":
                kwargs["initial"] = Fmi2Initial.calculated
                kwargs["variability"] = Fmi2Variability.continuous if kind is float else Fmi2Variability.discrete
            elif causality == "parameter":
                kwargs["variability"] = Fmi2Variability.fixed
                kwargs["initial"] = Fmi2Initial.exact
            else:
                kwargs["variability"] = Fmi2Variability.continuous if kind is float else Fmi2Variability.discrete
            self.register_variable(var_type(name, **kwargs))
            if unit and kind is float:
                self.var_units[name] = unit

    def declare_timing(self) -> None:
        """Declare the Integer parameter ``timing``: 0 Gauss–Seidel (the outputs follow the inputs
        set at each point), 1 Jacobi (the outputs are computed at each step, from that step's
        inputs, for the next point, and held until the next step: the same in a master that
        re-reads them after setting new inputs, as OMSimulator does, and in one that does not)."""
        self.timing = 0
        self.declare(
            ["timing"],
            "parameter",
            kind=int,
            description="0 Gauss-Seidel: outputs follow the inputs; 1 Jacobi: computed at each step and held",
        )

    @property
    def holds_outputs(self) -> bool:
        """The unit runs under Jacobi timing (see :meth:`declare_timing`)."""
        return int(getattr(self, "timing", 0)) == 1

    def check_timing(self) -> None:
        """Refuse a ``timing`` other than 0 or 1 (raises :class:`FmiError` naming it)."""
        if int(getattr(self, "timing", 0)) not in (0, 1):
            raise FmiError(f"parameter timing = {int(self.timing)}: must be 0 (Gauss-Seidel) or 1 (Jacobi)")

    # -- what subclasses implement ----------------------------------------------------------

    def setup(self) -> None:
        """Check the parameters and build the configuration and the initial state."""

    def compute_outputs(self) -> None:
        """Set the outputs from the present inputs and the committed state."""

    def advance(self, current_time: float, step_size: float) -> bool | None:
        """Commit one communication step with the present inputs; False discards it."""
        return True

    # -- life cycle --------------------------------------------------------------------------

    def _require(self, what: str, *modes: str) -> None:
        if self._mode not in modes:
            extra = f" ({self._error})" if self._mode == "error" and self._error else ""
            raise FmiError(f"{what} is not allowed when the unit is {self._mode}{extra}")

    def _configure(self) -> None:
        if not self._configured:
            try:
                self.setup()
            except FmiError:
                raise
            except Exception as err:  # the domain's typed errors, with their one-line messages
                raise FmiError(str(err)) from None
            self._configured = True
            self._stale = True

    def _refresh(self) -> None:
        if self._mode not in ("initialization", "step", "error"):
            return
        self._configure()
        if self._stale:
            try:
                self.compute_outputs()
            except FmiError:
                raise
            except Exception as err:
                raise FmiError(f"{type(err).__name__}: {err}") from None
            self._stale = False

    def setup_experiment(self, start_time, stop_time, tolerance):
        self._require("fmi2SetupExperiment", "instantiated")
        if not math.isfinite(start_time):
            raise FmiError(f"start time {start_time!r} is not finite")
        self._time = self._input_time = float(start_time)

    def enter_initialization_mode(self):
        self._require("fmi2EnterInitializationMode", "instantiated")
        self._mode = "initialization"
        self._stale = True

    def exit_initialization_mode(self):
        self._require("fmi2ExitInitializationMode", "initialization")
        self._configure()
        self._mode = "step"
        self._stale = True
        self._refresh()

    def do_step(self, current_time, step_size):
        self._require("fmi2DoStep", "step")
        if not (math.isfinite(step_size) and step_size > 0.0):
            raise FmiError(f"step size {step_size!r} must be a positive number of seconds")
        if not (
            math.isfinite(current_time) and abs(current_time - self._time) <= TIME_TOLERANCE * max(1.0, abs(self._time))
        ):
            raise FmiError(f"communication point {current_time!r} is not the unit's time {self._time!r}")
        if self._held:  # the inputs set since the last step count now
            self._held, self._stale = False, True
        self._refresh()
        try:
            ok = self.advance(current_time, step_size)
        except (FmiError, FmiDiscard) as err:
            self._mode, self._error = "error", str(err)
            raise
        except Exception as err:
            self._mode, self._error = "error", f"{type(err).__name__}: {err}"
            raise FmiError(self._error) from None
        self._time = current_time + step_size
        self._stale = True
        if self.holds_outputs:
            self._refresh()  # the next point's outputs, from this step's inputs
            self._held = True
        if ok is False:
            return False
        return True

    def terminate(self):
        self._require("fmi2Terminate", "initialization", "step", "error")
        self._mode = "terminated"

    @property
    def input_age(self) -> float:
        """Time since the inputs were last set (s): 0 at the point they were set, the step size
        when the outputs are read after a step with no new inputs (the Jacobi reading)."""
        return self._time - self._input_time

    # -- values ------------------------------------------------------------------------------

    def _variables(self, vrs, kind):
        """``(names, inputs only, any fixed parameter, attribute getter, reader)`` of a list of value
        references of one type (made once per list); ``reader(self)`` is the list of their values,
        converted to the type."""
        key = (kind, *vrs)
        entry = self._cache.get(key)
        if entry is None:
            names, inputs_only, fixed = [], True, False
            for vr in vrs:
                var = self.vars.get(vr)
                if var is None:
                    raise FmiError(f"no variable has the value reference {vr}")
                if not isinstance(var, kind):
                    raise FmiError(
                        f"{var.name} (value reference {vr}) is a {_TYPE_NAMES[type(var)]}, not a {_TYPE_NAMES[kind]}"
                    )
                names.append(var.local_name)
                inputs_only = inputs_only and var.causality == Fmi2Causality.input
                fixed = fixed or var.causality == Fmi2Causality.parameter
            getter = attrgetter(*names)
            convert = _CONVERT[kind]
            if len(names) == 1:

                def reader(slave, getter=getter, convert=convert):
                    return [convert(getter(slave))]
            else:

                def reader(slave, getter=getter, convert=convert):
                    return list(map(convert, getter(slave)))

            entry = self._cache[key] = (tuple(names), inputs_only, fixed, getter, reader)
        return entry

    def _get(self, vrs, kind):
        if not vrs:
            return []
        reader = self._variables(vrs, kind)[4]
        if self._stale:
            self._refresh()
        return reader(self)

    def get_real(self, vrs):
        return self._get(vrs, Real)

    def get_integer(self, vrs):
        return self._get(vrs, Integer)

    def get_boolean(self, vrs):
        return self._get(vrs, Boolean)

    def get_string(self, vrs):
        return self._get(vrs, String)

    def _set(self, vrs, values, kind, convert):
        if not vrs:
            return
        self._assign(vrs, self._variables(vrs, kind), values, kind, convert)

    def _assign(self, vrs, entry, values, kind, convert):
        """Set ``values`` to the variables ``vrs`` (their :meth:`_variables` ``entry``), by FMI's rules."""
        names, inputs_only, fixed = entry[:3]
        if self._mode == "terminated":
            raise FmiError("setting a value is not allowed when the unit is terminated")
        if not inputs_only:
            for vr in vrs:
                var = self.vars[vr]
                if var.causality not in (Fmi2Causality.input, Fmi2Causality.parameter):
                    raise FmiError(f"{var.name} is an {var.causality.name}: it cannot be set")
                if var.causality == Fmi2Causality.parameter and self._mode not in ("instantiated", "initialization"):
                    raise FmiError(f"{var.name} is a fixed parameter: it cannot be set after initialisation")
        converted = list(map(convert, values))
        if kind is Real:
            total = sum(converted)
            if total - total != 0.0:  # some value is NaN or infinite (or the sum overflowed)
                for name, v in zip(names, converted):
                    if not math.isfinite(v):
                        raise FmiError(f"{name} = {v!r} is not a finite number")
        self.__dict__.update(zip(names, converted))
        self._input_time = self._time
        if self._held and inputs_only:
            return  # Jacobi timing: the outputs stand; the inputs count at the next step
        if fixed:
            self._configured = False
        if fixed or self._feedthrough:
            self._stale = True

    def set_real(self, vrs, values):
        self._set(vrs, values, Real, float)

    def set_integer(self, vrs, values):
        self._set(vrs, values, Integer, int)

    def set_boolean(self, vrs, values):
        self._set(vrs, values, Boolean, bool)

    def set_string(self, vrs, values):
        self._set(vrs, values, String, str)

    # -- accessors bound to one list of value references, for an in-process master -----------

    def bound_getter(self, vrs, kind=Real):
        """``() -> values``: ``get_real(vrs)`` (``kind`` Integer, Boolean, String, or their names: the
        others) with the list's variables looked up once, at the first call (the same checks,
        values and errors). The units' C layer and the direct engine keep one per list they read."""
        vrs = list(vrs)
        kind = _KINDS.get(kind, kind)
        if not vrs:
            return list  # as _get: nothing to read, nothing computed
        entry = []

        def get():
            if not entry:
                entry.append(self._variables(vrs, kind)[4])
            if self._stale:
                self._refresh()
            return entry[0](self)

        return get

    def bound_setter(self, vrs, kind=Real):
        """``(values) -> None``: ``set_real(vrs, values)`` (``kind`` as in :meth:`bound_getter`) with the
        list's variables looked up once, at the first call (the same checks and errors)."""
        vrs = list(vrs)
        kind = _KINDS.get(kind, kind)
        convert = _CONVERT[kind]
        if not vrs:
            return lambda values: None  # as _set: nothing to set, nothing checked
        entry = []

        def set_(values):
            if not entry:
                entry.append(self._variables(vrs, kind))
            self._assign(vrs, entry[0], values, kind, convert)

        return set_


#: Inputs of both controller units (the PD unit accepts qdd_ref and ignores it).
CONTROLLER_INPUTS = vector("q") + vector("qd") + vector("q_ref") + vector("qd_ref") + vector("qdd_ref")
#: The orbital controller's feed-forward inputs: the reference where its torque acts.
FEEDFORWARD_INPUTS = vector("q_ff") + vector("qd_ff") + vector("qdd_ff")


def declare_controller(slave, friction_compensation: bool, qdd_note: str = "") -> None:
    """Declare the connectors and parameters the controller units share.

    Parameters
    ----------
    slave : ContractUnit
        The controller unit.
    friction_compensation : bool
        Its default.
    qdd_note : str
        Appended to the description of ``qdd_ref``.
    """
    for name in CONTROLLER_INPUTS:
        setattr(slave, name, 0.0)
    for i in range(1, 4):
        setattr(slave, f"tau{i}", 0.0)
    slave.friction_compensation = friction_compensation
    slave.model_scale = 1.0
    slave.declare(vector("q"), "input", unit="rad", description="measured joint angle")
    slave.declare(vector("qd"), "input", unit="rad/s", description="measured joint velocity")
    slave.declare(vector("q_ref"), "input", unit="rad", description="reference Phi(s)")
    slave.declare(vector("qd_ref"), "input", unit="rad/s", description="reference Phi'(s) sd")
    slave.declare(vector("qdd_ref"), "input", unit="rad/s2", description=f"reference acceleration{qdd_note}")
    slave.declare(vector("tau"), "output", unit="N.m", description="joint torque")
    slave.declare(["friction_compensation"], "parameter", kind=bool, description="add F^(qd*)")
    slave.declare(["model_scale"], "parameter", unit="1", description="scale on the model's masses and inertias")


def declare_feedforward(slave, note: str = "") -> None:
    """Declare the feed-forward inputs (the reference where the torque acts) both controllers take."""
    for name in FEEDFORWARD_INPUTS:
        setattr(slave, name, 0.0)
    slave.declare(vector("q_ff"), "input", unit="rad", description=f"reference where the torque acts{note}")
    slave.declare(vector("qd_ff"), "input", unit="rad/s", description=f"its velocity{note}")
    slave.declare(vector("qdd_ff"), "input", unit="rad/s2", description=f"its acceleration{note}")


def controller_model(slave):
    """The controller's model estimates (thesis parameters scaled by ``model_scale``)."""
    from irb140.model.parameters import RobotParameters

    return RobotParameters().scaled(positive(slave, "model_scale", float(slave.model_scale)))


def diagonal_gains(slave):
    """Validated ``kp1..3``, ``kd1..3`` of a unit as :class:`irb140.control.controllers.Gains`."""
    from irb140.control.controllers import Gains

    for name in ("kp", "kd"):
        for i, v in enumerate(values(slave, name)):
            finite(f"{name}{i + 1}", v, non_negative=True)
    return Gains(values(slave, "kp"), values(slave, "kd"))

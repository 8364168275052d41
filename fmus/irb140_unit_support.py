"""Support shared by the IRB140 co-simulation units (bundled inside every FMU).

* :func:`check_library`: refuse to run with an ``irb140`` library other than
  the one the FMU was built with (two FMUs in one process share one module).
* :func:`register`: declare a group of variables with the conventions the
  units share (outputs ``initial=exact`` with their start value, discrete
  variability for Integer and Boolean outputs, never ``initial`` on inputs).
"""

from __future__ import annotations

import json
import pathlib

from pythonfmu import Boolean, Fmi2Causality, Fmi2Initial, Fmi2Variability, Integer, Real, String

BUILD_INFO = "irb140_build.json"
#: This module's own source, read at import (the folder it came from may be deleted later).
SOURCE = pathlib.Path(__file__).read_bytes()

_CAUSALITY = {
    "input": Fmi2Causality.input,
    "output": Fmi2Causality.output,
    "parameter": Fmi2Causality.parameter,
}
_TYPES = {float: Real, int: Integer, bool: Boolean, str: String}


class LibraryMismatch(RuntimeError):
    """The irb140 library in this process is not the one the FMU was built with."""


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


def register(slave, names, causality: str, kind=float, description: str = "") -> None:
    """Register attributes of ``slave`` (already set to their start values) as FMI variables."""
    for name in names:
        var_type = _TYPES[kind]
        kwargs = {"causality": _CAUSALITY[causality], "description": description}
        if causality == "output":
            kwargs["initial"] = Fmi2Initial.exact
            kwargs["variability"] = Fmi2Variability.continuous if kind is float else Fmi2Variability.discrete
        elif causality == "parameter":
            kwargs["variability"] = Fmi2Variability.fixed
            kwargs["initial"] = Fmi2Initial.exact
        else:
            kwargs["variability"] = Fmi2Variability.continuous if kind is float else Fmi2Variability.discrete
        slave.register_variable(var_type(name, **kwargs))


def vector(prefix: str, n: int = 3) -> list[str]:
    """``[prefix1, prefix2, ...]``, the naming of the units' vector variables."""
    return [f"{prefix}{i}" for i in range(1, n + 1)]


def values(slave, prefix: str, n: int = 3) -> tuple:
    """``(slave.<prefix>1, ..., slave.<prefix>n)`` as floats."""
    return tuple(float(getattr(slave, f"{prefix}{i}")) for i in range(1, n + 1))


def controller_model(slave):
    """The controller's model estimates (thesis parameters scaled by ``model_scale``)."""
    import math

    from irb140.errors import IRB140Error
    from irb140.parameters import RobotParameters

    scale = float(slave.model_scale)
    if not (math.isfinite(scale) and scale > 0.0):
        raise IRB140Error(f"parameter model_scale = {scale!r} must be a positive number")
    return RobotParameters().scaled(scale)


def diagonal_gains(slave):
    """Validated ``kp1..3``, ``kd1..3`` of a unit as :class:`irb140.controllers.Gains`."""
    import math

    from irb140.controllers import Gains
    from irb140.errors import IRB140Error

    for name in ("kp", "kd"):
        for i, v in enumerate(values(slave, name)):
            if not (math.isfinite(v) and v >= 0.0):
                raise IRB140Error(f"parameter {name}{i + 1} = {v!r} must be a finite, non-negative gain")
    return Gains(values(slave, "kp"), values(slave, "kd"))


class FastRealAccess:
    """Faster ``get_*``/``set_real`` for units whose variables are plain attributes.

    pythonfmu looks every value reference up and calls a getter per variable;
    this mixin checks a list of value references once (each must be of the
    requested type), then reads with :func:`operator.attrgetter` and writes
    the instance dict.
    """

    def _access(self, vrs, kind, convert):
        key = (kind, *vrs)
        cache = self.__dict__.setdefault("_fast_access", {})
        entry = cache.get(key)
        if entry is None:
            from operator import attrgetter

            names = []
            for vr in vrs:
                var = self.vars[vr]
                if not isinstance(var, kind):
                    raise TypeError(f"Variable with valueReference={vr} is not of type {kind.__name__}!")
                names.append(var.local_name)
            getter = attrgetter(*names)
            if len(names) == 1:
                read = lambda obj: [convert(getter(obj))]  # noqa: E731
            else:
                read = lambda obj: [convert(v) for v in getter(obj)]  # noqa: E731
            entry = cache[key] = (tuple(names), read)
        return entry

    def get_real(self, vrs):
        return self._access(vrs, Real, float)[1](self)

    def get_integer(self, vrs):
        return self._access(vrs, Integer, int)[1](self)

    def get_boolean(self, vrs):
        return self._access(vrs, Boolean, bool)[1](self)

    def set_real(self, vrs, values):
        names = self._access(vrs, Real, float)[0]
        self.__dict__.update(zip(names, map(float, values)))


def guarded_step(step):
    """Wrap a unit's ``do_step``: an exception is logged as an FMI error and the step fails.

    pythonfmu turns an exception escaping ``do_step`` into a fatal error that
    also releases the Python instance, after which ``fmi2FreeInstance``
    crashes the host; a failed step (``False``, fmi2Discard) with a logged
    message leaves the instance usable and freeable.
    """
    import functools

    from pythonfmu.enums import Fmi2Status

    @functools.wraps(step)
    def wrapper(self, current_time, step_size):
        try:
            return step(self, current_time, step_size)
        except Exception as err:  # noqa: BLE001 - reported to the host through the FMI logger
            self.log(f"{type(err).__name__}: {err}", Fmi2Status.error)
            return False

    return wrapper


def guarded_init(init):
    """Wrap ``exit_initialization_mode``: log an exception as an FMI error, then re-raise.

    Initialisation has no failure return in pythonfmu, so the exception must
    escape (the host sees fmi2Fatal); the log line carries the readable message.
    """
    import functools

    from pythonfmu.enums import Fmi2Status

    @functools.wraps(init)
    def wrapper(self):
        try:
            return init(self)
        except Exception as err:
            self.log(f"{type(err).__name__}: {err}", Fmi2Status.error)
            raise

    return wrapper


#: Inputs of both controller units (the PD unit accepts qdd_ref and ignores it).
CONTROLLER_INPUTS = vector("q") + vector("qd") + vector("q_ref") + vector("qd_ref") + vector("qdd_ref")


def register_controller(slave, friction_compensation: bool, qdd_note: str = "") -> None:
    """Declare the connectors and parameters the controller units share.

    Parameters
    ----------
    slave : Fmi2Slave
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
    register(slave, vector("q"), "input", description="measured joint angle, rad")
    register(slave, vector("qd"), "input", description="measured joint velocity, rad/s")
    register(slave, vector("q_ref"), "input", description="reference Phi(s), rad")
    register(slave, vector("qd_ref"), "input", description="reference Phi'(s) sd, rad/s")
    register(slave, vector("qdd_ref"), "input", description=f"reference acceleration, rad/s^2{qdd_note}")
    register(slave, vector("tau"), "output", description="joint torque, N m")
    register(slave, ["friction_compensation"], "parameter", kind=bool, description="add F^(qd*)")
    register(slave, ["model_scale"], "parameter", description="scale on the model's masses and inertias")

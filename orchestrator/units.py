"""Units the master steps: an FMU through fmpy, or the same pythonfmu unit in-process.

Both kinds expose the same small interface (:class:`Unit`), built from the
FMU's model description, so the master cannot tell them apart:

* :class:`FmuUnit` loads the FMU's binary through fmpy and calls the FMI 2.0
  C API (the ``fmu`` engine);
* :class:`DirectUnit` imports the Python class a pythonfmu FMU carries in its
  resources and calls it directly, without the FMI layer (the ``direct``
  engine, for speed comparisons and debugging: the numbers are identical).
"""

from __future__ import annotations

import atexit
import functools
import importlib.util
import logging
import os
import pathlib
import shutil
import sys
import tempfile
from ctypes import CDLL, c_double, c_int, c_size_t, c_uint, c_void_p
from dataclasses import dataclass
from typing import Any, Callable

from .errors import UnitError

_log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Variable:
    """A scalar variable of a unit."""

    name: str
    vr: int
    type: str  # Real | Integer | Boolean | String
    causality: str
    variability: str
    start: Any = None


@dataclass(frozen=True)
class Description:
    """What the master needs of a model description.

    Attributes
    ----------
    variables : dict of str to Variable
    dependencies : dict of str to tuple of str or None
        For each output, the inputs it depends on within a step; None when
        the FMU does not say (then it depends on all inputs).
    guid, model_identifier : str
    """

    variables: dict[str, Variable]
    dependencies: dict[str, tuple[str, ...] | None]
    guid: str
    model_identifier: str

    def outputs(self) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == "output"]

    def inputs(self) -> list[Variable]:
        return [v for v in self.variables.values() if v.causality == "input"]


def _identity(fmu: pathlib.Path) -> tuple:
    """What identifies an FMU file's content for this process's caches: path, size, mtime."""
    st = fmu.stat()
    return (str(fmu.resolve()), st.st_size, st.st_mtime_ns)


#: Per process: FMU identity -> Description, and -> the folder it is extracted to with the process
#: that made it (a forked child inherits the table, not the folders), removed at exit by that process.
_DESCRIPTIONS: dict[tuple, Description] = {}
_EXTRACTED: dict[tuple, tuple[pathlib.Path, int]] = {}
#: The process whose multiprocessing exit finalizer is in place (0: none).
_HOOKED_PID = 0


@atexit.register
def _remove_extracted() -> None:
    """Remove the folders this process extracted (not those of a parent it was forked from)."""
    pid = os.getpid()
    for folder, made_by in _EXTRACTED.values():
        if made_by == pid:
            shutil.rmtree(folder, ignore_errors=True)
    _EXTRACTED.clear()


def _remove_at_exit() -> None:
    """Have this process remove its folders when it ends: ``atexit`` for a process that returns
    from its main, multiprocessing's exit finalizers for one of its children (which end with
    ``os._exit``, skipping ``atexit``: a study's Dask workers)."""
    global _HOOKED_PID
    if _HOOKED_PID != os.getpid():
        from multiprocessing import util

        _HOOKED_PID = os.getpid()
        util.Finalize(None, _remove_extracted, exitpriority=0)


def extracted(fmu: pathlib.Path, unit: str) -> pathlib.Path:
    """The folder an FMU is extracted to, once per process (a study's cases reuse it).

    Raises
    ------
    UnitError
        When the archive cannot be extracted.
    """
    import zipfile

    key = _identity(pathlib.Path(fmu))
    folder, _ = _EXTRACTED.get(key, (None, 0))
    if folder is None or not folder.is_dir():
        folder = pathlib.Path(tempfile.mkdtemp(prefix=f"irb140_{unit}_"))
        try:
            with zipfile.ZipFile(fmu) as z:
                z.extractall(folder)
        except (OSError, zipfile.BadZipFile) as err:
            shutil.rmtree(folder, ignore_errors=True)
            raise UnitError(f"unit {unit}: cannot extract {str(fmu)!r} ({err})") from None
        _EXTRACTED[key] = (folder, os.getpid())
        _remove_at_exit()
    return folder


def read_description(fmu: pathlib.Path, unit: str) -> Description:
    """Read an FMU's model description (FMI 2.0 co-simulation), once per process and file.

    Raises
    ------
    UnitError
        Missing or unreadable FMU, or not co-simulation.
    """
    from fmpy import read_model_description

    if not pathlib.Path(fmu).is_file():
        raise UnitError(f"unit {unit}: FMU file {str(fmu)!r} not found")
    key = _identity(pathlib.Path(fmu))
    known = _DESCRIPTIONS.get(key)
    if known is not None:
        return known
    try:
        md = read_model_description(str(fmu))
    except Exception as err:  # fmpy raises bare exceptions for broken archives
        raise UnitError(f"unit {unit}: cannot read {str(fmu)!r} as an FMU ({err})") from None
    if md.coSimulation is None or md.fmiVersion != "2.0":
        raise UnitError(f"unit {unit}: {str(fmu)!r} is not an FMI 2.0 co-simulation FMU")
    variables = {
        v.name: Variable(v.name, v.valueReference, v.type, v.causality, v.variability, v.start)
        for v in md.modelVariables
    }
    deps: dict[str, tuple[str, ...] | None] = {}
    for out in md.outputs:
        deps[out.variable.name] = None if out.dependencies is None else tuple(d.name for d in out.dependencies)
    desc = _DESCRIPTIONS[key] = Description(variables, deps, md.guid, md.coSimulation.modelIdentifier)
    return desc


class Unit:
    """What the master uses of a unit; values are lists in the order of ``vrs``.

    A concrete unit provides the lifecycle calls and the accessors bound to one list of value
    references (the stepping loop keeps them; the FMU engine builds its C buffers there). The
    one-off reads and writes go through those accessors, here, once for both engines.
    """

    name: str
    description: Description

    def instantiate(self) -> None:
        raise NotImplementedError

    def set_parameters(self, values: dict) -> None:
        raise NotImplementedError

    def initialize(self, start_time: float, stop_time: float) -> None:
        raise NotImplementedError

    def do_step(self, time: float, step: float) -> None:
        raise NotImplementedError

    def close(self) -> None:
        raise NotImplementedError

    def real_setter(self, vrs: list[int]) -> Callable[[list[float]], None]:
        raise NotImplementedError

    def real_getter(self, vrs: list[int]) -> Callable[[], list[float]]:
        raise NotImplementedError

    def integer_getter(self, vrs: list[int]) -> Callable[[], list[int]]:
        raise NotImplementedError

    def boolean_getter(self, vrs: list[int]) -> Callable[[], list[bool]]:
        raise NotImplementedError

    def set_real(self, vrs: list[int], values: list[float]) -> None:
        self.real_setter(vrs)(values)

    def get_real(self, vrs: list[int]) -> list[float]:
        return self.real_getter(vrs)()

    def get_integer(self, vrs: list[int]) -> list[int]:
        return self.integer_getter(vrs)()

    def get_boolean(self, vrs: list[int]) -> list[bool]:
        return self.boolean_getter(vrs)()

    def _typed_parameters(self, values: dict) -> dict[str, list]:
        """Group parameter values by FMI type, checking names, causality and types."""
        groups: dict[str, list] = {"Real": [], "Integer": [], "Boolean": [], "String": []}
        for name, value in values.items():
            var = self.description.variables.get(name)
            if var is None:
                raise UnitError(f"unit {self.name}: no variable {name!r} to set")
            if var.causality not in ("parameter", "input"):
                raise UnitError(f"unit {self.name}: {name} is an {var.causality}, not a parameter")
            ok = {
                "Real": isinstance(value, (int, float)) and not isinstance(value, bool),
                "Integer": isinstance(value, int) and not isinstance(value, bool),
                "Boolean": isinstance(value, bool),
                "String": isinstance(value, str),
            }[var.type]
            if not ok:
                raise UnitError(f"unit {self.name}: parameter {name} = {value!r} is not a {var.type}")
            groups[var.type].append((var.vr, value))
        return groups


#: Units by instance name, for the one logger callback every instance gets. fmpy's native logger
#: proxy (which formats the variadic message) keeps a single, process-wide Python callback: with a
#: callback per unit, every unit's messages would reach the last unit instantiated.
_LOG_TARGETS: dict[str, "FmuUnit"] = {}
_LOGGER = None


def _shared_logger():
    global _LOGGER
    if _LOGGER is None:
        from fmpy.fmi2 import fmi2CallbackLoggerTYPE

        def log(_env, instance, status, _category, message):
            text = message.decode("utf-8", "replace").strip() if message else ""
            name = instance.decode("utf-8", "replace") if instance else ""
            unit = _LOG_TARGETS.get(name)
            if unit is not None and status >= 3 and text:  # fmi2Error, fmi2Fatal
                unit.messages.append(text.splitlines()[-1])

        _LOGGER = fmi2CallbackLoggerTYPE(log)
    return _LOGGER


#: Loaded FMU libraries whose instance was freed, by extracted folder and model identifier: the
#: next instance of the same unit in the process reuses one (fmpy's freeInstance also unloads the
#: library, and loading it again binds every FMI function anew, some 4 ms an instance; FMI 2.0
#: lets one loaded library instantiate again).
_IDLE: dict[tuple[str, str], list] = {}


class FmuUnit(Unit):
    """An FMU instance driven through fmpy's FMI 2.0 API."""

    def __init__(self, name: str, fmu: pathlib.Path, description: Description):
        self.name = name
        self.description = description
        self.messages: list[str] = []
        self._dir = str(extracted(pathlib.Path(fmu), name))
        self._fmu = None
        self._fatal = False
        self._initialising = False  # fmi2EnterInitializationMode succeeded: fmi2Terminate may follow

    def _detail(self, since: int, fallback: str) -> str:
        """The first error the FMU logged since message ``since`` (the unit's own words)."""
        return self.messages[since] if len(self.messages) > since else fallback

    def _call(self, what: str, fn, *args):
        since = len(self.messages)
        try:
            return fn(*args)
        except Exception as err:
            # After fmi2Fatal the instance may not be used again, not even freed.
            self._fatal = getattr(err, "status", 4) >= 4
            raise UnitError(f"unit {self.name}: {what} failed: {self._detail(since, str(err))}") from None

    def instantiate(self) -> None:
        from ctypes import byref

        from fmpy.fmi1 import calloc, free
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
        )

        _LOG_TARGETS[self.name] = self
        self._callbacks = fmi2CallbackFunctions()
        self._callbacks.logger = _shared_logger()
        self._callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        try:
            from fmpy.logging import addLoggerProxy

            addLoggerProxy(byref(self._callbacks))
        except (ImportError, AttributeError, OSError) as err:  # the proxy only formats variadic messages
            _log.debug("fmpy's logger proxy is not available: %s", err)
        idle = _IDLE.get((self._dir, self.description.model_identifier))
        if idle:
            self._fmu = idle.pop()
            self._fmu.instanceName = self.name
        else:
            self._fmu = FMU2Slave(
                guid=self.description.guid,
                unzipDirectory=self._dir,
                modelIdentifier=self.description.model_identifier,
                instanceName=self.name,
            )
        self._call("instantiation", self._fmu.instantiate, False, self._callbacks, True)
        # The stepping loop calls the C functions directly with buffers and arguments made once
        # per variable list: fmpy's getReal/setReal build new ctypes arrays at every call, and
        # its prototypes convert every argument (a pointer type check per array). These are the
        # same functions of the same loaded library, without prototypes: every argument is
        # passed as the ctypes object made for it.
        dll = self._fmu.dll
        raw = CDLL(dll._name, handle=dll._handle)
        self._component = c_void_p(self._fmu.component)
        self._raw_get, self._raw_set = raw.fmi2GetReal, raw.fmi2SetReal
        self._raw_get_int, self._raw_get_bool = raw.fmi2GetInteger, raw.fmi2GetBoolean
        self._raw_step = raw.fmi2DoStep
        for f in (self._raw_get, self._raw_set, self._raw_get_int, self._raw_get_bool, self._raw_step):
            f.restype = c_int
        self._raw_step.argtypes = [c_void_p, c_double, c_double, c_int]

    def set_parameters(self, values: dict) -> None:
        groups = self._typed_parameters(values)
        for kind, pairs in groups.items():
            if pairs:
                vrs, vals = [p[0] for p in pairs], [p[1] for p in pairs]
                setter = getattr(self._fmu, f"set{kind}")
                self._call(f"setting parameters {sorted(values)}", setter, vrs, vals)

    def initialize(self, start_time: float, stop_time: float) -> None:
        self._call("setupExperiment", self._fmu.setupExperiment, None, start_time, stop_time)
        self._call("initialisation", self._fmu.enterInitializationMode)
        self._initialising = True
        self._call("initialisation", self._fmu.exitInitializationMode)

    def _failed(self, status: int, since: int, what: str, call: str) -> UnitError:
        self._fatal = status > 3  # after fmi2Fatal the instance may not even be freed
        return UnitError(f"unit {self.name}: {what} failed: {self._detail(since, call + ' failed')}")

    def real_setter(self, vrs):
        n = len(vrs)
        vr_arr, val_arr, size = (c_uint * n)(*vrs), (c_double * n)(), c_size_t(n)
        raw, component, messages = self._raw_set, self._component, self.messages

        def set_values(values) -> None:
            val_arr[:] = values
            since = len(messages)
            status = raw(component, vr_arr, size, val_arr)
            if status > 1:
                raise self._failed(status, since, "setting inputs", "fmi2SetReal")

        return set_values

    def _getter(self, raw, vrs, ctype, what: str, call: str):
        n = len(vrs)
        vr_arr, val_arr, size = (c_uint * n)(*vrs), (ctype * n)(), c_size_t(n)
        component, messages = self._component, self.messages

        def get_values():
            since = len(messages)
            status = raw(component, vr_arr, size, val_arr)
            if status > 1:
                raise self._failed(status, since, what, call)
            return val_arr[:]

        return get_values

    def real_getter(self, vrs):
        return self._getter(self._raw_get, vrs, c_double, "reading outputs", "fmi2GetReal")

    def integer_getter(self, vrs):
        return self._getter(self._raw_get_int, vrs, c_int, "reading Integer outputs", "fmi2GetInteger")

    def boolean_getter(self, vrs):
        get = self._getter(self._raw_get_bool, vrs, c_int, "reading Boolean outputs", "fmi2GetBoolean")
        return lambda: [v != 0 for v in get()]

    def do_step(self, time: float, step: float) -> None:
        since = len(self.messages)
        status = self._raw_step(self._component, time, step, 1)
        if status > 1:
            self._fatal = status > 3  # after fmi2Fatal the instance may not even be freed
            verb = "was discarded" if status == 2 else "failed"
            raise UnitError(
                f"unit {self.name}: step at t = {time:.4f} s {verb}: {self._detail(since, 'fmi2DoStep returned ' + str(status))}"
            )

    def close(self) -> None:
        if self._fmu is not None and self._fmu.component is not None and not self._fatal:
            # Closing must not hide the error that ended a run: a failure here is logged, not raised.
            # An instance never initialised is freed without fmi2Terminate (FMI 2.0 allows none there).
            fmu = self._fmu
            calls = (("terminate", fmu.terminate),) if self._initialising else ()
            freed = False
            for what, call in calls + (("freeInstance", lambda: fmu.fmi2FreeInstance(fmu.component)),):
                try:
                    call()
                    freed = what == "freeInstance"
                except Exception as err:  # noqa: BLE001 - fmpy raises bare Exceptions
                    _log.warning("unit %s: fmi2%s failed while closing: %s", self.name, what[0].upper() + what[1:], err)
            if freed:  # its library stays loaded for the next instance
                fmu.component = None
                _IDLE.setdefault((self._dir, self.description.model_identifier), []).append(fmu)
        self._fmu = None
        if _LOG_TARGETS.get(self.name) is self:
            del _LOG_TARGETS[self.name]


class DirectUnit(Unit):
    """The Python class inside a pythonfmu FMU, called in-process without FMI."""

    def __init__(self, name: str, fmu: pathlib.Path, description: Description):
        self.name = name
        self.description = description
        self._dir = extracted(pathlib.Path(fmu), name)
        self._resources = self._dir / "resources"
        module_file = self._resources / "slavemodule.txt"
        if not module_file.exists():
            raise UnitError(f"unit {name}: {str(fmu)!r} is not a pythonfmu FMU; use the fmu engine")
        self._module_name = module_file.read_text().strip()
        self._slave = None
        self._initialising = False

    def instantiate(self) -> None:
        resources = str(self._resources)
        sys.path.insert(0, resources)
        try:
            module = sys.modules.get(self._module_name)
            if module is None:
                spec = importlib.util.spec_from_file_location(
                    self._module_name, self._resources / f"{self._module_name}.py"
                )
                module = importlib.util.module_from_spec(spec)
                sys.modules[self._module_name] = module
                spec.loader.exec_module(module)
            cls = getattr(module, self.description.model_identifier)
            self._slave = cls(instance_name=self.name, resources=resources)
        except Exception as err:
            raise UnitError(f"unit {self.name}: instantiation failed: {type(err).__name__}: {err}") from None
        finally:
            sys.path.remove(resources)

    def set_parameters(self, values: dict) -> None:
        groups = self._typed_parameters(values)
        setters = {
            "Real": self._slave.set_real,
            "Integer": self._slave.set_integer,
            "Boolean": self._slave.set_boolean,
            "String": self._slave.set_string,
        }
        for kind, pairs in groups.items():
            if pairs:
                self._guard(
                    f"setting parameters {sorted(values)}", setters[kind], [p[0] for p in pairs], [p[1] for p in pairs]
                )

    def _guard(self, what: str, fn, *args):
        try:
            return fn(*args)
        except Exception as err:  # the unit's own FmiError, or a bug in it
            raise self._failure(what, err) from None

    def _failure(self, what: str, err: Exception) -> UnitError:
        detail = str(err) if type(err).__name__.startswith("Fmi") else f"{type(err).__name__}: {err}"
        return UnitError(f"unit {self.name}: {what} failed: {detail}")

    def initialize(self, start_time: float, stop_time: float) -> None:
        self._guard("setupExperiment", self._slave.setup_experiment, start_time, stop_time, None)
        self._guard("initialisation", self._slave.enter_initialization_mode)
        self._initialising = True
        self._guard("initialisation", self._slave.exit_initialization_mode)

    # The accessors call the unit's own accessor bound once to a list of value references (the
    # stepping loop keeps them); the one-off reads and writes go through them too.
    def _accessor(self, kind: str, method_name: str, vrs, failure: Callable[[Exception], UnitError]):
        """``(*values) -> result``: the slave's own accessor bound to ``vrs`` where it offers one
        (our units' ``bound_getter`` / ``bound_setter``: the variables looked up once), else its FMI
        method with ``vrs`` bound (a foreign pythonfmu unit); an exception turned into ``failure(err)``."""
        bind = getattr(self._slave, "bound_setter" if method_name.startswith("set") else "bound_getter", None)
        bound = functools.partial(getattr(self._slave, method_name), list(vrs)) if bind is None else bind(vrs, kind)

        def call(*values):
            try:
                return bound(*values)
            except Exception as err:
                raise failure(err) from None

        return call

    def real_setter(self, vrs):
        return self._accessor(
            "Real", "set_real", vrs, lambda err: UnitError(f"unit {self.name}: setting inputs failed: {err}")
        )

    def real_getter(self, vrs):
        return self._accessor(
            "Real", "get_real", vrs, lambda err: UnitError(f"unit {self.name}: reading outputs failed: {err}")
        )

    def integer_getter(self, vrs):
        return self._accessor("Integer", "get_integer", vrs, lambda err: self._failure("reading Integer outputs", err))

    def boolean_getter(self, vrs):
        return self._accessor("Boolean", "get_boolean", vrs, lambda err: self._failure("reading Boolean outputs", err))

    def do_step(self, time: float, step: float) -> None:
        try:
            ok = self._slave.do_step(time, step)
        except Exception as err:  # the unit's own FmiError, or a bug in it (the message is made only then)
            raise self._failure(f"step at t = {time:.4f} s", err) from None
        if ok is False:
            raise UnitError(f"unit {self.name}: step at t = {time:.4f} s was discarded")

    def close(self) -> None:
        if self._slave is not None and self._initialising:
            try:
                self._slave.terminate()
            except Exception as err:  # noqa: BLE001 - the unit's own error, or a bug in it
                _log.warning("unit %s: terminate failed while closing: %s", self.name, err)
        self._slave = None


ENGINES = {"fmu": FmuUnit, "direct": DirectUnit}

"""System descriptions (TOML): units, parameters, connections, step and stop condition.

Format::

    step = 0.004                    # communication step, s (default 0.004)
    stop_time = 10.0                # s
    stop_when = "trajectory.done"   # optional: a Boolean output that ends the run, or a list
                                    # of them (the run ends when any is true)
    mode = "gauss-seidel"           # or "jacobi"

    [[units]]
    name = "plant"
    fmu = "fmus/plant.fmu"          # relative to the description file
    [units.parameters]
    q0_1 = 0.0

    connections = [                 # at top level, before the first [[units]]
      "controller.tau1 -> plant.tau1",
    ]

    [[guards]]                      # optional: bounds that stop a diverging run
    variable = "plant.qd1"
    abs_max = 50.0

Every output of every unit is recorded; non-finite outputs always stop the run.
"""

from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import dataclass, field

from .errors import SystemError_

MODES = ("gauss-seidel", "jacobi")
_TOP = {"step", "stop_time", "stop_when", "mode", "units", "connections", "guards"}
_UNIT = {"name", "fmu", "parameters"}
_GUARD = {"variable", "abs_max"}


@dataclass(frozen=True)
class UnitSpec:
    """One unit: an FMU, its instance name and its parameter values."""

    name: str
    fmu: pathlib.Path
    parameters: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Connection:
    """``src_unit.src_var -> dst_unit.dst_var``."""

    src_unit: str
    src_var: str
    dst_unit: str
    dst_var: str

    def __str__(self) -> str:
        return f"{self.src_unit}.{self.src_var} -> {self.dst_unit}.{self.dst_var}"


@dataclass(frozen=True)
class Guard:
    """Stop the run when ``|unit.variable| > abs_max``."""

    unit: str
    variable: str
    abs_max: float


@dataclass(frozen=True)
class SystemSpec:
    """A validated-in-form system description (the wiring is checked against the FMUs by the master).

    Attributes
    ----------
    units : tuple of UnitSpec
    connections : tuple of Connection
    step : float
        Communication step (s).
    stop_time : float
        Last time (s).
    stop_when : tuple of (unit, variable)
        Boolean outputs that end the run when any is true (empty: none).
    mode : str
        ``gauss-seidel`` or ``jacobi``.
    guards : tuple of Guard
    """

    units: tuple[UnitSpec, ...]
    connections: tuple[Connection, ...]
    step: float = 0.004
    stop_time: float = 10.0
    stop_when: tuple[tuple[str, str], ...] = ()
    mode: str = "gauss-seidel"
    guards: tuple[Guard, ...] = ()


def _ref(text, field_name: str) -> tuple[str, str]:
    if not isinstance(text, str) or text.count(".") < 1:
        raise SystemError_(f"{field_name} = {text!r}: expected 'unit.variable'")
    unit, _, var = text.strip().partition(".")
    if not unit or not var:
        raise SystemError_(f"{field_name} = {text!r}: expected 'unit.variable'")
    return unit, var


def parse_connection(text, field_name: str = "connections") -> Connection:
    """Parse ``"a.x -> b.y"``."""
    if not isinstance(text, str) or "->" not in text:
        raise SystemError_(f"{field_name} = {text!r}: expected 'unit.variable -> unit.variable'")
    left, right = text.split("->", 1)
    su, sv = _ref(left.strip(), field_name)
    du, dv = _ref(right.strip(), field_name)
    return Connection(su, sv, du, dv)


def system_from_dict(data: dict, base_dir: pathlib.Path | str = ".") -> SystemSpec:
    """Build a :class:`SystemSpec` from parsed TOML (or a dict built in code).

    Raises
    ------
    SystemError_
        Naming the field and the value.
    """
    base = pathlib.Path(base_dir)
    for key in data:
        if key not in _TOP:
            raise SystemError_(f"{key} = {data[key]!r}: unknown key (allowed: {', '.join(sorted(_TOP))})")
    step = data.get("step", 0.004)
    if isinstance(step, bool) or not isinstance(step, (int, float)) or not (step > 0 and math.isfinite(step)):
        raise SystemError_(f"step = {step!r}: must be a positive number of seconds")
    stop_time = data.get("stop_time", 10.0)
    if (
        isinstance(stop_time, bool)
        or not isinstance(stop_time, (int, float))
        or not (stop_time > 0 and math.isfinite(stop_time))
    ):
        raise SystemError_(f"stop_time = {stop_time!r}: must be a positive number of seconds")
    mode = data.get("mode", "gauss-seidel")
    if mode not in MODES:
        raise SystemError_(f"mode = {mode!r}: must be one of {', '.join(MODES)}")
    raw_stop = data.get("stop_when") or []
    if isinstance(raw_stop, str):
        raw_stop = [raw_stop]
    if not isinstance(raw_stop, list):
        raise SystemError_(f"stop_when = {raw_stop!r}: expected 'unit.variable' or a list of them")
    stop_when = tuple(_ref(ref, f"stop_when[{k}]") for k, ref in enumerate(raw_stop))
    units = data.get("units")
    if not isinstance(units, list) or not units:
        raise SystemError_("units: at least one [[units]] table is required")
    specs = []
    for k, u in enumerate(units):
        if not isinstance(u, dict):
            raise SystemError_(f"units[{k}] = {u!r}: must be a table")
        for key in u:
            if key not in _UNIT:
                raise SystemError_(f"units[{k}].{key} = {u[key]!r}: unknown key (allowed: {', '.join(sorted(_UNIT))})")
        name, fmu = u.get("name"), u.get("fmu")
        if not isinstance(name, str) or not name.isidentifier():
            raise SystemError_(f"units[{k}].name = {name!r}: must be an identifier")
        if not isinstance(fmu, (str, pathlib.Path)):
            raise SystemError_(f"units[{k}].fmu = {fmu!r}: must be a path to an .fmu file")
        params = u.get("parameters", {})
        if not isinstance(params, dict):
            raise SystemError_(f"units[{k}].parameters = {params!r}: must be a table")
        path = pathlib.Path(fmu)
        specs.append(UnitSpec(name, path if path.is_absolute() else base / path, dict(params)))
    names = [s.name for s in specs]
    for n in names:
        if names.count(n) > 1:
            raise SystemError_(f"units: the name {n!r} is used twice")
    connections = data.get("connections", [])
    if not isinstance(connections, list):
        raise SystemError_(f"connections = {connections!r}: must be a list of 'a.x -> b.y' strings")
    conns = tuple(parse_connection(c, f"connections[{k}]") for k, c in enumerate(connections))
    guards = []
    for k, g in enumerate(data.get("guards", [])):
        if not isinstance(g, dict) or set(g) - _GUARD or "variable" not in g or "abs_max" not in g:
            raise SystemError_(f"guards[{k}] = {g!r}: expected {{variable = 'unit.var', abs_max = number}}")
        unit, var = _ref(g["variable"], f"guards[{k}].variable")
        limit = g["abs_max"]
        if isinstance(limit, bool) or not isinstance(limit, (int, float)) or not limit > 0:
            raise SystemError_(f"guards[{k}].abs_max = {limit!r}: must be a positive number")
        guards.append(Guard(unit, var, float(limit)))
    return SystemSpec(tuple(specs), conns, float(step), float(stop_time), stop_when, mode, tuple(guards))


def load_system(path: str | pathlib.Path) -> SystemSpec:
    """Read a system description file (TOML)."""
    file = pathlib.Path(path)
    try:
        data = tomllib.loads(file.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SystemError_(f"system description {str(file)!r}: file not found") from None
    except (OSError, UnicodeDecodeError) as err:
        raise SystemError_(f"system description {str(file)!r}: cannot be read ({err})") from None
    except tomllib.TOMLDecodeError as err:
        raise SystemError_(f"system description {str(file)!r}: not valid TOML ({err})") from None
    return system_from_dict(data, file.parent)

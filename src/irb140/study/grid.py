"""Sweep parameters: ``KEY=V1,V2,...`` into a parsed scenario, every case checked before any runs.

``KEY`` is a dotted path into the scenario file, with ``[i]`` for list items, as many as needed:
``segments[0].transition.radius``, ``segments[0].profile.points[6][1]``, ``limits.qd_max``.
A value is a TOML value: a number, ``true``/``false``, a quoted string, an array
(``[3,3,4]``); text that is not TOML is a bare string (``method=optimal``). Values are separated
by the commas outside brackets: ``limits.qd_max=[3,3,4],[3.4,3.4,4.5]``.
"""

from __future__ import annotations

import copy
import itertools
import re
import tomllib
from dataclasses import dataclass
from typing import Callable

from irb140.errors import StudyError

_NAME = re.compile(r"[A-Za-z_][\w-]*")
_PART = re.compile(r"^([A-Za-z_][\w-]*)((?:\[\d+\])*)$")

Step = str | int


@dataclass(frozen=True)
class Param:
    """One swept key and its values.

    Attributes
    ----------
    key : str
        As written, e.g. ``segments[0].profile.points[6][1]``.
    path : tuple of str and int
        The key as table names and list indexes.
    values : tuple
        The values, parsed as TOML.
    """

    key: str
    path: tuple[Step, ...]
    values: tuple


@dataclass(frozen=True)
class Case:
    """One combination of the swept values.

    Attributes
    ----------
    index : int
        Position in the grid (row-major over the parameters, as given).
    values : tuple
        One value per parameter.
    data : dict
        The scenario with the values set.
    """

    index: int
    values: tuple
    data: dict

    def label(self, keys: list[str]) -> str:
        """``key=value,...`` of the case."""
        return ",".join(f"{k}={format_value(v)}" for k, v in zip(keys, self.values))


def format_value(value) -> str:
    """A value as it would be written on the command line (TOML for arrays and strings)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, list):
        return "[" + ",".join(format_value(v) for v in value) + "]"
    return repr(value) if isinstance(value, float) else str(value)


#: Units of the scenario keys a study varies, by the key's last name (path velocities and
#: coordinates depend on the path: "rad or m").
KEY_UNITS = {
    "radius": "m",
    "speed": "m/s",
    "qd_max": "rad/s",
    "qdd_max": "rad/s^2",
    "tau_max": "N m",
    "margin": "fraction of the limits",
    "start": "path units/s",
    "end": "path units/s",
    "intervals": "intervals",
    "center": "m",
    "normal": "",
    "zero_direction": "",
}


def unit_of(key: str) -> str:
    """The unit of a study key, e.g. ``"m"`` for ``segments[0].transition.radius`` ("" if unknown).

    A spline point's second entry (``points[k][1]``) is a path velocity, its first a path
    coordinate: "rad/s or m/s" and "rad or m".
    """
    steps = parse_path(key, "key")
    names = [step for step in steps if isinstance(step, str)]
    last = names[-1] if names else ""
    if last == "points":
        tail = [step for step in steps[steps.index("points") + 1 :] if isinstance(step, int)]
        if len(tail) == 2:
            return "rad/s or m/s" if tail[1] == 1 else "rad or m"
        return ""
    if last in ("start", "end") and "path" in names:  # a line's end points, not a profile's ends
        return "m"
    return KEY_UNITS.get(last, "")


def describe_key(key: str) -> str:
    """``key (unit)``, or ``key`` when its unit is unknown or none."""
    unit = unit_of(key)
    return f"{key} ({unit})" if unit else key


def parse_path(key: str, where: str) -> tuple[Step, ...]:
    """``"a.b[0][1].c"`` -> ``("a", "b", 0, 1, "c")``.

    Raises
    ------
    StudyError
        When the key is not a dotted path of names with ``[i]`` indexes.
    """
    steps: list[Step] = []
    for part in key.split("."):
        match = _PART.match(part)
        if not match:
            raise StudyError(f"{where}: {key!r} is not a key like segments[0].transition.radius")
        steps.append(match.group(1))
        steps += [int(i) for i in re.findall(r"\[(\d+)\]", match.group(2))]
    return tuple(steps)


def split_values(text: str) -> list[str]:
    """Split at the commas outside brackets and quotes."""
    out, depth, quote, current = [], 0, "", []
    for ch in text:
        if quote:
            if ch == quote:
                quote = ""
        elif ch in "\"'":
            quote = ch
        elif ch == "[":
            depth += 1
        elif ch == "]":
            depth -= 1
        elif ch == "," and depth == 0:
            out.append("".join(current))
            current = []
            continue
        current.append(ch)
    out.append("".join(current))
    return [v.strip() for v in out]


def parse_value(text: str):
    """A TOML value, or the text itself when it is not TOML (a bare string)."""
    try:
        return tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        return text


def parse_param(spec: str) -> Param:
    """``"a.b[0].c=1,2"`` -> ``Param("a.b[0].c", ("a", "b", 0, "c"), (1, 2))``.

    Raises
    ------
    StudyError
        When the text is not ``KEY=V1,V2,...``.
    """
    key, sep, values = spec.partition("=")
    key = key.strip()
    where = f"--param {spec}"
    if not sep or not values.strip():
        raise StudyError(f"{where}: expected KEY=V1,V2,... with KEY like segments[0].transition.radius")
    parts = split_values(values)
    if any(not p for p in parts):
        raise StudyError(f"{where}: an empty value")
    return Param(key, parse_path(key, where), tuple(parse_value(p) for p in parts))


def _describe(path: tuple[Step, ...]) -> str:
    text = ""
    for step in path:
        text += f"[{step}]" if isinstance(step, int) else (f".{step}" if text else step)
    return text


def set_value(data: dict, param: Param, value) -> None:
    """Set a parameter's value in parsed TOML; every table and list on the way must exist.

    Raises
    ------
    StudyError
        Naming the key and the part of it the scenario does not have.
    """
    node = data
    path = param.path
    for depth, step in enumerate(path[:-1]):
        here = _describe(path[: depth + 1])
        if isinstance(step, int):
            if not isinstance(node, list):
                raise StudyError(f"--param {param.key}: {_describe(path[:depth])} is not a list")
            if step >= len(node):
                raise StudyError(f"--param {param.key}: {here} does not exist (the list has {len(node)} items)")
            node = node[step]
        else:
            if not isinstance(node, dict) or step not in node:
                raise StudyError(f"--param {param.key}: {here} does not exist in the scenario")
            node = node[step]
    last = path[-1]
    if isinstance(last, int):
        if not isinstance(node, list):
            raise StudyError(f"--param {param.key}: {_describe(path[:-1])} is not a list")
        if last >= len(node):
            raise StudyError(f"--param {param.key}: {_describe(path)} does not exist (the list has {len(node)} items)")
        node[last] = value
    else:
        if not isinstance(node, dict):
            raise StudyError(f"--param {param.key}: {_describe(path[:-1])} is not a table")
        node[last] = value


def check(base: dict, params: list[Param], validate: Callable[[dict], None]) -> None:
    """Refuse a study before it runs: each value, set alone on the scenario, must be valid.

    Parameters
    ----------
    base : dict
        The parsed scenario.
    params : list of Param
    validate : callable
        Raises on an invalid scenario (``irb140.scenario.scenario_from_dict``); its message is kept.

    Raises
    ------
    StudyError
        Naming the key and the value (a key the scenario does not have, an index out of range,
        a value of the wrong type, an unknown key).
    """
    keys = [p.key for p in params]
    for key in keys:
        if keys.count(key) > 1:
            raise StudyError(f"--param {key}: given twice")
    for param in params:
        for value in param.values:
            case = copy.deepcopy(base)
            set_value(case, param, value)
            try:
                validate(case)
            except StudyError:
                raise
            except Exception as err:  # the scenario's own typed error, one line
                raise StudyError(f"--param {param.key}={format_value(value)}: {err}") from None


def cases(base: dict, params: list[Param]) -> list[Case]:
    """Every combination of the values (the first parameter varies slowest)."""
    out = []
    for index, combo in enumerate(itertools.product(*(p.values for p in params))):
        data = copy.deepcopy(base)
        for param, value in zip(params, combo):
            set_value(data, param, value)
        out.append(Case(index, tuple(combo), data))
    return out

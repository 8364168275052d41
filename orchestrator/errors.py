"""Typed errors of the co-simulation master, each with a one-line message."""

from __future__ import annotations


class OrchestratorError(Exception):
    """Base class of the master's errors."""


class SystemError_(OrchestratorError, ValueError):
    """A system description that cannot be read or is malformed."""


class WiringError(OrchestratorError, ValueError):
    """Connections or parameters that do not match the units' variables.

    Attributes
    ----------
    problems : list of str
        One line per mistake.
    """

    def __init__(self, problems: list[str]):
        self.problems = list(problems)
        super().__init__("; ".join(self.problems))


class UnitError(OrchestratorError, RuntimeError):
    """A unit failed (missing FMU, failed FMI call), with its name and the time."""


class DivergenceError(OrchestratorError, RuntimeError):
    """A non-finite or out-of-bounds output: the run stopped.

    Attributes
    ----------
    time : float
        Simulation time of the offending sample (s).
    unit, variable : str
        Where it happened.
    value : float
        The value.
    """

    def __init__(self, time: float, unit: str, variable: str, value: float, reason: str):
        self.time, self.unit, self.variable, self.value = time, unit, variable, value
        super().__init__(f"diverged at t = {time:.4f} s: {unit}.{variable} = {value!r} ({reason})")

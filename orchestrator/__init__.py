"""A fixed-step FMI 2.0 co-simulation master on fmpy.

It knows FMI, not robotics: a system description names units (FMUs),
parameters, connections ``unit.variable -> unit.variable``, a communication
step and a stop condition; :func:`irb140_orchestrator.master.run` checks the wiring,
orders the units from the connections and the FMUs' declared output
dependencies, steps them, records every output and guards against divergence.
:mod:`irb140_orchestrator.ssp` writes and reads systems as SSP 1.0 packages.

The names below are imported on first use (fmpy and the XML tooling are not
needed to read an error class).
"""

from __future__ import annotations

import importlib

from .errors import DivergenceError, OrchestratorError, UnitError, WiringError

_LAZY = {
    "RunResult": "master",
    "run": "master",
    "check_units": "master",
    "Package": "ssp",
    "read_ssp": "ssp",
    "write_ssp": "ssp",
    "SystemSpec": "system",
    "load_system": "system",
    "system_from_dict": "system",
}

__all__ = ["DivergenceError", "OrchestratorError", "UnitError", "WiringError", *_LAZY]


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'orchestrator' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{module}", __name__), name)
    globals()[name] = value
    return value

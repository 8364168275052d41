"""A fixed-step FMI 2.0 co-simulation master on fmpy.

It knows FMI, not robotics: a system description names units (FMUs),
parameters, connections ``unit.variable -> unit.variable``, a communication
step and a stop condition; :func:`orchestrator.master.run` checks the wiring,
orders the units from the connections and the FMUs' declared output
dependencies, steps them, records every output and guards against divergence.
"""

from .errors import DivergenceError, OrchestratorError, UnitError, WiringError
from .master import RunResult, run
from .ssp import Package, read_ssp, write_ssp
from .system import SystemSpec, load_system, system_from_dict

__all__ = [
    "DivergenceError",
    "OrchestratorError",
    "Package",
    "RunResult",
    "SystemSpec",
    "UnitError",
    "WiringError",
    "load_system",
    "read_ssp",
    "run",
    "system_from_dict",
    "write_ssp",
]

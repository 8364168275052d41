"""Time-optimal, path-constrained motion of an ABB IRB140 (3-DOF model).

The domain library: robot model, paths, velocity profiles and control laws,
on numpy and scipy only (no FMI). The co-simulation units in ``fmus/`` and
the master in ``orchestrator/`` are thin layers over it.
"""

from irb140.errors import IRB140Error
from irb140.model.parameters import RobotParameters
from irb140.model.robot import IRB140

__version__ = "0.1.0"

__all__ = ["IRB140", "IRB140Error", "RobotParameters", "__version__"]

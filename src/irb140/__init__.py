"""Time-optimal, path-constrained motion of an ABB IRB140 (3-DOF model).

The domain library: robot model, paths, velocity profiles and control laws,
on numpy and scipy only (no FMI). The co-simulation units in ``fmus/`` and
the master in ``orchestrator/`` are thin layers over it.
"""

from irb140.blas import one_blas_thread
from irb140.errors import IRB140Error
from irb140.model.parameters import RobotParameters
from irb140.model.robot import IRB140

__version__ = "0.1.0"

__all__ = [
    "IRB140",
    "IRB140Error",
    "RobotParameters",
    "__version__",
    "export_ssp",
    "load",
    "plan",
    "robustness",
    "simulate",
    "sweep",
]


def load(scenario):
    """Read and validate a scenario: a TOML file or a shipped name (``"thesis/hc-s"``).
    See :func:`irb140.scenario.load_scenario`."""
    from irb140.scenario import load_scenario

    return load_scenario(scenario)


@one_blas_thread()
def plan(scenario):
    """Plan a scenario (a file, a shipped name or a loaded :class:`~irb140.scenario.Scenario`):
    every segment's joint path, profile, period and bound check. See
    :func:`irb140.planning.plans.plan`."""
    from irb140.planning.plans import plan as plan_scenario
    from irb140.scenario import Scenario, load_scenario

    return plan_scenario(scenario if isinstance(scenario, Scenario) else load_scenario(scenario))


@one_blas_thread()
def simulate(scenario, **options):
    """Plan a scenario and run its closed loop through the FMUs: :func:`irb140.runs.run_scenario`."""
    from irb140.runs import run_scenario

    return run_scenario(scenario, **options)


@one_blas_thread()
def export_ssp(scenario, out, **options):
    """The closed loop as an SSP package ``out/<name>.ssp``: :func:`irb140.runs.export_package`."""
    from irb140.runs import export_package

    return export_package(scenario, out, **options)


@one_blas_thread()
def sweep(scenario, params, out, **options):
    """Simulate every combination of scenario values as Dask tasks; the :class:`~irb140.studies.Study`
    (rows, ``.frame``, ``.summary``). See :func:`irb140.studies.sweep`."""
    from irb140.studies import sweep as run_sweep

    return run_sweep(scenario, params, out, **options)


@one_blas_thread()
def robustness(scenario, out, **options):
    """A Monte Carlo study of the closed loop under plant uncertainty; the
    :class:`~irb140.studies.Study`. See :func:`irb140.studies.robustness`."""
    from irb140.studies import robustness as run_robustness

    return run_robustness(scenario, out, **options)

"""Runs of the closed loop for scripts: plan, simulate through the units, export as SSP.

``irb140.simulate``, ``irb140.export_ssp`` and the command line are layers over these: a
:class:`Run` holds what a run recorded and says how it went.
"""

from __future__ import annotations

import functools
import pathlib
from dataclasses import dataclass

import numpy as np

from irb140.cosim import (
    SimOptions,
    Simulation,
    check_options,
    parse_override,
    run_system,
    simulate_plan,
    summary,
    write_results,
    write_summary,
)
from irb140.errors import IRB140Error
from irb140.planning.plans import Plan


@dataclass
class Run:
    """A finished closed-loop run of :func:`run_scenario` (``irb140.simulate``).

    Attributes
    ----------
    simulation : Simulation
        The run itself: the master's recording, the metrics, the system it ran.
    plan : Plan
        The plan the units followed.
    """

    simulation: Simulation
    plan: Plan

    @property
    def status(self) -> str:
        """The outcome: ``completed``, ``tracking_failed``, ``not_reached``, ``joint_limit``,
        ``limits_exceeded``, ``diverged``, ``unit_failed`` or ``interrupted``."""
        return self.simulation.status.value

    @property
    def message(self) -> str:
        """Why, where the run did not complete ("" where it did)."""
        return self.simulation.message

    @functools.cached_property
    def summary(self) -> dict:
        """What ``irb140 simulate --json`` prints: periods, errors (rad, m), peak torques (N m)…
        (computed once)."""
        return summary(self.simulation, self.plan)

    @property
    def names(self) -> list[str]:
        """The recorded signals, ``unit.variable`` (and ``time``, s)."""
        return list(self.simulation.result.names)

    @functools.cached_property
    def frame(self) -> np.ndarray:
        """The recording as a numpy structured array, one field per signal (``run.frame["plant.q1"]``)."""
        rows = self.simulation.result.rows
        dtype = [(name, float) for name in self.simulation.result.names]
        return np.array([tuple(float(v) for v in row) for row in rows], dtype=dtype)

    def column(self, name: str) -> np.ndarray:
        """One recorded signal over time (its SI unit: rad, rad/s, N m, s)."""
        return self.frame[name]

    def plot(self, out: str | pathlib.Path | None = None) -> dict:
        """The run's figures (joints, tool path, errors): matplotlib figures by name, or with
        ``out`` written there as PNG files (the list of their paths)."""
        from irb140.plotting import plot_simulation, simulation_figures

        params = self.plan.segments[0].joint_path.params
        if out is None:
            return simulation_figures(self.simulation.trace, params, self.plan.scenario.name)
        folder = pathlib.Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        return plot_simulation(self.simulation.trace, params, self.plan.scenario.name, folder)

    def write(self, out: str | pathlib.Path) -> pathlib.Path:
        """``results.csv``, ``recording.csv`` and ``summary.json`` into ``out`` (made if missing)."""
        folder = pathlib.Path(out)
        folder.mkdir(parents=True, exist_ok=True)
        write_results(folder, self.simulation)
        write_summary(folder, self.summary)
        return folder


def loop_options(
    engine: str = "fmu",
    mode: str = "gauss-seidel",
    controller: str = "orbital",
    initial_velocity: str = "rest",
    friction: bool = True,
    set: dict | None = None,  # noqa: A002
    native: bool = False,
    stop_time: float | None = None,
    model_scale: float = 1.0,
    gain_scale: float = 1.0,
) -> SimOptions:
    """:class:`SimOptions` from keyword arguments; ``set`` maps ``"unit.name"`` to a value
    (``{"plant.payload": 6.0}``), as ``--set`` does."""
    overrides = tuple(parse_override(f"{key}={value}") for key, value in (set or {}).items())
    options = SimOptions(
        engine=engine,
        mode=mode,
        controller=controller,
        initial_velocity=initial_velocity,
        friction=friction,
        model_scale=model_scale,
        gain_scale=gain_scale,
        stop_time=stop_time,
        overrides=overrides,
        native=native,
    )
    check_options(options)  # before anything is planned or built
    return options


def run_scenario(scenario: str | pathlib.Path, *, fmu_dir: str | pathlib.Path | None = None, **options) -> Run:
    """Plan a scenario and run its closed loop through the co-simulation units (``irb140.simulate``).

    Parameters
    ----------
    scenario : str or Path
        A scenario file (TOML), a shipped scenario's name (``"thesis/hc-s"``), or an SSP package
        exported by :func:`export_ssp` (then no loop option may be given: the package fixes them).
    fmu_dir : str or Path, optional
        Where the units' FMUs are built or reused (a cache in the user's folder by default).
    **options
        Of :func:`loop_options`: ``engine`` ("fmu", or "direct": the same units in-process),
        ``mode`` ("gauss-seidel" or "jacobi"), ``controller`` ("orbital" or "pd"),
        ``initial_velocity``, ``friction``, ``set`` (``{"plant.payload": 6.0}``), ``native``,
        ``stop_time`` (s), ``model_scale``, ``gain_scale``.

    Returns
    -------
    Run

    Raises
    ------
    IRB140Error
        A scenario that does not plan or an option out of its range, in one line.
    """
    from irb140.scenario import shipped_path

    file = shipped_path(scenario)
    if file.suffix.lower() == ".ssp":
        refuse_package_options(sorted(set(options) - {"engine"}))
        return run_package(file, options.get("engine", "fmu"))
    return run_file(file, loop_options(**options), fmu_dir)


def run_file(scenario: str | pathlib.Path, options: SimOptions, fmu_dir: str | pathlib.Path | None = None) -> Run:
    """Plan a scenario file (or a shipped name) and run its closed loop with ``options``."""
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario, shipped_path

    planned = plan(load_scenario(scenario))
    text = shipped_path(scenario).read_text(encoding="utf-8")
    return Run(simulate_plan(text, planned, options, pathlib.Path(fmu_dir) if fmu_dir else None), planned)


def run_package(package: str | pathlib.Path, engine: str = "fmu") -> Run:
    """Run an SSP package exported by :func:`export_package` as it is (its FMUs extracted to a
    temporary folder for the run)."""
    import tempfile

    from irb140.packages import load_package
    from irb140_orchestrator.errors import OrchestratorError

    with tempfile.TemporaryDirectory(prefix="irb140-ssp-") as tmp:
        try:
            system, planned, options = load_package(package, pathlib.Path(tmp), engine)
            run = Run(run_system(system, planned, options), planned)
        except (IRB140Error, OrchestratorError) as err:
            err.args = (_in_package(str(err), tmp, package), *err.args[1:])
            raise
        run.simulation.message = _in_package(run.simulation.message, tmp, package)
        return run


def _in_package(text: str, folder: str, package: str | pathlib.Path) -> str:
    """``text`` with the temporary folder a package was extracted to written as the package:
    ``/tmp/irb140-ssp-x/resources/plant.fmu`` -> ``sl-s.ssp:resources/plant.fmu`` (the user's path)."""
    for prefix in {folder, str(pathlib.Path(folder).resolve())}:
        text = text.replace(prefix + "/", f"{package}:").replace(prefix, str(package))
    return text


def refuse_package_options(given: list[str]) -> None:
    """A package fixes the system: refuse the loop options ``given`` with it (the first named).

    Raises
    ------
    IRB140Error
    """
    if given:
        raise IRB140Error(f"{given[0]}: an .ssp package fixes the system; give loop options with a scenario file")


def export_package(
    scenario: str | pathlib.Path, out: str | pathlib.Path, *, fmu_dir: str | pathlib.Path | None = None, **options
) -> pathlib.Path:
    """Plan a scenario and write its closed loop as an SSP 1.0 package ``out/<name>.ssp``
    (``irb140.export_ssp``); ``options`` as :func:`run_scenario`'s (``mode`` "jacobi" by default,
    the timing of SSP tools). Returns the package's path."""
    from irb140.packages import export

    options.setdefault("mode", "jacobi")
    folder = pathlib.Path(out)
    folder.mkdir(parents=True, exist_ok=True)
    path, _, _ = export(scenario, loop_options(**options), folder, pathlib.Path(fmu_dir) if fmu_dir else None)
    return path

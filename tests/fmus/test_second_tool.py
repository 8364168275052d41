"""The FMUs in a second FMI tool: DNV's libcosim (Open Simulation Platform), through libcosimpy.

libcosim loads the FMUs with the FMI Library (not fmpy) and steps them with
its own fixed-step (Jacobi-type) algorithm, so these tests check the units
against an FMI host that shares no code with the project's master.
"""

from __future__ import annotations

import pathlib

import numpy as np
import pytest

libcosimpy = pytest.importorskip("libcosimpy")

from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

from irb140.scenario import SHIPPED  # noqa: E402
from irb140.sim import plant  # noqa: E402
from tests.helpers import bench_row, load_benchmark  # noqa: E402

STEP_NS = 4_000_000
SCENARIO = SHIPPED / "thesis" / "sl-s.toml"


def execution(units: dict[str, pathlib.Path]):
    log_output_level(CosimLogLevel.ERROR)
    ex = CosimExecution.from_step_size(step_size=STEP_NS)
    index, refs = {}, {}
    for name, fmu in units.items():
        index[name] = ex.add_local_slave(CosimLocalSlave(fmu_path=str(fmu), instance_name=name))
        refs[name] = {v.name.decode(): v.reference for v in ex.slave_variables(index[name])}
    return ex, index, refs


def set_initial(ex, index, refs, unit, values):
    for key, value in values.items():
        ref = refs[unit][key]
        if isinstance(value, bool):
            ex.boolean_initial_value(index[unit], ref, value)
        elif isinstance(value, str):
            ex.string_initial_value(index[unit], ref, value)
        elif isinstance(value, int):
            ex.integer_initial_value(index[unit], ref, value)
        else:
            ex.real_initial_value(index[unit], ref, float(value))


def test_plant_in_libcosim_steps_like_the_domain_plant(fmu_dir, robot):
    ex, index, refs = execution({"plant": fmu_dir / "plant.fmu"})
    q0, tau = (0.1, 0.5, -0.2), (40.0, 250.0, 60.0)
    set_initial(
        ex,
        index,
        refs,
        "plant",
        {"q0_1": q0[0], "q0_2": q0[1], "q0_3": q0[2]} | {f"tau{i + 1}": tau[i] for i in range(3)},
    )
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    cfg = plant.PlantConfig(robot.params)
    state = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0))
    names = ["q1", "q2", "q3", "qd1", "qd2", "qd3"]
    for _ in range(25):
        assert ex.step(1)
        state = plant.step(cfg, state, tau, 0.004)
        got = observer.last_real_values(index["plant"], [refs["plant"][n] for n in names])
        # libcosim counts time in nanoseconds and passes each step's length as a difference
        # of doubles, which may differ from 0.004 in the last bit.
        assert got == pytest.approx(list(state.q + state.qd), rel=1e-12, abs=1e-15)


THESIS = SCENARIO.parent
#: The issue's bound on libcosim's closed loop (rad); our master's Jacobi run of the same package
#: is the reference the test compares with.
LIBCOSIM_MAX_JOINT_ERROR = 2e-3


HOSTS = load_benchmark("hosts")  # the page docs/generated/bench-hosts.md is written by it


@pytest.fixture(scope="module")
def packages(fmu_dir, tmp_path_factory):
    """hc-s, vc-s and sl-s exported as SSP packages (Jacobi gains, the export's default), and the
    jerk-limited hc-s (its trajectory unit plans with HiGHS inside the host's embedded Python);
    the native units' packages of two of them (no Python in libcosim's process)."""
    out = tmp_path_factory.mktemp("ssp")
    made = HOSTS.export_all(out, fmu_dir)
    native = HOSTS.export_all(out / "native", fmu_dir, native=True)
    made |= {f"native {name}": native[name] for name in ("hc-s", "smooth/hc-s")}
    return made


@pytest.mark.parametrize("name", ["hc-s", "vc-s", "sl-s", "smooth/hc-s", "native hc-s", "native smooth/hc-s"])
def test_the_exported_package_runs_in_libcosim_to_the_end_of_its_path(packages, tmp_path, name):
    row, got = HOSTS.compare(packages[name], tmp_path)
    trace, m, planned = got["trace"], got["metrics"], got["planned"]
    assert trace.done[-1], "libcosim's run did not reach the end of the path"
    assert np.allclose(trace.time, 0.004 * np.arange(1, len(trace.time) + 1), atol=1e-12)  # the package's 4 ms
    assert m.max_joint_error <= LIBCOSIM_MAX_JOINT_ERROR
    assert m.period == pytest.approx(planned.period, rel=0.01)
    # Our master, Jacobi as libcosim is, runs the same package to the same motion: libcosim's
    # nanosecond clock makes its step lengths differ from 0.004 in the last bits only (a
    # jerk-limited profile's curved intervals advance by Runge-Kutta steps whose count follows
    # the step length: there the motions agree to 1e-8, elsewhere to 1e-9).
    assert got["ours_steps"] >= len(trace.time) - 1
    assert got["difference"] < (1e-8 if "smooth" in name else 1e-9)
    # The guide's table (docs/generated/bench-hosts.md) is this run's in every untimed column but
    # the difference from our master (its last bits, bounded above); the native units give the
    # Python units' row.
    case = name.removeprefix("native ")
    committed = bench_row("hosts", case)
    timed = [c.endswith("†") for c in HOSTS.HEADER[1:]]
    fresh = [case] + ["" if t else c for c, t in zip(row, timed)]
    k = HOSTS.HEADER.index("largest difference from our master (rad)")
    fresh[k] = committed[k] = ""
    assert fresh == committed, (
        "docs/generated/bench-hosts.md is stale: run `python benchmarks/hosts.py --docs docs/generated`"
    )


def test_fmpy_simulate_ssp_runs_the_package_its_trajectory_unit_carrying_its_scenario(packages):
    # fmpy's own SSP simulator takes one parameter set as an argument (it ignores the package's
    # bindings) and has no String support in set_value: the trajectory unit plans the scenario it
    # carries in its resources. Given the trajectory unit's own bindings, the package steps.
    from fmpy.ssp.simulation import simulate_ssp
    from fmpy.ssp.ssd import read_ssd

    ssd = read_ssd(str(packages["sl-s"]))
    trajectory = next(c for c in ssd.system.elements if c.name == "trajectory")
    parameter_set = trajectory.parameterBindings[0].parameterValues[0]
    for p in parameter_set.parameters:
        p.name = f"trajectory.{p.name}"  # simulate_ssp matches parameters by their component path
    assert not any(p.type == "String" for p in parameter_set.parameters)
    result = simulate_ssp(str(packages["sl-s"]), stop_time=0.012, step_size=0.004, parameter_set=parameter_set)
    assert len(result) >= 3 and np.isfinite(result["trajectory.s"]).all()
    assert 0.45 <= result["trajectory.s"][0] <= 0.65  # projected onto the line: its scenario was planned

"""The FMUs in a second FMI tool: DNV's libcosim (Open Simulation Platform), through libcosimpy.

libcosim loads the FMUs with the FMI Library (not fmpy) and steps them with
its own fixed-step (Jacobi-type) algorithm, so these tests check the units
against an FMI host that shares no code with the project's master.
"""

from __future__ import annotations

import pathlib

import pytest

libcosimpy = pytest.importorskip("libcosimpy")

from libcosimpy.CosimExecution import CosimExecution  # noqa: E402
from libcosimpy.CosimLogging import CosimLogLevel, log_output_level  # noqa: E402
from libcosimpy.CosimObserver import CosimObserver  # noqa: E402
from libcosimpy.CosimSlave import CosimLocalSlave  # noqa: E402

from irb140 import plant  # noqa: E402
from irb140.cli.cosim import SimOptions, build_system  # noqa: E402
from irb140.planning import plan  # noqa: E402
from irb140.scenario import load_scenario  # noqa: E402

STEP_NS = 4_000_000
SCENARIO = pathlib.Path(__file__).resolve().parents[2] / "scenarios" / "thesis" / "sl-s.toml"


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
    set_initial(ex, index, refs, "plant", {"q0_1": q0[0], "q0_2": q0[1], "q0_3": q0[2]}
                | {f"tau{i + 1}": tau[i] for i in range(3)})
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


def test_closed_loop_in_libcosim_follows_the_path_to_its_end(fmu_dir):
    planned = plan(load_scenario(SCENARIO))
    fmus = {n: fmu_dir / f"{n}.fmu" for n in ("plant", "trajectory", "controller")}
    # libcosim's algorithm gives the loop one extra step of delay (Jacobi): the gains designed
    # for that timing.
    system = build_system(SCENARIO.read_text(), planned, fmus, SimOptions(mode="jacobi"))
    ex, index, refs = execution({u["name"]: u["fmu"] for u in system["units"]})
    for unit in system["units"]:
        set_initial(ex, index, refs, unit["name"], unit["parameters"])
    for c in system["connections"]:
        (su, sv), (du, dv) = (side.strip().split(".") for side in c.split("->"))
        ex.connect_real_variables(index[su], refs[su][sv], index[du], refs[du][dv])
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    done, steps, worst = False, 0, 0.0
    while not done and steps < 400:
        assert ex.step(1)
        steps += 1
        done = observer.last_boolean_values(index["trajectory"], [refs["trajectory"]["done"]])[0]
        s = observer.last_real_values(index["trajectory"], [refs["trajectory"]["s"]])[0]
        worst = max(worst, s)
    assert done and worst >= 0.65 - 1e-4  # within the generator's end tolerance (0.05 mm)
    assert 0.5 * planned.period < steps * 0.004 < 2.0 * planned.period

"""The master: wiring checks, ordering, engines, recording, divergence, swapping units."""

from __future__ import annotations

import copy
import math

import numpy as np
import pytest

from irb140.cosim import SimOptions, build_system, trace_of
from irb140.planning.plans import plan
from irb140.scenario import SHIPPED, load_scenario
from irb140_orchestrator import UnitError, WiringError, load_system, run, system_from_dict
from irb140_orchestrator.errors import SystemError_
from irb140_orchestrator.master import check_wiring, order_units
from irb140_orchestrator.units import read_description

SCENARIO = SHIPPED / "thesis" / "sl-s.toml"


@pytest.fixture(scope="module")
def sl_system(fmu_dir):
    planned = plan(load_scenario(SCENARIO))
    fmus = {n: fmu_dir / f"{n}.fmu" for n in ("plant", "trajectory", "controller", "pd_controller", "sensor")}
    return build_system(SCENARIO.read_text(), planned, fmus, SimOptions()), planned


def descriptions(system):
    return {u.name: read_description(u.fmu, u.name) for u in system.units}


def wiring_problems(data) -> list[str]:
    system = system_from_dict(data)
    with pytest.raises(WiringError) as info:
        check_wiring(system, descriptions(system))
    return info.value.problems


def test_order_is_derived_from_connections_and_dependencies(sl_system):
    system = system_from_dict(sl_system[0])
    assert order_units(system, descriptions(system)) == ["trajectory", "controller", "plant"]


@pytest.mark.parametrize(
    "change, needle",
    [
        (lambda d: d["connections"].append("nowhere.x -> plant.tau1"), "no unit named 'nowhere'"),
        (lambda d: d["connections"].append("plant.q9 -> controller.q1"), "has no variable 'q9'"),
        (lambda d: d["connections"].append("plant.q1 -> trajectory.q_ref1"), "is an output, not an input"),
        (lambda d: d["connections"].append("controller.q1 -> plant.tau1"), "is an input, not an output"),
        (lambda d: d["connections"].append("trajectory.q_ref1 -> plant.tau1"), "already has a source"),
        (lambda d: d["connections"].remove("controller.tau2 -> plant.tau2"), "plant.tau2: input is neither connected"),
        (lambda d: d["connections"].append("trajectory.segment -> plant.tau1"), "only Real variables"),
        (lambda d: d["units"][2]["parameters"].update(bogus=1.0), "plant has no variable 'bogus'"),
        (lambda d: d.update(stop_when="trajectory.s"), "not a Boolean output"),
    ],
)
def test_each_wiring_mistake_is_reported_in_one_line(sl_system, change, needle):
    data = copy.deepcopy(sl_system[0])
    change(data)
    problems = wiring_problems(data)
    assert any(needle in p for p in problems), problems
    assert all("\n" not in p for p in problems)


def test_several_mistakes_are_all_reported(sl_system):
    data = copy.deepcopy(sl_system[0])
    data["connections"] += ["plant.q9 -> controller.q1", "nowhere.x -> plant.tau1"]
    data["connections"].remove("controller.tau3 -> plant.tau3")
    problems = wiring_problems(data)
    assert len(problems) == 3, problems


def test_algebraic_loop_is_refused(sl_system):
    data = copy.deepcopy(sl_system[0])
    data["connections"].remove("plant.q1 -> controller.q1")
    data["connections"].append("controller.tau1 -> controller.q1")  # controller feeds itself
    system = system_from_dict(data)
    with pytest.raises(WiringError, match="algebraic loop"):
        order_units(system, descriptions(system))


def test_missing_fmu_file(sl_system, tmp_path):
    data = copy.deepcopy(sl_system[0])
    data["units"][0]["fmu"] = str(tmp_path / "nope.fmu")
    with pytest.raises(UnitError, match="nope.fmu' not found"):
        run(system_from_dict(data))


@pytest.mark.parametrize(
    "data, needle",
    [
        ({"units": [], "connections": []}, "at least one"),
        ({"step": -1, "units": [{"name": "a", "fmu": "x"}]}, "step = -1"),
        ({"mode": "parallel", "units": [{"name": "a", "fmu": "x"}]}, "mode = 'parallel'"),
        (
            {"units": [{"name": "a", "fmu": "x"}], "connections": ["a.x => b.y"]},
            "expected 'unit.variable -> unit.variable'",
        ),
        ({"units": [{"name": "a", "fmu": "x"}, {"name": "a", "fmu": "y"}]}, "used twice"),
        ({"colour": 1, "units": []}, "colour = 1: unknown key"),
    ],
)
def test_bad_system_descriptions(data, needle):
    with pytest.raises(SystemError_, match=needle):
        system_from_dict(data)


def test_engines_give_identical_numbers_and_time_counts_steps(sl_system):
    system = system_from_dict(sl_system[0])
    fmu, direct = run(system, engine="fmu"), run(system, engine="direct")
    assert fmu.completed and direct.completed and fmu.stopped_by == "stop_when"
    assert fmu.names == direct.names
    assert fmu.rows == direct.rows  # bit for bit
    times = fmu.column("time")
    assert times == [k * 0.004 for k in range(len(times))]


def test_jacobi_mode_reads_the_values_of_the_previous_step(sl_system):
    data = copy.deepcopy(sl_system[0])
    data["mode"] = "jacobi"
    data["stop_time"] = 0.06  # the LQR gains assume Gauss-Seidel timing; Jacobi's delays destabilise them later
    jac = run(system_from_dict(data), engine="direct")
    gs = run(system_from_dict(sl_system[0]), engine="direct")
    assert jac.completed
    path = sl_system[1].segments[0].joint_path
    from irb140.model.kinematics import fk

    def projected(result, k, ahead=0.0):
        q = [result.column(f"plant.q{i}")[k] + ahead * result.column(f"plant.qd{i}")[k] for i in (1, 2, 3)]
        return path.path.project(fk(path.params, q))

    for k in range(2, 12):
        # Gauss-Seidel: the reference of row k comes from q(t_k); Jacobi: from the state of
        # t_{k-1}, which the trajectory extrapolates over the step to t_k with qd.
        assert gs.column("trajectory.s")[k] == pytest.approx(projected(gs, k), abs=1e-12)
        assert jac.column("trajectory.s")[k] == pytest.approx(projected(jac, k - 1, 0.004), abs=1e-12)
    # and not the held input's
    assert max(abs(jac.column("trajectory.s")[k] - projected(jac, k - 1)) for k in range(2, 12)) > 1e-6


def test_diverging_run_stops_and_keeps_what_it_recorded(sl_system):
    data = copy.deepcopy(sl_system[0])
    for i in (1, 2, 3):  # gains far beyond what a 4 ms loop can take: the sampled loop is unstable
        data["units"][1]["parameters"][f"wp{i}"] = 5e7
        data["units"][1]["parameters"][f"wd{i}"] = 0.0
    data["units"][2]["parameters"]["joint_limits"] = False  # else a joint stop ends the run first
    result = run(system_from_dict(data), engine="fmu")
    assert not result.completed and result.stopped_by == "error"
    assert "diverged at t = " in result.message and "plant." in result.message
    assert len(result.rows) > 1 and all(math.isfinite(v) for row in result.rows for v in row)


def test_controller_is_swapped_by_changing_only_the_fmu(sl_system, fmu_dir):
    data = copy.deepcopy(sl_system[0])
    data["units"][1]["fmu"] = str(fmu_dir / "pd_controller.fmu")
    data["units"][1]["parameters"] = {}  # the PD unit's defaults: Kp = 150, Kd = 50 (Section 3.3)
    data["stop_time"] = 0.4
    pd = run(system_from_dict(data), engine="fmu")
    orbital = run(system_from_dict(sl_system[0]), engine="fmu")
    assert pd.completed and orbital.completed
    assert pd.column("controller.tau2") != orbital.column("controller.tau2")[: pd.steps]
    # Kp = 150 N m/rad cannot beat Coulomb friction with millimetre errors: the arm barely
    # moves along the path, while the orbital controller finishes the line.
    s_pd, s_orb = pd.column("trajectory.s"), orbital.column("trajectory.s")
    assert s_orb[-1] >= 0.65 - 1e-4 and s_pd[-1] - s_pd[0] < 0.1 * (s_orb[-1] - s_orb[0])


def test_system_file_with_relative_fmu_paths(sl_system, fmu_dir, tmp_path):
    import shutil

    for name in ("plant", "trajectory", "controller"):
        shutil.copy(fmu_dir / f"{name}.fmu", tmp_path / f"{name}.fmu")
    data = sl_system[0]
    lines = [
        "step = 0.004",
        "stop_time = 0.1",
        'stop_when = "trajectory.done"',
        "connections = [" + ", ".join(f'"{c}"' for c in data["connections"]) + "]",
    ]
    for unit in data["units"]:
        lines += ["[[units]]", f'name = "{unit["name"]}"', f'fmu = "{unit["name"]}.fmu"', "[units.parameters]"]
        for key, value in unit["parameters"].items():
            lines.append(
                f"{key} = {repr(value).lower() if isinstance(value, bool) else repr(value)}"
                if not isinstance(value, str)
                else f"{key} = '''{value}'''"
            )
    (tmp_path / "system.toml").write_text("\n".join(lines) + "\n")
    result = run(load_system(tmp_path / "system.toml"), engine="fmu")
    assert result.completed and result.steps == 25


def test_recording_gives_the_metrics_their_signals(sl_system):
    result = run(system_from_dict(sl_system[0]), engine="direct")
    trace = trace_of(result)
    assert trace.done[-1] and not trace.done[:-1].any()
    assert np.allclose(trace.q[0], trace.q_ref[0], atol=1e-12)


def test_each_units_error_message_reaches_that_unit(fmu_dir):
    """fmpy's native logger proxy keeps one callback per process: the messages are routed by instance."""
    from irb140_orchestrator.units import FmuUnit

    units = []
    try:
        for name in ("sensor", "plant"):  # the plant is instantiated last
            unit = FmuUnit(name, fmu_dir / f"{name}.fmu", read_description(fmu_dir / f"{name}.fmu", name))
            unit.instantiate()
            units.append(unit)
        units[0].set_parameters({"delay_steps": -2})
        with pytest.raises(UnitError, match="unit sensor: initialisation failed: .*delay_steps = -2"):
            units[0].initialize(0.0, 1.0)
        assert units[1].messages == []
    finally:
        for unit in units:
            unit.close()


def test_a_run_stops_at_the_first_of_several_stop_conditions(sl_system):
    data = copy.deepcopy(sl_system[0])
    assert data["stop_when"] == ["trajectory.done", "plant.at_limit"]
    data["units"][2]["parameters"]["q_max2"] = 0.5  # joint 2 passes 0.5 rad on the way
    result = run(system_from_dict(data), engine="direct")
    assert result.completed and result.stopped_by == "stop_when"
    assert result.column("plant.at_limit")[-1] == 1.0 and result.column("trajectory.done")[-1] == 0.0
    assert system_from_dict(dict(data, stop_when="trajectory.done")).stop_when == (("trajectory", "done"),)
    with pytest.raises(SystemError_, match="stop_when = 3"):
        system_from_dict(dict(data, stop_when=3))


def test_direct_units_bound_accessors_keep_the_fmi_rules_and_values(fmu_dir):
    """The direct engine's accessors use our units' own bound ones (the variables looked up once):
    the same values as the units' FMI methods and as a foreign unit's path (its FMI method, bound
    by the master), and each broken rule still a one-line UnitError naming the unit."""
    from irb140_orchestrator.units import DirectUnit

    unit = DirectUnit(
        "controller", fmu_dir / "controller.fmu", read_description(fmu_dir / "controller.fmu", "controller")
    )
    unit.instantiate()
    unit.initialize(0.0, 1.0)
    by_name = {v.name: v.vr for v in unit.description.variables.values()}
    inputs, outputs = [by_name[f"q_ref{i}"] for i in (1, 2, 3)], [by_name[f"tau{i}"] for i in (1, 2, 3)]
    unit.real_setter(inputs)([0.1, -0.2, 0.3])
    bound = unit.real_getter(outputs)()
    assert bound == unit._slave.get_real(outputs) and any(v != 0.0 for v in bound)
    with pytest.MonkeyPatch.context() as mp:  # a unit without bound accessors: its FMI methods
        mp.setattr(type(unit._slave), "bound_getter", None)
        assert unit.real_getter(outputs)() == bound
    with pytest.raises(UnitError, match=r"unit controller: setting inputs failed: q_ref1 = nan is not a finite number"):
        unit.real_setter(inputs)([math.nan, 0.0, 0.0])
    with pytest.raises(UnitError, match=r"unit controller: setting inputs failed: tau1 is an output: it cannot be set"):
        unit.real_setter(outputs[:1])([1.0])
    with pytest.raises(
        UnitError, match=r"unit controller: reading outputs failed: no variable has the value reference 99999"
    ):
        unit.real_getter([99999])()
    with pytest.raises(UnitError, match=r"unit controller: reading Boolean outputs failed: .*is a Real"):
        unit.boolean_getter(outputs[:1])()
    unit.close()


def test_a_freed_units_library_serves_its_next_instance_with_the_same_results(sl_system):
    """A closed run leaves its units' libraries loaded (FMI 2.0: one library instantiates again):
    the next run of the same FMUs takes them, and steps to the same recording."""
    from irb140_orchestrator import units

    first = run(system_from_dict(sl_system[0]), engine="fmu")
    idle = {key: list(slaves) for key, slaves in units._IDLE.items()}
    assert {key[1] for key in idle} >= {"IRB140PlantUnit", "IRB140TrajectoryUnit", "IRB140OrbitalControllerUnit"}
    second = run(system_from_dict(sl_system[0]), engine="fmu")
    again = {key: list(slaves) for key, slaves in units._IDLE.items()}
    for key, slaves in idle.items():  # the same loaded libraries, back in the pool
        assert {id(s) for s in slaves} <= {id(s) for s in again[key]}, key
    assert second.rows == first.rows and second.stopped_by == first.stopped_by == "stop_when"

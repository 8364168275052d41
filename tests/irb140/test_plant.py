"""The hybrid plant against solve_ivp, physical laws and stick–slip behaviour."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140 import motion, plant
from irb140.controllers import orbital_torque
from irb140.dynamics import kinetic_energy, potential_energy
from irb140.gains import gains_for_plan
from irb140.parameters import SAMPLE_TIME
from irb140.planning import plan
from irb140.scenario import load_scenario

from .plant_reference import reference_step
from .test_profiles import SCENARIOS


def closed_loop(robot, case, substeps=1):
    """Run the domain blocks in a loop; return the plant states and the held torques."""
    planned = plan(load_scenario(SCENARIOS / f"{case}.toml"))
    segs = motion.segments_of(planned)
    gains = gains_for_plan(planned, SAMPLE_TIME).gains
    cfg = plant.PlantConfig(robot.params, friction=True, substeps=substeps)
    q0, _ = motion.start_configuration(segs)
    state, gen = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0)), motion.initial_state(segs)
    states, taus = [state], []
    while True:
        ref, gen = motion.reference(segs, gen, state.q)
        if ref.done:
            return cfg, states, taus
        tau = orbital_torque(robot.params, gains, state.q, state.qd, ref.q, ref.qd, ref.qdd)
        state = plant.step(cfg, state, tau, SAMPLE_TIME)
        states.append(state)
        taus.append(tau)


def test_plant_matches_solve_ivp_on_the_held_inputs_of_hc_s(robot):
    """Issue requirement: state error <= 1e-6 rad against solve_ivp at rtol 1e-10."""
    cfg, states, taus = closed_loop(robot, "hc-s")
    q, qd, modes = np.array(states[0].q), np.array(states[0].qd), states[0].modes
    worst_q = worst_qd = 0.0
    for k, tau in enumerate(taus):
        q, qd, modes = reference_step(cfg, q, qd, modes, tau, SAMPLE_TIME, rtol=1e-10, atol=1e-12)
        worst_q = max(worst_q, float(np.abs(q - states[k + 1].q).max()))
        worst_qd = max(worst_qd, float(np.abs(qd - states[k + 1].qd).max()))
    assert len(taus) > 300
    assert worst_q <= 1e-6
    assert worst_qd <= 1e-5


def test_joint_at_rest_sticks_while_the_torque_is_below_coulomb(robot):
    cfg = plant.PlantConfig(robot.params, friction=True)
    q0 = (0.2, 0.5, -0.3)
    hold = np.array(robot.gravity(q0)) + 0.5 * np.array(robot.params.coulomb) * np.array([1, -1, 1])
    state = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0))
    for _ in range(50):
        state = plant.step(cfg, state, hold, SAMPLE_TIME)
    assert state.q == q0 and state.qd == (0.0, 0.0, 0.0) and state.modes == (0, 0, 0)


def test_joint_breaks_away_when_the_torque_exceeds_coulomb(robot):
    cfg = plant.PlantConfig(robot.params, friction=True)
    q0 = (0.2, 0.5, -0.3)
    push = np.array(robot.gravity(q0))
    push[0] += robot.params.coulomb[0] + 5.0  # joint 1 only
    state = plant.step(cfg, plant.initial_state(cfg, q0, (0, 0, 0)), push, SAMPLE_TIME)
    assert state.qd[0] > 0.0 and state.modes[0] == 1
    # In the first step, joint 1 accelerates at about 5 N m / M11 (the others held by friction).
    m11 = robot.mass_matrix(q0)[0, 0]
    assert state.qd[0] == pytest.approx(5.0 / m11 * SAMPLE_TIME, rel=0.05)


def test_reversing_joint_stops_exactly_then_sticks_or_reverses(robot):
    cfg = plant.PlantConfig(robot.params, friction=True)
    q0 = (0.0, 0.5, -0.3)
    g = np.array(robot.gravity(q0))
    # Joint 1 moving forward with only gravity compensation: friction brakes it to rest, and
    # it stays there (no chatter, no reversal).
    state = plant.initial_state(cfg, q0, (0.3, 0.0, 0.0))
    speeds = []
    for _ in range(200):
        state = plant.step(cfg, state, g, SAMPLE_TIME)
        speeds.append(state.qd[0])
    assert min(speeds) >= 0.0
    assert speeds[-1] == 0.0 and state.modes[0] == 0


def test_energy_is_conserved_without_friction_and_dissipated_with_it(robot):
    for friction in (False, True):
        cfg = plant.PlantConfig(robot.params, friction=friction)
        state = plant.initial_state(cfg, (0.3, 0.4, -0.2), (1.0, -0.5, 0.8))
        energies = []
        for _ in range(250):
            state = plant.step(cfg, state, (0.0, 0.0, 0.0), SAMPLE_TIME)
            energies.append(kinetic_energy(robot.params, state.q, state.qd) + potential_energy(robot.params, state.q))
        if not friction:
            assert max(energies) - min(energies) < 1e-6 * abs(energies[0])
        else:
            assert all(b <= a + 1e-9 for a, b in zip(energies, energies[1:]))
            assert energies[-1] < energies[0] - 10.0


def test_torque_limits_saturate(robot):
    cfg = plant.PlantConfig(robot.params, friction=False, tau_max=(10.0, 10.0, 10.0))
    assert plant.saturate(cfg, (100.0, -100.0, 5.0)) == (10.0, -10.0, 5.0)


@settings(max_examples=150, deadline=None)
@given(
    q=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-1.0, 0.8)),
    rest=st.tuples(st.sampled_from([0.0, 1e-7, -1e-7, 1e-4, -1e-4]), st.sampled_from([0.0, 1e-4]), st.sampled_from([0.0, -1e-4])),
    push=st.tuples(st.floats(-1.1, 1.1), st.floats(-1.1, 1.1), st.floats(-1.1, 1.1)),
)
def test_near_the_stick_slip_threshold_the_plant_never_chatters(q, rest, push):
    """Torques within 10 % of the Coulomb level around gravity, from rest or creeping."""
    from irb140 import IRB140

    robot = IRB140()
    cfg = plant.PlantConfig(robot.params)
    tau = np.array(robot.gravity(q)) + np.array(robot.params.coulomb) * np.array(push)
    state = plant.initial_state(cfg, q, rest)
    for _ in range(5):
        state = plant.step(cfg, state, tau, SAMPLE_TIME)  # raises on an event cascade
        assert all(v == 0.0 for v, m in zip(state.qd, state.modes) if m == 0)
        assert all(np.isfinite(state.q + state.qd))

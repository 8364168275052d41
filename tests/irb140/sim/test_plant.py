"""The hybrid plant against solve_ivp, physical laws and stick–slip behaviour."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140.control import motion
from irb140.control.controllers import ControllerState, orbital_torque
from irb140.control.gains import feedback_design
from irb140.errors import IRB140Error
from irb140.model.dynamics import kinetic_energy, potential_energy
from irb140.model.parameters import SAMPLE_TIME
from irb140.planning.plans import plan
from irb140.scenario import load_scenario
from irb140.sim import plant
from tests.helpers import SCENARIOS

from .stick_slip_reference import reference_step


def closed_loop(robot, case, substeps=1, max_steps=2000):
    """Run the domain blocks in a loop; return the plant states and the held torques."""
    planned = plan(load_scenario(SCENARIOS / f"{case}.toml"))
    segs = motion.segments_of(planned)
    # The law without its payload fit: the torques of the runs the plant's references were written for.
    gains = dataclasses.replace(feedback_design(SAMPLE_TIME).gains, payload_window=0.0)
    cfg = plant.PlantConfig(robot.params, friction=True, substeps=substeps)
    q0, _ = motion.start_configuration(segs)
    state, gen = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0)), motion.initial_state(segs)
    memory = ControllerState()
    states, taus = [state], []
    for _ in range(max_steps):
        ref, gen = motion.reference(segs, gen, state.q, SAMPLE_TIME, motion.PHASE_WINDOW)
        if ref.done:
            return cfg, states, taus
        tau, memory = orbital_torque(
            robot.params, gains, memory, state.q, state.qd, ref.q, ref.qd, ref.qdd, SAMPLE_TIME
        )
        state = plant.step(cfg, state, tau, SAMPLE_TIME)
        states.append(state)
        taus.append(tau)
    raise AssertionError(f"{case} did not reach its end in {max_steps} steps")


def test_plant_matches_solve_ivp_on_the_held_inputs_of_hc_s(robot):
    """Issue requirement: state error <= 1e-6 rad against solve_ivp at rtol 1e-10, the reference
    written from the equations (Newton-Euler, the friction law) run on its own from the start."""
    cfg, states, taus = closed_loop(robot, "hc-s")
    q, qd = np.array(states[0].q), np.array(states[0].qd)
    worst_q = worst_qd = 0.0
    for k, tau in enumerate(taus):
        q, qd = reference_step(robot.params, q, qd, np.asarray(tau), SAMPLE_TIME, rtol=1e-10, atol=1e-12)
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
        # No joint limits: this motion falls into joint 2's upper stop after 0.5 s.
        cfg = plant.PlantConfig(robot.params, friction=friction, joint_limits=False)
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


def energy(robot, state) -> float:
    return kinetic_energy(robot.params, state.q, state.qd) + potential_energy(robot.params, state.q)


def test_a_falling_arm_stops_at_its_joint_limit_losing_energy_only_at_the_impact(robot):
    cfg = plant.PlantConfig(robot.params, friction=False)
    state = plant.initial_state(cfg, (0.3, 0.4, -0.2), (1.0, -0.5, 0.8))
    e0, drops = energy(robot, state), []
    for _ in range(250):
        before = state
        state = plant.step(cfg, state, (0.0, 0.0, 0.0), SAMPLE_TIME)
        if state.stops != before.stops:
            drops.append(energy(robot, before) - energy(robot, state))
        elif state.stops == (0, 1, 0):
            # Held at the stop, the other joints move without friction: energy is conserved.
            assert energy(robot, state) == pytest.approx(energy(robot, before), abs=1e-7 * e0)
        assert robot.params.q_min[1] <= state.q[1] <= robot.params.q_max[1]
    assert state.limit_hit == 2 and state.q[1] == robot.params.q_max[1] and state.qd[1] == 0.0
    assert drops and drops[0] > 1.0  # the inelastic impact dissipates the joint's kinetic energy


def test_the_impact_changes_only_the_stopped_joints_momentum(robot):
    q, qd = (0.1, 1.2, -0.4), (0.7, 2.0, -1.1)
    cfg = plant.PlantConfig(robot.params)
    after = np.array(plant.impact(cfg, q, qd, (0, 1, 0)))
    m = robot.mass_matrix(q)
    dp = m @ after - m @ np.array(qd)
    assert after[1] == 0.0
    assert abs(dp[0]) < 1e-12 and abs(dp[2]) < 1e-12 and dp[1] < 0.0
    assert after @ m @ after < np.array(qd) @ m @ np.array(qd)


@pytest.mark.parametrize("friction", [False, True])
def test_a_joint_stop_holds_a_push_and_releases_a_pull(robot, friction):
    cfg = plant.PlantConfig(robot.params, friction=friction)
    q0 = (0.2, 1.85, -0.3)
    g = np.array(robot.gravity(q0))
    state = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0))
    for _ in range(100):
        state = plant.step(cfg, state, g + np.array([0.0, 80.0, 0.0]), SAMPLE_TIME)
        assert state.q[1] <= robot.params.q_max[1]
    assert state.stops == (0, 1, 0) and state.limit_hit == 2
    assert state.q[1] == robot.params.q_max[1] and state.qd[1] == 0.0
    # A pull below the Coulomb level keeps it (with friction); a strong pull releases it.
    if friction:
        weak = plant.step(
            cfg, state, np.array(robot.gravity(state.q)) - [0.0, 0.5 * robot.params.coulomb[1], 0.0], SAMPLE_TIME
        )
        assert weak.stops == (0, 1, 0)
    for _ in range(20):
        state = plant.step(cfg, state, np.array(robot.gravity(state.q)) - [0.0, 80.0, 0.0], SAMPLE_TIME)
    assert state.stops == (0, 0, 0) and state.qd[1] < 0.0 and state.q[1] < robot.params.q_max[1] - 0.01
    assert state.limit_hit == 2  # the first stop reached is remembered


def test_a_start_outside_the_joint_limits_is_refused(robot):
    cfg = plant.PlantConfig(robot.params)
    with pytest.raises(IRB140Error, match="q2 = 2.0 rad lies outside the joint limits"):
        plant.initial_state(cfg, (0.0, 2.0, 0.0), (0.0, 0.0, 0.0))


def test_torque_limits_saturate(robot):
    cfg = plant.PlantConfig(robot.params, friction=False, tau_max=(10.0, 10.0, 10.0))
    assert plant.saturate(cfg, (100.0, -100.0, 5.0)) == (10.0, -10.0, 5.0)


@settings(max_examples=150, deadline=None)
@given(
    q=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(-1.0, 0.8)),
    rest=st.tuples(
        st.sampled_from([0.0, 1e-7, -1e-7, 1e-4, -1e-4]), st.sampled_from([0.0, 1e-4]), st.sampled_from([0.0, -1e-4])
    ),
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


@pytest.mark.parametrize("case", ["hc-r", "sl-f"])
def test_plant_matches_a_stick_slip_reference_written_from_the_equations(robot, case):
    # hc-r and sl-f start from rest against friction and stop at their ends: joints stick,
    # break away and stop during the run. The reference shares nothing with the plant's code.
    cfg, states, taus = closed_loop(robot, case)
    worst_q = worst_qd = 0.0
    events = 0
    for k, tau in enumerate(taus):
        q, qd = reference_step(robot.params, states[k].q, states[k].qd, np.asarray(tau), SAMPLE_TIME)
        worst_q = max(worst_q, float(np.abs(q - states[k + 1].q).max()))
        worst_qd = max(worst_qd, float(np.abs(qd - states[k + 1].qd).max()))
        # A joint held at rest, or stopping and reversing within the sample: the stick law is exercised.
        events += sum(1 for i in range(3) if states[k + 1].qd[i] == 0.0 or states[k].qd[i] * states[k + 1].qd[i] < 0)
    assert events >= 4
    assert worst_q <= 1e-6, worst_q
    assert worst_qd <= 1e-4, worst_qd

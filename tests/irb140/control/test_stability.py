"""The linearised sampled loop against simulations of small perturbations of the nonlinear plant."""

from __future__ import annotations

import numpy as np
import pytest

from irb140.control.gains import feedback_design, gains_for_plan
from irb140.control.stability import along_plan, closed_loop_matrix, diagonal_orbital_law, orbital_law
from irb140.model.parameters import SAMPLE_TIME
from irb140.planning.plans import plan
from irb140.scenario import load_scenario
from irb140.sim import plant
from tests.helpers import SCENARIOS

DT = SAMPLE_TIME
#: hc at s = 0, where the earlier diagonal design's coupled loop is unstable.
Q_HC0 = (0.0, 1.3690, -1.0860)


def growth_rate(robot, law, q0, timing="gauss-seidel", steps=60, skip=30, size=1e-6, delay=0):
    """Per-step growth of a small perturbation of a held configuration, simulated on the true plant.

    The torque is the law's (held over each 4 ms step; one step late under Jacobi timing), from a
    measurement ``delay`` steps old; the rate is measured after ``skip`` steps, when the slowest
    mode dominates.
    """
    from collections import deque

    cfg = plant.PlantConfig(robot.params, friction=False, joint_limits=False)
    zero = np.zeros(3)
    rng = np.random.default_rng(1)
    state = plant.initial_state(cfg, np.array(q0) + size * rng.standard_normal(3), size * rng.standard_normal(3))
    ref = (np.array(q0), zero, zero)
    memory = law.memory_point(ref, DT) if law.memory_point else np.zeros(law.memory_size)
    held = law.step(np.array(q0), zero, memory, ref)[0]
    line = deque([(np.array(q0), zero)] * delay, maxlen=delay + 1)
    norms = []
    for _ in range(steps):
        line.append((np.array(state.q), np.array(state.qd)))
        tau, memory = law.step(*line[0], memory, (np.array(q0), zero, zero))
        applied = held if timing == "jacobi" else tau
        held = tau
        state = plant.step(cfg, state, applied, DT)
        rest = law.memory_point(ref, DT) if law.memory_point else np.zeros(law.memory_size)
        norms.append(np.linalg.norm(np.concatenate([np.array(state.q) - q0, state.qd, memory - rest])))
    # The slope of log |x| over the window (a least-squares fit averages out the oscillation of
    # the norm of a complex mode).
    k = np.arange(skip, steps)
    return float(np.exp(np.polyfit(k, np.log(norms[skip:]), 1)[0]))


def radius(robot, law, q0, timing="gauss-seidel", delay=0):
    zero = np.zeros(3)
    return max(abs(np.linalg.eigvals(closed_loop_matrix(robot.params, law, q0, zero, zero, DT, timing, delay))))


def test_the_diagonal_design_is_unstable_on_the_coupled_arm_as_the_linearisation_says(robot):
    planned = plan(load_scenario(SCENARIOS / "hc-s.toml"))
    law = diagonal_orbital_law(robot.params, gains_for_plan(planned, DT).gains)
    rho = radius(robot, law, Q_HC0)
    assert rho > 1.1  # its per-joint design claims 0.71
    assert growth_rate(robot, law, Q_HC0, size=1e-12, skip=20) == pytest.approx(rho, rel=5e-3)


@pytest.mark.parametrize("timing, delay", [("gauss-seidel", 0), ("jacobi", 0), ("gauss-seidel", 2), ("jacobi", 2)])
def test_the_shaped_design_decays_at_its_linearised_rate(robot, timing, delay):
    # Without the position filter, whose own pole (1 - L = 0.75) lies close to the slowest one
    # of the loop and would blur the measured rate. The nonlinear loop, simulated, against the
    # spectral radius of its linearisation, as declared and with one sample more.
    gains = feedback_design(DT, timing=timing, delay_steps=delay, noise_q=0.0).gains
    law = orbital_law(robot.params, gains, DT)
    for actual in (delay, delay + 1):
        rho = radius(robot, law, Q_HC0, timing, actual)
        assert rho < 0.97
        steps = int(min(400, np.log(1e-6) / np.log(rho)))  # until 1e-6 of the start (1e-12 rad): close modes
        assert growth_rate(robot, law, Q_HC0, timing, delay=actual, steps=steps, skip=steps // 2) == pytest.approx(
            rho, rel=3e-3
        )


def test_the_faster_undelayed_design_is_unstable_with_one_sample_more(robot):
    """Today's weights unslowed (the earlier default): one sample of delay more, and it diverges."""
    from irb140.control.gains import DEFAULT_WEIGHTS

    law = orbital_law(robot.params, feedback_design(DT, DEFAULT_WEIGHTS, noise_q=0.0).gains, DT)
    rho = radius(robot, law, Q_HC0, "gauss-seidel", 1)
    assert rho > 1.2
    assert growth_rate(robot, law, Q_HC0, delay=1, size=1e-12, skip=20) == pytest.approx(rho, rel=5e-3)


@pytest.mark.parametrize("case", ["hc-s", "vc-s", "sl-s"])
def test_the_spectral_radius_stays_within_0_97_on_every_thesis_path_with_one_undeclared_sample(robot, case):
    planned = plan(load_scenario(SCENARIOS / f"{case}.toml"))
    for timing, delay in (("gauss-seidel", 0), ("jacobi", 0), ("gauss-seidel", 3), ("jacobi", 3)):
        law = orbital_law(robot.params, feedback_design(DT, timing=timing, delay_steps=delay).gains, DT)
        for actual in (delay, delay + 1):
            assert along_plan(planned, law, DT, timing, samples=11, delay=actual).max_radius < 0.97, (timing, actual)


def test_the_shaped_design_stays_stable_with_the_rated_payload_and_inertia_errors(robot):
    # The payload fit held: the feedback alone against the model error.
    planned = plan(load_scenario(SCENARIOS / "hc-s.toml"))
    for timing, delay in (("gauss-seidel", 0), ("jacobi", 0), ("jacobi", 3)):
        law = orbital_law(robot.params, feedback_design(DT, timing=timing, delay_steps=delay).gains, DT)
        for truth in (robot.params.with_payload(6.0), robot.params.scaled(0.8), robot.params.scaled(1.25)):
            assert along_plan(planned, law, DT, timing, plant=truth, samples=11, delay=delay).max_radius < 1.0, timing


def test_linearisation_of_the_orbital_law_matches_the_closed_form(robot):
    """With M^ = M at rest the loop is three copies of the unit design: its poles, and zeros."""
    design = feedback_design(DT)
    law = orbital_law(robot.params, design.gains, DT)
    zero = np.zeros(3)
    mat = closed_loop_matrix(robot.params, law, Q_HC0, zero, zero, DT)
    # The viscous friction of the plant is not in the unit design: compare without it. What
    # remains differs by the gravity stiffness acting within each held step (of order 1e-4).
    frictionless = type(robot.params)(viscous=(0.0, 0.0, 0.0))
    mat = closed_loop_matrix(frictionless, law, Q_HC0, zero, zero, DT)
    got = sorted(abs(np.linalg.eigvals(mat)))
    # The last velocity and the last measurement are memory only (poles at 0); the position
    # filter's error decays on its own, by 1 - L per step.
    filter_pole = 1.0 - design.gains.position_filter
    expected = sorted([abs(z) for z in design.poles] * 3 + [0.0] * 9 + [filter_pole] * 3)
    assert got == pytest.approx(expected, abs=2e-4)


def one_step_matrix(robot, law, q0, timing, delay, h=1e-7):
    """The Jacobian, by central differences, of one 4 ms step of the whole nonlinear loop held at a
    configuration: the plant's own integrator (plant.step, friction off), the law, the line of
    delayed measurements and, under Jacobi, the torque in flight. Independent of the linearisation
    (c2d of the continuous plant, the law apart), which the plant's friction (viscous, with no
    Coulomb friction, constant away from rest) is also in."""
    # Viscous friction on, as in the linearisation; no Coulomb friction (it would stick the arm at rest).
    import dataclasses

    cfg = plant.PlantConfig(dataclasses.replace(robot.params, coulomb=(0.0, 0.0, 0.0)), joint_limits=False)
    zero = np.zeros(3)
    ref = (np.array(q0), zero, zero)
    memory0 = law.memory_point(ref, DT)
    held = law.step(np.array(q0), zero, memory0, ref)[0]
    n_m = law.memory_size
    flight = 3 if timing == "jacobi" else 0
    z0 = np.concatenate([np.tile(np.concatenate([q0, zero]), delay + 1), memory0, held[:flight]])

    def step(z):
        states = [z[6 * k : 6 * k + 6] for k in range(delay + 1)]  # now, one step ago, ...
        memory = z[6 * (delay + 1) : 6 * (delay + 1) + n_m]
        seen = states[delay]
        tau, memory = law.step(seen[:3], seen[3:], memory, ref)
        applied = z[6 * (delay + 1) + n_m :] if flight else tau
        state = plant.initial_state(cfg, tuple(states[0][:3]), tuple(states[0][3:]))
        state = plant.step(cfg, state, tuple(applied), DT)
        now = np.concatenate([state.q, state.qd])
        return np.concatenate([now, *states[:delay], memory, tau[:flight]])

    cols = [(step(z0 + h * e) - step(z0 - h * e)) / (2 * h) for e in np.eye(len(z0))]
    return np.array(cols).T


@pytest.mark.parametrize("timing, delay", [("gauss-seidel", 0), ("jacobi", 0), ("gauss-seidel", 2), ("jacobi", 1)])
def test_the_linearisation_equals_finite_differences_of_the_whole_one_step_loop(robot, timing, delay):
    for actual in (delay, delay + 1):  # as declared, and one sample more
        gains = feedback_design(DT, timing=timing, delay_steps=delay).gains
        law = orbital_law(robot.params, gains, DT)
        zero = np.zeros(3)
        linear = closed_loop_matrix(robot.params, law, Q_HC0, zero, zero, DT, timing, actual)
        numeric = one_step_matrix(robot, law, Q_HC0, timing, actual)
        rho, rho_fd = (max(abs(np.linalg.eigvals(m))) for m in (linear, numeric))
        assert rho_fd == pytest.approx(rho, rel=2e-4), (timing, delay, actual)


@pytest.mark.parametrize("case", ["thesis/hc-s", "optimal/vc-s", "optimal/sl-s"])
def test_the_reference_the_loop_is_linearised_about_is_the_motion_in_time(case):
    """qd* and qdd* against the time law itself: central differences over time of q* and qd* along
    the profile's own advance (s(t +- dt)), independent of the chain rule the formula uses."""
    from irb140.control.stability import reference_state
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario

    seg = plan(load_scenario(case)).segments[0]
    jp, prof = seg.joint_path, seg.segment.profile
    span = seg.segment.s_end - seg.segment.s_start
    dt = 1e-5
    for start in seg.segment.s_start + span * np.array([0.2, 0.37, 0.5, 0.81]):
        behind = float(start)  # s(t - dt), s(t), s(t + dt) along the time law
        s = prof.advance(behind, dt)
        ahead = prof.advance(s, dt)
        q, qd, qdd = reference_state(jp, prof, s)
        q_a, qd_a, _ = reference_state(jp, prof, ahead)
        q_b, qd_b, _ = reference_state(jp, prof, behind)
        assert np.allclose((q_a - q_b) / (2 * dt), qd, rtol=1e-5, atol=1e-6)
        assert np.allclose((qd_a - qd_b) / (2 * dt), qdd, rtol=2e-3, atol=1e-3 * (1 + np.abs(qdd).max()))


# -- The laws on their reference motion, and what the linearisation is made of ----------------

#: A moving reference: an arbitrary point of a motion (rad, rad/s, rad/s^2).
MOVING = (np.array(Q_HC0), np.array([0.5, -0.3, 0.8]), np.array([1.0, 2.0, -1.5]))


def test_the_orbital_law_on_its_reference_motion_is_the_models_inverse_dynamics(robot):
    """Measured exactly on the reference, with the memory the reference motion leaves (the filter's
    last estimate a sample back along it), the law's error is zero: its torque is the model's
    inverse dynamics plus the friction compensation, whatever the delay."""
    for timing, delay in (("gauss-seidel", 0), ("jacobi", 2)):
        gains = feedback_design(DT, timing=timing, delay_steps=delay).gains
        assert gains.position_filter < 1.0  # the filter in use: its memory matters
        law = orbital_law(robot.params, gains, DT)
        tau, _ = law.step(*MOVING[:2], law.memory_point(MOVING, DT), MOVING)
        expected = robot.inverse_dynamics(*MOVING) + robot.friction(MOVING[1])
        assert np.allclose(tau, expected, rtol=1e-9, atol=1e-6), (timing, delay)


def test_the_pd_law_on_its_reference_is_gravity_and_off_it_the_pd_terms(robot):
    from irb140.control.controllers import Gains
    from irb140.control.stability import pd_law

    gains = Gains(kp=(100.0, 200.0, 300.0), kd=(10.0, 20.0, 30.0))
    law = pd_law(robot.params, gains)
    tau, memory = law.step(*MOVING[:2], np.zeros(0), MOVING)
    assert np.allclose(tau, robot.gravity(MOVING[0]), rtol=1e-12) and memory.shape == (0,)
    e, ed = np.array([1e-3, -2e-3, 5e-4]), np.array([0.01, 0.0, -0.02])
    tau, _ = law.step(MOVING[0] + e, MOVING[1] + ed, np.zeros(0), MOVING)
    pd = -np.array(gains.kp) * e - np.array(gains.kd) * ed
    assert np.allclose(tau, robot.gravity(MOVING[0] + e) + pd, rtol=1e-10)


def test_the_diagonal_law_is_the_model_on_its_reference_less_its_gains_off_it(robot):
    from irb140.control.controllers import Gains

    gains = Gains(kp=(100.0, 200.0, 300.0), kd=(10.0, 20.0, 30.0))
    law = diagonal_orbital_law(robot.params, gains)
    q, qd, qdd = MOVING
    tau, _ = law.step(q, qd, np.zeros(0), MOVING)
    c = robot.coriolis_matrix(q, qd)
    assert np.allclose(tau, robot.mass_matrix(q) @ qdd + c @ qd + robot.gravity(q), rtol=1e-10)
    e, ed = np.array([1e-3, -2e-3, 5e-4]), np.array([0.01, 0.0, -0.02])
    tau, _ = law.step(q + e, qd + ed, np.zeros(0), MOVING)
    m, c, g = robot.mass_matrix(q + e), robot.coriolis_matrix(q + e, qd + ed), robot.gravity(q + e)
    expected = m @ qdd + c @ qd + g - np.array(gains.kp) * e - np.array(gains.kd) * ed
    assert np.allclose(tau, expected, rtol=1e-10)


def test_a_memoryless_law_gives_the_plants_own_six_states(robot):
    from irb140.control.controllers import Gains
    from irb140.control.stability import pd_law

    gains = Gains(kp=(100.0, 200.0, 300.0), kd=(10.0, 20.0, 30.0))
    for law in (pd_law(robot.params, gains), diagonal_orbital_law(robot.params, gains)):
        assert closed_loop_matrix(robot.params, law, *MOVING, DT).shape == (6, 6)
        assert closed_loop_matrix(robot.params, law, *MOVING, DT, "jacobi").shape == (9, 9)  # + the torque in flight


def test_a_loop_law_and_a_report_are_frozen(robot):
    import dataclasses

    law = orbital_law(robot.params, feedback_design(DT).gains, DT)
    with pytest.raises(dataclasses.FrozenInstanceError):
        law.memory_size = 0
    report = along_plan(plan(load_scenario(SCENARIOS / "sl-s.toml")), law, DT, samples=3)
    with pytest.raises(dataclasses.FrozenInstanceError):
        report.radii = ()


def test_along_a_plan_61_points_per_segment_with_no_delay_by_default(robot):
    planned = plan(load_scenario(SCENARIOS / "sl-s.toml"))
    law = orbital_law(robot.params, feedback_design(DT).gains, DT)
    report = along_plan(planned, law, DT)
    assert len(report.radii) == 61 * len(planned.segments)
    assert report.radii == along_plan(planned, law, DT, delay=0, samples=61).radii


def test_the_sampled_plant_is_the_flow_of_the_arm_under_the_torque_that_keeps_the_motion(robot):
    """A and B against the flow of the nonlinear arm (solve_ivp, tight tolerances) from perturbed
    states, under the torque that gives the reference motion (the inverse dynamics with viscous
    friction): the ZOH sample of the linearisation about that motion, to the motion's own
    curvature over one step."""
    from scipy.integrate import solve_ivp

    from irb140.control.stability import sampled_plant

    q, qd, qdd = MOVING
    a, b = sampled_plant(robot.params, q, qd, qdd, DT)
    beta = np.array(robot.params.viscous)
    tau = robot.inverse_dynamics(q, qd, qdd) + beta * qd

    def flow(x0, torque):
        def f(_t, x):
            return np.concatenate(
                [
                    x[3:],
                    np.linalg.solve(
                        robot.mass_matrix(x[:3]),
                        torque - robot.inverse_dynamics(x[:3], x[3:], np.zeros(3)) - beta * x[3:],
                    ),
                ]
            )

        return solve_ivp(f, (0.0, DT), x0, rtol=1e-12, atol=1e-14, method="DOP853").y[:, -1]

    x0, h = np.concatenate([q, qd]), 1e-5
    a_fd = np.array([(flow(x0 + h * e, tau) - flow(x0 - h * e, tau)) / (2 * h) for e in np.eye(6)]).T
    b_fd = np.array([(flow(x0, tau + h * e) - flow(x0, tau - h * e)) / (2 * h) for e in np.eye(3)]).T
    # About 2e-4 is the motion's own curvature over the step (the linearisation is about its start);
    # a torque wrong by the viscous friction's 2 beta qd errs by 2e-2.
    assert np.abs(a - a_fd).max() < 1e-3
    assert np.allclose(b, b_fd, rtol=0, atol=2e-3 * np.abs(b_fd).max())


def test_the_loop_is_linearised_about_the_references_own_acceleration(robot):
    """Under Jacobi the plant's block of the loop matrix is the sampled plant itself, held by the
    torque of the reference motion (q*, qd*, qdd*)."""
    from irb140.control.controllers import Gains
    from irb140.control.stability import pd_law, sampled_plant

    law = pd_law(robot.params, Gains(kp=(100.0, 200.0, 300.0), kd=(10.0, 20.0, 30.0)))
    mat = closed_loop_matrix(robot.params, law, *MOVING, DT, "jacobi")
    a, b = sampled_plant(robot.params, *MOVING, DT)
    assert np.allclose(mat[:6, :6], a, rtol=0, atol=1e-12) and np.allclose(mat[:6, 6:], b, rtol=0, atol=1e-15)

"""Control laws and LQR gains against independent computations."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import scipy.linalg

from irb140.control.controllers import ControllerState, FeedbackGains, Gains, orbital_torque, pd_gravity_torque
from irb140.control.gains import FeedbackWeights, Weights, feedback_design, lqr_gains

DT = 0.004
GAINS = FeedbackGains((2e4, 3e4, 4e4), (200.0, 250.0, 300.0), (1e5, 2e5, 3e5), tangential_max=0.0)


def law(robot, gains, q, qd, q_ref, qd_ref, qdd_ref, state=ControllerState(), friction=True):
    tau, new = orbital_torque(robot.params, gains, state, q, qd, q_ref, qd_ref, qdd_ref, DT, friction)
    return np.array(tau), new


def test_orbital_law_on_the_orbit_is_the_inverse_dynamics_plus_friction(robot, rng):
    for _ in range(10):
        q, qd, qdd = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3), rng.uniform(-5, 5, 3)
        tau, _ = law(robot, GAINS, q, qd, q, qd, qdd)
        assert np.allclose(tau, robot.inverse_dynamics(q, qd, qdd) + robot.friction(qd), atol=1e-9)


def test_feedback_is_shaped_by_the_model_inertia_and_uses_the_reference_velocity(robot, rng):
    q, qd = np.array([0.1, 0.4, -0.2]), np.array([0.3, -0.2, 0.5])
    q_ref = q - np.array([1e-3, -2e-3, 5e-4])
    qd_ref = qd - np.array([0.01, 0.02, -0.03])
    qdd_ref = np.array([1.0, -2.0, 3.0])
    tau, _ = law(robot, GAINS, q, qd, q_ref, qd_ref, qdd_ref, friction=False)
    # Independent: the law written out with numpy on the robot's own M, C, G.
    v = -np.array(GAINS.wp) * (q - q_ref) - np.array(GAINS.wd) * (qd - qd_ref)
    m, c, g = robot.mass_matrix(q), robot.coriolis_matrix(q, qd), robot.gravity(q)
    assert np.allclose(tau, m @ (qdd_ref + v) + c @ qd_ref + g, rtol=1e-12, atol=1e-9)
    # Off the orbit the feed-forward multiplies the *reference* velocity, not the measured one.
    assert not np.allclose(tau, m @ (qdd_ref + v) + c @ qd + g, atol=1e-3)


def test_integral_accumulates_the_error_and_is_bounded(robot):
    q = np.array([0.1, 0.4, -0.2])
    y = np.array([1e-4, -2e-4, 3e-4])
    state = ControllerState()
    for k in range(1, 6):
        _, state = law(robot, GAINS, q, np.zeros(3), q - y, np.zeros(3), np.zeros(3), state)
        assert np.allclose(state.xi, k * DT * y, rtol=1e-12)
    tight = dataclasses.replace(GAINS, integral_max=0.1)
    for _ in range(100):
        _, state = law(robot, tight, q, np.zeros(3), q - y, np.zeros(3), np.zeros(3), state)
    assert np.allclose(np.abs(np.array(state.xi) * tight.wi), 0.1)


def test_with_a_delay_the_model_is_evaluated_at_the_feed_forward_reference(robot):
    # On the orbit, with no error and no commands in flight, the delayed law's torque is the inverse
    # dynamics of the feed-forward reference (where the torque acts), not of the measurement's.
    q, qd, qdd = np.array([0.2, 0.5, -0.1]), np.array([0.4, -0.3, 0.2]), np.array([2.0, 1.0, -3.0])
    ff = (q + 0.006 * qd, qd + 0.006 * qdd, qdd + np.array([1.0, -2.0, 0.5]))
    delayed = dataclasses.replace(GAINS, timing="jacobi", delay_steps=1)
    tau, state = orbital_torque(robot.params, delayed, ControllerState(), q, qd, q, qd, qdd, DT, False, ff)
    assert np.allclose(state.v, 0.0, atol=1e-12) and len(state.history) == 1
    assert np.allclose(tau, robot.inverse_dynamics(*ff), atol=1e-9)


def test_the_law_predicts_the_error_over_the_commands_in_flight(robot):
    # The unit double integrator y'' = u stepped by hand over the commands in flight, the integral
    # summing the predicted errors: the feedback acceleration is -K of that prediction.
    delayed = dataclasses.replace(GAINS, delay_steps=3)
    history = ((1.0, -2.0, 0.5), (3.0, 0.0, -1.0), (-2.0, 1.0, 2.0))
    state = ControllerState(xi=(1e-6, -2e-6, 3e-6), history=history)
    q = np.array([0.1, 0.4, -0.2])
    y, yd = np.array([1e-4, -2e-4, 5e-5]), np.array([0.01, -0.02, 0.005])
    _, new = orbital_torque(robot.params, delayed, state, q, np.zeros(3), q - y, -yd, np.zeros(3), DT, False)
    e, xi = np.stack([y, yd]), np.array(state.xi)
    for u in np.array(history):
        xi = xi + DT * e[0]
        e = np.stack([e[0] + DT * e[1] + 0.5 * DT**2 * u, e[1] + DT * u])
    expected = -np.array(GAINS.wp) * e[0] - np.array(GAINS.wd) * e[1] - np.array(GAINS.wi) * xi
    assert np.allclose(new.v, expected, rtol=1e-12)
    assert new.history == history[1:] + (new.v,)  # the oldest command has acted, the new one joins
    assert np.allclose(new.xi, np.array(state.xi) + DT * y, rtol=1e-12)  # the integral of what was measured


def test_saturation_cuts_the_torque_feeds_the_prediction_what_acts_and_stops_the_integral(robot):
    q, y = np.array([0.1, 0.4, -0.2]), np.array([2e-3, -1e-4, 1e-4])
    free = dataclasses.replace(GAINS, delay_steps=1)
    tau_free, s_free = orbital_torque(
        robot.params, free, ControllerState(), q, np.zeros(3), q - y, np.zeros(3), np.zeros(3), DT, False
    )
    limits = (0.5 * abs(tau_free[0]), 10 * abs(tau_free[1]), 10 * abs(tau_free[2]))  # joint 1 saturates
    cut = dataclasses.replace(free, tau_max=limits)
    tau, s_cut = orbital_torque(
        robot.params, cut, ControllerState(), q, np.zeros(3), q - y, np.zeros(3), np.zeros(3), DT, False
    )
    # By hand: joint 1 at its limit with the law's sign, the others as computed.
    assert tau[0] == pytest.approx(np.sign(tau_free[0]) * limits[0], rel=1e-15)
    assert tau[1:] == pytest.approx(tau_free[1:], rel=1e-15)
    # The feedback acceleration of the cut torque: v + M^-1 (tau_cut - tau), M at the measured point.
    expected_v = np.array(s_free.v) + np.linalg.solve(robot.mass_matrix(q), np.array(tau) - np.array(tau_free))
    assert np.allclose(s_cut.v, expected_v, rtol=1e-10) and s_cut.history == (s_cut.v,)
    # Anti-windup: the saturated joint's integral stands, the others integrate.
    assert s_cut.xi[0] == 0.0 and s_cut.xi[1:] == pytest.approx(tuple(DT * y[1:]), rel=1e-12)


def test_the_payload_fit_finds_an_unknown_payload_from_the_motion(robot):
    """The true arm with 4 kg at the tool, the law's model without: the fit recovers the plant's payload."""
    from irb140.sim import plant

    truth = robot.params.with_payload(4.0)
    cfg = plant.PlantConfig(truth, friction=True)
    gains = dataclasses.replace(GAINS, payload_window=0.05)
    state = plant.initial_state(cfg, (0.1, 0.5, -0.3), (0.5, 0.4, -0.6))
    memory = ControllerState()
    for k in range(60):
        t = k * DT
        ref = (np.array([0.1, 0.5, -0.3]) + np.array([0.5, 0.4, -0.6]) * t, np.array([0.5, 0.4, -0.6]), np.zeros(3))
        tau, memory = orbital_torque(robot.params, gains, memory, state.q, state.qd, *ref, DT)
        state = plant.step(cfg, state, tau, DT)
    assert memory.payload == pytest.approx(4.0, rel=2e-3)


def test_the_payload_fit_holds_on_a_sliver_of_evidence(robot):
    """A joint creeping past the sliding speed under velocity noise is no evidence of a mass.

    Joint 1 measured at 0.021 then 0.0215 rad/s, the others still: the 1 kg regressor is tiny and the
    residual is what the noise made of it. Fitted as least squares alone that would be a payload of
    several kg (an encoder-and-noise hc-s run found 17 kg this way and diverged); the fit holds.
    """
    from irb140.control.controllers import PAYLOAD_EVIDENCE, SLIDING
    from irb140.model.robot import IRB140

    gains = dataclasses.replace(GAINS, payload_window=0.1)
    q0 = np.array([0.0, 0.42, 0.6])
    qd0, qd1 = np.array([1.05 * SLIDING, 0.0, 0.0]), np.array([1.075 * SLIDING, 0.0, 0.0])
    q1 = q0 + DT * 0.5 * (qd0 + qd1)
    ahead = q0 + np.array([1e-4, 0.0, 0.0])  # a reference a little ahead: the torque pushes joint 1 on
    tau0, memory = law(robot, gains, q0, qd0, ahead, qd0, np.zeros(3))
    _, memory = law(robot, gains, q1, qd1, ahead, qd0, np.zeros(3), state=memory)
    # Independently, from the Newton-Euler model: the regressor and the residual of that interval.
    qm, qdm, acc = 0.5 * (q0 + q1), 0.5 * (qd0 + qd1), (qd1 - qd0) / DT
    one_kg = IRB140(robot.params.with_payload(1.0))
    y = one_kg.inverse_dynamics(qm, qdm, acc) - robot.inverse_dynamics(qm, qdm, acc)
    r = tau0 - robot.inverse_dynamics(qm, qdm, acc) - robot.friction(qdm)
    assert memory.payload == 0.0
    assert y[0] ** 2 < PAYLOAD_EVIDENCE and r[0] / y[0] > 1.0  # least squares alone: over 1 kg


def test_an_encoder_and_noise_find_no_payload_on_an_empty_arm():
    """thesis hc-s with the encoder's resolution and noise, seed 1: its first sliver of evidence made
    17 kg, the model's inertia four times joint 3's and the loop diverged in 72 ms. The arm carries
    nothing: the estimate stays 0 kg and the run ends as planned (the plan's own speed excess)."""
    import irb140

    noisy = {"sensor.resolution": 2 * np.pi / 2**20, "sensor.noise_q": 1e-4, "sensor.noise_qd": 1e-2, "sensor.seed": 1}
    run = irb140.simulate("thesis/hc-s", engine="direct", set=noisy)
    assert run.status == "limits_exceeded" and run.summary["as_planned"], run.summary["message"]
    assert np.max(run.frame["controller.payload_estimate"]) == 0.0


def test_tangential_feedback_is_limited_and_the_transversal_part_kept(robot):
    q, qd_ref = np.array([0.1, 0.6, 0.2]), np.array([1.0, 0.5, -0.4])
    limited = dataclasses.replace(GAINS, tangential_max=50.0)
    y = -0.01 * qd_ref + np.array([0.0, 1e-4, 2e-4])  # far behind along the path, a little off it
    _, free = law(robot, GAINS, q, np.zeros(3), q - y, qd_ref, np.zeros(3), friction=False)
    _, cut = law(robot, limited, q, np.zeros(3), q - y, qd_ref, np.zeros(3), friction=False)
    j = robot.jacobian(q)
    tangent = j @ qd_ref / np.linalg.norm(j @ qd_ref)
    a_free, a_cut = j @ np.array(free.v), j @ np.array(cut.v)
    assert abs(a_free @ tangent) > 50.0
    assert a_cut @ tangent == pytest.approx(np.sign(a_free @ tangent) * 50.0, rel=1e-12)
    # What is removed lies along the path's joint-space tangent, so no other direction changes.
    removed = np.array(free.v) - np.array(cut.v)
    assert np.allclose(np.cross(removed, qd_ref), 0.0, atol=1e-9 * np.linalg.norm(removed))


def test_pd_uses_the_reference_velocity_error(robot):
    gains = Gains((100.0, 200.0, 300.0), (10.0, 20.0, 30.0))
    q, qd = np.array([0.1, 0.4, -0.2]), np.zeros(3)
    # PD (2.32) with erratum 5: Kd multiplies qd* - qd.
    pd = pd_gravity_torque(robot.params, gains, q, qd, q, qd + np.array([0.0, 0.1, 0.0]))
    assert np.allclose(np.array(pd) - robot.gravity(q), [0.0, 2.0, 0.0])


def test_bad_feedback_gains_are_refused():
    with pytest.raises(Exception, match="timing 'sideways'"):
        FeedbackGains((1.0,) * 3, (1.0,) * 3, timing="sideways")
    with pytest.raises(Exception, match="wp must be non-negative"):
        FeedbackGains((-1.0, 1.0, 1.0), (1.0,) * 3)


def riccati_gain(a, b, q, r):
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    return np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)


def test_shaped_design_solves_the_riccati_equation_of_the_sampled_unit_double_integrator():
    w = FeedbackWeights(y_max=5e-5, yd_max=1e-2, xi_max=1e-6, a_max=3.0)
    # Independent: the exact ZOH of y'' = v with the integral row, written out by hand.
    a = np.array([[1.0, DT, 0.0], [0.0, 1.0, 0.0], [DT, 0.0, 1.0]])
    b = np.array([[DT**2 / 2], [DT], [0.0]])
    q = np.diag([1 / w.y_max**2, 1 / w.yd_max**2, 1 / w.xi_max**2])
    r = np.array([[1 / w.a_max**2]])
    k = riccati_gain(a, b, q, r)
    design = feedback_design(DT, w)
    assert (design.gains.wp[0], design.gains.wd[0], design.gains.wi[0]) == pytest.approx(tuple(k[0]), rel=1e-8)
    assert sorted(abs(z) for z in design.poles) == pytest.approx(sorted(abs(np.linalg.eigvals(a - b @ k))), rel=1e-8)
    # The law predicts over the loop's delay: given weights give the same gains in any timing.
    jacobi = feedback_design(DT, w, timing="jacobi", delay_steps=2).gains
    assert (jacobi.wp, jacobi.wd, jacobi.wi) == (design.gains.wp, design.gains.wd, design.gains.wi)


def test_the_default_design_is_the_lqr_slowed_for_its_delay_and_keeps_a_margin_for_one_more_sample():
    from irb140.control.gains import DEFAULT_WEIGHTS, delay_scale, slowed, unit_loop

    previous = np.inf
    for delay in range(6):
        scale = delay_scale(DT, delay)
        w = slowed(DEFAULT_WEIGHTS, scale)
        a = np.array([[1.0, DT, 0.0], [0.0, 1.0, 0.0], [DT, 0.0, 1.0]])
        b = np.array([[DT**2 / 2], [DT], [0.0]])
        k = riccati_gain(
            a, b, np.diag([1 / w.y_max**2, 1 / w.yd_max**2, 1 / w.xi_max**2]), np.array([[1 / w.a_max**2]])
        )
        gains = feedback_design(DT, delay_steps=delay).gains
        assert (gains.wp[0], gains.wd[0], gains.wi[0]) == pytest.approx(tuple(k[0]), rel=1e-8)
        assert gains.wp[0] < previous  # a longer delay, a slower design
        previous = gains.wp[0]
        own = max(abs(np.linalg.eigvals(a - b @ k)))
        # As declared the predicted loop has the design's poles (and zeros); one sample more decays.
        assert max(abs(np.linalg.eigvals(unit_loop(k, DT, delay, delay)))) == pytest.approx(own, rel=1e-9)
        assert max(abs(np.linalg.eigvals(unit_loop(k, DT, delay, delay + 1)))) < 1.0


def test_lqr_gains_solve_the_discrete_riccati_equation():
    m, dt, w = 2.0, 0.004, Weights(y_max=1e-3, yd_max=0.05, tau_max=20.0)
    design = lqr_gains([m, m, m], dt, w)
    # Independent: exact ZOH discretisation of m y'' = u and scipy's DARE.
    a = np.array([[1.0, dt], [0.0, 1.0]])
    b = np.array([[dt**2 / (2 * m)], [dt / m]])
    k = riccati_gain(a, b, np.diag([1 / w.y_max**2, 1 / w.yd_max**2]), np.array([[1 / w.tau_max**2]]))
    assert design.gains.kp[0] == pytest.approx(k[0, 0], rel=1e-8)
    assert design.gains.kd[0] == pytest.approx(k[0, 1], rel=1e-8)
    assert max(abs(z) for pair in design.poles for z in pair) < 1.0


def test_the_position_filter_is_exact_on_a_held_acceleration_and_halves_encoder_noise(robot):
    from irb140.control.gains import position_filter_gain

    gain = position_filter_gain(DT, 1e-4, 1e-2)
    assert 0.2 < gain < 0.3
    # Independent: the scalar Kalman filter in closed form, P- = (Q + sqrt(Q^2 + 4 Q R)) / 2.
    walk, r = (DT * 1e-2) ** 2 / 2, 1e-8
    prior = (walk + np.sqrt(walk**2 + 4 * walk * r)) / 2
    assert gain == pytest.approx(prior / (prior + r), rel=1e-9)
    filtered = dataclasses.replace(GAINS, position_filter=gain)
    rng = np.random.default_rng(4)
    q0, v0, a = np.array([0.1, 0.4, -0.2]), np.array([0.5, -0.3, 0.2]), np.array([2.0, -1.0, 3.0])
    state, errors_exact, errors_noisy = ControllerState(), [], []
    noisy_state = ControllerState()
    for k in range(400):
        t = k * DT
        q, qd = q0 + v0 * t + 0.5 * a * t * t, v0 + a * t
        _, state = law(robot, filtered, q, qd, q, qd, a, state)
        errors_exact.append(np.abs(np.array(state.q_hat) - q).max())
        _, noisy_state = law(
            robot,
            filtered,
            q + 1e-4 * rng.standard_normal(3),
            qd + 1e-2 * rng.standard_normal(3),
            q,
            qd,
            a,
            noisy_state,
        )
        errors_noisy.append(np.array(noisy_state.q_hat) - q)
    assert max(errors_exact) < 1e-12  # a held acceleration: the trapezoid is exact
    spread = np.std(np.array(errors_noisy[50:]), axis=0)
    assert np.all(spread < 0.6e-4) and np.all(spread > 0.35e-4)  # about half the 1e-4 rad of the encoder


def _christoffel_terms(params, q, qd, qd_ref, h=1e-6):
    """``M(q)``, ``C(q, qd) qd_ref`` and ``G(q)`` from the recursive Newton-Euler algorithm alone.

    ``C`` is the Christoffel matrix of ``M`` (differentiated by central differences):
    ``C_ij = sum_k 1/2 (dM_ij/dq_k + dM_ik/dq_j - dM_jk/dq_i) qd_k``.
    """
    from irb140.model.newton_euler import rnea_float

    def mass(qq):
        return np.column_stack([rnea_float(params, qq, (0, 0, 0), tuple(np.eye(3)[j]), gravity=0.0) for j in range(3)])

    dm = [(mass(q + h * np.eye(3)[k]) - mass(q - h * np.eye(3)[k])) / (2 * h) for k in range(3)]
    c = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            c[i, j] = sum(0.5 * (dm[k][i, j] + dm[j][i, k] - dm[i][j, k]) * qd[k] for k in range(3))
    gravity = np.array(rnea_float(params, q, (0, 0, 0), (0, 0, 0)))
    return mass(q), c @ qd_ref, gravity


def test_the_law_off_the_orbit_against_its_equation_built_from_newton_euler(robot, rng):
    # Far off the orbit: measured and reference velocities differ by up to 1 rad/s and in sign
    # (so Coulomb compensation of qd* and of qd differ), with an integral state, friction on.
    p = robot.params
    for _ in range(8):
        q = rng.uniform(-1.0, 1.0, 3) * np.array([2.0, 0.8, 0.8]) + np.array([0.0, 0.5, 0.0])
        q_ref = q + rng.uniform(-0.02, 0.02, 3)
        qd_ref = rng.uniform(-1.5, 1.5, 3)
        qd = -qd_ref + rng.uniform(-0.5, 0.5, 3)
        qdd_ref = rng.uniform(-10.0, 10.0, 3)
        state = ControllerState(xi=tuple(rng.uniform(-1e-4, 1e-4, 3)))
        tau, _ = law(robot, GAINS, q, qd, q_ref, qd_ref, qdd_ref, state=state, friction=True)
        m, c_qd_ref, g = _christoffel_terms(p, q, qd, qd_ref)
        v = (
            -np.array(GAINS.wp) * (q - q_ref)
            - np.array(GAINS.wd) * (qd - qd_ref)
            - np.array(GAINS.wi) * np.array(state.xi)
        )
        friction = np.array(p.coulomb) * np.sign(qd_ref) + np.array(p.viscous) * qd_ref  # F^(qd*)
        expected = m @ (qdd_ref + v) + c_qd_ref + g + friction
        assert np.allclose(tau, expected, rtol=1e-7, atol=1e-6), (tau, expected)

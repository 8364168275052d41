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


def test_jacobi_timing_evaluates_the_model_where_its_torque_will_act(robot):
    # On the orbit, with no error and no memory, the Jacobi law's torque is the inverse dynamics
    # of the reference one step later (the state and the reference predicted by one step).
    q, qd, qdd = np.array([0.2, 0.5, -0.1]), np.array([0.4, -0.3, 0.2]), np.array([2.0, 1.0, -3.0])
    jacobi = dataclasses.replace(GAINS, timing="jacobi")
    tau, state = law(robot, jacobi, q, qd, q, qd, qdd, friction=False)
    assert np.allclose(state.v, 0.0, atol=1e-12)
    q1, qd1 = q + DT * qd, qd + DT * qdd
    # Independent: M, C, G of the robot at the predicted point, C with the predicted velocity.
    expected = robot.mass_matrix(q1) @ qdd + robot.coriolis_matrix(q1, qd1) @ qd1 + robot.gravity(q1)
    assert np.allclose(tau, expected, atol=1e-9)
    gauss_seidel, _ = law(robot, GAINS, q, qd, q, qd, qdd, friction=False)
    assert np.allclose(gauss_seidel, robot.inverse_dynamics(q, qd, qdd), atol=1e-9)


def test_jacobi_timing_extrapolates_the_reference_acceleration_from_the_last_two_samples(robot):
    # A reference whose acceleration changes at a constant rate (jerk): the torque for the next
    # interval uses the acceleration of the next sample, extrapolated from the last two.
    q, qd, qdd = np.array([0.2, 0.5, -0.1]), np.array([0.4, -0.3, 0.2]), np.array([2.0, 1.0, -3.0])
    jerk = np.array([300.0, -200.0, 100.0])
    jacobi = dataclasses.replace(GAINS, timing="jacobi")
    state = ControllerState(qdd_ref_last=tuple(qdd - DT * jerk))
    tau, new = law(robot, jacobi, q, qd, q, qd, qdd, state=state, friction=False)
    q1, qd1 = q + DT * qd, qd + DT * qdd
    expected = robot.mass_matrix(q1) @ (qdd + DT * jerk) + robot.coriolis_matrix(q1, qd1) @ qd1 + robot.gravity(q1)
    assert np.allclose(tau, expected, atol=1e-9)
    assert np.allclose(new.qdd_ref_last, qdd)  # the sample's own acceleration is remembered
    gauss_seidel, _ = law(robot, GAINS, q, qd, q, qd, qdd, state=state, friction=False)
    assert np.allclose(gauss_seidel, robot.inverse_dynamics(q, qd, qdd), atol=1e-9)  # no extrapolation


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
    # Jacobi: the same weights on the system with the command in flight as a state.
    az = np.block([[a, b], [np.zeros((1, 4))]])
    bz = np.array([[0.0], [0.0], [0.0], [1.0]])
    kz = riccati_gain(az, bz, scipy.linalg.block_diag(q, 0.0), r)
    jacobi = feedback_design(DT, w, timing="jacobi").gains
    assert (jacobi.wp[0], jacobi.wd[0], jacobi.wi[0], jacobi.wu[0]) == pytest.approx(tuple(kz[0]), rel=1e-8)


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
        _, noisy_state = law(robot, filtered, q + 1e-4 * rng.standard_normal(3), qd + 1e-2 * rng.standard_normal(3),
                             q, qd, a, noisy_state)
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
        v = -np.array(GAINS.wp) * (q - q_ref) - np.array(GAINS.wd) * (qd - qd_ref) - np.array(GAINS.wi) * np.array(state.xi)
        friction = np.array(p.coulomb) * np.sign(qd_ref) + np.array(p.viscous) * qd_ref  # F^(qd*)
        expected = m @ (qdd_ref + v) + c_qd_ref + g + friction
        assert np.allclose(tau, expected, rtol=1e-7, atol=1e-6), (tau, expected)

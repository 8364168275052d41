"""Control laws and LQR gains against independent computations."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg

from irb140.controllers import Gains, orbital_torque, pd_gravity_torque
from irb140.gains import Weights, lqr_gains


def test_orbital_law_on_the_orbit_is_the_inverse_dynamics_plus_friction(robot, rng):
    gains = Gains((1e4, 1e4, 1e4), (100.0, 100.0, 100.0))
    for _ in range(10):
        q, qd, qdd = rng.uniform(-2, 2, 3), rng.uniform(-2, 2, 3), rng.uniform(-5, 5, 3)
        tau = orbital_torque(robot.params, gains, q, qd, q, qd, qdd, friction_compensation=True)
        expected = robot.inverse_dynamics(q, qd, qdd) + robot.friction(qd)
        assert np.allclose(tau, expected, atol=1e-9)


def test_feedback_terms_oppose_the_error(robot):
    gains = Gains((100.0, 200.0, 300.0), (10.0, 20.0, 30.0))
    q, qd = np.array([0.1, 0.4, -0.2]), np.zeros(3)
    q_ref = q - np.array([0.01, 0.0, 0.0])  # joint 1 is ahead of the reference
    base = orbital_torque(robot.params, gains, q, qd, q, qd, np.zeros(3))
    tau = orbital_torque(robot.params, gains, q, qd, q_ref, qd, np.zeros(3))
    assert np.allclose(np.array(tau) - base, [-1.0, 0.0, 0.0])
    # PD (2.32) with erratum 5: Kd multiplies qd* - qd.
    pd = pd_gravity_torque(robot.params, gains, q, qd, q, qd + np.array([0.0, 0.1, 0.0]))
    assert np.allclose(np.array(pd) - robot.gravity(q), [0.0, 2.0, 0.0])


def test_lqr_gains_solve_the_discrete_riccati_equation():
    m, dt, w = 2.0, 0.004, Weights(y_max=1e-3, yd_max=0.05, tau_max=20.0)
    design = lqr_gains([m, m, m], dt, w)
    # Independent: exact ZOH discretisation of m y'' = u and scipy's DARE.
    a = np.array([[1.0, dt], [0.0, 1.0]])
    b = np.array([[dt**2 / (2 * m)], [dt / m]])
    q = np.diag([1 / w.y_max**2, 1 / w.yd_max**2])
    r = np.array([[1 / w.tau_max**2]])
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    k = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    assert design.gains.kp[0] == pytest.approx(k[0, 0], rel=1e-8)
    assert design.gains.kd[0] == pytest.approx(k[0, 1], rel=1e-8)
    poles = np.linalg.eigvals(a - b @ k)
    assert sorted(np.abs(poles)) == pytest.approx(sorted(abs(z) for z in design.poles[0]), rel=1e-8)
    assert max(abs(z) for pair in design.poles for z in pair) < 1.0

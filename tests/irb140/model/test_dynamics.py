"""Dynamics against the recursive Newton–Euler reference and physical laws."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from irb140 import IRB140, IRB140Error, RobotParameters
from irb140.model.newton_euler import rnea_float
from irb140.model.parameters import INERTIA_AS_PRINTED


def states(rng, n=40):
    for _ in range(n):
        yield rng.uniform(-3, 3, 3), rng.uniform(-3, 3, 3), rng.uniform(-10, 10, 3)


def test_generated_dynamics_equal_the_recursive_algorithm(robot, rng):
    for q, qd, qdd in states(rng):
        ref = rnea_float(robot.params, q, qd, qdd)
        assert np.allclose(robot.inverse_dynamics(q, qd, qdd), ref, rtol=1e-11, atol=1e-10)


def test_mass_matrix_columns_and_gravity_from_the_recursion(robot, rng):
    for q, _, _ in states(rng, 10):
        g = rnea_float(robot.params, q, [0, 0, 0], [0, 0, 0])
        assert np.allclose(robot.gravity(q), g, atol=1e-10)
        cols = [rnea_float(robot.params, q, [0, 0, 0], e, gravity=0.0) for e in np.eye(3)]
        assert np.allclose(robot.mass_matrix(q), np.column_stack(cols), atol=1e-11)


def test_mass_matrix_symmetric_positive_definite(robot, rng):
    for q, _, _ in states(rng, 200):
        m = robot.mass_matrix(q)
        assert np.array_equal(m, m.T)
        assert np.linalg.eigvalsh(m)[0] > 0.0


def test_mdot_minus_2c_is_skew_symmetric(robot, rng):
    h = 1e-6
    for q, qd, _ in states(rng):
        mdot = (robot.mass_matrix(q + h * qd) - robot.mass_matrix(q - h * qd)) / (2 * h)
        n = mdot - 2 * robot.coriolis_matrix(q, qd)
        assert np.allclose(n, -n.T, atol=1e-7)


def test_coriolis_times_velocity_equals_velocity_terms_of_the_recursion(robot, rng):
    for q, qd, _ in states(rng):
        ref = np.array(rnea_float(robot.params, q, qd, [0, 0, 0])) - robot.gravity(q)
        assert np.allclose(robot.coriolis_matrix(q, qd) @ qd, ref, atol=1e-10)


def test_gravity_is_the_gradient_of_the_potential_energy(robot, rng):
    from irb140.model.dynamics import potential_energy

    h = 1e-6
    for q, _, _ in states(rng, 20):
        grad = [
            (potential_energy(robot.params, q + h * e) - potential_energy(robot.params, q - h * e)) / (2 * h)
            for e in np.eye(3)
        ]
        assert np.allclose(robot.gravity(q), grad, atol=1e-6)


def test_inverse_of_forward_dynamics_is_identity(robot, rng):
    for q, qd, _ in states(rng):
        tau = rng.uniform(-100, 100, 3)
        qdd = robot.forward_dynamics(q, qd, tau)
        assert np.allclose(robot.inverse_dynamics(q, qd, qdd), tau, rtol=1e-10, atol=1e-9)


def test_energy_is_conserved_without_torque_and_friction(robot):
    def rhs(_t, x):
        return np.concatenate([x[3:], robot.forward_dynamics(x[:3], x[3:], [0.0, 0.0, 0.0])])

    x0 = np.array([0.3, 0.4, -0.2, 1.0, -0.5, 0.8])
    sol = solve_ivp(rhs, (0.0, 1.5), x0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    assert sol.success
    energies = [robot.energy(sol.sol(t)[:3], sol.sol(t)[3:]) for t in np.linspace(0, 1.5, 60)]
    swing = max(energies) - min(energies)
    kinetic0 = 0.5 * x0[3:] @ robot.mass_matrix(x0[:3]) @ x0[3:]
    assert swing < 1e-7 * kinetic0
    # The motion is not trivial: the arm falls, so potential energy turns into kinetic energy.
    assert abs(robot.energy(sol.y[:3, -1], [0, 0, 0]) - energies[0]) > 1.0


def test_friction_is_coulomb_plus_viscous(robot):
    f = robot.friction([0.5, -0.2, 0.0])
    p = robot.params
    assert f[0] == pytest.approx(p.coulomb[0] + 0.5 * p.viscous[0])
    assert f[1] == pytest.approx(-p.coulomb[1] - 0.2 * p.viscous[1])
    assert f[2] == 0.0


def test_thesis_tensors_as_printed_are_rejected():
    with pytest.raises(IRB140Error, match="not symmetric"):
        RobotParameters(inertia=INERTIA_AS_PRINTED)


def test_inertial_scale_scales_the_dynamics(robot, rng):
    scaled = IRB140(robot.params.scaled(1.3))
    for q, qd, qdd in states(rng, 5):
        assert np.allclose(scaled.inverse_dynamics(q, qd, qdd), 1.3 * robot.inverse_dynamics(q, qd, qdd))


def test_overrides_reach_the_generated_code(rng):
    heavy = IRB140(masses=(34.655, 15.994, 30.0))
    for q, qd, qdd in states(rng, 5):
        assert np.allclose(heavy.inverse_dynamics(q, qd, qdd), rnea_float(heavy.params, q, qd, qdd), atol=1e-10)


def test_path_dynamics_coefficients_equal_the_scalar_model(robot):
    """alpha = M Phi', beta = M Phi'' + C(Phi, Phi') Phi', gamma = G on a whole joint path at once,
    against the generated scalar functions, and tau = alpha sdd + beta sd^2 + gamma against the
    recursive Newton-Euler torques of the same motion."""
    from irb140.model.dynamics import path_dynamics
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset

    jp = JointPath(robot.params, preset("vc"))
    s = np.linspace(-3.0, 3.0, 41)
    q, dq, ddq = jp.sample(s)
    alpha, beta, gamma = path_dynamics(robot.params, q, dq, ddq)
    for k in range(len(s)):
        m, c, g = robot.mass_matrix(q[k]), robot.coriolis_matrix(q[k], dq[k]), robot.gravity(q[k])
        assert np.allclose(alpha[k], m @ dq[k], rtol=1e-12, atol=1e-12)
        assert np.allclose(beta[k], m @ ddq[k] + c @ dq[k], rtol=1e-12, atol=1e-11)
        assert np.allclose(gamma[k], g, rtol=1e-12, atol=1e-11)
        sd, sdd = 1.7, -0.6
        tau = rnea_float(robot.params, q[k], dq[k] * sd, ddq[k] * sd**2 + dq[k] * sdd)
        assert np.allclose(alpha[k] * sdd + beta[k] * sd**2 + gamma[k], tau, rtol=1e-10, atol=1e-9)


@settings(max_examples=60, deadline=None)
@given(
    st.tuples(st.floats(-2.5, 2.5), st.floats(-1.2, 1.2), st.floats(-2.5, 0.8)),
    st.tuples(*(st.floats(-2.0, 2.0) for _ in range(3))),
    st.tuples(*(st.floats(-10.0, 10.0) for _ in range(3))),
    st.floats(0.5, 8.0),
)
def test_a_payload_is_a_point_mass_at_the_tool_point(q, qd, qdd, mass):
    """The merged link 3 (mass, centre of mass and inertia shifted by the parallel-axis theorem)
    against the physics of a point mass m at the tool point: it adds J^T m (a - g) to the torques,
    with the tool point's acceleration a = J qdd + (dJ/dt) qd from the kinematics alone (dJ/dt by
    a central difference). A link 3 whose own inertia stayed about its old centre of mass, or a
    centre of mass not moved, fails this."""
    from irb140 import IRB140

    bare = IRB140()
    loaded = IRB140(bare.params.with_payload(mass))
    q, qd, qdd = np.array(q), np.array(qd), np.array(qdd)
    jac = np.array(bare.jacobian(q))
    h = 1e-6
    jac_dot = (np.array(bare.jacobian(q + h * qd)) - np.array(bare.jacobian(q - h * qd))) / (2.0 * h)
    accel = jac @ qdd + jac_dot @ qd
    gravity = np.array([0.0, 0.0, -bare.params.gravity])
    extra = jac.T @ (mass * (accel - gravity))
    added = np.array(loaded.inverse_dynamics(q, qd, qdd)) - np.array(bare.inverse_dynamics(q, qd, qdd))
    assert np.allclose(added, extra, rtol=1e-6, atol=1e-6 * (1.0 + np.abs(extra).max()))

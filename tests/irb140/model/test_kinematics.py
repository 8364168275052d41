"""Kinematics against the DH product, finite differences and FK/IK round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from irb140 import IRB140
from irb140.errors import JointLimitError, SingularityError, UnreachableError
from irb140.model.kinematics import solve3
from tests.helpers import random_configuration

angles = st.tuples(st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi), st.floats(-math.pi, math.pi))
ROBOT = IRB140()


@given(angles)
@settings(max_examples=200, deadline=None)
def test_closed_form_fk_equals_dh_product(q):
    frames = ROBOT.link_frames(q)
    assert np.allclose(ROBOT.fk(q), frames[-1][:3, 3], atol=1e-12)


def test_home_pose_matches_table_3_1(robot):
    # q = 0: link 2 vertical, link 3 horizontal (Fig. 3.1).
    assert np.allclose(robot.fk([0, 0, 0]), [0.070 + 0.445, 0.0, 0.352 + 0.360])


@pytest.mark.parametrize("elbow", ["up", "down"])
def test_fk_ik_round_trip_over_the_workspace(robot, rng, elbow):
    for _ in range(500):
        q = random_configuration(rng, elbow)
        q_back = robot.ik(robot.fk(q), elbow=elbow, check_limits=False)
        assert np.allclose(q_back, q, atol=1e-9), (q, q_back)


def test_elbows_reach_the_same_point_differently(robot):
    p = np.array([0.6, 0.2, 0.4])
    up, down = robot.ik(p, "up"), robot.ik(p, "down", check_limits=False)
    assert np.allclose(robot.fk(up), p) and np.allclose(robot.fk(down), p)
    assert -math.pi / 2 < up[2] < math.pi / 2 and down[2] < -math.pi / 2


def test_unreachable_point_raises(robot):
    with pytest.raises(UnreachableError, match="outside the workspace"):
        robot.ik([2.0, 0.0, 0.5])
    with pytest.raises(UnreachableError, match="base axis"):
        robot.ik([0.0, 0.0, 0.5])


def test_joint_limit_raises(robot):
    # Shoulder leaning back past its limit q2_min = -1.5708 rad (Table 4.1).
    q = np.array([0.0, -1.7, 1.2])
    p = robot.fk(q)
    assert np.allclose(robot.ik(p, check_limits=False), q)
    with pytest.raises(JointLimitError, match="joint 2 angle -1.7 rad is outside its limits"):
        robot.ik(p)


def test_jacobian_matches_finite_differences(robot, rng):
    h = 1e-6
    for _ in range(50):
        q = rng.uniform(-2.5, 2.5, 3)
        fd = np.column_stack([(robot.fk(q + h * e) - robot.fk(q - h * e)) / (2 * h) for e in np.eye(3)])
        assert np.allclose(robot.jacobian(q), fd, atol=1e-8)


def test_jacobian_rate_matches_finite_differences(robot, rng):
    h = 1e-6
    for _ in range(50):
        q, qd = rng.uniform(-2.5, 2.5, 3), rng.uniform(-3, 3, 3)
        fd = (robot.jacobian(q + h * qd) - robot.jacobian(q - h * qd)) / (2 * h)
        assert np.allclose(robot.jacobian_dot(q, qd), fd, atol=1e-7)


def test_jacobian_determinant_vanishes_at_the_elbow_singularity(robot):
    q = [0.3, 0.2, -math.pi / 2]  # arm stretched
    assert abs(np.linalg.det(robot.jacobian(q))) < 1e-12


def test_solve3_matches_numpy(rng):
    for _ in range(100):
        m = rng.normal(size=(3, 3))
        b = rng.normal(size=3)
        assert np.allclose(solve3(m.tolist(), b.tolist()), np.linalg.solve(m, b), atol=1e-9)
    with pytest.raises(SingularityError):
        solve3([[1, 2, 3], [2, 4, 6], [0, 1, 0]], [1, 2, 3])


def test_path_rates_solve_the_jacobian_systems(robot, rng):
    """The closed-form rates equal numpy's solves of J q' = p', J q'' = p'' - J'(q') q'."""
    from irb140.model.kinematics import path_rates

    for _ in range(100):
        q = np.array(random_configuration(rng))
        dp, ddp = rng.normal(size=3), rng.normal(size=3)
        jac = np.array(robot.jacobian(q))
        dq_ref = np.linalg.solve(jac, dp)
        ddq_ref = np.linalg.solve(jac, ddp - np.array(robot.jacobian_dot(q, dq_ref)) @ dq_ref)
        dq, ddq = path_rates(robot.params, q, dp, ddp)
        scale = 1.0 + np.abs(dq_ref).max() ** 2 + np.abs(ddq_ref).max()
        assert np.allclose(dq, dq_ref, rtol=1e-9, atol=1e-12 * scale)
        assert np.allclose(ddq, ddq_ref, rtol=1e-9, atol=1e-10 * scale)
    with pytest.raises(SingularityError):
        path_rates(robot.params, [0.3, 0.2, -math.pi / 2], dp, ddp)  # arm stretched


def test_batch_forward_kinematics_equals_the_scalar_one(robot, rng):
    from irb140.model.kinematics import fk, fk_batch

    q = np.array([random_configuration(rng) for _ in range(50)])
    assert np.allclose(fk_batch(robot.params, q), [fk(robot.params, tuple(x)) for x in q], atol=1e-15, rtol=0)


def test_bad_arguments_are_typed_library_errors(robot):
    from irb140.errors import ArgumentError, IRB140Error
    from irb140.model.kinematics import ik

    with pytest.raises(ArgumentError, match="elbow must be 'up' or 'down', got 'sideways'"):
        ik(robot.params, (0.6, 0.0, 0.4), "sideways")
    with pytest.raises(ArgumentError, match=r"q must have shape \(3,\), got \(2,\)"):
        robot.fk((0.1, 0.2))
    assert issubclass(ArgumentError, IRB140Error)  # the CLI turns it into one line, exit 2

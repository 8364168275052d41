"""Joint path Phi(s): IK on the path, exact derivatives against finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.errors import PathError
from irb140.path.joint_path import JointPath
from irb140.path.paths import CircleArc, Line, preset


@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_phi_traces_the_path_and_its_derivatives_match_finite_differences(robot, name):
    path = preset(name)
    jp = JointPath(robot.params, path)
    lo, hi = path.s_range
    h = 1e-5
    for s in np.linspace(lo + 0.02, hi - 0.02, 25):
        q, dq, ddq = jp.evaluate(s)
        assert np.allclose(robot.fk(q), path.point(s), atol=1e-12)
        q_plus, q_minus = np.array(jp.q(s + h)), np.array(jp.q(s - h))
        assert np.allclose(dq, (q_plus - q_minus) / (2 * h), atol=1e-7)
        assert np.allclose(ddq, (q_plus - 2 * np.array(q) + q_minus) / h**2, atol=1e-4)


def test_true_horizontal_circle_differs_from_the_thesis_formula(robot):
    """Erratum 1: (4.20) uses x - a1 for the arm-plane reach; the tool then leaves the circle."""
    a1, a2, a3 = robot.params.a
    d1 = robot.params.d[0]
    worst = 0.0
    for s in np.linspace(-math.pi, math.pi, 201):
        x = 0.2 * math.cos(s) + 0.65
        l = math.sqrt((d1 - 0.3) ** 2 + (x - a1) ** 2)  # (4.20) as printed
        theta_m = math.acos((a3**2 + a2**2 - l**2) / (2 * a3 * a2))
        theta_f = math.atan((d1 - 0.3) / (x - a1))
        theta_b = math.asin(a3 * math.sin(theta_m) / l) - theta_f  # erratum 2: arcsin
        q = [math.atan2(0.2 * math.sin(s), x), math.pi / 2 - theta_b, math.pi / 2 - theta_m]
        x_t, y_t, z_t = robot.fk(q)
        off_circle = math.hypot(math.hypot(x_t - 0.65, y_t) - 0.2, z_t - 0.3)
        worst = max(worst, off_circle)
        q_true = JointPath(robot.params, preset("hc")).q(s)
        assert np.allclose(robot.fk(q_true), preset("hc").point(s), atol=1e-12)
    assert 0.012 < worst < 0.014  # the tool leaves the circle by up to about 13 mm


def test_path_outside_the_workspace_is_reported(robot):
    far = Line((0.5, 0.0, 0.3), (1.5, 0.0, 0.3))
    with pytest.raises(PathError, match="leaves the workspace at s = "):
        JointPath(robot.params, far).validate(*far.s_range)


def test_path_crossing_a_joint_limit_is_reported(robot):
    behind = CircleArc((0.0, 0.0, 0.5), 0.5, (0, 0, 1), (1, 0, 0), (0.0, 3.5))  # q1 passes +-3.1415
    with pytest.raises(PathError, match="crosses a joint limit: joint 1"):
        JointPath(robot.params, behind).validate(*behind.s_range)


def test_path_through_a_singularity_is_reported(robot):
    across_axis = Line((0.2, -0.2, 0.6), (-0.2, 0.2, 0.6))  # passes above the base axis... close to r = 0
    with pytest.raises(PathError):
        JointPath(robot.params, across_axis).validate(*across_axis.s_range)
    stretched = Line((0.6, 0.0, 0.71), (0.95, 0.0, 0.71))  # reaches full stretch of links 2-3
    with pytest.raises(PathError, match="singularity|workspace"):
        JointPath(robot.params, stretched).validate(*stretched.s_range)


@pytest.mark.parametrize("elbow", ["up", "down"])
@pytest.mark.parametrize(
    "path",
    [
        preset("hc"),
        preset("vc"),
        preset("sl"),
        Line((0.4, -0.3, 0.5), (0.6, 0.3, 0.2)),
        CircleArc((0.55, 0.1, 0.45), 0.15, (0.0, 0.6, 0.8), (1.0, 0.0, 0.0), (0.0, 4.0)),
    ],
)
def test_batch_sample_equals_point_by_point_evaluation(robot, path, elbow):
    """The vectorised Phi, Phi', Phi'' (structured J^-1) against the scalar IK and Cramer solve."""
    jp = JointPath(robot.params, path, elbow)
    s = np.linspace(*path.s_range, 301)
    batch = jp.sample(s)
    scalar = [np.array(v) for v in zip(*(jp.evaluate(float(x)) for x in s))]
    for b, one in zip(batch, scalar):
        assert np.allclose(b, one, atol=1e-12, rtol=1e-12)


def test_batch_sample_reports_unreachable_points_and_singularities(robot):
    from irb140.errors import SingularityError, UnreachableError

    far = JointPath(robot.params, Line((0.5, 0.0, 0.5), (1.5, 0.0, 0.5)))
    with pytest.raises(UnreachableError, match="outside"):
        far.sample(np.linspace(0.0, 1.0, 11))
    # The elbow singularity (cos q3 = 0, arm stretched) and the shoulder one (tool on the base axis, r = 0).
    from irb140.model.kinematics import differential_ik_batch

    ones = np.ones((1, 3))
    with pytest.raises(SingularityError, match="singular"):
        differential_ik_batch(robot.params, np.array([[0.2, 0.3, -math.pi / 2]]), ones, ones)
    a1, a2, a3 = robot.params.a
    q2 = 0.3
    q3 = math.acos(-(a1 + a2 * math.sin(q2)) / a3) - q2  # r = a1 + a2 sin q2 + a3 cos(q2 + q3) = 0
    with pytest.raises(SingularityError, match="singular"):
        differential_ik_batch(robot.params, np.array([[0.2, q2, q3]]), ones, ones)

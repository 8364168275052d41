"""The dense checker against the recursive Newton-Euler torques of the same motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.path.joint_path import JointPath
from irb140.planning.topp.limit_ratios import joint_ratios
from irb140.planning.topp.optimal import PathLimits, solve
from irb140.path.paths import preset

QD = (3.4907, 3.4907, 4.5379)


def test_dense_check_torques_equal_the_recursive_newton_euler(robot):
    """The checker's torques (alpha sdd + beta sd^2 + gamma + friction) against rnea on the motion."""
    from irb140.model.newton_euler import rnea_float

    jp = JointPath(robot.params, preset("hc"))
    limits = PathLimits(QD, tau_max=(300.0, 600.0, 150.0))
    prof = solve(jp, (-math.pi, math.pi), limits, "zero", "zero")
    s = np.linspace(-3.0, 3.0, 13) + 0.011
    ratios = joint_ratios(jp, prof, limits, s)
    for k, sk in enumerate(s):
        q, dq, ddq = (np.array(v) for v in jp.evaluate(float(sk)))
        h, dh = prof.evaluate(float(sk))
        qd, qdd = dq * h, ddq * h * h + dq * h * dh
        tau = np.array(rnea_float(robot.params, q, qd, qdd)) + np.array(robot.friction(qd))
        for j in range(3):
            assert ratios[f"torque {j + 1}"][k] == pytest.approx(abs(tau[j]) / limits.tau_max[j], rel=1e-9)
            assert ratios[f"velocity {j + 1}"][k] == pytest.approx(abs(qd[j]) / QD[j], rel=1e-12)

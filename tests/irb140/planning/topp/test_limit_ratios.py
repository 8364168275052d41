"""The dense checker against the recursive Newton-Euler torques of the same motion."""

from __future__ import annotations

import math

import numpy as np
import pytest

from irb140.path.joint_path import JointPath
from irb140.path.paths import preset
from irb140.planning.topp.limit_ratios import constraint_ratios, joint_ratios
from irb140.planning.topp.optimal import PathLimits, solve
from tests.helpers import SCENARIOS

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


OPTIMAL_SHIPPED = sorted(p.name for p in (SCENARIOS.parent / "optimal").glob("*.toml"))


@pytest.mark.parametrize("name", OPTIMAL_SHIPPED)
def test_every_shipped_optimal_profile_keeps_its_limits_between_the_gridpoints_by_brute_force(name):
    # Brute force, independent of the dense checker: 40 points in every planning interval,
    # qd = Phi' h and qdd = Phi'' h^2 + Phi' sdd with sdd = (h^2)'/2 from finite differences of h^2.
    from irb140.planning.plans import plan
    from irb140.scenario import load_scenario

    result = plan(load_scenario(SCENARIOS.parent / "optimal" / name))
    for seg in result.segments:
        prof = seg.segment.profile
        if prof.method != "optimal":
            continue
        lim = prof.limits
        grid = np.asarray(prof.grid)
        inner = (grid[:-1, None] + np.diff(grid)[:, None] * np.linspace(0.0, 1.0, 41)[None, 1:-1]).ravel()
        s = np.sort(np.concatenate([grid, inner]))
        s = s[(s >= seg.segment.s_start) & (s <= seg.segment.s_end)]
        _, dq, ddq = seg.joint_path.sample(s)
        h = np.asarray(prof(s))
        step = 1e-7
        sdd = (
            np.asarray(prof(np.minimum(s + step, grid[-1]))) ** 2 - np.asarray(prof(np.maximum(s - step, grid[0]))) ** 2
        ) / (2.0 * (np.minimum(s + step, grid[-1]) - np.maximum(s - step, grid[0])))
        qd = dq * h[:, None]
        worst = float(np.max(np.abs(qd) / np.asarray(lim.qd_max)))
        if lim.qdd_max is not None:
            qdd = ddq * (h**2)[:, None] + dq * sdd[:, None]
            # At a gridpoint sdd jumps; the one-sided values are both within the limit, the
            # central difference of a kink averages them, so it is within too.
            worst = max(worst, float(np.max(np.abs(qdd) / np.asarray(lim.qdd_max))))
        assert worst <= 1.0 + 1e-6, (name, worst)
        dense = max(constraint_ratios(seg.joint_path, prof, lim, s).values())
        assert dense == pytest.approx(worst, rel=1e-4), name  # the checker sees what brute force sees

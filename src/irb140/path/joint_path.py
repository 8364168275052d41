"""Joint path Phi(s) = IK(p(s)) and its exact derivatives (thesis Section 4.2).

``Phi'(s) = J^-1 p'(s)`` and ``Phi''(s) = J^-1 (p''(s) - (dJ/ds) Phi'(s))``,
with ``dJ/ds`` the Jacobian rate along ``Phi'``: no finite differences. Both are the numeric
core's (``irb_joint_point``, the motion generator's own evaluation), one point or a grid at once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from irb140.binding import core
from irb140.errors import JointLimitError, KinematicsError, PathError, SingularityError
from irb140.model.kinematics import (
    LIMIT_TOLERANCE,
    Elbow,
    check_joint_limits,
    ik,
    ik_batch,
    path_rates,
    third_derivative_batch,
)
from irb140.model.parameters import RobotParameters
from irb140.path.paths import Path

Vec3 = tuple[float, float, float]

#: Smallest admissible |det J| / (a2 a3 (a1 + a2 + a3)) = |r cos q3| / (a1 + a2 + a3) along a path.
SINGULARITY_THRESHOLD = 1e-3


def manipulability(params: RobotParameters, q) -> float:
    """Normalised Jacobian determinant ``|r cos q3| / (a1 + a2 + a3)`` (dimensionless).

    Zero at the shoulder singularity (tool point on the base axis, r = 0) and
    at the elbow singularity (arm stretched or folded, cos q3 = 0).
    """
    a1, a2, a3 = params.a
    r = a1 + a2 * math.sin(q[1]) + a3 * math.cos(q[1] + q[2])
    return abs(r * math.cos(q[2])) / (a1 + a2 + a3)


@dataclass(frozen=True)
class JointPath:
    """The joint path of a task-space path for one elbow configuration.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    path : Path
        Task-space path.
    elbow : {"up", "down"}
        Elbow configuration used by the inverse kinematics.
    """

    params: RobotParameters
    path: Path
    elbow: Elbow = "up"

    def q(self, s: float) -> Vec3:
        """Phi(s) (rad); joint limits are not checked (see :meth:`validate`)."""
        return ik(self.params, self.path.point(s), self.elbow, check_limits=False)

    def evaluate(self, s: float) -> tuple[Vec3, Vec3, Vec3]:
        """``Phi(s)``, ``Phi'(s)``, ``Phi''(s)`` (rad, rad/unit s, rad/unit s^2).

        Raises
        ------
        KinematicsError
            When p(s) is unreachable or the Jacobian is singular there.
        """
        p, dp, ddp = self.path.derivatives(s)
        point = core.joint_point(self.params.arm, self.elbow == "up", p, dp, ddp)
        if isinstance(point, int):
            self._raise_at(p, dp, ddp)
        return point

    def _raise_at(self, p, dp, ddp) -> None:
        """Raise the typed error of a tool point where the core's joint point failed."""
        q = ik(self.params, p, self.elbow, check_limits=False)  # UnreachableError
        path_rates(self.params, q, dp, ddp)  # SingularityError
        raise KinematicsError(f"the joint path cannot be evaluated at the tool point {tuple(p)!r}")

    def sample(self, s_values) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Phi, Phi', Phi'' on many path coordinates at once; arrays of shape (n, 3).

        The same quantities as :meth:`evaluate`, point by point.

        Raises
        ------
        KinematicsError
            When a point is unreachable or the Jacobian is singular there.
        """
        s = np.atleast_1d(np.asarray(s_values, dtype=float))
        p, dp, ddp = (np.ascontiguousarray(a) for a in self.path.derivatives_batch(s))
        out = np.empty((3, len(s), 3))
        failed = core.many(2, self.params.arm, self.elbow == "up", p, dp, ddp, out[0], out[1], out[2])
        if failed != -1:
            k = failed[0]
            self._raise_at(p[k], dp[k], ddp[k])
        return out[0], out[1], out[2]

    def sample3(self, s_values) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Phi, Phi', Phi'', Phi''' on many path coordinates at once; arrays of shape (n, 3).

        ``Phi'''`` is exact, through the Jacobian
        (:func:`irb140.model.kinematics.third_derivative_batch`); the jerk limits need it.

        Raises
        ------
        KinematicsError
            When a point is unreachable or the Jacobian is singular there.
        """
        s = np.atleast_1d(np.asarray(s_values, dtype=float))
        q, dq, ddq = self.sample(s)
        dddq = third_derivative_batch(self.params, q, dq, ddq, self.path.third_derivative_batch(s))
        return q, dq, ddq, dddq

    def validate(self, s_lo: float, s_hi: float, samples: int = 2001) -> None:
        """Check that the arm can follow the path on ``[s_lo, s_hi]``.

        Every sample must be reachable, inside the joint limits, away from a
        singularity, and the inverse kinematics must not jump between samples.

        Raises
        ------
        PathError
            Naming the path coordinate and the reason.
        """
        step = (s_hi - s_lo) / (samples - 1)
        if not self._passes_all(s_lo, s_hi, samples, step):
            self._first_failure(s_lo, s_hi, step, samples)
        try:
            self.evaluate(s_lo)
            self.evaluate(s_hi)
        except SingularityError as err:
            raise PathError(f"path passes a singularity: {err}") from None

    def _passes_all(self, s_lo: float, s_hi: float, samples: int, step: float) -> bool:
        """Every check of :meth:`validate` at once on arrays (True: the path passes them all)."""
        s = s_lo + np.arange(samples) * step
        s[-1] = s_hi
        try:
            q = ik_batch(self.params, self.path.derivatives_batch(s)[0], self.elbow)
        except KinematicsError:
            return False
        lo, hi = np.array(self.params.q_min), np.array(self.params.q_max)
        if not np.all((q >= lo - LIMIT_TOLERANCE) & (q <= hi + LIMIT_TOLERANCE)):
            return False
        a1, a2, a3 = self.params.a
        r = a1 + a2 * np.sin(q[:, 1]) + a3 * np.cos(q[:, 1] + q[:, 2])
        if np.any(np.abs(r * np.cos(q[:, 2])) / (a1 + a2 + a3) < SINGULARITY_THRESHOLD):
            return False
        return bool(np.all(np.abs(np.diff(q, axis=0)) <= 0.5))

    def _first_failure(self, s_lo: float, s_hi: float, step: float, samples: int) -> None:
        """Walk the samples one by one and raise the first failure's :class:`PathError`."""
        previous = None
        for k in range(samples):
            s = s_lo + k * step if k < samples - 1 else s_hi
            where = f"at s = {s:.6g}"
            try:
                p = self.path.point(s)
                q = ik(self.params, p, self.elbow, check_limits=False)
                check_joint_limits(self.params, q, where)
            except JointLimitError as err:
                raise PathError(f"path crosses a joint limit: {err}") from None
            except KinematicsError as err:
                raise PathError(f"path leaves the workspace {where}: {err}") from None
            if manipulability(self.params, q) < SINGULARITY_THRESHOLD:
                raise PathError(
                    f"path passes a singularity {where} (normalised det J = {manipulability(self.params, q):.3g})"
                )
            if previous is not None:
                for i in range(3):
                    jump = abs(q[i] - previous[i])
                    if jump > math.pi:
                        # The principal angle wrapped: the continuous joint angle passes +-pi,
                        # beyond the limits of Table 4.1 for joints 1 and 2.
                        raise PathError(
                            f"path crosses a joint limit: joint {i + 1} passes +-pi between "
                            f"s = {s - step:.6g} and s = {s:.6g} (limits [{self.params.q_min[i]:.6g}, "
                            f"{self.params.q_max[i]:.6g}] rad)"
                        )
                    if jump > 0.5:
                        raise PathError(f"inverse kinematics jumps by {jump:.3g} rad on joint {i + 1} {where}")
            previous = q

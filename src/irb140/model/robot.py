"""The :class:`IRB140` facade: the model's parameters and its numpy API."""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Sequence

import numpy as np

from irb140.errors import ArgumentError
from irb140.model import dynamics, kinematics
from irb140.model.kinematics import Elbow
from irb140.model.parameters import RobotParameters


def _vec(x: Sequence[float], name: str) -> tuple[float, float, float]:
    arr = np.asarray(x, dtype=float)
    if arr.shape != (3,):
        raise ArgumentError(f"{name} must have shape (3,), got {arr.shape}")
    return (float(arr[0]), float(arr[1]), float(arr[2]))


@dataclass(frozen=True)
class IRB140:
    """ABB IRB140 reduced to 3 DOF (thesis Chapter 3).

    Parameters
    ----------
    params : RobotParameters, optional
        Model parameters; the thesis values by default.
    **overrides
        Fields of :class:`RobotParameters` to replace, e.g.
        ``IRB140(masses=(30.0, 15.0, 20.0))``.

    Examples
    --------
    >>> robot = IRB140()
    >>> q = robot.ik([0.6, 0.1, 0.4], elbow="up")
    >>> bool(np.allclose(robot.fk(q), [0.6, 0.1, 0.4]))
    True
    """

    params: RobotParameters = field(default_factory=RobotParameters)

    def __init__(self, params: RobotParameters | None = None, **overrides) -> None:
        base = params if params is not None else RobotParameters()
        object.__setattr__(self, "params", replace(base, **overrides) if overrides else base)

    # Kinematics ---------------------------------------------------------------------------
    def fk(self, q: Sequence[float]) -> np.ndarray:
        """Tool point (m) for joint angles ``q`` (rad); shape (3,)."""
        return np.array(kinematics.fk(self.params, _vec(q, "q")))

    def link_frames(self, q: Sequence[float]) -> list[np.ndarray]:
        """Poses (4x4, m) of frames 0..3 in the base frame for ``q`` (rad)."""
        return kinematics.link_frames(self.params, _vec(q, "q"))

    def ik(self, p: Sequence[float], elbow: Elbow = "up", check_limits: bool = True) -> np.ndarray:
        """Joint angles (rad) reaching tool point ``p`` (m); see :func:`irb140.model.kinematics.ik`."""
        return np.array(kinematics.ik(self.params, _vec(p, "p"), elbow, check_limits))

    def jacobian(self, q: Sequence[float]) -> np.ndarray:
        """Linear-velocity Jacobian (m/rad) at ``q`` (rad); shape (3, 3)."""
        return np.array(kinematics.jacobian(self.params, _vec(q, "q")))

    def jacobian_dot(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """Time derivative of the Jacobian (m/(rad s)) at ``q`` (rad) moving with ``qd`` (rad/s)."""
        return np.array(kinematics.jacobian_dot(self.params, _vec(q, "q"), _vec(qd, "qd")))

    # Dynamics -----------------------------------------------------------------------------
    def mass_matrix(self, q: Sequence[float]) -> np.ndarray:
        """M(q) (kg m^2); shape (3, 3)."""
        return np.array(dynamics.mass_matrix(self.params, _vec(q, "q")))

    def coriolis_matrix(self, q: Sequence[float], qd: Sequence[float]) -> np.ndarray:
        """C(q, qd) (kg m^2/s), Christoffel-consistent; shape (3, 3)."""
        return np.array(dynamics.coriolis_matrix(self.params, _vec(q, "q"), _vec(qd, "qd")))

    def gravity(self, q: Sequence[float]) -> np.ndarray:
        """G(q) (N m); shape (3,)."""
        return np.array(dynamics.gravity(self.params, _vec(q, "q")))

    def inverse_dynamics(self, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float]) -> np.ndarray:
        """Rigid-body torques ``M qdd + C qd + G`` (N m), no friction."""
        return np.array(dynamics.inverse_dynamics(self.params, _vec(q, "q"), _vec(qd, "qd"), _vec(qdd, "qdd")))

    def forward_dynamics(self, q: Sequence[float], qd: Sequence[float], tau: Sequence[float]) -> np.ndarray:
        """Accelerations ``M^-1 (tau - C qd - G)`` (rad/s^2), no friction."""
        return np.array(dynamics.forward_dynamics(self.params, _vec(q, "q"), _vec(qd, "qd"), _vec(tau, "tau")))

    def friction(self, qd: Sequence[float]) -> np.ndarray:
        """Friction ``F_c sgn(qd) + beta qd`` (N m) at velocities ``qd`` (rad/s)."""
        return np.array(dynamics.friction(self.params, _vec(qd, "qd")))

    def energy(self, q: Sequence[float], qd: Sequence[float]) -> float:
        """Total mechanical energy, kinetic plus potential (J)."""
        q3, qd3 = _vec(q, "q"), _vec(qd, "qd")
        return dynamics.kinetic_energy(self.params, q3, qd3) + dynamics.potential_energy(self.params, q3)

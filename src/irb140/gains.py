"""Feedback gains by discrete LQR on the sampled error dynamics (python-control).

With the feed-forward of (5.9) cancelling the model, the tracking error of
joint i obeys approximately ``m_i y'' = v_i`` with ``v = -Kp y - Kd y'``
(the thesis does not state its gains: erratum 7). The torque is computed
from the sample at t_k and held for 4 ms, so the design discretises the
double integrator with a zero-order hold (``control.c2d``) and solves a
discrete LQR (``control.dlqr``) per joint, with Bryson weights: an error of
``y_max`` rad, an error rate of ``yd_max`` rad/s and a torque of
``tau_max`` N m cost the same. ``m_i`` is the mean of ``M_ii(q)`` along the
planned path.
"""

from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from .controllers import Gains
from .errors import IRB140Error
from .planning import Plan


@dataclass(frozen=True)
class Weights:
    """Bryson weights of the LQR design.

    Attributes
    ----------
    y_max : float
        Acceptable position error (rad).
    yd_max : float
        Acceptable velocity error (rad/s).
    tau_max : float
        Acceptable feedback torque (N m).
    """

    y_max: float = 2e-4
    yd_max: float = 2e-2
    tau_max: float = 10.0

    def __post_init__(self) -> None:
        for name in ("y_max", "yd_max", "tau_max"):
            if not getattr(self, name) > 0.0:
                raise IRB140Error(f"LQR weight {name} must be positive, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class GainDesign:
    """Result of :func:`lqr_gains`.

    Attributes
    ----------
    gains : Gains
        Kp (N m/rad), Kd (N m s/rad).
    inertia : tuple of 3 float
        Design inertias m_i (kg m^2).
    poles : tuple of 3 pairs of complex
        Closed-loop poles of each joint's sampled error dynamics (z-plane).
    dt : float
        Sample time (s).
    """

    gains: Gains
    inertia: tuple[float, float, float]
    poles: tuple[tuple[complex, complex], ...]
    dt: float

    def continuous_poles(self) -> tuple[tuple[complex, complex], ...]:
        """The poles mapped to the s-plane, ``ln(z) / dt`` (1/s)."""
        return tuple(tuple(complex(np.log(z) / self.dt) for z in pair) for pair in self.poles)  # type: ignore[misc]


def lqr_gains(inertia, dt: float, weights: Weights = Weights()) -> GainDesign:
    """Per-joint discrete LQR gains for ``m_i y'' = v_i`` sampled with a zero-order hold.

    Parameters
    ----------
    inertia : sequence of 3 float
        Design inertias (kg m^2), positive.
    dt : float
        Sample time (s).
    weights : Weights
        Bryson weights.

    Returns
    -------
    GainDesign
    """
    if not dt > 0.0:
        raise IRB140Error(f"sample time must be positive, got {dt!r}")
    kp, kd, poles = [], [], []
    q_mat = np.diag([1.0 / weights.y_max**2, 1.0 / weights.yd_max**2])
    r_mat = np.array([[1.0 / weights.tau_max**2]])
    for m in inertia:
        if not m > 0.0:
            raise IRB140Error(f"design inertia must be positive, got {m!r}")
        plant = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0 / m]], np.eye(2), np.zeros((2, 1)))
        sampled = control.c2d(plant, dt, method="zoh")
        k, _, eig = control.dlqr(sampled.A, sampled.B, q_mat, r_mat)
        kp.append(float(k[0, 0]))
        kd.append(float(k[0, 1]))
        poles.append(tuple(complex(e) for e in eig))
    return GainDesign(Gains(tuple(kp), tuple(kd)), tuple(float(m) for m in inertia), tuple(poles), dt)  # type: ignore[arg-type]


def design_inertia(plan: Plan, samples: int = 101) -> tuple[float, float, float]:
    """Mean of the diagonal of M(q) along every segment of a plan (kg m^2)."""
    from .dynamics import mass_matrix

    values = []
    for seg in plan.segments:
        for s in np.linspace(seg.segment.s_start, seg.segment.s_end, samples):
            m = mass_matrix(seg.joint_path.params, seg.joint_path.q(float(s)))
            values.append([m[0][0], m[1][1], m[2][2]])
    mean = np.mean(values, axis=0)
    return (float(mean[0]), float(mean[1]), float(mean[2]))


def gains_for_plan(plan: Plan, dt: float, weights: Weights = Weights()) -> GainDesign:
    """LQR gains designed on the mean inertias along a plan's paths."""
    return lqr_gains(design_inertia(plan), dt, weights)

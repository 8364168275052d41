"""Control laws: orbital stabilisation (5.9) and PD with gravity compensation (Section 2.4).

Both use model estimates (a :class:`RobotParameters`, possibly scaled to
study model mismatch) and optional friction compensation ``F_hat(qd*)``,
evaluated at the *reference* velocity: the measured velocity passes through
zero at every reversal and would switch the Coulomb term back and forth.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

from . import dynamics_generated as gen
from .dynamics import friction
from .errors import IRB140Error
from .parameters import RobotParameters

Vec3 = tuple[float, float, float]


@dataclass(frozen=True)
class Gains:
    """Diagonal feedback gains.

    Attributes
    ----------
    kp : tuple of 3 float
        Position gains (N m/rad).
    kd : tuple of 3 float
        Velocity gains (N m s/rad).
    """

    kp: Vec3
    kd: Vec3

    def __post_init__(self) -> None:
        for name in ("kp", "kd"):
            values = getattr(self, name)
            if len(values) != 3 or any(not (v >= 0.0) for v in values):
                raise IRB140Error(f"gains {name} must be three non-negative numbers, got {values!r}")


def orbital_torque(
    model: RobotParameters,
    gains: Gains,
    q: Sequence[float],
    qd: Sequence[float],
    q_ref: Sequence[float],
    qd_ref: Sequence[float],
    qdd_ref: Sequence[float],
    friction_compensation: bool = True,
) -> Vec3:
    """Orbitally stabilising law (5.9).

    ``tau = M(q) qdd* + C(q, qd) qd* + G(q) + F(qd*) - Kp y - Kd y'`` with
    ``y = q - Phi(s)``, ``y' = qd - Phi'(s) sd`` and ``s = Pr(q)``: the
    reference comes from the motion generator at the measured configuration.

    Parameters
    ----------
    model : RobotParameters
        Model estimates M^, C^, G^, F^.
    gains : Gains
        Kp (N m/rad), Kd (N m s/rad).
    q, qd : sequence of 3 float
        Measured state (rad, rad/s).
    q_ref, qd_ref, qdd_ref : sequence of 3 float
        Reference (rad, rad/s, rad/s^2).
    friction_compensation : bool
        Add ``F^(qd*)``.

    Returns
    -------
    tuple of 3 float
        Joint torques (N m).
    """
    p = model.dynamic_vector()
    m = gen.mass_matrix(q, p)
    c = gen.coriolis_matrix(q, qd, p)
    g = gen.gravity(q, p)
    f = friction(model, qd_ref) if friction_compensation else (0.0, 0.0, 0.0)
    out = []
    for i in range(3):
        ff = (
            m[i][0] * qdd_ref[0] + m[i][1] * qdd_ref[1] + m[i][2] * qdd_ref[2]
            + c[i][0] * qd_ref[0] + c[i][1] * qd_ref[1] + c[i][2] * qd_ref[2]
            + g[i] + f[i]
        )
        out.append(ff - gains.kp[i] * (q[i] - q_ref[i]) - gains.kd[i] * (qd[i] - qd_ref[i]))
    return tuple(out)  # type: ignore[return-value]


def pd_gravity_torque(
    model: RobotParameters,
    gains: Gains,
    q: Sequence[float],
    qd: Sequence[float],
    q_ref: Sequence[float],
    qd_ref: Sequence[float],
    friction_compensation: bool = False,
) -> Vec3:
    """PD control with gravity compensation (Section 2.4, (2.32) with erratum 5).

    ``tau = G(q) + Kp (q* - q) + Kd (qd* - qd) [+ F(qd*)]``.

    Parameters
    ----------
    model : RobotParameters
        Model estimates G^, F^.
    gains : Gains
        Kp (N m/rad), Kd (N m s/rad).
    q, qd : sequence of 3 float
        Measured state (rad, rad/s).
    q_ref, qd_ref : sequence of 3 float
        Reference (rad, rad/s).
    friction_compensation : bool
        Add ``F^(qd*)``.

    Returns
    -------
    tuple of 3 float
        Joint torques (N m).
    """
    g = gen.gravity(q, model.dynamic_vector())
    f = friction(model, qd_ref) if friction_compensation else (0.0, 0.0, 0.0)
    return tuple(  # type: ignore[return-value]
        g[i] + f[i] + gains.kp[i] * (q_ref[i] - q[i]) + gains.kd[i] * (qd_ref[i] - qd[i]) for i in range(3)
    )

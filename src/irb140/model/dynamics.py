"""Rigid-body dynamics M(q) qdd + C(q, qd) qd + G(q) = tau, friction and energy.

The fast path evaluates the closed forms generated from the recursive
Newton–Euler algorithm (:mod:`irb140.model.dynamics_generated`); the tests check
them against :func:`irb140.model.newton_euler.rnea_float` and against physical laws.
Functions take and return plain tuples of floats (see :mod:`irb140.model.kinematics`
for why); :class:`irb140.model.robot.IRB140` offers the numpy interface.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from irb140.binding import core
from irb140.model import dynamics_generated as gen
from irb140.model.kinematics import link_frames, solve3
from irb140.model.parameters import RobotParameters

Vec3 = tuple[float, float, float]


def mass_matrix(params: RobotParameters, q: Sequence[float]):
    """Joint-space inertia matrix M(q).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).

    Returns
    -------
    tuple of 3 rows of 3 float
        M (kg m^2), symmetric positive definite.
    """
    return gen.mass_matrix(q, params.dynamic_vector())


def coriolis_matrix(params: RobotParameters, q: Sequence[float], qd: Sequence[float]):
    """Coriolis and centrifugal matrix C(q, qd) from the Christoffel symbols of M.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).
    qd : sequence of 3 float
        Joint velocities (rad/s).

    Returns
    -------
    tuple of 3 rows of 3 float
        C (kg m^2/s); ``dM/dt - 2 C`` is skew-symmetric.
    """
    return gen.coriolis_matrix(q, qd, params.dynamic_vector())


def gravity(params: RobotParameters, q: Sequence[float]) -> Vec3:
    """Gravity torques G(q).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).

    Returns
    -------
    tuple of 3 float
        G (N m).
    """
    return gen.gravity(q, params.dynamic_vector())


def _matvec(m, v) -> Vec3:
    return (
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    )


def inverse_dynamics(params: RobotParameters, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float]) -> Vec3:
    """Rigid-body torques ``M qdd + C qd + G`` (no friction).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, qd, qdd : sequence of 3 float
        Joint angles (rad), velocities (rad/s), accelerations (rad/s^2).

    Returns
    -------
    tuple of 3 float
        Joint torques (N m).
    """
    p = params.dynamic_vector()
    m = _matvec(gen.mass_matrix(q, p), qdd)
    c = _matvec(gen.coriolis_matrix(q, qd, p), qd)
    g = gen.gravity(q, p)
    return (m[0] + c[0] + g[0], m[1] + c[1] + g[1], m[2] + c[2] + g[2])


def forward_dynamics(params: RobotParameters, q: Sequence[float], qd: Sequence[float], tau: Sequence[float]) -> Vec3:
    """Joint accelerations ``M^-1 (tau - C qd - G)`` (no friction).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, qd : sequence of 3 float
        Joint angles (rad) and velocities (rad/s).
    tau : sequence of 3 float
        Joint torques (N m), friction already subtracted if any.

    Returns
    -------
    tuple of 3 float
        Joint accelerations (rad/s^2).
    """
    p = params.dynamic_vector()
    c = _matvec(gen.coriolis_matrix(q, qd, p), qd)
    g = gen.gravity(q, p)
    rhs = (tau[0] - c[0] - g[0], tau[1] - c[1] - g[1], tau[2] - c[2] - g[2])
    return solve3(gen.mass_matrix(q, p), rhs)


def friction(params: RobotParameters, qd: Sequence[float]) -> Vec3:
    """Joint friction ``F(qd) = F_c sgn(qd) + beta qd`` (5.10), Appendix D values.

    Parameters
    ----------
    params : RobotParameters
        Robot model with ``coulomb`` (N m) and ``viscous`` (N m s/rad).
    qd : sequence of 3 float
        Joint velocities (rad/s); ``sgn(0) = 0``.

    Returns
    -------
    tuple of 3 float
        Friction torques opposing the motion (N m).
    """
    out = []
    for i in range(3):
        v = float(qd[i])
        sign = (v > 0.0) - (v < 0.0)
        out.append(params.coulomb[i] * sign + params.viscous[i] * v)
    return tuple(out)  # type: ignore[return-value]


def kinetic_energy(params: RobotParameters, q: Sequence[float], qd: Sequence[float]) -> float:
    """Kinetic energy ``qd^T M(q) qd / 2``.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, qd : sequence of 3 float
        Joint angles (rad) and velocities (rad/s).

    Returns
    -------
    float
        Kinetic energy (J).
    """
    mq = _matvec(mass_matrix(params, q), qd)
    return 0.5 * (qd[0] * mq[0] + qd[1] * mq[1] + qd[2] * mq[2])


def potential_energy(params: RobotParameters, q: Sequence[float]) -> float:
    """Gravitational potential energy ``sum_i m_i g z_ci`` from the DH frames.

    Computed from the positions of the centres of mass (not from G), so it is
    an independent check of the dynamics.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).

    Returns
    -------
    float
        Potential energy relative to z = 0 (J).
    """
    frames = link_frames(params, q)
    energy = 0.0
    for i in range(3):
        alpha = params.alpha[i]
        r_prev = (params.a[i], params.d[i] * math.sin(alpha), params.d[i] * math.cos(alpha))
        r_ic = [params.com[i][k] - r_prev[k] for k in range(3)]
        frame = frames[i + 1]
        z_c = frame[2, 0] * r_ic[0] + frame[2, 1] * r_ic[1] + frame[2, 2] * r_ic[2] + frame[2, 3]
        energy += params.masses[i] * params.gravity * z_c
    return energy


def path_dynamics(
    params: RobotParameters, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Coefficients of the rigid-body torques along a path, eq. (4.63), at many samples.

    On a joint path ``q = Phi(s)`` the torques are
    ``tau = alpha(s) sdd + beta(s) sd^2 + gamma(s)`` with ``alpha = M Phi'``,
    ``beta = M Phi'' + C(Phi, Phi') Phi'`` and ``gamma = G`` (friction excluded).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, dq, ddq : ndarray, shape (n, 3)
        ``Phi``, ``Phi'``, ``Phi''`` at the samples (rad, rad/unit, rad/unit^2).

    Returns
    -------
    alpha, beta, gamma : ndarray, shape (n, 3)
        Torque per unit of ``sdd`` and of ``sd^2`` (N m s^2 per path unit, or per
        path unit squared) and the gravity torques (N m).
    """
    q, dq, ddq = (np.ascontiguousarray(np.asarray(v, dtype=float).reshape(-1, 3)) for v in (q, dq, ddq))
    out = np.empty((3,) + q.shape)
    core.path_dynamics(params.hoisted_bytes(), q, dq, ddq, out)  # the numeric core's, point by point
    return out[0], out[1], out[2]


def path_dynamics_rates(
    params: RobotParameters, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, dddq: np.ndarray
) -> tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """The torque coefficients of :func:`path_dynamics` and their derivatives in s, exactly.

    The generated closed forms are evaluated on first-order jets (:mod:`irb140.model.jets`)
    along ``Phi(s + t)``: ``q = Phi + Phi' t``, the velocity argument ``Phi' + Phi'' t`` and
    ``Phi'' + Phi''' t``. The torque rate along a motion is then
    ``tau_dot = alpha' sd sdd + alpha sddd + beta' sd^3 + 2 beta sd sdd + gamma' sd``.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, dq, ddq, dddq : ndarray, shape (n, 3)
        ``Phi`` to ``Phi'''`` at the samples (rad, rad/unit, rad/unit^2, rad/unit^3).

    Returns
    -------
    (alpha, alpha'), (beta, beta'), (gamma, gamma') : pairs of ndarray, shape (n, 3)
        The coefficients (N m s^2 per path unit, per path unit squared; N m) and their
        derivatives along s (the same per path unit).
    """
    from irb140.model.jets import Jet, jet_cos, jet_sin

    q, dq, ddq, dddq = (np.asarray(v, dtype=float) for v in (q, dq, ddq, dddq))
    p = params.dynamic_vector()
    qs = tuple(Jet([q[:, k], dq[:, k]]) for k in range(3))
    vs = tuple(Jet([dq[:, k], ddq[:, k]]) for k in range(3))
    ws = tuple(Jet([ddq[:, k], dddq[:, k]]) for k in range(3))
    mass, bias = gen.mass_matrix_and_bias(qs, vs, p, cos=jet_cos, sin=jet_sin)  # bias = C(Phi, Phi') Phi' + G
    grav = gen.gravity(qs, p, cos=jet_cos, sin=jet_sin)
    shape = q.shape[:1]

    def lifted(v):
        return v if isinstance(v, Jet) else Jet([v, 0.0])

    def pair(jets):
        jets = [lifted(j) for j in jets]
        return (
            np.column_stack([np.broadcast_to(j.c[0], shape) for j in jets]),
            np.column_stack([np.broadcast_to(j.c[1], shape) for j in jets]),
        )

    alpha = [lifted(row[0]) * vs[0] + lifted(row[1]) * vs[1] + lifted(row[2]) * vs[2] for row in mass]
    m_ddq = [lifted(row[0]) * ws[0] + lifted(row[1]) * ws[1] + lifted(row[2]) * ws[2] for row in mass]
    beta = [m + lifted(b) - lifted(g) for m, b, g in zip(m_ddq, bias, grav)]
    return pair(alpha), pair(beta), pair(grav)

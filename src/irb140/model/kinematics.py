"""Kinematics of the 3-DOF IRB140: DH frames, FK, IK, Jacobian and its rate.

Joint angles follow Table 3.1: ``theta_i = q_i + theta_offset_i`` with
offsets (0, -pi/2, +pi/2), so that at q = 0 link 2 is vertical and link 3
horizontal. With ``r`` the horizontal distance of the tool point from the
base axis and ``z`` its height,

    r = a1 + a2 sin q2 + a3 cos(q2 + q3),   z = d1 + a2 cos q2 - a3 sin(q2 + q3),

and ``x = r cos q1``, ``y = r sin q1``. The closed forms below are checked in
the tests against the product of the DH matrices (:func:`link_frames`).

FK, IK, the Jacobian, its rate and the joint rates along a tool path are the numeric core's
(``src/irb140/core/robot.c``, through :mod:`irb140.binding`), one point at a time on plain
floats and tuples or many at once on arrays; :class:`irb140.model.robot.IRB140` wraps them with
numpy arrays. The DH frames (:func:`link_frames`) are written here, from the DH table, as the
independent account the tests hold the closed forms to.
"""

from __future__ import annotations

import math
from typing import Literal, Sequence

import numpy as np

from irb140.binding import core
from irb140.errors import ArgumentError, JointLimitError, SingularityError, UnreachableError
from irb140.model.parameters import RobotParameters
from irb140.tolerances import LIMIT_TOLERANCE

Elbow = Literal["up", "down"]


def dh_matrix(a: float, alpha: float, d: float, theta: float) -> np.ndarray:
    """Homogeneous DH transform ``Rot_z(theta) Trans_z(d) Trans_x(a) Rot_x(alpha)``.

    Parameters
    ----------
    a, d : float
        Link length and offset (m).
    alpha, theta : float
        Link twist and joint angle (rad).

    Returns
    -------
    ndarray, shape (4, 4)
        The transform from frame i to frame i-1.
    """
    ct, st = math.cos(theta), math.sin(theta)
    ca, sa = math.cos(alpha), math.sin(alpha)
    return np.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def link_frames(params: RobotParameters, q: Sequence[float]) -> list[np.ndarray]:
    """Poses of frames 0..3 in the base frame, from the DH table.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).

    Returns
    -------
    list of ndarray, shape (4, 4)
        ``[T_0^0, T_0^1, T_0^2, T_0^3]``; the origin of frame 3 is the tool point (m).
    """
    frames = [np.eye(4)]
    for i in range(3):
        a_i = dh_matrix(params.a[i], params.alpha[i], params.d[i], q[i] + params.theta_offset[i])
        frames.append(frames[-1] @ a_i)
    return frames


def _up(elbow: str) -> bool:
    if elbow not in ("up", "down"):
        raise ArgumentError(f"elbow must be 'up' or 'down', got {elbow!r}")
    return elbow == "up"


def fk(params: RobotParameters, q: Sequence[float]) -> tuple[float, float, float]:
    """Tool point of the arm (closed form of ``T_0^3``).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).

    Returns
    -------
    tuple of 3 float
        Tool point (x, y, z) in the base frame (m).
    """
    return core.fk(params.arm, q)


def _many(kind: int, params: RobotParameters, up: bool, inputs, n_out: int):
    """The core's point function ``kind`` (0 fk, 1 ik, 2 joint point, 3 joint rates) on (n, 3)
    arrays: its outputs, and the first failing index with the core's status (or None)."""
    arrays = [np.ascontiguousarray(np.asarray(a, dtype=float).reshape(-1, 3)) for a in inputs]
    outs = [np.empty_like(arrays[0]) for _ in range(n_out)]
    failed = core.many(kind, params.arm, up, *arrays, *outs)
    return outs, (None if failed == -1 else failed)


def fk_batch(params: RobotParameters, q) -> np.ndarray:
    """:func:`fk` of many configurations: ``q`` of shape (n, 3) (rad) -> tool points (n, 3) (m)."""
    return _many(0, params, True, [q], 1)[0][0]


def jacobian(params: RobotParameters, q: Sequence[float]) -> tuple[tuple[float, float, float], ...]:
    """Linear-velocity Jacobian ``J(q) = d fk / d q``.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).

    Returns
    -------
    tuple of 3 rows of 3 float
        ``J`` (m/rad); the tool velocity is ``J @ qd`` (m/s).
    """
    return core.jacobian(params.arm, q)


def jacobian_dot(
    params: RobotParameters, q: Sequence[float], qd: Sequence[float]
) -> tuple[tuple[float, float, float], ...]:
    """Time derivative of the Jacobian along a motion, ``dJ/dt = sum_k dJ/dq_k qd_k``.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles (rad).
    qd : sequence of 3 float
        Joint velocities (rad/s); pass ``Phi'(s)`` to get ``dJ/ds``.

    Returns
    -------
    tuple of 3 rows of 3 float
        ``dJ/dt`` (m/(rad s)).
    """
    return core.jacobian_dot(params.arm, q, qd)


def _singular(q) -> SingularityError:
    return SingularityError(f"matrix is singular: the Jacobian at q = ({', '.join(f'{float(v):.6g}' for v in q)}) rad")


def path_rates(
    params: RobotParameters, q: Sequence[float], dp: Sequence[float], ddp: Sequence[float]
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Joint rates along a tool path: ``J q' = p'`` and ``J q'' = p'' - J'(q') q'``.

    The Jacobian's structure solves both systems in closed form: the component of the tool
    rate across the arm plane moves only ``q1`` (``r q1' = -sin q1 x' + cos q1 y'``) and the
    in-plane components solve the 2 x 2 system of the planar partials.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : sequence of 3 float
        Joint angles at the path point (rad).
    dp, ddp : sequence of 3 float
        The tool path's first and second derivatives there (m/unit, m/unit^2); with time
        derivatives, the joint velocities and accelerations.

    Returns
    -------
    dq : tuple of 3 float
        ``q'`` (rad/unit).
    ddq : tuple of 3 float
        ``q''`` (rad/unit^2).

    Raises
    ------
    SingularityError
        When ``J`` is singular (``|det J| <= 1e-12`` times the cube of its largest entry).
    """
    out = core.path_rates(params.arm, q, dp, ddp)
    if isinstance(out, int):
        raise _singular(q)
    return out


def check_joint_limits(params: RobotParameters, q: Sequence[float], where: str = "") -> None:
    """Raise :class:`JointLimitError` if any joint is outside Table 4.1's limits.

    Parameters
    ----------
    params : RobotParameters
        Robot model with its limits.
    q : sequence of 3 float
        Joint angles (rad).
    where : str, optional
        Context appended to the message (e.g. ``"at s = 0.3"``).
    """
    for i in range(3):
        if not (params.q_min[i] - LIMIT_TOLERANCE <= q[i] <= params.q_max[i] + LIMIT_TOLERANCE):
            raise JointLimitError(i + 1, q[i], params.q_min[i], params.q_max[i], where)


def _unreachable(params: RobotParameters, p: Sequence[float]) -> UnreachableError:
    """Why the core could not reach the tool point ``p`` (m)."""
    x, y, z = (float(v) for v in p)
    if not all(math.isfinite(v) for v in (x, y, z)):
        return UnreachableError((x, y, z), "coordinates must be finite")
    a1, a2, a3 = params.a
    horizontal = math.hypot(x, y)
    if horizontal < 1e-9:
        return UnreachableError((x, y, z), "the point is on the base axis, where q1 is undefined")
    dist = math.hypot(horizontal - a1, z - params.d[0])
    return UnreachableError(
        (x, y, z), f"distance {dist:.6g} m from the shoulder is outside [{abs(a2 - a3):.6g}, {a2 + a3:.6g}] m"
    )


def ik(
    params: RobotParameters,
    p: Sequence[float],
    elbow: Elbow = "up",
    check_limits: bool = True,
) -> tuple[float, float, float]:
    """Analytic inverse kinematics of the tool point.

    The base joint faces the point (``q1 = atan2(y, x)``); the shoulder and
    elbow solve the planar two-link problem in the arm plane, whose reach is
    the radial distance ``sqrt(x^2 + y^2) - a1`` (the thesis's ``x - a1`` in
    (4.20) is erratum 1).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    p : sequence of 3 float
        Tool point (m).
    elbow : {"up", "down"}
        Elbow above (``q3`` in (-pi/2, pi/2)) or below the shoulder-wrist line.
    check_limits : bool
        Raise :class:`JointLimitError` when the solution violates Table 4.1.

    Returns
    -------
    tuple of 3 float
        Joint angles (rad).

    Raises
    ------
    UnreachableError
        The point is out of reach, or on the base axis where q1 is undefined.
    JointLimitError
        The solution violates a joint limit.
    """
    q = core.ik(params.arm, _up(elbow), p)
    if isinstance(q, int):
        raise _unreachable(params, p)
    if check_limits:
        x, y, z = p
        check_joint_limits(params, q, f"at point ({x:.6g}, {y:.6g}, {z:.6g}) m")
    return q


def solve3(m, b) -> tuple[float, float, float]:
    """Solve a 3x3 linear system by Cramer's rule (no numpy overhead).

    Parameters
    ----------
    m : 3 rows of 3 float
        Matrix.
    b : sequence of 3 float
        Right-hand side.

    Returns
    -------
    tuple of 3 float
        ``x`` with ``m @ x = b``.

    Raises
    ------
    SingularityError
        When the determinant is zero relative to the matrix scale.
    """
    (a, b_, c), (d, e, f), (g, h, i) = m
    co0 = e * i - f * h
    co1 = f * g - d * i
    co2 = d * h - e * g
    det = a * co0 + b_ * co1 + c * co2
    scale = max(abs(a), abs(b_), abs(c), abs(d), abs(e), abs(f), abs(g), abs(h), abs(i))
    if scale == 0.0 or abs(det) <= 1e-12 * scale**3:
        raise SingularityError(f"matrix is singular (determinant {det:.3g})")
    r0, r1, r2 = b
    x0 = (r0 * co0 + b_ * (f * r2 - r1 * i) + c * (r1 * h - e * r2)) / det
    x1 = (a * (r1 * i - f * r2) + r0 * co1 + c * (d * r2 - r1 * g)) / det
    x2 = (a * (e * r2 - r1 * h) + b_ * (r1 * g - d * r2) + r0 * co2) / det
    return (x0, x1, x2)


# Batch versions along many configurations (planning evaluates whole grids at once).


def differential_ik_batch(
    params: RobotParameters, q: np.ndarray, dp: np.ndarray, ddp: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Joint rates of many tool-point motions: ``dq = J^-1 dp``, ``ddq = J^-1 (ddp - (dJ/dt) dq)``.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q : ndarray, shape (n, 3)
        Joint angles (rad).
    dp, ddp : ndarray, shape (n, 3)
        Tool velocity and acceleration (m/s, m/s^2), or path derivatives ``p'``, ``p''``.

    Returns
    -------
    dq, ddq : ndarray, shape (n, 3)
        Joint velocities and accelerations (rad/s, rad/s^2), or ``Phi'``, ``Phi''``.

    Raises
    ------
    SingularityError
        When ``J`` is singular at one of the configurations.
    """
    (dq, ddq), failed = _many(3, params, True, [q, dp, ddp], 2)
    if failed is not None:
        raise _singular(np.asarray(q, dtype=float).reshape(-1, 3)[failed[0]])
    return dq, ddq


def _fk_terms(params: RobotParameters, q1, q2, q3, sin, cos):
    """The tool point's x, y, z from joint values of any type ``sin``/``cos`` accept (the jets
    whose Taylor coefficients :func:`third_derivative_batch` needs)."""
    a1, a2, a3 = params.a
    r = a1 + a2 * sin(q2) + a3 * cos(q2 + q3)
    z = params.d[0] + a2 * cos(q2) - a3 * sin(q2 + q3)
    return r * cos(q1), r * sin(q1), z


def third_derivative_batch(
    params: RobotParameters, q: np.ndarray, dq: np.ndarray, ddq: np.ndarray, dddp: np.ndarray
) -> np.ndarray:
    """Third derivative of the joint path, ``Phi''' = J^-1 (p''' - 6 c_3)``, at many samples.

    Along ``Phi(s + t) = Phi + Phi' t + Phi'' t^2 / 2 + Phi''' t^3 / 6 + ...`` the tool point's
    third Taylor coefficient is ``J Phi''' / 6 + c_3``, with ``c_3`` that of
    ``fk(Phi + Phi' t + Phi'' t^2 / 2)`` computed exactly with jets (:mod:`irb140.model.jets`);
    it must equal ``p''' / 6``.

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, dq, ddq : ndarray, shape (n, 3)
        ``Phi``, ``Phi'``, ``Phi''`` (rad, rad/unit, rad/unit^2).
    dddp : ndarray, shape (n, 3)
        ``p'''`` of the tool path (m/unit^3).

    Returns
    -------
    ndarray, shape (n, 3)
        ``Phi'''`` (rad/unit^3).
    """
    from irb140.model.jets import Jet, jet_cos, jet_sin

    q, dq, ddq = (np.asarray(v, dtype=float) for v in (q, dq, ddq))
    joints = [Jet([q[:, k], dq[:, k], 0.5 * ddq[:, k], 0.0]) for k in range(3)]
    c3 = np.column_stack([term.c[3] for term in _fk_terms(params, *joints, sin=jet_sin, cos=jet_cos)])
    rhs = np.asarray(dddp, dtype=float) - 6.0 * c3
    return differential_ik_batch(params, q, rhs, np.zeros_like(rhs))[0]  # J^-1 (p''' - 6 c_3)


def ik_batch(params: RobotParameters, points: np.ndarray, elbow: Elbow = "up") -> np.ndarray:
    """:func:`ik` of many tool points (joint limits not checked).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    points : ndarray, shape (n, 3)
        Tool points (m).
    elbow : {"up", "down"}
        Elbow configuration.

    Returns
    -------
    ndarray, shape (n, 3)
        Joint angles (rad), equal to :func:`ik` point by point.

    Raises
    ------
    UnreachableError
        For the first point out of reach or on the base axis.
    """
    (q,), failed = _many(1, params, _up(elbow), [points], 1)
    if failed is not None:
        raise _unreachable(params, np.asarray(points, dtype=float).reshape(-1, 3)[failed[0]])
    return q

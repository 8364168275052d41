"""Kinematics of the 3-DOF IRB140: DH frames, FK, IK, Jacobian and its rate.

Joint angles follow Table 3.1: ``theta_i = q_i + theta_offset_i`` with
offsets (0, -pi/2, +pi/2), so that at q = 0 link 2 is vertical and link 3
horizontal. With ``r`` the horizontal distance of the tool point from the
base axis and ``z`` its height,

    r = a1 + a2 sin q2 + a3 cos(q2 + q3),   z = d1 + a2 cos q2 - a3 sin(q2 + q3),

and ``x = r cos q1``, ``y = r sin q1``. The closed forms below are checked in
the tests against the product of the DH matrices (:func:`link_frames`).

The functions work on plain floats and tuples, because the co-simulation
units call them every 4 ms and numpy's per-call overhead dominates for 3x3
problems; :class:`irb140.model.robot.IRB140` wraps them with numpy arrays.
"""

from __future__ import annotations

import math
from typing import Literal, Sequence

import numpy as np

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
    a1, a2, a3 = params.a
    q1, q2, q3 = q
    r = a1 + a2 * math.sin(q2) + a3 * math.cos(q2 + q3)
    z = params.d[0] + a2 * math.cos(q2) - a3 * math.sin(q2 + q3)
    return (r * math.cos(q1), r * math.sin(q1), z)


def fk_batch(params: RobotParameters, q) -> np.ndarray:
    """:func:`fk` of many configurations: ``q`` of shape (n, 3) (rad) -> tool points (n, 3) (m)."""
    q = np.asarray(q, dtype=float).reshape(-1, 3)
    a1, a2, a3 = params.a
    r = a1 + a2 * np.sin(q[:, 1]) + a3 * np.cos(q[:, 1] + q[:, 2])
    z = params.d[0] + a2 * np.cos(q[:, 1]) - a3 * np.sin(q[:, 1] + q[:, 2])
    return np.column_stack([r * np.cos(q[:, 0]), r * np.sin(q[:, 0]), z])


def _partials(a, s2, c2, s23, c23):
    """r, z's partial derivatives from the joint angles' sines and cosines (floats or arrays)."""
    a1, a2, a3 = a
    u = a3 * c23
    w = a3 * s23
    r = a1 + a2 * s2 + u
    r2, r3 = a2 * c2 - w, -w
    z2, z3 = -a2 * s2 - u, -u
    return r, r2, r3, z2, z3


def _planar_partials(params: RobotParameters, q2: float, q3: float):
    """r, z and their partial derivatives with respect to q2, q3 (m, m/rad)."""
    return _partials(params.a, math.sin(q2), math.cos(q2), math.sin(q2 + q3), math.cos(q2 + q3))


def _jacobian_rows(s1, c1, partials):
    """Rows of J from sin q1, cos q1 and the planar partials (floats or arrays)."""
    r, r2, r3, z2, z3 = partials
    return (
        (-s1 * r, c1 * r2, c1 * r3),
        (c1 * r, s1 * r2, s1 * r3),
        (0.0, z2, z3),
    )


def _jacobian_dot_rows(s1, c1, partials, v1, v2, v3):
    """Rows of dJ/dt (floats or arrays); see :func:`jacobian_dot`."""
    r, r2, r3, z2, z3 = partials
    # Derivatives of the planar partials (see the module docstring):
    # d(r2) = z2 v2 + z3 v3, d(r3) = z3 (v2 + v3), d(z2) = -(r2 v2 + r3 v3), d(z3) = -r3 (v2 + v3).
    rd = r2 * v2 + r3 * v3
    r2d = z2 * v2 + z3 * v3
    r3d = z3 * (v2 + v3)
    z2d = -(r2 * v2 + r3 * v3)
    z3d = -r3 * (v2 + v3)
    return (
        (-c1 * v1 * r - s1 * rd, -s1 * v1 * r2 + c1 * r2d, -s1 * v1 * r3 + c1 * r3d),
        (-s1 * v1 * r + c1 * rd, c1 * v1 * r2 + s1 * r2d, c1 * v1 * r3 + s1 * r3d),
        (0.0, z2d, z3d),
    )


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
    q1, q2, q3 = q
    return _jacobian_rows(math.sin(q1), math.cos(q1), _planar_partials(params, q2, q3))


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
    q1, q2, q3 = q
    v1, v2, v3 = qd
    return _jacobian_dot_rows(math.sin(q1), math.cos(q1), _planar_partials(params, q2, q3), v1, v2, v3)


def path_rates(
    params: RobotParameters, q: Sequence[float], dp: Sequence[float], ddp: Sequence[float]
) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
    """Joint rates along a tool path: ``J q' = p'`` and ``J q'' = p'' - J'(q') q'``.

    The Jacobian's structure solves both systems in closed form: the component of the tool
    rate across the arm plane moves only ``q1`` (``r q1' = -sin q1 x' + cos q1 y'``) and the
    in-plane components solve the 2 x 2 system of the planar partials. One set of sines and
    cosines serves both solves.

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
        When ``J`` is singular (the test of :func:`solve3`).
    """
    q1, q2, q3 = q
    s1, c1 = math.sin(q1), math.cos(q1)
    partials = r, r2, r3, z2, z3 = _planar_partials(params, q2, q3)
    det2 = r2 * z3 - r3 * z2
    det = -r * det2
    scale = max(abs(s1 * r), abs(c1 * r), abs(c1 * r2), abs(c1 * r3), abs(s1 * r2), abs(s1 * r3), abs(z2), abs(z3))
    if scale == 0.0 or abs(det) <= 1e-12 * scale**3:
        raise SingularityError(f"matrix is singular (determinant {det:.3g})")

    def solve(b0: float, b1: float, b2: float) -> tuple[float, float, float]:
        radial = c1 * b0 + s1 * b1
        return ((c1 * b1 - s1 * b0) / r, (radial * z3 - r3 * b2) / det2, (r2 * b2 - z2 * radial) / det2)

    dq = v1, v2, v3 = solve(dp[0], dp[1], dp[2])
    (j00, j01, j02), (j10, j11, j12), (_, j21, j22) = _jacobian_dot_rows(s1, c1, partials, v1, v2, v3)
    ddq = solve(ddp[0] - (j00 * v1 + j01 * v2 + j02 * v3), ddp[1] - (j10 * v1 + j11 * v2 + j12 * v3),
                ddp[2] - (j21 * v2 + j22 * v3))
    return dq, ddq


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
    if elbow not in ("up", "down"):
        raise ArgumentError(f"elbow must be 'up' or 'down', got {elbow!r}")
    x, y, z = (float(v) for v in p)
    if not all(math.isfinite(v) for v in (x, y, z)):
        raise UnreachableError((x, y, z), "coordinates must be finite")
    a1, a2, a3 = params.a
    horizontal = math.hypot(x, y)
    if horizontal < 1e-9:
        raise UnreachableError((x, y, z), "the point is on the base axis, where q1 is undefined")
    q1 = math.atan2(y, x)
    rho = horizontal - a1
    h = z - params.d[0]
    cos_psi = (rho * rho + h * h - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
    if abs(cos_psi) > 1.0 + 1e-12:
        dist = math.hypot(rho, h)
        raise UnreachableError(
            (x, y, z),
            f"distance {dist:.6g} m from the shoulder is outside [{abs(a2 - a3):.6g}, {a2 + a3:.6g}] m",
        )
    psi = math.acos(max(-1.0, min(1.0, cos_psi)))
    if elbow == "up":
        psi = -psi
    phi2 = math.atan2(h, rho) - math.atan2(a3 * math.sin(psi), a2 + a3 * math.cos(psi))
    q2 = math.remainder(math.pi / 2 - phi2, 2.0 * math.pi)
    q3 = -psi - math.pi / 2
    q = (q1, q2, q3)
    if check_limits:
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


def _planar_partials_batch(params: RobotParameters, q: np.ndarray):
    s1, c1 = np.sin(q[:, 0]), np.cos(q[:, 0])
    q23 = q[:, 1] + q[:, 2]
    return s1, c1, _partials(params.a, np.sin(q[:, 1]), np.cos(q[:, 1]), np.sin(q23), np.cos(q23))


def differential_ik_batch(
    params: RobotParameters, q: np.ndarray, dp: np.ndarray, ddp: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Joint rates of many tool-point motions: ``dq = J^-1 dp``, ``ddq = J^-1 (ddp - (dJ/dt) dq)``.

    ``J = Rot_z(q1) A`` with ``A = [[0, r2, r3], [r, 0, 0], [0, z2, z3]]``: the base
    rotation is undone and the remaining system splits into ``r dq1`` and a 2x2
    problem in the arm plane (exact, as :func:`solve3` on :func:`jacobian`).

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
    q = np.asarray(q, dtype=float)
    solve, partials = _jacobian_solver(params, q)
    dq = solve(np.asarray(dp, dtype=float))
    s1, c1 = np.sin(q[:, 0]), np.cos(q[:, 0])
    rows = _jacobian_dot_rows(s1, c1, partials, dq[:, 0], dq[:, 1], dq[:, 2])
    jdq = np.column_stack([row[0] * dq[:, 0] + row[1] * dq[:, 1] + row[2] * dq[:, 2] for row in rows])
    return dq, solve(np.asarray(ddp, dtype=float) - jdq)


def _jacobian_solver(params: RobotParameters, q: np.ndarray):
    """``b -> J(q)^-1 b`` for many configurations at once, and the planar partials.

    Raises
    ------
    SingularityError
        When ``J`` is singular at one of the configurations.
    """
    s1, c1, partials = _planar_partials_batch(params, q)
    r, r2, r3, z2, z3 = partials
    det2 = r2 * z3 - r3 * z2
    det = r * det2
    scale = np.max(np.abs([r, r2, r3, z2, z3]), axis=0)
    singular = (scale == 0.0) | (np.abs(det) <= 1e-12 * scale**3)
    if singular.any():
        k = int(np.argmax(singular))
        raise SingularityError(f"matrix is singular (determinant {det[k]:.3g})")

    def solve(b):
        bx, by = c1 * b[:, 0] + s1 * b[:, 1], c1 * b[:, 1] - s1 * b[:, 0]  # Rot_z(q1)^T b
        bz = b[:, 2]
        return np.column_stack([by / r, (z3 * bx - r3 * bz) / det2, (r2 * bz - z2 * bx) / det2])

    return solve, partials


def _fk_terms(params: RobotParameters, q1, q2, q3, sin, cos):
    """The tool point's x, y, z from joint values of any type ``sin``/``cos`` accept (jets too)."""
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
    solve, _ = _jacobian_solver(params, q)
    return solve(np.asarray(dddp, dtype=float) - 6.0 * c3)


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
    if elbow not in ("up", "down"):
        raise ArgumentError(f"elbow must be 'up' or 'down', got {elbow!r}")
    p = np.asarray(points, dtype=float)
    a1, a2, a3 = params.a
    horizontal = np.hypot(p[:, 0], p[:, 1])
    rho = horizontal - a1
    h = p[:, 2] - params.d[0]
    cos_psi = (rho * rho + h * h - a2 * a2 - a3 * a3) / (2.0 * a2 * a3)
    bad = ~np.isfinite(cos_psi) | (horizontal < 1e-9) | (np.abs(cos_psi) > 1.0 + 1e-12)
    if bad.any():
        ik(params, p[int(np.argmax(bad))], elbow, check_limits=False)  # raises with the scalar's message
    psi = np.arccos(np.clip(cos_psi, -1.0, 1.0))
    if elbow == "up":
        psi = -psi
    phi2 = np.arctan2(h, rho) - np.arctan2(a3 * np.sin(psi), a2 + a3 * np.cos(psi))
    q2 = np.remainder(np.pi / 2 - phi2 + np.pi, 2.0 * np.pi) - np.pi
    return np.column_stack([np.arctan2(p[:, 1], p[:, 0]), q2, -psi - np.pi / 2])


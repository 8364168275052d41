"""Recursive Newton–Euler inverse dynamics (thesis Section 2.2.3, Spong's form).

This is the reference algorithm of the project. It is written once, on plain
Python scalars, with the trigonometric functions passed in, so that the same
code runs on floats (the numerical reference used by the tests) and on sympy
symbols (:mod:`irb140.model.dynamics_codegen` runs it symbolically to generate the
fast closed forms in :mod:`irb140.model.dynamics_generated`).

Conventions (Spong, Hutchinson & Vidyasagar; thesis Section 3.2.4): all link
quantities are expressed in the link's own frame i; ``r_{i-1,i}`` is the
vector from the origin of frame i-1 to the origin of frame i and
``r_{i-1,ci}`` from the origin of frame i-1 to the centre of mass of link i;
``r_{i,ci} = r_{i-1,ci} - r_{i-1,i}``. The inertia ``I_i`` is about the centre
of mass. Forward recursion for i = 1..3::

    w_i  = R_i^T w_{i-1} + b_i qd_i
    dw_i = R_i^T dw_{i-1} + b_i qdd_i + w_i x b_i qd_i
    ae_i = R_i^T ae_{i-1} + dw_i x r_{i-1,i}  + w_i x (w_i x r_{i-1,i})
    ac_i = R_i^T ae_{i-1} + dw_i x r_{i-1,ci} + w_i x (w_i x r_{i-1,ci})
    g_i  = R_i^T g_{i-1}

with ``R_i`` the rotation of frame i relative to i-1 and ``b_i = R_i^T z``
the joint axis in frame i. Backward recursion for i = 3..1 (the thesis's link
2 and link 1 lines repeat other links: erratum 4)::

    f_i   = R_{i+1} f_{i+1} + m_i ac_i - m_i g_i
    t_i   = R_{i+1} t_{i+1} - f_i x r_{i-1,ci} + (R_{i+1} f_{i+1}) x r_{i,ci}
            + I_i dw_i + w_i x (I_i w_i)
    tau_i = b_i . t_i
"""

from __future__ import annotations

import math
from typing import Callable, Sequence

Vec = list


def _cross(u, v) -> Vec:
    return [u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]]


def _add(*vs) -> Vec:
    return [sum(c) for c in zip(*vs)]


def _scale(k, v) -> Vec:
    return [k * c for c in v]


def _matvec(m, v) -> Vec:
    return [m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2] for r in range(3)]


def _tmatvec(m, v) -> Vec:
    """``m.T @ v``."""
    return [m[0][c] * v[0] + m[1][c] * v[1] + m[2][c] * v[2] for c in range(3)]


def _dot(u, v):
    return u[0] * v[0] + u[1] * v[1] + u[2] * v[2]


def rnea(
    geometry: Sequence,
    inertial: Sequence,
    q: Sequence,
    qd: Sequence,
    qdd: Sequence,
    gravity,
    sin: Callable = math.sin,
    cos: Callable = math.cos,
    alpha_cos_sin: Sequence = ((0, -1), (1, 0), (1, 0)),
    theta_offset: Sequence = (0.0, -math.pi / 2, math.pi / 2),
) -> list:
    """Joint torques ``M(q) qdd + C(q, qd) qd + G(q)`` by recursive Newton–Euler.

    Parameters
    ----------
    geometry : sequence
        ``(a1, a2, a3, d1)`` (m); d2 = d3 = 0.
    inertial : sequence of 3 tuples
        Per link ``(m, (cx, cy, cz), ((Ixx, Ixy, Ixz), (Ixy, Iyy, Iyz), (Ixz, Iyz, Izz)))``:
        mass (kg), ``r_{i-1,ci}`` in frame i (m), inertia about the centre of
        mass in frame-i axes (kg m^2).
    q, qd, qdd : sequence of 3
        Joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
    gravity : scalar
        Gravity along -z of frame 0 (m/s^2); 0 removes G.
    sin, cos : callable
        Trigonometric functions of the scalar type (``math`` or ``sympy``).
    alpha_cos_sin : sequence of 3 pairs
        ``(cos alpha_i, sin alpha_i)`` of Table 3.1, exact.
    theta_offset : sequence of 3
        Joint-angle offsets of Table 3.1 (rad).

    Returns
    -------
    list of 3
        Joint torques (N m), rigid body, no friction.
    """
    a = (geometry[0], geometry[1], geometry[2])
    d = (geometry[3], 0, 0)
    rotations, r_prev_to_frame = [], []
    for i in range(3):
        th = q[i] + theta_offset[i]
        ct, st = cos(th), sin(th)
        ca, sa = alpha_cos_sin[i]
        rotations.append([[ct, -st * ca, st * sa], [st, ct * ca, -ct * sa], [0, sa, ca]])
        r_prev_to_frame.append([a[i], d[i] * sa, d[i] * ca])
    z = [0, 0, 1]

    w = [0, 0, 0]
    dw = [0, 0, 0]
    ae = [0, 0, 0]
    g = [0, 0, -gravity]
    links = []
    for i in range(3):
        rot = rotations[i]
        b = _tmatvec(rot, z)
        r_e = r_prev_to_frame[i]
        r_c = list(inertial[i][1])
        w = _add(_tmatvec(rot, w), _scale(qd[i], b))
        dw = _add(_tmatvec(rot, dw), _scale(qdd[i], b), _cross(w, _scale(qd[i], b)))
        ae_prev = _tmatvec(rot, ae)
        ac = _add(ae_prev, _cross(dw, r_c), _cross(w, _cross(w, r_c)))
        ae = _add(ae_prev, _cross(dw, r_e), _cross(w, _cross(w, r_e)))
        g = _tmatvec(rot, g)
        links.append((b, w, dw, ac, g, r_e, r_c))

    f_next = [0, 0, 0]
    t_next = [0, 0, 0]
    tau = [0, 0, 0]
    for i in (2, 1, 0):
        b, w, dw, ac, g, r_e, r_c = links[i]
        mass, _, inertia = inertial[i]
        rot_next = rotations[i + 1] if i < 2 else None
        rf_next = _matvec(rot_next, f_next) if rot_next else [0, 0, 0]
        rt_next = _matvec(rot_next, t_next) if rot_next else [0, 0, 0]
        f = _add(rf_next, _scale(mass, ac), _scale(-mass, g))
        r_ic = [r_c[k] - r_e[k] for k in range(3)]
        t = _add(
            rt_next,
            _scale(-1, _cross(f, r_c)),
            _cross(rf_next, r_ic),
            _matvec(inertia, dw),
            _cross(w, _matvec(inertia, w)),
        )
        tau[i] = _dot(b, t)
        f_next, t_next = f, t
    return tau


def inertial_from_parameters(params) -> list:
    """Per-link ``(m, com, inertia)`` tuples of a :class:`RobotParameters`.

    Parameters
    ----------
    params : RobotParameters
        Robot model.

    Returns
    -------
    list of 3 tuples
        The ``inertial`` argument of :func:`rnea`.
    """
    return [(params.masses[i], params.com[i], params.inertia[i]) for i in range(3)]


def rnea_float(params, q, qd, qdd, gravity: float | None = None) -> list[float]:
    """:func:`rnea` on floats for a :class:`RobotParameters` (reference, slow).

    Parameters
    ----------
    params : RobotParameters
        Robot model.
    q, qd, qdd : sequence of 3 float
        Joint angles (rad), velocities (rad/s), accelerations (rad/s^2).
    gravity : float, optional
        Overrides ``params.gravity`` (m/s^2).

    Returns
    -------
    list of 3 float
        Joint torques (N m).
    """
    g = params.gravity if gravity is None else gravity
    return rnea(
        (params.a[0], params.a[1], params.a[2], params.d[0]),
        inertial_from_parameters(params),
        q,
        qd,
        qdd,
        g,
    )

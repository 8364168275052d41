"""Control laws: orbital stabilisation (5.9) and PD with gravity compensation (Section 2.4).

Both use model estimates (a :class:`RobotParameters`, possibly scaled to
study model mismatch) and optional friction compensation ``F_hat(qd*)``,
evaluated at the *reference* velocity: the measured velocity passes through
zero at every reversal and would switch the Coulomb term back and forth.

The orbital law keeps (5.9)'s structure, model feed-forward plus feedback on
``y = q - q*`` and ``y' = qd - qd*``, with the feedback shaped by the model's
inertia::

    tau = M^(q) (qdd* + v) + C^(q, qd) qd* + G^(q) + F^(qd*),
    v   = -Lp y - Ld y' - Li xi           (xi: the integral of y, rad s)

``Lp, Ld, Li`` are per-joint accelerations per unit error (1/s^2, 1/s,
1/s^3), designed once on a unit double integrator (:mod:`irb140.gains`).
With ``M^ = M`` the error dynamics are three decoupled copies of that
design wherever the arm is on the path, which a diagonal ``Kp, Kd`` on the
coupled arm is not (its sampled loop has a spectral radius up to 1.19 on
``hc``: :mod:`irb140.stability`). The integral removes what the feed-forward
misses at rest (an unknown payload's weight); its contribution is bounded by
``integral_max`` (rad/s^2).

Along the path, the feedback acceleration is limited to
``tangential_max`` (m/s^2 of tool acceleration): the component of ``J v``
along the path's tangent is what makes the arm catch up with a reference
that runs ahead (a start from rest at the boundary velocity), and a model
error turns part of every such acceleration into a deviation from the path.

Timing. Under a Gauss–Seidel master the torque computed from the sample at
``t_k`` acts over ``[t_k, t_k+1]``. Under a Jacobi master the controller
reads the reference one step late and its torque acts one step later
(``timing = "jacobi"``): the law then extrapolates the reference by one
step, predicts the state at the start of the interval its torque acts on,
and feeds back its own previous command (``Lu``, from a design on the
delay-augmented system).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

from . import dynamics_generated as gen
from .dynamics import friction
from .errors import IRB140Error
from .kinematics import jacobian
from .parameters import RobotParameters

Vec3 = tuple[float, float, float]

#: Master timings a feedback design can be made for.
TIMINGS = ("gauss-seidel", "jacobi")


@dataclass(frozen=True)
class Gains:
    """Diagonal feedback gains (the PD controller).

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
            if len(values) != 3 or any(not (v >= 0.0 and math.isfinite(v)) for v in values):
                raise IRB140Error(f"gains {name} must be three finite, non-negative numbers, got {values!r}")


@dataclass(frozen=True)
class FeedbackGains:
    """Feedback of the orbital law, in accelerations (shaped by ``M^(q)`` into torques).

    Attributes
    ----------
    wp : tuple of 3 float
        Position gains Lp (1/s^2).
    wd : tuple of 3 float
        Velocity gains Ld (1/s).
    wi : tuple of 3 float
        Integral gains Li (1/s^3).
    wu : tuple of 3 float
        Gains on the previous feedback command (dimensionless), Jacobi timing only.
    timing : {"gauss-seidel", "jacobi"}
        The master timing the gains were designed for.
    integral_max : float
        Bound on each joint's integral contribution ``|Li xi|`` (rad/s^2).
    tangential_max : float
        Bound on the feedback's tool acceleration along the path (m/s^2); 0: none.
    """

    wp: Vec3
    wd: Vec3
    wi: Vec3 = (0.0, 0.0, 0.0)
    wu: Vec3 = (0.0, 0.0, 0.0)
    timing: str = "gauss-seidel"
    integral_max: float = 200.0
    tangential_max: float = 100.0

    def __post_init__(self) -> None:
        for name in ("wp", "wd", "wi", "wu"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise IRB140Error(f"feedback gains {name} must be three finite numbers, got {getattr(self, name)!r}")
            if name != "wu" and min(values) < 0.0:
                raise IRB140Error(f"feedback gains {name} must be non-negative, got {values!r}")
            object.__setattr__(self, name, values)
        if self.timing not in TIMINGS:
            raise IRB140Error(f"timing {self.timing!r}: must be one of {', '.join(TIMINGS)}")
        for name in ("integral_max", "tangential_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise IRB140Error(f"{name} = {v!r}: must be a finite, non-negative number")


@dataclass(frozen=True)
class ControllerState:
    """Memory of the orbital law between samples.

    Attributes
    ----------
    xi : tuple of 3 float
        Integral of the position error (rad s).
    v : tuple of 3 float
        The last feedback acceleration commanded (rad/s^2).
    """

    xi: Vec3 = (0.0, 0.0, 0.0)
    v: Vec3 = (0.0, 0.0, 0.0)


def _limit_tangential(model: RobotParameters, q: Sequence[float], direction: Sequence[float], v: list[float],
                      limit: float) -> list[float]:
    """Remove from ``v`` the part of its tool acceleration along the path beyond ``limit`` (m/s^2)."""
    j = jacobian(model, q)
    t = [j[r][0] * direction[0] + j[r][1] * direction[1] + j[r][2] * direction[2] for r in range(3)]
    norm = math.sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2])
    if norm == 0.0:
        return v
    a = sum((j[r][0] * v[0] + j[r][1] * v[1] + j[r][2] * v[2]) * t[r] for r in range(3)) / norm
    if abs(a) <= limit:
        return v
    excess = (a - math.copysign(limit, a)) / norm  # J direction / norm is the unit tangent
    return [v[i] - excess * direction[i] for i in range(3)]


def orbital_torque(
    model: RobotParameters,
    gains: FeedbackGains,
    state: ControllerState,
    q: Sequence[float],
    qd: Sequence[float],
    q_ref: Sequence[float],
    qd_ref: Sequence[float],
    qdd_ref: Sequence[float],
    dt: float,
    friction_compensation: bool = True,
) -> tuple[Vec3, ControllerState]:
    """Orbitally stabilising law (5.9) with inertia-shaped feedback.

    ``tau = M^(q) (qdd* + v) + C^(q, qd) qd* + G^(q) + F^(qd*)`` with
    ``v = -Lp y - Ld y' - Li xi``, ``y = q - Phi(s)``, ``y' = qd - Phi'(s) sd``:
    the reference comes from the motion generator at the measured configuration.

    Parameters
    ----------
    model : RobotParameters
        Model estimates M^, C^, G^, F^.
    gains : FeedbackGains
        Lp (1/s^2), Ld (1/s), Li (1/s^3), and for Jacobi timing Lu.
    state : ControllerState
        Integral and last command.
    q, qd : sequence of 3 float
        Measured state (rad, rad/s).
    q_ref, qd_ref, qdd_ref : sequence of 3 float
        Reference (rad, rad/s, rad/s^2).
    dt : float
        Sample time (s).
    friction_compensation : bool
        Add ``F^(qd*)``.

    Returns
    -------
    tau : tuple of 3 float
        Joint torques (N m).
    state : ControllerState
        Memory for the next sample.
    """
    jacobi = gains.timing == "jacobi"
    if jacobi:
        # The reference is one step old: bring it to the measurement's time.
        h2 = 0.5 * dt * dt
        q_ref = [q_ref[i] + dt * qd_ref[i] + h2 * qdd_ref[i] for i in range(3)]
        qd_ref = [qd_ref[i] + dt * qdd_ref[i] for i in range(3)]
    y = [q[i] - q_ref[i] for i in range(3)]
    yd = [qd[i] - qd_ref[i] for i in range(3)]
    xi = state.xi
    wp, wd, wi, wu = gains.wp, gains.wd, gains.wi, gains.wu
    v = [-wp[i] * y[i] - wd[i] * yd[i] - wi[i] * xi[i] - wu[i] * state.v[i] for i in range(3)]
    if gains.tangential_max > 0.0:
        v = _limit_tangential(model, q, qd_ref, v, gains.tangential_max)
    if jacobi:
        # The torque acts over the next interval: evaluate the model there.
        qp = [q[i] + dt * qd[i] for i in range(3)]
        qdp = [qd[i] + dt * (qdd_ref[i] + state.v[i]) for i in range(3)]
        qd_ff = [qd_ref[i] + dt * qdd_ref[i] for i in range(3)]
    else:
        qp, qdp, qd_ff = q, qd, qd_ref
    p = model.dynamic_vector()
    m = gen.mass_matrix(qp, p)
    c = gen.coriolis_matrix(qp, qdp, p)
    g = gen.gravity(qp, p)
    f = friction(model, qd_ff) if friction_compensation else (0.0, 0.0, 0.0)
    a = [qdd_ref[i] + v[i] for i in range(3)]
    tau = tuple(
        m[i][0] * a[0] + m[i][1] * a[1] + m[i][2] * a[2]
        + c[i][0] * qd_ff[0] + c[i][1] * qd_ff[1] + c[i][2] * qd_ff[2]
        + g[i] + f[i]
        for i in range(3)
    )
    new_xi = []
    for i in range(3):
        x = xi[i] + dt * y[i]
        if wi[i] > 0.0:
            bound = gains.integral_max / wi[i]
            x = min(max(x, -bound), bound)
        new_xi.append(x)
    return tau, ControllerState(tuple(new_xi), tuple(v))  # type: ignore[return-value, arg-type]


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

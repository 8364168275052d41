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
1/s^3), designed once on a unit double integrator (:mod:`irb140.control.gains`).
With ``M^ = M`` the error dynamics are three decoupled copies of that
design wherever the arm is on the path, which a diagonal ``Kp, Kd`` on the
coupled arm is not (its sampled loop has a spectral radius up to 1.19 on
``hc``: :mod:`irb140.control.stability`). The integral removes what the feed-forward
misses at rest (an unknown payload's weight); its contribution is bounded by
``integral_max`` (rad/s^2).

Along the path, the feedback acceleration is limited to
``tangential_max`` (m/s^2 of tool acceleration): the component of ``J v``
along the path's tangent is what makes the arm catch up with a reference
that runs ahead (a start from rest at the boundary velocity), and a model
error turns part of every such acceleration into a deviation from the path.

Position filter. Joint encoders are noisy in position but the measured
velocity is good; the law can estimate each joint angle by the steady-state
Kalman filter of a random walk driven by the measured velocity,
``q^_k = p + L (q_k - p)`` with ``p = q^_{k-1} + dt (qd_{k-1} + qd_k) / 2``
(trapezoidal: exact while the acceleration is constant over a step, as it is
under a held torque). ``L = 1`` uses the measurement as it is; the gain for
given noise levels comes from :func:`irb140.control.gains.position_filter_gain`.

Timing. Under a Gauss–Seidel master the torque computed from the sample at
``t_k`` acts over ``[t_k, t_k+1]``. Under a Jacobi master it acts one step
later, over ``[t_k+1, t_k+2]`` (``timing = "jacobi"``): the law then
evaluates the model where that interval starts (the state predicted one step
ahead, the reference extrapolated one step) and feeds back its own previous
command (``Lu``, from a design on the delay-augmented system). The reference
itself is that of ``t_k`` in both timings: the trajectory unit's outputs, read
after its step, are those of the next communication point.
"""

from __future__ import annotations

import array
import math
from dataclasses import dataclass
from typing import Sequence

from irb140.model import dynamics_generated as gen
from irb140.model import kernel as _kernel
from irb140.model.dynamics import friction
from irb140.errors import IRB140Error
from irb140.model.kinematics import jacobian
from irb140.model.parameters import RobotParameters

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
    position_filter : float
        Gain L in (0, 1] of the position filter; 1: the measured angles as they are.
    """

    wp: Vec3
    wd: Vec3
    wi: Vec3 = (0.0, 0.0, 0.0)
    wu: Vec3 = (0.0, 0.0, 0.0)
    timing: str = "gauss-seidel"
    integral_max: float = 200.0
    tangential_max: float = 100.0
    position_filter: float = 1.0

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
        if not (isinstance(self.position_filter, (int, float)) and 0.0 < self.position_filter <= 1.0):
            raise IRB140Error(f"position_filter = {self.position_filter!r}: must lie in (0, 1]")


@dataclass(frozen=True)
class ControllerState:
    """Memory of the orbital law between samples.

    Attributes
    ----------
    xi : tuple of 3 float
        Integral of the position error (rad s).
    v : tuple of 3 float
        The last feedback acceleration commanded (rad/s^2).
    q_hat : tuple of 3 float or None
        The position filter's last estimate (rad); None before the first sample.
    qd_last : tuple of 3 float
        The last measured velocity (rad/s).
    qdd_ref_last : tuple of 3 float or None
        The last reference acceleration (rad/s^2), for the Jacobi timing's
        extrapolation of the feed-forward; None before the first sample.
    """

    xi: Vec3 = (0.0, 0.0, 0.0)
    v: Vec3 = (0.0, 0.0, 0.0)
    q_hat: Vec3 | None = None
    qd_last: Vec3 = (0.0, 0.0, 0.0)
    qdd_ref_last: Vec3 | None = None


def _limit_tangential(model: RobotParameters, q: Sequence[float], direction: Sequence[float],
                      v0: float, v1: float, v2: float, limit: float) -> tuple[float, float, float]:
    """Remove from ``v`` the part of its tool acceleration along the path beyond ``limit`` (m/s^2)."""
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = jacobian(model, q)
    d0, d1, d2 = direction
    t0 = j00 * d0 + j01 * d1 + j02 * d2
    t1 = j10 * d0 + j11 * d1 + j12 * d2
    t2 = j20 * d0 + j21 * d1 + j22 * d2
    norm = math.sqrt(t0 * t0 + t1 * t1 + t2 * t2)
    if norm == 0.0:
        return v0, v1, v2
    a = ((j00 * v0 + j01 * v1 + j02 * v2) * t0 + (j10 * v0 + j11 * v1 + j12 * v2) * t1
         + (j20 * v0 + j21 * v1 + j22 * v2) * t2) / norm
    if abs(a) <= limit:
        return v0, v1, v2
    excess = (a - math.copysign(limit, a)) / norm  # J direction / norm is the unit tangent
    return v0 - excess * d0, v1 - excess * d1, v2 - excess * d2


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
    kernel = _kernel.KERNEL
    if kernel is not None:
        # The same law compiled (the same formulas in the same order).
        tau, xi, v, q_used = kernel.orbital_law(
            model.hoisted_bytes(), _law_constants(model, gains), state.xi, state.v, state.q_hat, state.qd_last,
            state.qdd_ref_last, q, qd, q_ref, qd_ref, qdd_ref, dt, friction_compensation)
        return tau, ControllerState(xi, v, q_used, (float(qd[0]), float(qd[1]), float(qd[2])),
                                    (float(qdd_ref[0]), float(qdd_ref[1]), float(qdd_ref[2])))
    # Without the kernel, the same law in Python:
    q0, q1, q2 = q
    qd0, qd1, qd2 = qd
    gain = gains.position_filter
    if gain < 1.0 and state.q_hat is not None:
        (h0, h1, h2), (l0, l1, l2) = state.q_hat, state.qd_last
        half = 0.5 * dt
        p0, p1, p2 = h0 + half * (l0 + qd0), h1 + half * (l1 + qd1), h2 + half * (l2 + qd2)
        q0, q1, q2 = p0 + gain * (q0 - p0), p1 + gain * (q1 - p1), p2 + gain * (q2 - p2)
    r0, r1, r2 = q_ref
    rd0, rd1, rd2 = qd_ref
    a0, a1, a2 = qdd_ref
    jacobi = gains.timing == "jacobi"
    y0, y1, y2 = q0 - r0, q1 - r1, q2 - r2
    x0, x1, x2 = state.xi
    u0, u1, u2 = state.v
    wp, wd, wi, wu = gains.wp, gains.wd, gains.wi, gains.wu
    v0 = -wp[0] * y0 - wd[0] * (qd0 - rd0) - wi[0] * x0 - wu[0] * u0
    v1 = -wp[1] * y1 - wd[1] * (qd1 - rd1) - wi[1] * x1 - wu[1] * u1
    v2 = -wp[2] * y2 - wd[2] * (qd2 - rd2) - wi[2] * x2 - wu[2] * u2
    q_now = (q0, q1, q2)
    if gains.tangential_max > 0.0:
        v0, v1, v2 = _limit_tangential(model, q_now, (rd0, rd1, rd2), v0, v1, v2, gains.tangential_max)
    if jacobi:
        # The torque acts over the next interval: evaluate the model there, and the reference
        # acceleration extrapolated to it from the last two samples.
        qp = (q0 + dt * qd0, q1 + dt * qd1, q2 + dt * qd2)
        qdp = (qd0 + dt * (a0 + u0), qd1 + dt * (a1 + u1), qd2 + dt * (a2 + u2))
        f0, f1, f2 = rd0 + dt * a0, rd1 + dt * a1, rd2 + dt * a2
        if state.qdd_ref_last is not None:
            l0, l1, l2 = state.qdd_ref_last
            a0, a1, a2 = a0 + (a0 - l0), a1 + (a1 - l1), a2 + (a2 - l2)
    else:
        qp, qdp = q_now, (qd0, qd1, qd2)
        f0, f1, f2 = rd0, rd1, rd2
    t0, t1, t2 = _kernel.torque(model, qp, qdp, (f0, f1, f2), (a0 + v0, a1 + v1, a2 + v2))
    if friction_compensation:
        fr = friction(model, (f0, f1, f2))
        t0, t1, t2 = t0 + fr[0], t1 + fr[1], t2 + fr[2]
    tau = (t0, t1, t2)
    limit = gains.integral_max
    xi = []
    for x, y, k in ((x0, y0, wi[0]), (x1, y1, wi[1]), (x2, y2, wi[2])):
        x = x + dt * y
        if k > 0.0:
            bound = limit / k
            x = -bound if x < -bound else (bound if x > bound else x)
        xi.append(x)
    new = ControllerState((xi[0], xi[1], xi[2]), (v0, v1, v2), (float(q0), float(q1), float(q2)),
                          (float(qd0), float(qd1), float(qd2)), (float(qdd_ref[0]), float(qdd_ref[1]), float(qdd_ref[2])))
    return tau, new


def _law_constants(model: RobotParameters, gains: FeedbackGains) -> bytes:
    """The constants of the compiled ``orbital_law`` for a model and gains (packed doubles, made
    once per pair and kept on the gains)."""
    cached = gains.__dict__.get("_law_constants")
    if cached is not None and cached[0] is model:
        return cached[1]
    values = [*model.a, model.d[0], *model.coulomb, *model.viscous, *gains.wp, *gains.wd, *gains.wi, *gains.wu,
              1.0 if gains.timing == "jacobi" else 0.0, gains.integral_max, gains.tangential_max,
              gains.position_filter]
    packed = array.array("d", [float(x) for x in values]).tobytes()
    object.__setattr__(gains, "_law_constants", (model, packed))
    return packed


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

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

The loop's delay. A torque computed from a measurement acts ``D`` samples
later: one under a Jacobi master (``timing = "jacobi"``: the master hands the
torque to the plant one step after it was computed), plus ``delay_steps``, the
samples by which the measurement itself is late (a sensor's delay). The law
remembers the feedback accelerations of the ``D`` commands in flight and
predicts the error where its torque will act by stepping the unit model
``y'' = v`` with them (a state predictor, as in a Smith predictor); the
feed-forward is evaluated there too, at the reference the motion generator
gives for the middle of that interval (its ``q_ff``, ``qd_ff``, ``qdd_ff``) and
``q^ = q_ff + y^``. With the model right, the delayed loop then behaves as the
undelayed one, ``D`` samples later.

Payload. The model's dynamics are linear in a point mass at the tool point
(``RobotParameters.with_payload``), so the law carries a payload ``m^`` in its
model, ``M^ + m^ M_1`` and so on (``M_1`` the mass matrix of 1 kg there alone),
and fits it to what each interval's torque did: with ``Y`` the torque that
1 kg needs for the measured motion over the interval (its mean position and
velocity, its velocity difference over ``dt`` as the acceleration) and ``r`` the
applied torque less the model's, ``m^ = sum(Y r) / sum(Y^2)`` over the joints
that slide (their friction is the model's; a stuck joint's is unknown),
exponentially forgotten over ``payload_window`` seconds. An unknown payload's
weight and inertia are then in the model after a few samples (6 kg on hc-s:
within 0.1 g after 24 ms), where feedback alone would leave them to the
integral.

Actuator limits. With ``tau_max`` the command is saturated at the actuators'
limits. The prediction then uses the feedback acceleration that the saturated
torque gives, and the integral of a saturated joint stands still
(anti-windup).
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
    timing : {"gauss-seidel", "jacobi"}
        The master timing the law runs under: under Jacobi its torque acts one sample later.
    delay_steps : int
        Whole samples by which the measurement is older than the law's sample (a sensor's delay).
    integral_max : float
        Bound on each joint's integral contribution ``|Li xi|`` (rad/s^2).
    tangential_max : float
        Bound on the feedback's tool acceleration along the path (m/s^2); 0: none.
    position_filter : float
        Gain L in (0, 1] of the position filter; 1: the measured angles as they are.
    tau_max : tuple of 3 float or None
        Actuator limits the command is saturated at (N m); None: none.
    """

    wp: Vec3
    wd: Vec3
    wi: Vec3 = (0.0, 0.0, 0.0)
    timing: str = "gauss-seidel"
    delay_steps: int = 0
    integral_max: float = 200.0
    tangential_max: float = 100.0
    position_filter: float = 1.0
    tau_max: Vec3 | None = None
    payload: float = 0.0
    payload_window: float = 0.1

    def __post_init__(self) -> None:
        for name in ("wp", "wd", "wi"):
            values = tuple(float(v) for v in getattr(self, name))
            if len(values) != 3 or not all(math.isfinite(v) for v in values):
                raise IRB140Error(f"feedback gains {name} must be three finite numbers, got {getattr(self, name)!r}")
            if min(values) < 0.0:
                raise IRB140Error(f"feedback gains {name} must be non-negative, got {values!r}")
            object.__setattr__(self, name, values)
        if self.timing not in TIMINGS:
            raise IRB140Error(f"timing {self.timing!r}: must be one of {', '.join(TIMINGS)}")
        d = self.delay_steps
        if isinstance(d, bool) or not isinstance(d, int) or not 0 <= d <= MAX_DELAY_STEPS:
            raise IRB140Error(f"delay_steps = {d!r}: must be a whole number of samples from 0 to {MAX_DELAY_STEPS}")
        for name in ("integral_max", "tangential_max"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v >= 0.0):
                raise IRB140Error(f"{name} = {v!r}: must be a finite, non-negative number")
        if not (isinstance(self.position_filter, (int, float)) and 0.0 < self.position_filter <= 1.0):
            raise IRB140Error(f"position_filter = {self.position_filter!r}: must lie in (0, 1]")
        if self.tau_max is not None:
            limits = tuple(float(v) for v in self.tau_max)
            if len(limits) != 3 or not all(math.isfinite(v) and v >= 0.0 for v in limits):
                raise IRB140Error(f"tau_max = {self.tau_max!r}: must be three finite, non-negative torques (0: none)")
            object.__setattr__(self, "tau_max", limits if any(limits) else None)

    @property
    def loop_delay(self) -> int:
        """Samples from the measured state to the interval its torque acts over (0: at once)."""
        return (1 if self.timing == "jacobi" else 0) + self.delay_steps


#: Largest declared measurement delay (samples).
MAX_DELAY_STEPS = 8

@dataclass(frozen=True)
class ControllerState:
    """Memory of the orbital law between samples.

    Attributes
    ----------
    xi : tuple of 3 float
        Integral of the measured position error (rad s).
    history : tuple of tuple of 3 float
        The feedback accelerations of the commands in flight (rad/s^2), oldest first: those
        that act between the measured state and the interval of the next command
        (``loop_delay`` of them; as applied, after the actuator limits).
    q_hat : tuple of 3 float or None
        The position filter's last estimate (rad); None before the first sample.
    qd_last : tuple of 3 float
        The last measured velocity (rad/s).
    torques : tuple of tuple of 3 float
        The last ``loop_delay + 1`` torques commanded (N m), oldest first, for the payload fit
        (the oldest acted between the last two measurements); empty without the fit.
    measured : tuple of two tuples of 3 float or None
        The last measurement ``(q, qd)`` (rad, rad/s); None before the first sample.
    payload : float or None
        The payload in the model (kg); None before the first sample (``gains.payload``).
    fit : tuple of 2 float
        The payload fit's forgotten sums ``(sum Y^2, sum Y r)`` (N^2 m^2 / kg^2, N^2 m^2 / kg).
    v : tuple of 3 float
        The feedback acceleration of the last command, as applied (rad/s^2).
    """

    xi: Vec3 = (0.0, 0.0, 0.0)
    history: tuple[Vec3, ...] = ()
    q_hat: Vec3 | None = None
    qd_last: Vec3 = (0.0, 0.0, 0.0)
    torques: tuple[Vec3, ...] = ()
    measured: tuple[Vec3, Vec3] | None = None
    payload: float | None = None
    fit: tuple[float, float] = (0.0, 0.0)
    v: Vec3 = (0.0, 0.0, 0.0)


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
    feedforward: tuple[Sequence[float], Sequence[float], Sequence[float]] | None = None,
) -> tuple[Vec3, ControllerState]:
    """Orbitally stabilising law (5.9) with inertia-shaped feedback, a known loop delay, a fitted
    payload and actuator limits (see the module's docstring).

    The measured error ``y = q - Phi(s)``, ``y' = qd - Phi'(s) sd`` is that of the measurement's
    time; it is predicted ``loop_delay`` samples ahead with the commands in flight, and fed back,
    ``v = -Lp y^ - Ld y^' - Li xi^``;
    ``tau = M^(q^) (qdd*^ + v) + C^(q^, qd^) qd*^ + G^(q^) + F^(qd*^)`` with the reference
    ``(q*^, qd*^, qdd*^)`` where the torque acts (``feedforward``) and ``q^ = q*^ + y^``,
    ``qd^ = qd*^ + y^'``. With no delay and the measurement's reference as the feed-forward this
    is (5.9) as it stands.

    Parameters
    ----------
    model : RobotParameters
        Model estimates M^, C^, G^, F^ (without payload: ``gains.payload`` is its start).
    gains : FeedbackGains
        Lp (1/s^2), Ld (1/s), Li (1/s^3), the loop's timing and delay, the actuator limits.
    state : ControllerState
        Integral, commands in flight, filter and payload-fit memory.
    q, qd : sequence of 3 float
        Measured state (rad, rad/s).
    q_ref, qd_ref, qdd_ref : sequence of 3 float
        Reference at the measured state (rad, rad/s, rad/s^2).
    dt : float
        Sample time (s).
    friction_compensation : bool
        Add ``F^(qd*)``.
    feedforward : tuple of three sequences of 3 float, optional
        The reference where the torque acts (rad, rad/s, rad/s^2); by default the
        measurement's.

    Returns
    -------
    tau : tuple of 3 float
        Joint torques (N m), within ``tau_max``.
    state : ControllerState
        Memory for the next sample.
    """
    delay = gains.loop_delay
    measured = ((float(q[0]), float(q[1]), float(q[2])), (float(qd[0]), float(qd[1]), float(qd[2])))
    payload, fit = _fit_payload(model, gains, state, measured, dt)
    q0, q1, q2 = measured[0]
    qd0, qd1, qd2 = measured[1]
    gain = gains.position_filter
    if gain < 1.0 and state.q_hat is not None:
        (h0, h1, h2), (l0, l1, l2) = state.q_hat, state.qd_last
        half = 0.5 * dt
        p0, p1, p2 = h0 + half * (l0 + qd0), h1 + half * (l1 + qd1), h2 + half * (l2 + qd2)
        q0, q1, q2 = p0 + gain * (q0 - p0), p1 + gain * (q1 - p1), p2 + gain * (q2 - p2)
    y = [q0 - q_ref[0], q1 - q_ref[1], q2 - q_ref[2]]
    x = list(state.xi)
    # The error where the torque acts: the unit double integrator stepped with the commands in flight.
    yp, ydp, xp = list(y), [qd0 - qd_ref[0], qd1 - qd_ref[1], qd2 - qd_ref[2]], list(x)
    half_dt2 = 0.5 * dt * dt
    for u in state.history:
        for i in range(3):
            xp[i] = xp[i] + dt * yp[i]
            yp[i] = yp[i] + dt * ydp[i] + half_dt2 * u[i]
            ydp[i] = ydp[i] + dt * u[i]
    wp, wd, wi = gains.wp, gains.wd, gains.wi
    v = [-wp[i] * yp[i] - wd[i] * ydp[i] - wi[i] * xp[i] for i in range(3)]
    # The model where the torque acts, at the motion generator's reference for that interval.
    ra, rda, aa = feedforward if feedforward is not None else (q_ref, qd_ref, qdd_ref)
    qp = (ra[0] + yp[0], ra[1] + yp[1], ra[2] + yp[2])
    qdp = (rda[0] + ydp[0], rda[1] + ydp[1], rda[2] + ydp[2])
    if gains.tangential_max > 0.0:
        v = list(_limit_tangential(model, qp, rda, v[0], v[1], v[2], gains.tangential_max))
    acc = (aa[0] + v[0], aa[1] + v[1], aa[2] + v[2])
    tau = list(_kernel.torque(model, qp, qdp, rda, acc))
    if payload:
        extra = _kernel.torque(UNIT_PAYLOAD, qp, qdp, rda, acc)
        tau = [tau[i] + payload * extra[i] for i in range(3)]
    if friction_compensation:
        fr = friction(model, rda)
        tau = [tau[i] + fr[i] for i in range(3)]
    saturated = (False, False, False)
    if gains.tau_max is not None:
        tau, saturated, v = _saturate(model, payload, gains.tau_max, tau, v, qp)
    limit = gains.integral_max
    xi = []
    for i in range(3):
        xn = x[i] if saturated[i] else x[i] + dt * y[i]  # anti-windup: a saturated joint's integral stands
        if wi[i] > 0.0:
            bound = limit / wi[i]
            xn = -bound if xn < -bound else (bound if xn > bound else xn)
        xi.append(xn)
    out = (tau[0], tau[1], tau[2])
    history = (state.history + ((v[0], v[1], v[2]),))[-delay:] if delay else ()
    torques = (state.torques + (out,))[-(delay + 1):] if gains.payload_window > 0.0 else ()
    new = ControllerState((xi[0], xi[1], xi[2]), history, (q0, q1, q2), measured[1], torques, measured, payload, fit,
                          (v[0], v[1], v[2]))
    return out, new


def _saturate(model: RobotParameters, payload: float, limits: Vec3, tau: list[float], v: list[float], q: Vec3):
    """The torque within the actuators' limits, which joints were cut, and the feedback
    acceleration the cut torque gives (``v + M^(q)^-1 (tau_cut - tau)``)."""
    cut = [0.0, 0.0, 0.0]
    saturated = [False, False, False]
    for i in range(3):
        limit = limits[i]
        if limit > 0.0 and abs(tau[i]) > limit:
            clipped = math.copysign(limit, tau[i])
            cut[i], tau[i], saturated[i] = clipped - tau[i], clipped, True
    if any(saturated):
        m = _kernel.mass_matrix_and_bias(model, q, (0.0, 0.0, 0.0))[0]
        if payload:
            m1 = _kernel.mass_matrix_and_bias(UNIT_PAYLOAD, q, (0.0, 0.0, 0.0))[0]
            m = [[m[r][c] + payload * m1[r][c] for c in range(3)] for r in range(3)]
        dv = _solve3(m, cut)
        v = [v[i] + dv[i] for i in range(3)]
    return tau, tuple(saturated), v


def _fit_payload(model: RobotParameters, gains: FeedbackGains, state: ControllerState,
                 measured: tuple[Vec3, Vec3], dt: float) -> tuple[float, tuple[float, float]]:
    """The payload estimate (kg) after one more interval's evidence, and the fit's sums
    ``(sum Y^2, sum Y r)``; the estimate as it stood where there is none."""
    payload = gains.payload if state.payload is None else state.payload
    if not (gains.payload_window > 0.0 and state.measured is not None and len(state.torques) > gains.loop_delay):
        return payload, state.fit
    applied = state.torques[0]  # the torque that acted between the last measurement and this one
    (pq, pqd), (nq, nqd) = state.measured, measured
    qm = [0.5 * (pq[i] + nq[i]) for i in range(3)]
    qdm = [0.5 * (pqd[i] + nqd[i]) for i in range(3)]
    acc = [(nqd[i] - pqd[i]) / dt for i in range(3)]
    base = _kernel.torque(model, qm, qdm, qdm, acc)
    unit = _kernel.torque(UNIT_PAYLOAD, qm, qdm, qdm, acc)
    fr = friction(model, qdm)
    forget = math.exp(-dt / gains.payload_window)
    syy, syr = forget * state.fit[0], forget * state.fit[1]
    for i in range(3):
        if pqd[i] * nqd[i] > 0.0 and abs(nqd[i]) > SLIDING and abs(pqd[i]) > SLIDING:
            syy += unit[i] * unit[i]
            syr += unit[i] * (applied[i] - base[i] - fr[i])
    if syy > 0.0:
        payload = min(max(syr / syy, 0.0), PAYLOAD_MAX)
    return payload, (syy, syr)


#: Joint speed above which a joint counts as sliding in the payload fit (rad/s): its friction
#: is then the model's, not the unknown holding torque of a stuck joint.
SLIDING = 0.02

#: Largest payload the fit reports (kg).
PAYLOAD_MAX = 30.0


class _PointMass:
    """The hoisted constants of a 1 kg point mass at the tool point alone, as the dynamics
    functions take a model's (the dynamics are linear in them: a payload m adds m times these)."""

    def __init__(self) -> None:
        base = RobotParameters()
        self._vector = tuple(b - a for a, b in zip(base.hoisted_vector(), base.with_payload(1.0).hoisted_vector()))
        self._bytes = array.array("d", self._vector).tobytes()

    def hoisted_vector(self) -> tuple[float, ...]:
        return self._vector

    def hoisted_bytes(self) -> bytes:
        return self._bytes


#: A 1 kg point mass at the tool point (:class:`_PointMass`).
UNIT_PAYLOAD = _PointMass()


def _solve3(m, b) -> list[float]:
    """``m^-1 b`` for a symmetric positive definite 3 x 3 ``m`` (Cramer's rule)."""
    (a00, a01, a02), (a10, a11, a12), (a20, a21, a22) = m
    c00 = a11 * a22 - a12 * a21
    c01 = a12 * a20 - a10 * a22
    c02 = a10 * a21 - a11 * a20
    det = a00 * c00 + a01 * c01 + a02 * c02
    b0, b1, b2 = b
    x0 = (b0 * c00 + b1 * (a02 * a21 - a01 * a22) + b2 * (a01 * a12 - a02 * a11)) / det
    x1 = (b0 * c01 + b1 * (a00 * a22 - a02 * a20) + b2 * (a02 * a10 - a00 * a12)) / det
    x2 = (b0 * c02 + b1 * (a01 * a20 - a00 * a21) + b2 * (a00 * a11 - a01 * a10)) / det
    return [x0, x1, x2]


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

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
exponentially forgotten over ``payload_window`` seconds, and held while that
evidence ``sum(Y^2)`` is below ``PAYLOAD_EVIDENCE`` (a joint creeping past
``SLIDING`` under velocity noise is no evidence of a mass). An unknown payload's
weight and inertia are then in the model after a few samples (6 kg on hc-s:
within 0.1 g after 24 ms), where feedback alone would leave them to the
integral.

Actuator limits. With ``tau_max`` the command is saturated at the actuators'
limits. The prediction then uses the feedback acceleration that the saturated
torque gives, and the integral of a saturated joint stands still
(anti-windup).

Both laws are the numeric core's (``src/irb140/core/control.c``): the Python controller units
and the native ones run the same code.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

from irb140.binding import core
from irb140.errors import IRB140Error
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
MAX_DELAY_STEPS = core.MAX_LOOP_DELAY - 1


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

    @functools.cached_property
    def packed(self) -> bytes:
        """The memory as the numeric core's law reads it."""
        return core.orbital_state(
            self.xi, self.history, self.q_hat, self.qd_last, self.torques, self.measured, self.payload, self.fit, self.v
        )

    @classmethod
    def unpack(cls, packed: bytes) -> "ControllerState":
        """The memory the core's law left in ``packed``."""
        state = cls(*core.orbital_state_fields(packed))
        state.__dict__["packed"] = packed  # (cached_property's slot: the bytes it would make)
        return state


@functools.lru_cache(maxsize=64)
def law_config(model: RobotParameters, gains: FeedbackGains, friction_compensation: bool = True) -> bytes:
    """The orbital law's configuration as the numeric core reads it: the model's dynamics
    constants and those of 1 kg at its tool point, its friction, and the gains (made once per
    model, gains and friction compensation)."""
    return core.orbital_config(
        model.dynamic_vector(),
        model.coulomb,
        model.viscous,
        gains.wp,
        gains.wd,
        gains.wi,
        gains.loop_delay,
        gains.integral_max,
        gains.tangential_max,
        gains.position_filter,
        gains.tau_max or (0.0, 0.0, 0.0),
        gains.payload,
        gains.payload_window,
        bool(friction_compensation),
    )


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
    payload and actuator limits (see the module's docstring; the numeric core's law).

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
    ff = None if feedforward is None else (*feedforward[0], *feedforward[1], *feedforward[2])
    tau, _, packed = core.orbital_torque(
        law_config(model, gains, friction_compensation), state.packed, q, qd, q_ref, qd_ref, qdd_ref, ff, dt
    )
    return tau, ControllerState.unpack(packed)


#: Joint speed above which a joint counts as sliding in the payload fit (rad/s): its friction
#: is then the model's, not the unknown holding torque of a stuck joint.
SLIDING = core.SLIDING

#: Largest payload the fit reports (kg).
PAYLOAD_MAX = core.PAYLOAD_MAX

#: The fit's evidence sum(Y^2) ((N m/kg)^2) below which it holds its estimate: with at least this
#: much, a torque residual of 1 N m moves the estimate by at most 0.5 kg.
PAYLOAD_EVIDENCE = core.PAYLOAD_EVIDENCE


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

    ``tau = G(q) + Kp (q* - q) + Kd (qd* - qd) [+ F(qd*)]`` (the numeric core's).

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
    return core.pd_torque(
        model.hoisted_bytes(),
        model.coulomb,
        model.viscous,
        gains.kp,
        gains.kd,
        bool(friction_compensation),
        q,
        qd,
        q_ref,
        qd_ref,
    )

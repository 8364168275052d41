"""The arm as a plant: M q'' + C q' + G + F(q') = tau, with exact stick–slip friction.

Coulomb friction ``F_c sgn(q')`` is discontinuous at ``q' = 0``. Instead of
regularising it (a stiff ``tanh``), the plant treats each joint as being in
one of three *modes*:

* ``+1`` / ``-1``: slipping forwards / backwards, friction ``+-F_c + beta q'``
  (smooth while the mode holds);
* ``0``: stuck, ``q'_i = 0`` and ``q''_i = 0``; the friction torque
  ``lambda_i`` is whatever holds the joint, as long as ``|lambda_i| <= F_c,i``
  (static and Coulomb levels are equal, as in (5.10)).

Inside a mode the right-hand side is smooth and is integrated with the
classical fourth-order Runge–Kutta formula on fixed sub-steps, one per
communication step by default (four evaluations of the dynamics: the
fifth-order Dormand–Prince formula took six, for an accuracy far beyond the
need: 5e-12 against 2.5e-9 rad per 4 ms step on hc-r, both against an
independent reference). A mode ends at
an *event*: a slipping joint's velocity reaches zero, or a stuck joint's
holding torque reaches ``F_c``. Events are located inside the sub-step by
regula falsi (Illinois variant) to a relative time tolerance of 1e-12, the
state is advanced to the event, and :func:`settle_modes` chooses the new
modes. Nothing chatters: a stuck joint stays exactly at rest, and a reversing
joint passes through zero velocity at the right instant.

Joint position limits (Table 4.1) are hard stops. A joint that reaches one
is stopped by a perfectly inelastic impact (the impulse that zeroes its
velocity, through M, so the other joints keep their share of the momentum),
then held at the limit while the drive pushes into it: like a stuck joint,
but the stop supplies any torque in its direction, friction at most ``F_c``
in the other. It leaves the stop when the drive pulls away by more than
``F_c``. Reaching a stop is an event located inside the sub-step like the
friction events.

Why a fixed-step formula written here and not :func:`scipy.integrate.solve_ivp`:
the plant advances one 4 ms communication step at a time, and ``solve_ivp``'s
set-up cost per call (about 1 ms) is far over the step's budget (about 60 us
for the 20x-real-time goal). ``solve_ivp`` (DOP853, rtol 1e-10) is the
reference the tests compare this integrator against: on the hc-s and hc-r
closed loops the state differs by less than 1e-8 rad per step (the goal: 1e-6).

The plant is the numeric core's (``src/irb140/core/plant.c``): the Python plant unit reaches
it through :mod:`irb140.binding`, the native one links it. This module holds the configuration
and the state and checks them.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

from irb140.binding import core, raise_typed
from irb140.errors import IRB140Error
from irb140.model.parameters import RobotParameters

Vec3 = tuple[float, float, float]
Modes = tuple[int, int, int]


@dataclass(frozen=True)
class PlantConfig:
    """Configuration of the plant.

    Attributes
    ----------
    params : RobotParameters
        The true robot (its ``coulomb`` and ``viscous`` give the friction).
    friction : bool
        Include Coulomb + viscous friction.
    tau_max : tuple of 3 float or None
        Actuator saturation (N m); ``None`` or a non-positive entry means unlimited.
    substeps : int
        Runge–Kutta sub-steps per communication step.
    joint_limits : bool
        Hard stops at ``params.q_min`` / ``params.q_max`` (rad).
    """

    params: RobotParameters
    friction: bool = True
    tau_max: Vec3 | None = None
    substeps: int = 1
    joint_limits: bool = True

    def __post_init__(self) -> None:
        if not isinstance(self.substeps, int) or isinstance(self.substeps, bool) or self.substeps < 1:
            raise IRB140Error(f"substeps must be a positive integer, got {self.substeps!r}")
        if self.tau_max is not None:
            limits = tuple(float(v) for v in self.tau_max)
            if len(limits) != 3 or not all(math.isfinite(v) for v in limits):
                raise IRB140Error(f"tau_max must be three finite torques (<= 0: none), got {self.tau_max!r}")

    @functools.cached_property
    def core_config(self) -> bytes:
        """The configuration as the numeric core's plant reads it (made once)."""
        p = self.params
        tau_max = (0.0, 0.0, 0.0) if self.tau_max is None else tuple(float(v) for v in self.tau_max)
        return core.plant_config(
            p.hoisted_bytes(),
            p.coulomb,
            p.viscous,
            p.q_min,
            p.q_max,
            tau_max,
            bool(self.friction),
            bool(self.joint_limits),
            int(self.substeps),
        )


@dataclass(frozen=True)
class PlantState:
    """State of the plant.

    Attributes
    ----------
    q : tuple of 3 float
        Joint angles (rad).
    qd : tuple of 3 float
        Joint velocities (rad/s).
    modes : tuple of 3 int
        Friction mode per joint: +1/-1 slipping, 0 stuck (or at a stop).
    stops : tuple of 3 int
        Per joint: +1 held at its upper limit, -1 at its lower limit, 0 free.
    limit_hit : int
        The first stop reached since the start: +j (upper) or -j (lower) for
        the 1-based joint j, 0 if none.
    """

    q: Vec3
    qd: Vec3
    modes: Modes
    stops: Modes = (0, 0, 0)
    limit_hit: int = 0


def accelerations(
    config: PlantConfig,
    q: Sequence[float],
    qd: Sequence[float],
    tau: Sequence[float],
    modes: Modes,
    stops: Modes = (0, 0, 0),
) -> tuple[Vec3, Vec3]:
    """Joint accelerations in a friction mode, and the holding torques of held joints.

    Parameters
    ----------
    config : PlantConfig
        Plant configuration.
    q, qd : sequence of 3 float
        State (rad, rad/s).
    tau : sequence of 3 float
        Applied torques (N m), already saturated.
    modes : tuple of 3 int
        +1/-1 slipping, 0 stuck (ignored without friction).
    stops : tuple of 3 int
        Joints held at a limit (+1 upper, -1 lower, 0 free).

    Returns
    -------
    qdd : tuple of 3 float
        Accelerations (rad/s^2); zero for held joints.
    holding : tuple of 3 float
        Torque the friction or the stop must supply to keep each held joint at rest (N m, in
        the sense of the friction torque: it is subtracted from the drive); zero for moving
        joints.
    """
    return core.plant_accelerations(config.core_config, q, qd, tau, modes, stops)


def impact(config: PlantConfig, q: Sequence[float], qd: Sequence[float], stops: Modes) -> Vec3:
    """Velocities after a perfectly inelastic impact that brings the joints at a stop to rest.

    The impulse ``E lambda`` on the stopped joints (columns ``E`` of the identity) is the one for
    which ``qd+ = qd + M^-1 E lambda`` has ``E^T qd+ = 0``: the other joints keep their
    generalised momentum.

    Parameters
    ----------
    config : PlantConfig
        Plant configuration.
    q, qd : sequence of 3 float
        Configuration (rad) and velocity before the impact (rad/s).
    stops : tuple of 3 int
        Joints held at a stop.

    Returns
    -------
    tuple of 3 float
        Velocities after the impact (rad/s), exactly zero at the stops.
    """
    return core.plant_impact(config.core_config, q, qd, stops)


def saturate(config: PlantConfig, tau: Sequence[float]) -> Vec3:
    """Apply the actuator limits ``tau_max`` (N m)."""
    return core.plant_saturate(config.core_config, tau)


def initial_state(config: PlantConfig, q0: Sequence[float], qd0: Sequence[float]) -> PlantState:
    """Plant state at rest or moving; joints at rest start stuck (modes settle at the first step).

    Raises
    ------
    IRB140Error
        When a joint starts outside its limits (with ``joint_limits``).
    """
    q = tuple(float(v) for v in q0)
    qd = tuple(float(v) for v in qd0)
    if config.joint_limits:
        lo, hi = config.params.q_min, config.params.q_max
        for i in range(3):
            if not lo[i] <= q[i] <= hi[i]:
                raise IRB140Error(
                    f"initial q{i + 1} = {q[i]!r} rad lies outside the joint limits [{lo[i]}, {hi[i]}] rad"
                )
    modes = tuple(1 if v > 0 else (-1 if v < 0 else 0) for v in qd) if config.friction else (1, 1, 1)
    return PlantState(q, qd, modes)  # type: ignore[arg-type]


def step(config: PlantConfig, state: PlantState, tau: Sequence[float], dt: float) -> PlantState:
    """Advance the plant over one communication step with ``tau`` held.

    Parameters
    ----------
    config : PlantConfig
        Plant configuration.
    state : PlantState
        State at the start of the step.
    tau : sequence of 3 float
        Torques held over the step (N m), saturated by ``tau_max``.
    dt : float
        Step length (s).

    Returns
    -------
    PlantState
        State at the end of the step.

    Raises
    ------
    IRB140Error
        When friction or stop events do not end within the step (stick-slip chatter).
    """
    try:
        q, qd, modes, stops, limit_hit = core.plant_step(
            config.core_config, (state.q, state.qd, state.modes, state.stops, state.limit_hit), tau, dt
        )
    except core.CoreError as err:
        raise_typed(err)
    return PlantState(q, qd, modes, stops, limit_hit)

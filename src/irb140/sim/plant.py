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

Where the compiled kernel is built (:mod:`irb140.model.kernel`), a whole step in which no joint
is at a stop and no event comes runs there (``free_step``: every joint moving, or some stuck by
friction and staying so), and so do the Runge–Kutta step of a mode with no joint at a stop and
``M`` with the bias; with no joint at a stop the event functions where a joint is stuck
(``events``) and the location of an event (``locate_event``) run there too. The formulas are
those of :func:`step`, :func:`_rk4`, :func:`event_functions`, :func:`_locate_event` and
:func:`settle_modes`' test for a joint breaking away, on the same generated expressions. Modes
and stops are settled in Python, and events where a joint is at a stop located there.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence

from irb140.model import dynamics_generated as gen
from irb140.model import kernel as _kernel
from irb140.errors import IRB140Error
from irb140.model.kinematics import solve3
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
        if not isinstance(self.substeps, int) or self.substeps < 1:
            raise IRB140Error(f"substeps must be a positive integer, got {self.substeps!r}")

    @functools.cached_property
    def kernel_constants(self) -> tuple:
        """``(k, F_c, beta, q_min, q_max)``: the compiled kernel's constants of the model
        (``RobotParameters.hoisted_bytes``), the friction coefficients (N m, N m s/rad) and the
        joint limits (rad; None without joint limits), made once per configuration."""
        p = self.params
        lo, hi = (p.q_min, p.q_max) if self.joint_limits else (None, None)
        return p.hoisted_bytes(), p.coulomb, p.viscous, lo, hi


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


_ZERO = (0.0, 0.0, 0.0)
_FREE: Modes = (0, 0, 0)


def _solve_spd3(m, b):
    """Solve ``m x = b`` for a symmetric positive definite 3x3 ``m`` (the mass matrix)."""
    (a, d, e), (_, f, g), (_, _, k) = m
    c0 = f * k - g * g
    c1 = e * g - d * k
    c2 = d * g - e * f
    det = a * c0 + d * c1 + e * c2
    c4 = a * k - e * e
    c5 = d * e - a * g
    c8 = a * f - d * d
    b0, b1, b2 = b
    inv = 1.0 / det
    return (
        (c0 * b0 + c1 * b1 + c2 * b2) * inv,
        (c1 * b0 + c4 * b1 + c5 * b2) * inv,
        (c2 * b0 + c5 * b1 + c8 * b2) * inv,
    )


def _solve_subset(m, rows: list[int], rhs: list[float]) -> list[float]:
    """Solve ``m[rows][:, rows] x = rhs`` for 0 to 3 rows."""
    n = len(rows)
    if n == 0:
        return []
    if n == 1:
        return [rhs[0] / m[rows[0]][rows[0]]]
    if n == 2:
        a, b = m[rows[0]][rows[0]], m[rows[0]][rows[1]]
        c, d = m[rows[1]][rows[0]], m[rows[1]][rows[1]]
        det = a * d - b * c
        return [(d * rhs[0] - b * rhs[1]) / det, (a * rhs[1] - c * rhs[0]) / det]
    return list(solve3(m, rhs))


def accelerations(
    config: PlantConfig,
    q: Sequence[float],
    qd: Sequence[float],
    tau: Sequence[float],
    modes: Modes,
    stops: Modes = _FREE,
) -> tuple[list[float], list[float]]:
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
    qdd : list of 3 float
        Accelerations (rad/s^2); zero for held joints.
    holding : list of 3 float
        Torque the friction or the stop must supply to keep each held joint
        at rest (N m, in the sense of the friction torque: it is subtracted
        from the drive); zero for moving joints.
    """
    m, bias = _kernel.mass_matrix_and_bias(config.params, q, qd)
    drive = [tau[0] - bias[0], tau[1] - bias[1], tau[2] - bias[2]]
    friction = config.friction
    fc, beta = config.params.coulomb, config.params.viscous
    if stops is _FREE:
        if not friction:
            return _solve_spd3(m, drive), _ZERO
        if modes[0] and modes[1] and modes[2]:  # every joint slipping: the common case
            rhs3 = (
                drive[0] - fc[0] * modes[0] - beta[0] * qd[0],
                drive[1] - fc[1] * modes[1] - beta[1] * qd[1],
                drive[2] - fc[2] * modes[2] - beta[2] * qd[2],
            )
            return _solve_spd3(m, rhs3), _ZERO
    free = [i for i in range(3) if not stops[i] and (not friction or modes[i] != 0)]
    held = [i for i in range(3) if i not in free]
    if friction:
        rhs = [drive[i] - fc[i] * modes[i] - beta[i] * qd[i] for i in free]
    else:
        rhs = [drive[i] for i in free]
    sol = _solve_subset(m, free, rhs)
    qdd = [0.0, 0.0, 0.0]
    for k, i in enumerate(free):
        qdd[i] = sol[k]
    holding = [0.0, 0.0, 0.0]
    for i in held:
        holding[i] = drive[i] - (m[i][0] * qdd[0] + m[i][1] * qdd[1] + m[i][2] * qdd[2])
    return qdd, holding


def _release_ratio(config: PlantConfig, i: int, holding: float, stop: int) -> float:
    """How far a held joint's holding torque exceeds what keeps it at rest (> 1: it moves).

    A stuck joint is held by friction up to ``F_c`` in either direction; a
    joint at a stop also by the stop, without bound, in the stop's direction.
    """
    fc = config.params.coulomb[i] if config.friction else 0.0
    if stop * holding > 0.0:  # pushing into the stop: the stop holds it
        return 0.0
    if fc > 0.0:
        return abs(holding) / fc
    return math.inf if holding != 0.0 else 0.0


def settle_modes(
    config: PlantConfig,
    q: Sequence[float],
    qd: Sequence[float],
    tau: Sequence[float],
    released: dict[int, int] | None = None,
    pinned: frozenset[int] = frozenset(),
    stops: Modes = _FREE,
) -> Modes:
    """Consistent friction modes for a state (and, through ``stops``, the joints left at a stop).

    Joints moving keep the sign of their velocity. Joints at rest start stuck;
    while some held joint needs more holding torque than ``F_c`` (a joint at
    a stop: pulled away from it by more than ``F_c``), the one that exceeds it
    most (relative to its ``F_c``) is released in the direction of its
    holding torque, and the others are re-examined. A released joint must then
    accelerate in its direction of motion; through the coupling of M it may
    not, and then the opposite direction is tried (not into a stop), and if
    neither is consistent the joint stays held.

    Parameters
    ----------
    config : PlantConfig
        Plant configuration.
    q, qd : sequence of 3 float
        State (rad, rad/s).
    tau : sequence of 3 float
        Applied torques (N m).
    released : dict, optional
        Joints at rest known to be breaking away, with their direction.
    pinned : frozenset of int
        Joints at rest that must stay stuck (used to end Zeno-like event cascades).
    stops : tuple of 3 int
        Joints at a stop (+1 upper, -1 lower); a joint released from its stop
        is returned with mode +-1 and must be cleared from ``stops`` by the
        caller (:func:`release_stops`).

    Returns
    -------
    tuple of 3 int
        Modes (+1, -1 slipping; 0 stuck or held at a stop).
    """
    if not config.friction and stops is _FREE:
        return (1, 1, 1)
    if config.friction:
        modes = [1 if v > 0.0 else (-1 if v < 0.0 else 0) for v in qd]
        if stops is _FREE and not released and not pinned and 0 not in modes:
            return tuple(modes)  # type: ignore[return-value]  # every joint moving: nothing to settle
    else:
        modes = [1, 1, 1]
    for i in range(3):
        if stops[i]:
            modes[i] = 0
    for i in pinned:
        if qd[i] == 0.0:
            modes[i] = 0
    settled = set(pinned)
    held = list(stops)

    def current() -> Modes:
        return tuple(modes)  # type: ignore[return-value]

    def still() -> Modes:
        return tuple(s if modes[k] == 0 else 0 for k, s in enumerate(held))  # type: ignore[return-value]

    def release(i: int, sign: int) -> None:
        stop = held[i]
        for direction in (sign, -sign):
            if stop and direction == stop:
                continue  # never into the stop
            modes[i] = direction
            qdd, _ = accelerations(config, q, qd, tau, current(), still())
            if direction * qdd[i] > 0.0:
                return
        modes[i] = 0
        settled.add(i)

    for i, sign in (released or {}).items():
        if i not in pinned:
            release(i, sign)

    def is_held(i: int) -> bool:
        return modes[i] == 0 and (config.friction or held[i] != 0)

    while any(is_held(i) for i in range(3)):
        _, holding = accelerations(config, q, qd, tau, current(), still())
        worst, excess = -1, 1.0
        for i in range(3):
            if is_held(i) and i not in settled:
                ratio = _release_ratio(config, i, holding[i], held[i])
                if ratio > excess:
                    worst, excess = i, ratio
        if worst < 0:
            break
        release(worst, 1 if holding[worst] > 0.0 else -1)
    if not config.friction:
        return tuple(1 if m == 0 and not held[i] else m for i, m in enumerate(modes))  # type: ignore[return-value]
    return tuple(modes)  # type: ignore[return-value]


def release_stops(stops: Modes, modes: Modes) -> Modes:
    """The stops still holding after :func:`settle_modes` (a released joint has mode +-1).

    Returns :data:`_FREE` itself when no joint is held (the fast paths test identity).
    """
    if stops is _FREE:
        return _FREE
    out = tuple(s if m == 0 else 0 for s, m in zip(stops, modes))
    return _FREE if out == _FREE else out  # type: ignore[return-value]


def event_functions(
    config: PlantConfig, q, qd, tau, modes: Modes, quiet: frozenset[int] = frozenset(), stops: Modes = _FREE
) -> list[float]:
    """Signed distances to the end of the current modes (positive inside), six of them.

    Entries 0-2, friction and stops: a slipping joint i, ``modes_i * qd_i``
    (zero when it stops); a stuck joint, ``F_c,i - |holding_i|`` (zero at
    break-away); a joint at a stop, ``F_c,i + stop_i * holding_i`` (zero when
    the drive pulls it away). Entries 3-5, joint limits: a moving joint's
    distance to its nearer limit (rad). Joints in ``quiet`` (held for the rest
    of the step) and inactive entries report +1. With no joint at a stop, the compiled kernel's
    ``events`` where it is built (the same formulas).
    """
    kernel = _kernel.KERNEL
    if kernel is not None and stops is _FREE and (config.friction and 0 in modes):
        k, fc, beta, lo, hi = config.kernel_constants
        return kernel.events(k, q, qd, tau, modes, fc, beta, _mask(quiet), lo, hi)
    if stops is _FREE:
        if config.joint_limits:
            lo, hi = config.params.q_min, config.params.q_max
            q0, q1, q2 = q
            limits = [min(hi[0] - q0, q0 - lo[0]), min(hi[1] - q1, q1 - lo[1]), min(hi[2] - q2, q2 - lo[2])]
        else:
            limits = [1.0, 1.0, 1.0]
        if not config.friction:
            return [1.0, 1.0, 1.0] + limits
        if 0 not in modes:
            return [modes[0] * qd[0], modes[1] * qd[1], modes[2] * qd[2]] + limits
    elif config.joint_limits:
        lo, hi = config.params.q_min, config.params.q_max
        limits = [1.0 if stops[i] else min(hi[i] - q[i], q[i] - lo[i]) for i in range(3)]
    else:
        limits = [1.0, 1.0, 1.0]
    _, holding = accelerations(config, q, qd, tau, modes, stops)
    fc = config.params.coulomb if config.friction else _ZERO
    out = []
    for i in range(3):
        if i in quiet:
            out.append(1.0)
        elif stops[i]:
            out.append(fc[i] + stops[i] * holding[i])
        elif not config.friction:
            out.append(1.0)
        elif modes[i] != 0:
            out.append(modes[i] * qd[i])
        else:
            out.append(fc[i] - abs(holding[i]))
    return out + limits


def saturate(config: PlantConfig, tau: Sequence[float]) -> Vec3:
    """Apply the actuator limits ``tau_max`` (N m)."""
    if config.tau_max is None:
        return (float(tau[0]), float(tau[1]), float(tau[2]))
    out = []
    for i in range(3):
        lim = config.tau_max[i]
        out.append(min(max(tau[i], -lim), lim) if lim > 0.0 else float(tau[i]))
    return tuple(out)  # type: ignore[return-value]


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
                raise IRB140Error(f"initial q{i + 1} = {q[i]!r} rad lies outside the joint limits [{lo[i]}, {hi[i]}] rad")
    modes = tuple(1 if v > 0 else (-1 if v < 0 else 0) for v in qd) if config.friction else (1, 1, 1)
    return PlantState(q, qd, modes)  # type: ignore[arg-type]


def _held(config: PlantConfig, modes: Modes, stops: Modes, i: int) -> bool:
    return bool(stops[i]) or (config.friction and modes[i] == 0)


def impact(config: PlantConfig, q: Sequence[float], qd: Sequence[float], stops: Modes) -> list[float]:
    """Velocities after a perfectly inelastic impact that brings the joints at a stop to rest.

    The impulse ``E lambda`` on the stopped joints (columns ``E`` of the
    identity) is the one for which ``qd+ = qd + M^-1 E lambda`` has
    ``E^T qd+ = 0``: the other joints keep their generalised momentum.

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
    list of 3 float
        Velocities after the impact (rad/s), exactly zero at the stops.
    """
    import numpy as np

    locked = [i for i in range(3) if stops[i]]
    m = np.array(gen.mass_matrix(q, config.params.dynamic_vector()))
    minv = np.linalg.inv(m)
    v = np.asarray(qd, dtype=float)
    sub = minv[np.ix_(locked, locked)]
    lam = np.linalg.solve(sub, -v[locked])
    out = v + minv[:, locked] @ lam
    out[locked] = 0.0
    return [float(x) for x in out]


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
    """
    tau = saturate(config, tau)
    kernel = _kernel.KERNEL
    if kernel is not None and state.stops == _FREE:
        # No joint at a stop and no event in the step (the common case): the whole step in the
        # kernel, which declines (None) at the first event function <= 0, and at once where a
        # joint at rest breaks away (settle_modes decides then, below).
        v0, v1, v2 = state.qd
        modes: Modes | None = None  # None: a velocity that is not a number, the Python step decides
        if not config.friction:
            modes = (1, 1, 1)
        elif v0 == v0 and v1 == v1 and v2 == v2:  # settle_modes' modes where no joint breaks away
            modes = (1 if v0 > 0.0 else (-1 if v0 < 0.0 else 0), 1 if v1 > 0.0 else (-1 if v1 < 0.0 else 0),
                     1 if v2 > 0.0 else (-1 if v2 < 0.0 else 0))
        if modes is not None:
            k, fc, beta, lo, hi = config.kernel_constants
            done = kernel.free_step(k, state.q, state.qd, tau, modes if config.friction else None, fc, beta, dt,
                                    config.substeps, lo, hi)
            if done is not None:
                return PlantState(done[0], done[1], modes, _FREE, state.limit_hit)
    q, qd = list(state.q), list(state.qd)
    stops, limit_hit = state.stops, state.limit_hit
    if stops == _FREE:
        stops = _FREE  # the identity the fast paths test
    if config.friction or stops is not _FREE:
        modes = settle_modes(config, q, qd, tau, stops=stops)
        stops = release_stops(stops, modes)
    else:
        modes = (1, 1, 1)
    h = dt / config.substeps
    remaining = dt
    guard = 0
    instant: dict[int, int] = {}  # zero-length events per joint in this step
    pinned: frozenset[int] = frozenset()
    fc = config.params.coulomb
    free_step = _free_step(config, tau, modes, stops)
    while remaining > 1e-15 * dt:
        guard += 1
        if guard > 1000 * config.substeps:
            raise IRB140Error("plant: too many friction or stop events in one step (stick-slip chatter)")
        hh = min(h, remaining)
        if free_step is not None:
            q_new, v_new, g_min = free_step(q, qd, hh)
            if g_min > 0.0:
                q, qd, remaining = q_new, v_new, remaining - hh
                continue
        else:
            q_new, v_new = _rk4(config, q, qd, tau, modes, hh, stops)
        g_new = event_functions(config, q_new, v_new, tau, modes, pinned, stops)
        if min(g_new) > 0.0:
            q, qd, remaining = q_new, v_new, remaining - hh
            continue
        theta, q, qd, hit = _locate_event(config, q, qd, tau, modes, hh, g_new, pinned, stops)
        if theta <= 1e-12 * hh:
            for i in hit:
                instant[i] = instant.get(i, 0) + 1
            # A joint that keeps ending its mode at once sits exactly on the stick-slip
            # boundary: hold it stuck for the rest of the step instead of cycling.
            pinned = frozenset(i for i, n in instant.items() if n >= 3 and i < 3)
        limit_joints = [i - 3 for i in hit if i >= 3]
        if limit_joints:
            new_stops = list(stops)
            lo, hi = config.params.q_min, config.params.q_max
            for j in limit_joints:
                side = 1 if q[j] >= 0.5 * (lo[j] + hi[j]) else -1
                q[j] = hi[j] if side > 0 else lo[j]
                new_stops[j] = side
                if not limit_hit:
                    limit_hit = side * (j + 1)
            stops = _FREE if tuple(new_stops) == _FREE else tuple(new_stops)  # type: ignore[assignment]
            qd = impact(config, q, qd, stops)
            modes = tuple(0 if stops[i] else modes[i] for i in range(3))  # type: ignore[assignment]
        released = {}
        for i in hit:
            if i < 3 and not stops[i] and modes[i] != 0:
                qd[i] = 0.0  # the slipping joint stops exactly; settle_modes decides stick or reverse
        _, holding = accelerations(config, q, qd, tau, modes, stops)
        for i in hit:
            if i < 3 and _held(config, modes, stops, i) and i not in limit_joints:
                released[i] = 1 if holding[i] > 0.0 else -1  # break-away in the holding torque's direction
        remaining -= theta
        for i in pinned:
            qd[i] = 0.0
        modes = settle_modes(config, q, qd, tau, released, pinned, stops)
        stops = release_stops(stops, modes)
        # A joint left stuck although its holding torque exceeds F_c (no direction of motion
        # is consistent through the coupling of M) stays stuck until the end of the step.
        _, holding = accelerations(config, q, qd, tau, modes, stops)
        pinned = pinned | frozenset(
            i for i in range(3)
            if config.friction and not stops[i] and modes[i] == 0 and abs(holding[i]) >= fc[i]
        )
        free_step = _free_step(config, tau, modes, stops)
    return PlantState(tuple(q), tuple(qd), modes, stops, limit_hit)  # type: ignore[arg-type]


def _free_step(config: PlantConfig, tau, modes: Modes, stops: Modes):
    """Where every joint moves (no stop holds one, and with friction every joint slips), the
    compiled kernel's ``rk4_events``: ``(q, qd, h) -> (q_new, v_new, g_min)``, the step of
    :func:`_rk4` and the least of :func:`event_functions` at its end (the same formulas); None
    elsewhere, or without the kernel."""
    kernel = _kernel.KERNEL
    if kernel is None or stops != _FREE or (config.friction and 0 in modes):
        return None
    k, fc, beta, lo, hi = config.kernel_constants
    signs = modes if config.friction else None
    rk4_events = kernel.rk4_events
    return lambda q, qd, h: rk4_events(k, q, qd, tau, signs, fc, beta, h, lo, hi)


def _locate_event(config, q, qd, tau, modes, hh, g_end, quiet=frozenset(), stops=_FREE):
    """Earliest event time in (0, hh].

    Velocity events (a slipping joint stops) use Newton's method on
    ``modes_i * qd_i(theta)`` with its exact derivative ``modes_i * qdd_i``;
    holding, release and limit events use Illinois regula falsi.
    Each evaluation is one Runge–Kutta step of length theta from the sub-step start,
    inside a bracket that always contains the crossing.
    """
    kernel = _kernel.KERNEL
    if kernel is not None and stops is _FREE:
        k, fc_, beta, lo, hi = config.kernel_constants
        return kernel.locate_event(k, q, qd, tau, modes if config.friction else None, fc_, beta, hh, g_end, _mask(quiet),
                                   lo, hi)
    g0 = event_functions(config, q, qd, tau, modes, quiet, stops)
    crossing = [i for i in range(6) if g_end[i] <= 0.0]
    fc = config.params.coulomb

    def moving(i: int) -> bool:
        return i < 3 and not stops[i] and (not config.friction or modes[i] != 0)

    def tolerance(i: int) -> float:
        if i >= 3:
            return 1e-13
        return 1e-13 if moving(i) else 1e-11 * max(fc[i], 1.0)

    best_theta = hh
    for i in crossing:
        a, fa = 0.0, max(g0[i], 0.0)
        b, fb = hh, g_end[i]
        if fa == 0.0:
            best_theta = 0.0
            continue
        tol = tolerance(i)
        theta = a - fa * (b - a) / (fb - fa)
        side = 0
        for _ in range(50):
            qc, vc = _rk4(config, q, qd, tau, modes, theta, stops)
            gc = event_functions(config, qc, vc, tau, modes, quiet, stops)[i]
            if gc > 0.0:
                a, fa = theta, gc
                if side == -1:
                    fb *= 0.5
                side = -1
            else:
                b, fb = theta, gc
                if side == 1:
                    fa *= 0.5
                side = 1
            if abs(gc) <= tol or b - a <= 1e-14 * hh:
                break
            if moving(i) and config.friction:
                qdd, _ = accelerations(config, qc, vc, tau, modes, stops)
                slope = modes[i] * qdd[i]
                newton = theta - gc / slope if slope != 0.0 else -1.0
                theta = newton if a < newton < b else a - fa * (b - a) / (fb - fa)
            else:
                theta = a - fa * (b - a) / (fb - fa)
        best_theta = min(best_theta, theta if abs(gc) <= tol or gc <= 0.0 else b)
    q_e, v_e = _rk4(config, q, qd, tau, modes, best_theta, stops) if best_theta > 0.0 else (list(q), list(qd))
    g_e = event_functions(config, q_e, v_e, tau, modes, quiet, stops)
    hit = [i for i in crossing if g_e[i] <= (1e-12 if i >= 3 else (1e-9 if moving(i) else 1e-9 * max(fc[i], 1.0)))]
    if not hit:
        hit = crossing[:1]
    return best_theta, q_e, v_e, hit


def _mask(joints) -> int:
    """The bit mask of a set of joint indices (bit i: joint i + 1)."""
    return (1 if 0 in joints else 0) | (2 if 1 in joints else 0) | (4 if 2 in joints else 0)


def _mode_terms(config: PlantConfig, tau, modes: Modes):
    """``(drive, beta, free)`` of a friction mode with ``tau`` (N m) held and no joint at a stop:
    the drive torques less Coulomb friction (N m), the viscous coefficients (N m s/rad) and the
    joints that move."""
    if config.friction:
        fc, beta = config.params.coulomb, config.params.viscous
        drive = (tau[0] - fc[0] * modes[0], tau[1] - fc[1] * modes[1], tau[2] - fc[2] * modes[2])
        free = (0, 1, 2) if modes[0] and modes[1] and modes[2] else [i for i in range(3) if modes[i]]
        return drive, beta, free
    return tau, _ZERO, (0, 1, 2)


def _acceleration_function(config: PlantConfig, tau, modes: Modes, stops: Modes):
    """``(q, qd) -> qdd`` (rad/s^2) in a fixed friction mode with ``tau`` (N m) held: the
    accelerations of :func:`accelerations`, written out where no joint is at a stop (the joints
    that move, all three without friction, solve their sub-system of M; joints stuck by friction
    stay at zero); with a joint at a stop, :func:`accelerations` itself."""
    if stops is not _FREE:
        return lambda q, qd: accelerations(config, q, qd, tau, modes, stops)[0]
    k = config.params.hoisted_vector()
    mmb = gen.mass_matrix_and_bias_k
    drive, beta, free = _mode_terms(config, tau, modes)
    if len(free) == 3:
        (d0, d1, d2), (b0, b1, b2) = drive, beta

        def qdd3(q, qd):
            m, bias = mmb(q, qd, k)
            return _solve_spd3(m, (d0 - bias[0] - b0 * qd[0], d1 - bias[1] - b1 * qd[1], d2 - bias[2] - b2 * qd[2]))

        return qdd3
    if len(free) == 2:
        i, j = free
        di, dj, bi, bj = drive[i], drive[j], beta[i], beta[j]

        def qdd2(q, qd):
            m, bias = mmb(q, qd, k)
            ri, rj = di - bias[i] - bi * qd[i], dj - bias[j] - bj * qd[j]
            a, b, d = m[i][i], m[i][j], m[j][j]
            det = a * d - b * b
            out = [0.0, 0.0, 0.0]
            out[i], out[j] = (d * ri - b * rj) / det, (a * rj - b * ri) / det
            return out

        return qdd2
    if len(free) == 1:
        (i,) = free
        di, bi = drive[i], beta[i]

        def qdd1(q, qd):
            m, bias = mmb(q, qd, k)
            out = [0.0, 0.0, 0.0]
            out[i] = (di - bias[i] - bi * qd[i]) / m[i][i]
            return out

        return qdd1
    return lambda q, qd: [0.0, 0.0, 0.0]


def _rk4(config, q, qd, tau, modes, h, stops=_FREE):
    """One classical fourth-order Runge–Kutta step of length ``h`` in a fixed friction mode
    (four evaluations of the accelerations); the compiled kernel's where no joint is at a stop
    and the kernel is there (the same formula, in the same order of operations). Held joints
    (at a stop, or stuck by friction) end the step at rest."""
    kernel = _kernel.KERNEL
    if kernel is not None and stops is _FREE:
        drive, beta, free = _mode_terms(config, tau, modes)
        q_new, v_new = kernel.rk4(config.params.hoisted_bytes(), q, qd, drive, beta, _mask(free), h)
    else:
        q_new, v_new = _rk4_python(_acceleration_function(config, tau, modes, stops), q, qd, h)
    if config.friction or stops is not _FREE:
        for i in range(3):
            if stops[i] or (config.friction and modes[i] == 0):
                v_new[i] = 0.0
    return q_new, v_new


def _rk4_python(f, q, qd, h):
    """The Runge–Kutta step of :func:`_rk4` with the accelerations ``f(q, qd)`` (rad/s^2)."""
    q0, q1, q2 = q
    v0, v1, v2 = qd
    g = 0.5 * h
    a0, a1, a2 = f(q, qd)  # stage 1: (q, qd), slope (qd, a)
    p0, p1, p2 = q0 + g * v0, q1 + g * v1, q2 + g * v2
    u0, u1, u2 = v0 + g * a0, v1 + g * a1, v2 + g * a2
    b0, b1, b2 = f((p0, p1, p2), (u0, u1, u2))  # stage 2: slope (u, b)
    r0, r1, r2 = q0 + g * u0, q1 + g * u1, q2 + g * u2
    w0, w1, w2 = v0 + g * b0, v1 + g * b1, v2 + g * b2
    c0, c1, c2 = f((r0, r1, r2), (w0, w1, w2))  # stage 3: slope (w, c)
    s0, s1, s2 = q0 + h * w0, q1 + h * w1, q2 + h * w2
    z0, z1, z2 = v0 + h * c0, v1 + h * c1, v2 + h * c2
    e0, e1, e2 = f((s0, s1, s2), (z0, z1, z2))  # stage 4: slope (z, e)
    k = h / 6.0
    q_new = [q0 + k * (v0 + 2.0 * (u0 + w0) + z0), q1 + k * (v1 + 2.0 * (u1 + w1) + z1),
             q2 + k * (v2 + 2.0 * (u2 + w2) + z2)]
    v_new = [v0 + k * (a0 + 2.0 * (b0 + c0) + e0), v1 + k * (a1 + 2.0 * (b1 + c1) + e1),
             v2 + k * (a2 + 2.0 * (b2 + c2) + e2)]
    return q_new, v_new

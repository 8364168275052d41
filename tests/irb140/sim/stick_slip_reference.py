"""An independent reference of the stick-slip plant, written from the equations alone (tests only).

Nothing of :mod:`irb140.sim.plant` is used: the dynamics come from the recursive Newton-Euler
algorithm (``M`` column by column, the bias with zero acceleration), the friction law is written
here, and the integration is scipy's DOP853 at tight tolerance with its own event location.

The law, per joint i (thesis Appendix D): a moving joint feels ``F_i = Fc_i sgn(qd_i) + Fv_i qd_i``;
a joint at rest stays at rest while the friction it needs, ``f_i`` from
``M qdd + h = tau - f`` with ``qdd_i = 0``, is at most ``Fc_i``, and otherwise starts in the
direction of ``f_i`` with ``F_i = Fc_i sgn(f_i)``.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from irb140.model.newton_euler import rnea_float

#: Most events in one sample; more fail the test (a bug must not loop for ever).
MAX_EVENTS = 60
#: Most re-partitions of the joints at rest at one instant.
MAX_PARTITIONS = 8
#: Most right-hand-side evaluations of one integration between events.
MAX_RHS_CALLS = 200_000


def mass_and_bias(params, q, qd):
    """``M(q)`` from unit accelerations without gravity and velocity, and ``h = C qd + G``."""
    m = np.column_stack([rnea_float(params, q, (0.0, 0.0, 0.0), tuple(np.eye(3)[j]), gravity=0.0) for j in range(3)])
    h = np.array(rnea_float(params, q, qd, (0.0, 0.0, 0.0)))
    return m, h


def _accelerations(params, q, qd, tau, stuck, direction):
    """Accelerations and the friction the joints at rest need (zero for the moving ones)."""
    m, h = mass_and_bias(params, q, qd)
    fc, fv = np.asarray(params.coulomb), np.asarray(params.viscous)
    free = [i for i in range(3) if i not in stuck]
    friction = np.zeros(3)
    for i in free:
        # The direction it moves in over the integration (until its stop event): smooth up to the event.
        sign = direction[i] if i in direction else np.sign(qd[i])
        friction[i] = fc[i] * sign + fv[i] * qd[i]
    rhs = np.asarray(tau) - h - friction
    qdd = np.zeros(3)
    if free:
        qdd[free] = np.linalg.solve(m[np.ix_(free, free)], rhs[free])
    needed = np.zeros(3)
    for i in stuck:
        needed[i] = rhs[i] - m[i] @ qdd  # the friction torque that holds joint i
    return qdd, needed


def _partition(params, q, qd, tau, candidates, moving_direction):
    """Which joints at rest stay stuck: release the worst-overloaded one until all hold."""
    stuck = set(candidates)
    direction = dict(moving_direction)
    fc = np.asarray(params.coulomb)
    for _ in range(MAX_PARTITIONS):
        _, needed = _accelerations(params, q, qd, tau, stuck, direction)
        over = [(abs(needed[i]) / fc[i], i) for i in stuck if abs(needed[i]) > fc[i]]
        if not over:
            return stuck, direction
        _, i = max(over)
        stuck.discard(i)
        direction[i] = float(np.sign(needed[i]))
    raise AssertionError("reference: the joints at rest found no consistent partition")


#: Joint speed below which a joint counts as at rest at the start of a step (rad/s).
REST = 1e-9


def reference_step(params, q, qd, tau, dt, rtol=1e-11, atol=1e-13):
    """Advance ``(q, qd)`` over ``dt`` with ``tau`` held; returns the new ``(q, qd)``.

    Parameters
    ----------
    params : RobotParameters
        Robot (dynamics and friction coefficients).
    q, qd : array of 3
        State at the start (rad, rad/s); a joint with ``|qd| < REST`` is at rest.
    tau : array of 3
        Joint torques held over the step (N m).
    dt : float
        Step (s).
    """
    t, q, qd = 0.0, np.array(q, float), np.array(qd, float)
    # A joint creeping slower than REST (a sample that ended just as it stopped) starts at rest: its
    # stop event would otherwise sit at the interval's start, where the integrator cannot resolve it.
    qd[np.abs(qd) < REST] = 0.0
    direction = {i: float(np.sign(qd[i])) for i in range(3) if qd[i] != 0.0}
    stuck, direction = _partition(params, q, qd, tau, [i for i in range(3) if qd[i] == 0.0], direction)
    fc = np.asarray(params.coulomb)
    for _ in range(MAX_EVENTS):
        if dt - t <= 1e-15:
            return q, qd
        frozen, dirs = frozenset(stuck), dict(direction)

        calls = [0]

        def rhs(_t, y, frozen=frozen, dirs=dirs, calls=calls):
            calls[0] += 1
            if calls[0] > MAX_RHS_CALLS:  # a diverging or stiff state must fail, not crawl for ever
                raise AssertionError(f"reference: more than {MAX_RHS_CALLS} evaluations in one integration")
            qdd, _ = _accelerations(params, y[:3], y[3:], tau, frozen, dirs)
            return np.concatenate([y[3:], qdd])

        def make_event(i, frozen=frozen, dirs=dirs):
            if i in frozen:  # breaks away when the needed friction reaches Coulomb

                def ev(_t, y):
                    return fc[i] - abs(_accelerations(params, y[:3], y[3:], tau, frozen, dirs)[1][i])

                ev.direction = -1
            else:  # stops when its velocity crosses zero against its direction of motion

                def ev(_t, y):
                    return y[3 + i] * dirs.get(i, 1.0)

                ev.direction = -1
            ev.terminal = True
            return ev

        sol = solve_ivp(
            rhs,
            (t, dt),
            np.concatenate([q, qd]),
            method="DOP853",
            rtol=rtol,
            atol=atol,
            events=[make_event(i) for i in range(3)],
        )
        q, qd, t = sol.y[:3, -1].copy(), sol.y[3:, -1].copy(), float(sol.t[-1])
        for i in frozen:
            qd[i] = 0.0
        if sol.status != 1:
            continue
        hit = [i for i in range(3) if sol.t_events[i].size]
        _, needed = _accelerations(params, q, qd, tau, frozen, dirs)
        at_rest = set(frozen) - set(hit)
        for i in hit:
            if i in frozen:  # a stuck joint whose friction gave way: it starts in the direction it is pushed
                direction[i] = float(np.sign(needed[i]))
            else:  # a moving joint that stopped: it sticks or reverses, as the partition finds
                qd[i] = 0.0
                direction.pop(i, None)
                at_rest.add(i)
        stuck, direction = _partition(params, q, qd, tau, sorted(at_rest), direction)
    raise AssertionError(f"reference: more than {MAX_EVENTS} friction events in one {dt} s sample")

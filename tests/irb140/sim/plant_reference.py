"""A reference integrator of the hybrid plant on scipy's solve_ivp (tests only).

Same dynamics as :mod:`irb140.sim.plant` (it reuses its mode equations and its
mode selection), but integrated by DOP853 at tight tolerance with solve_ivp's
own event location instead of the plant's RK4 and Newton/regula-falsi.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

from irb140.sim import plant


#: Most right-hand-side evaluations of one integration between events.
MAX_RHS_CALLS = 200_000


def reference_step(config, q, qd, modes, tau, dt, rtol=1e-10, atol=1e-12, max_events=100):
    """Advance (q, qd) over dt with tau held, by solve_ivp with events.

    A joint whose holding torque sits exactly at the Coulomb level ends its
    stuck mode at once and is kept stuck (no consistent direction of motion):
    its event would recur at the same instant for ever, so after two such
    events it is held stuck for the rest of the step. More than
    ``max_events`` events in one step fail the test instead of looping.
    """
    tau = plant.saturate(config, tau)
    t, x = 0.0, np.concatenate([q, qd])
    modes = plant.settle_modes(config, x[:3], x[3:], tau)
    pinned: set[int] = set()
    repeats: dict[int, int] = {}
    for _ in range(max_events):
        if dt - t <= 1e-15:
            break
        frozen = modes

        calls = [0]

        def rhs(_t, y, calls=calls):
            calls[0] += 1
            if calls[0] > MAX_RHS_CALLS:  # a diverging or stiff state must fail, not crawl for ever
                raise AssertionError(f"reference integrator: more than {MAX_RHS_CALLS} evaluations in one step")
            qdd, _ = plant.accelerations(config, y[:3], y[3:], tau, frozen)
            return np.concatenate([y[3:], qdd])

        def make_event(i):
            def ev(_t, y):
                return 1.0 if i in pinned else plant.event_functions(config, y[:3], y[3:], tau, frozen)[i]

            ev.terminal = True
            ev.direction = -1
            return ev

        events = [make_event(i) for i in range(3)] if config.friction else None
        sol = solve_ivp(rhs, (t, dt), x, method="DOP853", rtol=rtol, atol=atol, events=events)
        x = sol.y[:, -1].copy()
        t = float(sol.t[-1])
        for i in range(3):
            if frozen[i] == 0:
                x[3 + i] = 0.0
        if sol.status == 1:
            hit = [i for i in range(3) if sol.t_events[i].size]
            _, holding = plant.accelerations(config, x[:3], x[3:], tau, frozen)
            released = {}
            for i in hit:
                if frozen[i] != 0:
                    x[3 + i] = 0.0
                else:
                    released[i] = 1 if holding[i] > 0 else -1
            modes = plant.settle_modes(config, x[:3], x[3:], tau, released, frozenset(pinned))
            for i in hit:
                if modes[i] == 0 and frozen[i] == 0:
                    repeats[i] = repeats.get(i, 0) + 1
                    if repeats[i] >= 2:
                        pinned.add(i)
    else:
        raise AssertionError(f"reference integrator: more than {max_events} events in one step")
    return x[:3], x[3:], modes

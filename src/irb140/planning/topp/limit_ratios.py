"""The ratio of every joint limit to its bound along a planned motion: the dense checks.

Independent of how a profile was planned: the profile's actual joint velocities, accelerations
and torques along the path. The velocity, acceleration, torque and tool limits' ratios are the
numeric core's (``irb_planner_ratios``); the jerk and torque-rate ones are computed here, with
jets.
"""

from __future__ import annotations

import numpy as np

from irb140.binding import core
from irb140.model.dynamics import path_dynamics, path_dynamics_rates
from irb140.path.joint_path import JointPath


def joint_ratios(
    jp: JointPath, profile, limits, s_values, derivatives: tuple | None = None, dynamics: tuple | None = None
) -> dict[str, np.ndarray]:
    """Ratio of every limit (``velocity 1`` ... ``torque 3``, ``tool speed``, ``tool acceleration``) to its bound.

    The profile's actual joint velocities ``Phi' sd``, accelerations
    ``Phi'' sd^2 + Phi' sdd`` and torques ``M qdd + C qd + G`` (plus friction
    ``F_c sgn(qd) + beta_v qd`` when the limits include it), evaluated along the
    path at once.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    profile : OptimalProfile or SplineProfile
        sd = h(s) (its ``core_profile``; under jerk or torque-rate limits an OptimalProfile).
    limits : irb140.planning.topp.optimal.PathLimits
        The limits.
    s_values : array_like
        Path coordinates.
    derivatives : tuple of ndarray, optional
        ``jp.sample3(s_values)`` (``Phi`` .. ``Phi'''``) when the caller already has them: a check
        repeated on the same points for several profiles evaluates the path once.
    dynamics : tuple of ndarray, optional
        ``path_dynamics`` at those points (``alpha``, ``beta``, ``gamma``), likewise.

    Returns
    -------
    dict of str to ndarray
        One array of ratios (1 means at the limit) per limit and joint.
    """
    names, table = ratio_table(jp, profile, limits, s_values, derivatives, dynamics)
    return dict(zip(names, table))


def ratio_table(
    jp: JointPath,
    profile,
    limits,
    s_values,
    derivatives: tuple | None = None,
    dynamics: np.ndarray | tuple | None = None,
) -> tuple[list[str], np.ndarray]:
    """:func:`joint_ratios` as one array: the limits' names and their ratios, shape (limits, n);
    ``dynamics`` may be the three coefficients stacked (3, n, 3)."""
    s = np.ascontiguousarray(np.atleast_1d(np.asarray(s_values, dtype=float)))
    rates = getattr(limits, "qddd_max", None) is not None or getattr(limits, "taud_max", None) is not None
    if derivatives is None:
        derivatives = jp.sample3(s) if rates else jp.sample(s)
    q, dq, ddq = derivatives[:3]
    if limits.tau_max is not None and dynamics is None:
        dynamics = path_dynamics(jp.params, q, dq, ddq)
    speed, accel = getattr(limits, "tool_speed_max", None), getattr(limits, "tool_acceleration_max", None)
    tool = speed is not None or accel is not None
    _, dp, ddp = jp.path.derivatives_batch(s) if tool else (None, None, None)
    names = [f"velocity {j + 1}" for j in range(3)]
    names += [f"acceleration {j + 1}" for j in range(3)] if limits.qdd_max is not None else []
    names += [f"torque {j + 1}" for j in range(3)] if limits.tau_max is not None else []
    names += (["tool speed"] if speed is not None else []) + (["tool acceleration"] if accel is not None else [])
    table = np.empty((len(names), len(s)))
    friction = limits.tau_max is not None and limits.friction
    doubles = np.ascontiguousarray
    stacked = None if dynamics is None else (dynamics if isinstance(dynamics, np.ndarray) else np.stack(dynamics))
    core.ratios(
        profile.core_profile,
        s,
        doubles(dq, dtype=float),
        doubles(ddq, dtype=float),
        None if stacked is None else doubles(stacked, dtype=float),
        jp.params.coulomb if friction else None,
        jp.params.viscous,
        limits.qd_max,
        limits.qdd_max,
        limits.tau_max,
        None if dp is None else doubles(dp),
        None if ddp is None else doubles(ddp),
        speed,
        accel,
        table,
    )
    if rates:
        h, sdd = profile.state(s)
        extra = _rate_ratios(jp, profile, limits, s, h, sdd, derivatives)
        names += list(extra)
        table = np.vstack([table] + [v[None, :] for v in extra.values()])
    return names, table


def _rate_ratios(jp: JointPath, profile, limits, s, h, sdd, derivatives) -> dict[str, np.ndarray]:
    """``jerk j`` and ``torque rate j``: ``qddd = Phi' sddd + 3 Phi'' sd sdd + Phi''' sd^3`` and
    ``tau_dot = alpha' sd sdd + alpha sddd + beta' sd^3 + 2 beta sd sdd + gamma' sd`` (+ ``beta_v qdd``)."""
    q, dq, ddq, dddq = derivatives
    sddd = np.asarray(profile.jerk(s), dtype=float)
    hs = (h * sdd)[:, None]
    h3 = (h**3)[:, None]
    out = {}
    if limits.qddd_max is not None:
        jerk = dq * sddd[:, None] + 3.0 * ddq * hs + dddq * h3
        out |= {f"jerk {j + 1}": np.abs(jerk[:, j]) / limits.qddd_max[j] for j in range(3)}
    if limits.taud_max is not None:
        (alpha, dalpha), (beta, dbeta), (_, dgamma) = path_dynamics_rates(jp.params, q, dq, ddq, dddq)
        rate = dalpha * hs + alpha * sddd[:, None] + dbeta * h3 + 2.0 * beta * hs + dgamma * h[:, None]
        if limits.friction:
            rate = rate + np.asarray(jp.params.viscous) * (ddq * (h * h)[:, None] + dq * sdd[:, None])
        out |= {f"torque rate {j + 1}": np.abs(rate[:, j]) / limits.taud_max[j] for j in range(3)}
    return out


def constraint_ratios(jp: JointPath, profile, limits, s_values) -> dict[str, float]:
    """Largest ratio of each limit family (``velocity``, ``acceleration``, ``torque``, and ``tool speed``,
    ``tool acceleration`` where the limits have them) on path coordinates.

    See :func:`joint_ratios`; 1 means at the limit, families without a limit give 0.
    """
    out = {"velocity": 0.0, "acceleration": 0.0, "torque": 0.0}
    for name, values in joint_ratios(jp, profile, limits, s_values).items():
        family = name[:-2] if name[-1].isdigit() else name  # "velocity 2" -> "velocity"; "tool speed"
        out[family] = max(out.get(family, 0.0), float(np.max(values)))
    return out


def binding_constraints(jp: JointPath, profile, limits, tight: float = 1e-2) -> list[dict]:
    """Runs of path where one limit is active: ``[{"constraint", "s_from", "s_to"}]``.

    On each interval the limit with the largest ratio over nine interior points
    (this interval's own constant sdd) is active when within ``tight`` of 1;
    consecutive intervals with the same active limit form a run (``none`` where
    no limit is active).

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    profile : OptimalProfile
        The profile.
    limits : irb140.planning.topp.optimal.PathLimits
        The limits it was planned for.
    tight : float
        Ratio distance from 1 within which a limit counts as active.

    Returns
    -------
    list of dict
        Runs in path order, with ``s_from``, ``s_to`` in path units.
    """
    grid = np.asarray(profile.grid)
    n = len(grid) - 1
    offsets = np.linspace(0.0, 1.0, 11)[1:-1]
    s = (grid[:-1, None] + np.diff(grid)[:, None] * offsets[None, :]).ravel()
    ratios = joint_ratios(jp, profile, limits, s)
    names = list(ratios)
    best = np.stack([ratios[k].reshape(n, -1).max(axis=1) for k in names])  # (limits, n)
    which, value = np.argmax(best, axis=0), np.max(best, axis=0)
    runs: list[dict] = []
    for i in range(n):
        label = names[which[i]] if value[i] >= 1.0 - tight else "none"
        if runs and runs[-1]["constraint"] == label:
            runs[-1]["s_to"] = float(grid[i + 1])
        else:
            runs.append({"constraint": label, "s_from": float(grid[i]), "s_to": float(grid[i + 1])})
    return runs

"""The ratio of every joint limit to its bound along a planned motion: the dense checks.

Independent of how a profile was planned: the profile's actual joint velocities, accelerations
and torques along the path, evaluated with the vectorised path and dynamics.
"""

from __future__ import annotations

import numpy as np

from irb140.model.dynamics import path_dynamics, path_dynamics_rates
from irb140.path.joint_path import JointPath


def joint_ratios(jp: JointPath, profile, limits, s_values, derivatives: tuple | None = None,
                 dynamics: tuple | None = None) -> dict[str, np.ndarray]:
    """Ratio of every limit (``velocity 1`` ... ``torque 3``, ``tool speed``, ``tool acceleration``) to its bound.

    The profile's actual joint velocities ``Phi' sd``, accelerations
    ``Phi'' sd^2 + Phi' sdd`` and torques ``M qdd + C qd + G`` (plus friction
    ``F_c sgn(qd) + beta_v qd`` when the limits include it), evaluated along the
    path at once.

    Parameters
    ----------
    jp : JointPath
        Phi(s).
    profile : OptimalProfile or profile with ``__call__`` and ``derivative``
        sd = h(s).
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
    s = np.atleast_1d(np.asarray(s_values, dtype=float))
    if derivatives is None:
        rates = getattr(limits, "qddd_max", None) is not None or getattr(limits, "taud_max", None) is not None
        derivatives = jp.sample3(s) if rates else jp.sample(s)
    q, dq, ddq = derivatives[:3]
    if hasattr(profile, "state"):  # an OptimalProfile: h and sdd of the interval holding s, at once
        h, sdd = profile.state(s)
    elif hasattr(profile, "acceleration"):
        h, sdd = np.asarray(profile(s), dtype=float), profile.acceleration(s)
    else:
        h = np.asarray(profile(s), dtype=float)
        with np.errstate(invalid="ignore"):
            sdd = np.where(h > 0.0, np.asarray(profile.derivative(s)) * h, 0.0)
    qd = dq * h[:, None]
    qdd = ddq * (h * h)[:, None] + dq * sdd[:, None]
    out = {f"velocity {j + 1}": np.abs(qd[:, j]) / limits.qd_max[j] for j in range(3)}
    if limits.qdd_max is not None:
        out |= {f"acceleration {j + 1}": np.abs(qdd[:, j]) / limits.qdd_max[j] for j in range(3)}
    if limits.tau_max is not None:
        alpha, beta, gamma = dynamics if dynamics is not None else path_dynamics(jp.params, q, dq, ddq)
        tau = alpha * sdd[:, None] + beta * (h * h)[:, None] + gamma  # M qdd + C qd + G, eq. (4.63)
        if limits.friction:  # Coulomb with the sign of the motion (also its limit at rest, h -> 0+)
            tau = tau + np.asarray(jp.params.coulomb) * np.sign(dq) + np.asarray(jp.params.viscous) * qd
        out |= {f"torque {j + 1}": np.abs(tau[:, j]) / limits.tau_max[j] for j in range(3)}
    if getattr(limits, "tool_speed_max", None) is not None or getattr(limits, "tool_acceleration_max", None) is not None:
        _, dp, ddp = jp.path.derivatives_batch(s)
        if limits.tool_speed_max is not None:
            out["tool speed"] = np.linalg.norm(dp, axis=1) * h / limits.tool_speed_max
        if limits.tool_acceleration_max is not None:
            accel = dp * sdd[:, None] + ddp * (h * h)[:, None]  # p_ddot = p' sdd + p'' sd^2
            out["tool acceleration"] = np.linalg.norm(accel, axis=1) / limits.tool_acceleration_max
    if getattr(limits, "qddd_max", None) is not None or getattr(limits, "taud_max", None) is not None:
        out |= _rate_ratios(jp, profile, limits, s, h, sdd, derivatives)
    return out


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

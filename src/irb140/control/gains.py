"""Feedback gains by discrete LQR on the sampled error dynamics (python-control).

The thesis does not state its gains (erratum 7). With the feed-forward of
(5.9) cancelling the model and the feedback shaped by the model's inertia
(:mod:`irb140.control.controllers`), every joint's tracking error obeys
``y'' = v``, a unit double integrator, wherever the arm is. The torque is
computed from the sample at t_k and held for 4 ms, so the design
discretises it with a zero-order hold (``control.c2d``), adds the integral
``xi_{k+1} = xi_k + dt y_k`` and solves a discrete LQR (``control.dlqr``)
with Bryson weights: an error of ``y_max`` rad, an error rate of ``yd_max``
rad/s, an integral of ``xi_max`` rad s and a feedback acceleration of
``a_max`` rad/s^2 cost the same. One design serves every joint and every
path (:func:`feedback_design`).

For a Jacobi master, whose controller output acts one step later, the design
is made on the system augmented with the command in flight,
``z = (y, y', xi, v_k)`` with input ``v_{k+1}``: it then feeds back the
previous command too (``wu``). Its weights accept errors 1.7 times larger
(``y_max`` 0.05 mrad, ``xi_max`` 1 µrad s): with the Gauss–Seidel weights the
delayed loop's spectral radius reaches 1.19 under the rated 6 kg payload, with
these 0.97.

:func:`lqr_gains` is the earlier per-joint design of constant diagonal gains
on ``m_i y'' = u`` (``m_i`` the mean of ``M_ii`` along a plan), kept for the
PD controller and to show why the coupled arm needs the shaped design
(:mod:`irb140.control.stability`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from irb140.control.controllers import TIMINGS, FeedbackGains, Gains
from irb140.errors import IRB140Error
from irb140.planning.plans import Plan


@dataclass(frozen=True)
class FeedbackWeights:
    """Bryson weights of the shaped (unit-inertia) design.

    Attributes
    ----------
    y_max : float
        Acceptable position error (rad).
    yd_max : float
        Acceptable velocity error (rad/s).
    xi_max : float
        Acceptable integral of the position error (rad s).
    a_max : float
        Acceptable feedback acceleration (rad/s^2).
    """

    y_max: float = 3e-5
    yd_max: float = 2e-2
    xi_max: float = 5e-7
    a_max: float = 2.0

    def __post_init__(self) -> None:
        for name in ("y_max", "yd_max", "xi_max", "a_max"):
            value = getattr(self, name)
            if not (isinstance(value, (int, float)) and value > 0.0 and np.isfinite(value)):
                raise IRB140Error(f"LQR weight {name} must be a positive number, got {value!r}")


@dataclass(frozen=True)
class FeedbackDesign:
    """Result of :func:`feedback_design`.

    Attributes
    ----------
    gains : FeedbackGains
        Lp (1/s^2), Ld (1/s), Li (1/s^3), Lu, for every joint.
    poles : tuple of complex
        Closed-loop poles of the sampled unit-inertia error dynamics (z-plane).
    dt : float
        Sample time (s).
    weights : FeedbackWeights
        The weights used.
    """

    gains: FeedbackGains
    poles: tuple[complex, ...]
    dt: float
    weights: FeedbackWeights

    def continuous_poles(self) -> tuple[complex, ...]:
        """The poles mapped to the s-plane, ``ln(z) / dt`` (1/s); poles at z = 0 are dropped."""
        return tuple(complex(np.log(z) / self.dt) for z in self.poles if abs(z) > 1e-12)


#: Default weights per master timing. Under Jacobi timing the torque acts one step late, which
#: costs phase margin: with the Gauss–Seidel weights the delayed loop would go unstable with
#: the rated 6 kg payload (its inertia gain 0.35 in the joint-3 direction), so the Jacobi
#: design accepts three times larger errors (stable for inertia gains 0.3 to 1.5).
DEFAULT_WEIGHTS = {
    "gauss-seidel": FeedbackWeights(),
    "jacobi": FeedbackWeights(y_max=5e-5, yd_max=2e-2, xi_max=1e-6, a_max=2.0),
}


def position_filter_gain(dt: float, noise_q: float, noise_qd: float) -> float:
    """Steady-state Kalman gain of the position filter of :func:`irb140.control.controllers.orbital_torque`.

    Each joint angle is a random walk driven by the measured velocity: over a
    step it moves by ``dt`` times the mean of two velocity readings, whose
    noise gives the walk a variance ``dt^2 noise_qd^2 / 2``; the angle is
    measured with variance ``noise_q^2``. ``control.dlqe`` gives the gain.

    Parameters
    ----------
    dt : float
        Sample time (s).
    noise_q : float
        Standard deviation of the measured angle (rad); 0 gives 1 (no filtering).
    noise_qd : float
        Standard deviation of the measured velocity (rad/s).

    Returns
    -------
    float
        L in (0, 1].
    """
    if not (noise_q >= 0.0 and noise_qd >= 0.0 and np.isfinite(noise_q) and np.isfinite(noise_qd)):
        raise IRB140Error(f"filter noise levels must be non-negative, got {noise_q!r}, {noise_qd!r}")
    if noise_q == 0.0:
        return 1.0
    walk = max((dt * noise_qd) ** 2 / 2.0, 1e-30)
    # The estimate after the measurement: x+ = (1 - L) x- + L y, L = P-/(P- + R), from the
    # predictor gain K = A L of dlqe (A = 1).
    import control  # imported here: it takes a second

    k, p_pred, _ = control.dlqe(np.eye(1), np.eye(1), np.eye(1), np.array([[walk]]), np.array([[noise_q**2]]))
    return float(p_pred[0, 0] / (p_pred[0, 0] + noise_q**2))


def unit_error_dynamics(dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Sampled ``y'' = v`` with a zero-order hold, augmented with ``xi_{k+1} = xi_k + dt y_k``.

    Returns
    -------
    a : ndarray, shape (3, 3)
        State ``(y, y', xi)`` transition.
    b : ndarray, shape (3, 1)
        Input ``v`` (rad/s^2).
    """
    import control  # imported here: it takes a second

    plant = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0]], np.eye(2), np.zeros((2, 1)))
    sampled = control.c2d(plant, dt, method="zoh")
    a = np.zeros((3, 3))
    a[:2, :2] = sampled.A
    a[2, 0], a[2, 2] = dt, 1.0
    b = np.zeros((3, 1))
    b[:2, 0] = sampled.B[:, 0]
    return a, b


def feedback_design(
    dt: float,
    weights: FeedbackWeights | None = None,
    timing: str = "gauss-seidel",
    integral_max: float = 200.0,
    tangential_max: float = 100.0,
    noise_q: float = 1e-4,
    noise_qd: float = 1e-2,
) -> FeedbackDesign:
    """Discrete LQR feedback of the shaped orbital law, for a master timing.

    Parameters
    ----------
    dt : float
        Sample time (s).
    weights : FeedbackWeights, optional
        Bryson weights (default: :data:`DEFAULT_WEIGHTS` of the timing).
    timing : {"gauss-seidel", "jacobi"}
        Gauss–Seidel: the torque acts over the sample's own interval; Jacobi:
        one interval later (the design includes the command in flight).
    integral_max, tangential_max : float
        Passed to :class:`FeedbackGains` (rad/s^2, m/s^2).
    noise_q, noise_qd : float
        Encoder noise the position filter is designed for (rad, rad/s);
        ``noise_q = 0`` turns the filter off (:func:`position_filter_gain`).

    Returns
    -------
    FeedbackDesign
    """
    if not (dt > 0.0 and np.isfinite(dt)):
        raise IRB140Error(f"sample time must be positive, got {dt!r}")
    if timing not in TIMINGS:
        raise IRB140Error(f"timing {timing!r}: must be one of {', '.join(TIMINGS)}")
    weights = weights or DEFAULT_WEIGHTS[timing]
    a, b = unit_error_dynamics(dt)
    q = np.diag([1.0 / weights.y_max**2, 1.0 / weights.yd_max**2, 1.0 / weights.xi_max**2])
    r = np.array([[1.0 / weights.a_max**2]])
    import control  # imported here: it takes a second

    if timing == "gauss-seidel":
        k, _, eig = control.dlqr(a, b, q, r)
        wp, wd, wi, wu = float(k[0, 0]), float(k[0, 1]), float(k[0, 2]), 0.0
    else:
        az = np.zeros((4, 4))
        az[:3, :3], az[:3, 3:] = a, b
        bz = np.array([[0.0], [0.0], [0.0], [1.0]])
        qz = np.zeros((4, 4))
        qz[:3, :3] = q
        k, _, eig = control.dlqr(az, bz, qz, r)
        wp, wd, wi, wu = float(k[0, 0]), float(k[0, 1]), float(k[0, 2]), float(k[0, 3])
    gains = FeedbackGains((wp,) * 3, (wd,) * 3, (wi,) * 3, (wu,) * 3, timing, integral_max, tangential_max,
                          position_filter_gain(dt, noise_q, noise_qd))
    return FeedbackDesign(gains, tuple(complex(e) for e in eig), dt, weights)


@dataclass(frozen=True)
class Weights:
    """Bryson weights of the LQR design.

    Attributes
    ----------
    y_max : float
        Acceptable position error (rad).
    yd_max : float
        Acceptable velocity error (rad/s).
    tau_max : float
        Acceptable feedback torque (N m).
    """

    y_max: float = 2e-4
    yd_max: float = 2e-2
    tau_max: float = 10.0

    def __post_init__(self) -> None:
        for name in ("y_max", "yd_max", "tau_max"):
            if not getattr(self, name) > 0.0:
                raise IRB140Error(f"LQR weight {name} must be positive, got {getattr(self, name)!r}")


@dataclass(frozen=True)
class GainDesign:
    """Result of :func:`lqr_gains`.

    Attributes
    ----------
    gains : Gains
        Kp (N m/rad), Kd (N m s/rad).
    inertia : tuple of 3 float
        Design inertias m_i (kg m^2).
    poles : tuple of 3 pairs of complex
        Closed-loop poles of each joint's sampled error dynamics (z-plane).
    dt : float
        Sample time (s).
    """

    gains: Gains
    inertia: tuple[float, float, float]
    poles: tuple[tuple[complex, complex], ...]
    dt: float

    def continuous_poles(self) -> tuple[tuple[complex, complex], ...]:
        """The poles mapped to the s-plane, ``ln(z) / dt`` (1/s)."""
        return tuple(tuple(complex(np.log(z) / self.dt) for z in pair) for pair in self.poles)  # type: ignore[misc]


def lqr_gains(inertia, dt: float, weights: Weights = Weights()) -> GainDesign:
    """Per-joint discrete LQR gains for ``m_i y'' = v_i`` sampled with a zero-order hold.

    Parameters
    ----------
    inertia : sequence of 3 float
        Design inertias (kg m^2), positive.
    dt : float
        Sample time (s).
    weights : Weights
        Bryson weights.

    Returns
    -------
    GainDesign
    """
    if not dt > 0.0:
        raise IRB140Error(f"sample time must be positive, got {dt!r}")
    kp, kd, poles = [], [], []
    q_mat = np.diag([1.0 / weights.y_max**2, 1.0 / weights.yd_max**2])
    r_mat = np.array([[1.0 / weights.tau_max**2]])
    import control  # imported here: it takes a second

    for m in inertia:
        if not m > 0.0:
            raise IRB140Error(f"design inertia must be positive, got {m!r}")
        plant = control.ss([[0.0, 1.0], [0.0, 0.0]], [[0.0], [1.0 / m]], np.eye(2), np.zeros((2, 1)))
        sampled = control.c2d(plant, dt, method="zoh")
        k, _, eig = control.dlqr(sampled.A, sampled.B, q_mat, r_mat)
        kp.append(float(k[0, 0]))
        kd.append(float(k[0, 1]))
        poles.append(tuple(complex(e) for e in eig))
    return GainDesign(Gains(tuple(kp), tuple(kd)), tuple(float(m) for m in inertia), tuple(poles), dt)  # type: ignore[arg-type]


def design_inertia(plan: Plan, samples: int = 101) -> tuple[float, float, float]:
    """Mean of the diagonal of M(q) along every segment of a plan (kg m^2)."""
    from irb140.model.dynamics import mass_matrix

    values = []
    for seg in plan.segments:
        for s in np.linspace(seg.segment.s_start, seg.segment.s_end, samples):
            m = mass_matrix(seg.joint_path.params, seg.joint_path.q(float(s)))
            values.append([m[0][0], m[1][1], m[2][2]])
    mean = np.mean(values, axis=0)
    return (float(mean[0]), float(mean[1]), float(mean[2]))


def gains_for_plan(plan: Plan, dt: float, weights: Weights = Weights()) -> GainDesign:
    """LQR gains designed on the mean inertias along a plan's paths."""
    return lqr_gains(design_inertia(plan), dt, weights)


#: Largest spectral radius a design may have along its plan.
MAX_SPECTRAL_RADIUS = 0.9


def pd_gains_for_plan(plan: Plan, dt: float, weights: Weights = Weights(), max_radius: float = MAX_SPECTRAL_RADIUS,
                      samples: int = 31) -> GainDesign:
    """Constant diagonal PD gains that keep the coupled arm's sampled loop stable along a plan.

    A per-joint LQR on the mean inertias (:func:`gains_for_plan`) ignores the
    coupling of M (``M_23`` reaches 1.8 ``M_33`` on hc): its coupled loop can
    be unstable. This design over the path's range halves the design
    inertias until the linearised loop of PD with gravity compensation
    (:func:`irb140.control.stability.along_plan`) has a spectral radius of at most
    ``max_radius`` at every point.

    Parameters
    ----------
    plan : Plan
        The motion.
    dt : float
        Sample time (s).
    weights : Weights
        Bryson weights of the per-joint design.
    max_radius : float
        Spectral radius to stay within.
    samples : int
        Points per segment at which the loop is checked.

    Returns
    -------
    GainDesign
        The gains, with the scaled design inertias.

    Raises
    ------
    IRB140Error
        If no scale down to 1/64 keeps the loop within ``max_radius``.
    """
    from irb140.control.stability import along_plan, pd_law

    base = design_inertia(plan)
    params = plan.segments[0].joint_path.params
    scale = 1.0
    while scale >= 1.0 / 64.0:
        design = lqr_gains([m * scale for m in base], dt, weights)
        report = along_plan(plan, pd_law(params, design.gains), dt, samples=samples)
        if report.max_radius <= max_radius:
            return design
        scale *= 0.5
    raise IRB140Error(f"no diagonal PD design keeps the spectral radius below {max_radius} along the plan")

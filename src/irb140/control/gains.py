"""Feedback gains by discrete LQR on the sampled error dynamics (python-control).

The thesis does not state its gains (erratum 7). With the feed-forward of
(5.9) cancelling the model and the feedback shaped by the model's inertia
(:mod:`irb140.control.controllers`), every joint's tracking error obeys
``y'' = v``, a unit double integrator, wherever the arm is. The torque is
held for 4 ms, so the design discretises it with a zero-order hold
(``control.c2d``), adds the integral ``xi_{k+1} = xi_k + dt y_k`` and solves a
discrete LQR (``control.dlqr``) with Bryson weights: an error of ``y_max`` rad,
an error rate of ``yd_max`` rad/s, an integral of ``xi_max`` rad s and a
feedback acceleration of ``a_max`` rad/s^2 cost the same. One design serves
every joint and every path (:func:`feedback_design`).

The loop's delay. A torque computed from a measurement acts ``D`` samples
later (``D`` = 1 under a Jacobi master, plus the measurement's own delay).
The law predicts the error over those ``D`` samples with the unit model and
the commands in flight (a state predictor, as in a Smith predictor; the
optimal LQR of the delayed system is the undelayed LQR gain applied to that
prediction, K. J. Åström and B. Wittenmark, *Computer-Controlled Systems*,
3rd ed., 1997, section 11.4). With the delay as declared the loop then has the
undelayed design's poles and ``D`` poles at zero. An undeclared sample more
(a host running Jacobi while the package says Gauss–Seidel, a sensor delay
nobody set) is not predicted, and a fast design loses its stability to it
(the 4 ms design of today's weights: spectral radius 1.35 with one sample
more). The default design is therefore the LQR of :data:`DEFAULT_WEIGHTS`
slowed in time by a factor ``b <= 1`` (``y_max / b^2``, ``yd_max / b``,
``xi_max / b^3``), ``b`` the largest for which the unit loop's spectral
radius stays within :data:`ROBUST_RADIUS` for the declared delay with the
inertia misjudged by the factors :data:`INERTIA_GAINS`, and for one sample
more (:func:`delay_scale`, :func:`unit_loop`).

:func:`lqr_gains` is the earlier per-joint design of constant diagonal gains
on ``m_i y'' = u`` (``m_i`` the mean of ``M_ii`` along a plan), kept for the
PD controller and to show why the coupled arm needs the shaped design
(:mod:`irb140.control.stability`).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from irb140.control.controllers import MAX_DELAY_STEPS, TIMINGS, FeedbackGains, Gains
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


#: The undelayed design's weights (scaled in time for a loop delay by :func:`delay_scale`).
DEFAULT_WEIGHTS = FeedbackWeights()

#: How much slower than the design itself the loop may decay with the inertia misjudged or
#: one sample more of delay: its spectral radius at most the design's own to this power.
ROBUST_DECAY = 0.5

#: Ratios of the true to the modelled inertia the design must stay stable for at the declared
#: delay (the payload fit brings an unknown payload back to 1 within a few samples).
INERTIA_GAINS = (0.5, 1.0, 1.5)


def unit_loop(gain: np.ndarray, dt: float, declared: int, actual: int, inertia_gain: float = 1.0) -> np.ndarray:
    """Transition of the sampled unit loop with a predicting law: the design model's closed loop.

    The plant ``e_{n+1} = A e_n + g B u_n`` (:func:`unit_error_dynamics`, ``e = (y, y', xi)``,
    ``g`` the inertia gain) is driven by ``u_n = -K e^``, where ``e^`` is the error predicted
    ``declared`` samples ahead of the measurement ``e_{n - actual}`` with the commands
    ``u_{n-1}, ..., u_{n-declared}``.

    Parameters
    ----------
    gain : ndarray, shape (1, 3)
        ``K = (Lp, Ld, Li)``.
    dt : float
        Sample time (s).
    declared, actual : int
        The delay the law predicts over, and the loop's true delay (samples).
    inertia_gain : float
        True over modelled inertia.

    Returns
    -------
    ndarray
        Square transition of ``(e_n, ..., e_{n-actual}, u_{n-1}, ..., u_{n-declared})``.
    """
    a, b = unit_error_dynamics(dt)
    n_e, n_u = 3 * (actual + 1), declared
    row = np.zeros(n_e + n_u)
    row[3 * actual : 3 * actual + 3] = -(gain @ np.linalg.matrix_power(a, declared))[0]
    for j in range(1, declared + 1):
        row[n_e + j - 1] = -(gain @ np.linalg.matrix_power(a, j - 1) @ b)[0, 0]
    out = np.zeros((n_e + n_u, n_e + n_u))
    out[0:3, 0:3] = a
    out[0:3, :] += inertia_gain * b @ row[None, :]
    for i in range(1, actual + 1):
        out[3 * i : 3 * i + 3, 3 * (i - 1) : 3 * i] = np.eye(3)
    if n_u:
        out[n_e, :] = row
        for j in range(1, n_u):
            out[n_e + j, n_e + j - 1] = 1.0
    return out


@functools.lru_cache(maxsize=256)
def _lqr(dt: float, weights: FeedbackWeights) -> tuple[np.ndarray, np.ndarray]:
    """The discrete LQR gain ``(1, 3)`` and closed-loop poles of the unit model (remembered per
    process, read-only: every run of a study designs the same loop)."""
    import control  # imported here: it takes a second

    a, b = unit_error_dynamics(dt)
    q = np.diag([1.0 / weights.y_max**2, 1.0 / weights.yd_max**2, 1.0 / weights.xi_max**2])
    r = np.array([[1.0 / weights.a_max**2]])
    k, _, eig = control.dlqr(a, b, q, r)
    k, eig = np.array(k), np.array(eig)
    k.setflags(write=False)
    eig.setflags(write=False)
    return k, eig


def slowed(weights: FeedbackWeights, scale: float) -> FeedbackWeights:
    """The weights of a design slowed in time by ``scale`` <= 1 (its poles' frequencies times ``scale``)."""
    return FeedbackWeights(weights.y_max / scale**2, weights.yd_max / scale, weights.xi_max / scale**3, weights.a_max)


def robust_decay(gain: np.ndarray, dt: float, delay: int) -> float:
    """How fast the unit loop still decays, relative to the design: ``log(rho) / log(rho_0)``, with
    ``rho`` the largest spectral radius for ``delay`` as declared (inertia misjudged by
    :data:`INERTIA_GAINS`) and with one undeclared sample more (the inertia right), ``rho_0``
    the design's own (1: as fast, 0: not at all, negative: unstable)."""
    a, b = unit_error_dynamics(dt)
    own = max(abs(np.linalg.eigvals(a - b @ gain)))
    radii = [max(abs(np.linalg.eigvals(unit_loop(gain, dt, delay, delay, g)))) for g in INERTIA_GAINS]
    radii.append(max(abs(np.linalg.eigvals(unit_loop(gain, dt, delay, delay + 1)))))
    return float(np.log(max(radii)) / np.log(own))


@functools.lru_cache(maxsize=64)
def delay_scale(dt: float, delay: int, weights: FeedbackWeights = DEFAULT_WEIGHTS) -> float:
    """The largest time scale ``b`` in (0, 1] of ``weights`` whose design keeps
    :func:`robust_decay` at least :data:`ROBUST_DECAY` (bisection, to 0.1 %).

    Raises
    ------
    IRB140Error
        If even ``b = 1/64`` does not.
    """

    def ok(scale: float) -> bool:
        return robust_decay(_lqr(dt, slowed(weights, scale))[0], dt, delay) >= ROBUST_DECAY

    if ok(1.0):
        return 1.0
    lo, hi = 1.0 / 64.0, 1.0
    if not ok(lo):
        raise IRB140Error(f"no slowed design keeps a loop delay of {delay} samples stable with one sample more")
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if ok(mid) else (lo, mid)
    return lo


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
    delay_steps: int = 0,
    integral_max: float = 200.0,
    tangential_max: float = 100.0,
    noise_q: float = 1e-4,
    noise_qd: float = 1e-2,
    tau_max=None,
) -> FeedbackDesign:
    """Discrete LQR feedback of the shaped orbital law for a loop delay.

    The law predicts the error over the loop's delay
    (:func:`irb140.control.controllers.orbital_torque`), so the gains are those of the
    undelayed loop; by default slowed for that delay (:func:`delay_scale`) so that one
    undeclared sample more keeps it stable.

    Parameters
    ----------
    dt : float
        Sample time (s).
    weights : FeedbackWeights, optional
        Bryson weights, used as given (default: :data:`DEFAULT_WEIGHTS` slowed by
        :func:`delay_scale` for the loop's delay).
    timing : {"gauss-seidel", "jacobi"}
        Gauss–Seidel: the torque acts over the sample's own interval; Jacobi: one interval later.
    delay_steps : int
        Whole samples by which the measurement is late.
    integral_max, tangential_max : float
        Passed to :class:`FeedbackGains` (rad/s^2, m/s^2).
    noise_q, noise_qd : float
        Encoder noise the position filter is designed for (rad, rad/s);
        ``noise_q = 0`` turns the filter off (:func:`position_filter_gain`).
    tau_max : sequence of 3 float, optional
        Actuator limits the command is saturated at (N m).

    Returns
    -------
    FeedbackDesign
    """
    if not (dt > 0.0 and np.isfinite(dt)):
        raise IRB140Error(f"sample time must be positive, got {dt!r}")
    if timing not in TIMINGS:
        raise IRB140Error(f"timing {timing!r}: must be one of {', '.join(TIMINGS)}")
    if isinstance(delay_steps, bool) or not isinstance(delay_steps, int) or not 0 <= delay_steps <= MAX_DELAY_STEPS:
        raise IRB140Error(
            f"delay_steps = {delay_steps!r}: must be a whole number of samples from 0 to {MAX_DELAY_STEPS}"
        )
    delay = TIMINGS.index(timing) + delay_steps
    if weights is None:
        weights = slowed(DEFAULT_WEIGHTS, delay_scale(float(dt), delay))
    k, eig = _lqr(dt, weights)
    wp, wd, wi = float(k[0, 0]), float(k[0, 1]), float(k[0, 2])
    gains = FeedbackGains(
        (wp,) * 3,
        (wd,) * 3,
        (wi,) * 3,
        timing,
        delay_steps,
        integral_max,
        tangential_max,
        position_filter_gain(dt, noise_q, noise_qd),
        tau_max,
    )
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


#: Largest spectral radius a design may have along its plan (a PD design slow enough to keep a
#: margin for one sample of delay decays more slowly than 0.9 per step on hc).
MAX_SPECTRAL_RADIUS = 0.95
#: ... and with one sample of delay it was not designed for (a Jacobi master, a sensor's delay).
PD_RADIUS_ONE_MORE = 0.98


@functools.lru_cache(maxsize=32)
def pd_gains_for_plan(
    plan: Plan, dt: float, weights: Weights = Weights(), max_radius: float = MAX_SPECTRAL_RADIUS, samples: int = 31
) -> GainDesign:
    """Constant diagonal PD gains that keep the coupled arm's sampled loop stable along a plan.

    A per-joint LQR on the mean inertias (:func:`gains_for_plan`) ignores the
    coupling of M (``M_23`` reaches 1.8 ``M_33`` on hc): its coupled loop can
    be unstable. This design over the path's range halves the design
    inertias until the linearised loop of PD with gravity compensation
    (:func:`irb140.control.stability.along_plan`) has a spectral radius of at most
    ``max_radius`` at every point. A process remembers the designs of its last plans (a study
    runs one plan under many perturbations).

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
        law = pd_law(params, design.gains)
        if (
            along_plan(plan, law, dt, samples=samples).max_radius <= max_radius
            and along_plan(plan, law, dt, samples=samples, delay=1).max_radius <= PD_RADIUS_ONE_MORE
        ):
            return design
        scale *= 0.5
    raise IRB140Error(
        f"no diagonal PD design keeps the spectral radius below {max_radius} along the plan "
        f"(and below {PD_RADIUS_ONE_MORE} with one sample of delay)"
    )

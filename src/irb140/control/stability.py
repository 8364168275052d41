"""Local stability of the sampled closed loop along a planned path.

At a point of the path the reference is ``(q*, qd*, qdd*) = (Phi, Phi' sd,
Phi'' sd^2 + Phi' sdd)``. For small deviations ``x = (q - q*, qd - qd*)``
the loop is linear:

* the plant, ``qdd = M(q)^-1 (tau - C(q, qd) qd - G(q) - beta qd)`` with the
  torque held over the step, is linearised about the reference at the torque
  that keeps it there (central differences of the generated dynamics; the
  Coulomb term is constant away from zero velocity) and sampled with a
  zero-order hold (``scipy.signal.cont2discrete``): ``x_{k+1} = A x_k + B tau_k``;
* the control law, with its memory ``c`` (the integral and the last command
  of the orbital law), is linearised the same way around the reference,
  by central differences of the law's own code: ``tau_k = T_x x_k + T_c c_k``,
  ``c_{k+1} = C_x x_k + C_c c_k``;
* under a Gauss–Seidel master the torque acts at once; under a Jacobi master
  one step later (the state gains the torque in flight).

The reference is held: the motion generator's phase window makes it follow
the planned time law for small deviations (without it, a deviation along the
path is neutral, an eigenvalue 1, which says nothing about stability). The
spectral radius of the closed-loop transition is the factor by which the
slowest mode shrinks per 4 ms step; below 1 the loop is locally stable.
"""

from __future__ import annotations

import dataclasses
import functools
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from irb140.control.controllers import TIMINGS, ControllerState, FeedbackGains, Gains, orbital_torque, pd_gravity_torque
from irb140.errors import IRB140Error
from irb140.model import dynamics_generated as gen
from irb140.model.parameters import RobotParameters
from irb140.planning.plans import Plan

#: Central-difference step (rad, rad/s, and the controller memory's units).
_FD_STEP = 1e-6

Law = Callable[[np.ndarray, np.ndarray, np.ndarray, tuple], tuple[np.ndarray, np.ndarray]]


@dataclass(frozen=True)
class LoopLaw:
    """A control law as the linearisation needs it.

    Attributes
    ----------
    step : callable
        ``step(q, qd, memory, reference) -> (tau, memory')`` with numpy
        vectors; ``reference = (q*, qd*, qdd*)``.
    memory_size : int
        Length of ``memory``.
    memory_point : callable, optional
        ``memory_point(reference, dt)``: the memory on the reference motion
        (zeros by default).
    """

    step: Law
    memory_size: int
    memory_point: Callable | None = None


def orbital_law(model: RobotParameters, gains: FeedbackGains, dt: float, friction_compensation: bool = True) -> LoopLaw:
    """The shaped orbital law (:func:`irb140.control.controllers.orbital_torque`), its payload
    fit held at the model's payload (a slow loop around the fast one).

    Its memory: the integral, the commands in flight, the position filter's estimate and last
    velocity (on the reference motion, those of the previous sample) and the last measurement.
    """
    gains = dataclasses.replace(gains, payload_window=0.0)
    delay = gains.loop_delay

    def unpack(memory):
        history = tuple(tuple(memory[3 + 3 * j : 6 + 3 * j]) for j in range(delay))
        k = 3 + 3 * delay
        return ControllerState(
            tuple(memory[:3]),
            history,
            tuple(memory[k : k + 3]),
            tuple(memory[k + 3 : k + 6]),
            (),
            (tuple(memory[k + 6 : k + 9]), tuple(memory[k + 9 : k + 12])),
            gains.payload,
        )

    def step(q, qd, memory, ref):
        tau, new = orbital_torque(
            model, gains, unpack(memory), q, qd, ref[0], ref[1], ref[2], dt, friction_compensation
        )
        flat = new.xi + sum(new.history, ()) + new.q_hat + new.qd_last + new.measured[0] + new.measured[1]
        return np.array(tau), np.array(flat)

    def point(ref, dt_):
        q, qd, qdd = ref
        return np.concatenate(
            [
                np.zeros(3 + 3 * delay),
                q - dt_ * qd + 0.5 * dt_ * dt_ * qdd,
                qd - dt_ * qdd,
                q - dt_ * qd,
                qd - dt_ * qdd,
            ]
        )

    return LoopLaw(step, 3 + 3 * delay + 12, point)


def pd_law(model: RobotParameters, gains: Gains, friction_compensation: bool = False) -> LoopLaw:
    """PD with gravity compensation (:func:`irb140.control.controllers.pd_gravity_torque`), memoryless."""

    def step(q, qd, memory, ref):
        return np.array(pd_gravity_torque(model, gains, q, qd, ref[0], ref[1], friction_compensation)), memory

    return LoopLaw(step, 0)


def diagonal_orbital_law(model: RobotParameters, gains: Gains) -> LoopLaw:
    """(5.9) with constant diagonal gains, ``tau = M^ qdd* + C^ qd* + G^ - Kp y - Kd y'`` (the earlier design)."""

    def step(q, qd, memory, ref):
        p = model.dynamic_vector()
        m = np.array(gen.mass_matrix(q, p))
        c = np.array(gen.coriolis_matrix(q, qd, p))
        g = np.array(gen.gravity(q, p))
        tau = m @ ref[2] + c @ ref[1] + g - np.array(gains.kp) * (q - ref[0]) - np.array(gains.kd) * (qd - ref[1])
        return tau, memory

    return LoopLaw(step, 0)


def _plant_vector_field(plant: RobotParameters, tau: np.ndarray):
    p = plant.dynamic_vector()
    beta = np.array(plant.viscous)

    def f(x):
        q, qd = x[:3], x[3:]
        m, bias = gen.mass_matrix_and_bias(q, qd, p)
        return np.concatenate([qd, np.linalg.solve(np.array(m), tau - np.array(bias) - beta * qd)])

    return f


def _jacobian(fun, x0: np.ndarray) -> np.ndarray:
    cols = []
    for k in range(len(x0)):
        e = np.zeros_like(x0)
        e[k] = _FD_STEP
        cols.append((fun(x0 + e) - fun(x0 - e)) / (2.0 * _FD_STEP))
    return np.array(cols).T


def sampled_plant(
    plant: RobotParameters, q: Sequence[float], qd: Sequence[float], qdd: Sequence[float], dt: float
) -> tuple[np.ndarray, np.ndarray]:
    """The plant linearised about a motion ``(q, qd, qdd)`` and sampled with a zero-order hold.

    A process remembers its last points (read-only arrays): a design checks the same points of a
    plan for every gain scale and delay it tries.

    Returns
    -------
    a : ndarray, shape (6, 6)
        Transition of ``(dq, dqd)`` over one step.
    b : ndarray, shape (6, 3)
        Effect of a torque deviation held over the step (rad / N m, rad/s / N m).
    """
    key = tuple(tuple(float(x) for x in np.asarray(v, dtype=float)) for v in (q, qd, qdd))
    return _sampled_plant(plant, *key, float(dt))


@functools.lru_cache(maxsize=4096)
def _sampled_plant(plant: RobotParameters, q: tuple, qd: tuple, qdd: tuple, dt: float) -> tuple[np.ndarray, np.ndarray]:
    q, qd, qdd = (np.array(v) for v in (q, qd, qdd))
    p = plant.dynamic_vector()
    m, bias = gen.mass_matrix_and_bias(q, qd, p)
    m = np.array(m)
    tau = m @ qdd + np.array(bias) + np.array(plant.viscous) * qd
    a_c = _jacobian(_plant_vector_field(plant, tau), np.concatenate([q, qd]))
    b_c = np.zeros((6, 3))
    b_c[3:, :] = np.linalg.inv(m)
    from scipy.signal import cont2discrete  # imported here: scipy.signal takes a second

    a, b, *_ = cont2discrete((a_c, b_c, np.eye(6), np.zeros((6, 3))), dt, method="zoh")
    a.setflags(write=False)
    b.setflags(write=False)
    return a, b


def closed_loop_matrix(
    plant: RobotParameters, law: LoopLaw, q, qd, qdd, dt: float, timing: str = "gauss-seidel", delay: int = 0
) -> np.ndarray:
    """Transition of the linearised sampled loop at a point of the motion.

    Parameters
    ----------
    plant : RobotParameters
        The true robot.
    law : LoopLaw
        The controller.
    q, qd, qdd : sequence of 3 float
        The reference at that point (rad, rad/s, rad/s^2).
    dt : float
        Sample time (s).
    timing : {"gauss-seidel", "jacobi"}
        When the torque acts: over the sample's own interval, or over the next.
    delay : int
        Samples by which the measurement the law reads is late.

    Returns
    -------
    ndarray
        Square transition of ``(dq, dqd, the states of the delay samples before, memory, torque
        in flight)`` (no torque in flight under Gauss–Seidel).
    """
    if timing not in TIMINGS:
        raise IRB140Error(f"timing {timing!r}: must be gauss-seidel or jacobi")
    ref = tuple(np.asarray(v, dtype=float) for v in (q, qd, qdd))
    a, b = sampled_plant(plant, ref[0], ref[1], ref[2], dt)
    n_m = law.memory_size
    memory0 = law.memory_point(ref, dt) if law.memory_point else np.zeros(n_m)
    z0 = np.concatenate([ref[0], ref[1], memory0])

    def out(z):
        tau, mem = law.step(z[:3], z[3:6], z[6:], ref)
        return np.concatenate([tau, mem])

    jac = _jacobian(out, z0)
    t_x, t_c = jac[:3, :6], jac[:3, 6:]
    c_x, c_c = jac[3:, :6], jac[3:, 6:]
    flight = 3 if timing == "jacobi" else 0
    n_x = 6 * (delay + 1)
    n = n_x + n_m + flight
    seen = slice(6 * delay, 6 * delay + 6)  # the state the law reads
    mem = slice(n_x, n_x + n_m)
    out_m = np.zeros((n, n))
    out_m[:6, :6] = a
    for k in range(1, delay + 1):  # the older states move down the line
        out_m[6 * k : 6 * k + 6, 6 * (k - 1) : 6 * k] = np.eye(6)
    out_m[mem, seen], out_m[mem, mem] = c_x, c_c
    if flight:
        out_m[:6, n_x + n_m :] = b
        out_m[n_x + n_m :, seen], out_m[n_x + n_m :, mem] = t_x, t_c
    else:
        out_m[:6, seen] += b @ t_x
        out_m[:6, mem] += b @ t_c
    return out_m


@dataclass(frozen=True)
class StabilityReport:
    """Spectral radii of the sampled loop along a plan.

    Attributes
    ----------
    radii : tuple of float
        Spectral radius at each sample point.
    segments : tuple of int
        Segment of each point (0-based).
    s : tuple of float
        Path coordinate of each point.
    timing : str
        The master timing analysed.
    """

    radii: tuple[float, ...]
    segments: tuple[int, ...]
    s: tuple[float, ...]
    timing: str

    @property
    def max_radius(self) -> float:
        """The largest spectral radius along the plan."""
        return max(self.radii)

    @property
    def worst(self) -> tuple[int, float]:
        """Segment and path coordinate of the largest spectral radius."""
        k = int(np.argmax(self.radii))
        return self.segments[k], self.s[k]


def reference_state(joint_path, profile, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The reference where the path is at ``s``: ``q* = Phi(s)`` (rad), ``qd* = Phi'(s) h``
    (rad/s) and ``qdd* = Phi''(s) h^2 + Phi'(s) sdd`` (rad/s^2), with ``h = sd`` and
    ``sdd = h h'`` (the chain rule: ``d h / dt = h' sd``)."""
    phi, dphi, ddphi = (np.array(v) for v in joint_path.evaluate(float(s)))
    h, dh = profile.evaluate(float(s))
    return phi, dphi * h, ddphi * h * h + dphi * dh * h


def along_plan(
    plan: Plan,
    law: LoopLaw,
    dt: float,
    timing: str = "gauss-seidel",
    plant: RobotParameters | None = None,
    samples: int = 61,
    delay: int = 0,
) -> StabilityReport:
    """Spectral radius of the linearised sampled loop at ``samples`` points of every segment.

    Parameters
    ----------
    plan : Plan
        The planned motion (paths and profiles).
    law : LoopLaw
        The controller.
    dt : float
        Sample time (s).
    timing : {"gauss-seidel", "jacobi"}
        Master timing.
    plant : RobotParameters, optional
        The true robot (default: the plan's model, i.e. no mismatch).
    samples : int
        Points per segment.
    delay : int
        Samples by which the measurement is late (the law may be told another delay).

    Returns
    -------
    StabilityReport
    """
    radii, segs, ss = [], [], []
    for k, seg in enumerate(plan.segments):
        jp, prof = seg.joint_path, seg.segment.profile
        truth = plant or jp.params
        for s in np.linspace(seg.segment.s_start, seg.segment.s_end, samples):
            phi, qd, qdd = reference_state(jp, prof, float(s))
            mat = closed_loop_matrix(truth, law, phi, qd, qdd, dt, timing, delay)
            radii.append(float(max(abs(np.linalg.eigvals(mat)))))
            segs.append(k)
            ss.append(float(s))
    return StabilityReport(tuple(radii), tuple(segs), tuple(ss), timing)

"""The compiled kernel against the pure-Python code it replaces on the hot paths."""

from __future__ import annotations

import logging
import math
import os
import shutil
import types

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from irb140 import IRB140
from irb140.control import motion
from irb140.control.controllers import ControllerState, orbital_torque
from irb140.control.gains import feedback_design
from irb140.model import dynamics_generated as gen
from irb140.model import kernel
from irb140.model.parameters import SAMPLE_TIME
from irb140.planning.plans import plan
from irb140.scenario import load_scenario
from irb140.sim import plant
from tests.conftest import SCENARIOS

PURE = os.environ.get("IRB140_PURE_PYTHON", "") not in ("", "0")
needs_kernel = pytest.mark.skipif(kernel.KERNEL is None, reason="the compiled kernel is not built (or IRB140_PURE_PYTHON is set)")

angles = st.tuples(*[st.floats(-3.2, 3.2)] * 3)
rates = st.tuples(*[st.floats(-5.0, 5.0)] * 3)


#: Configurations near and across the joint limits (rad), and torques within the drives' (N m).
CONFIGURATIONS = st.tuples(st.floats(-3.0, 3.0), st.floats(-1.7, 1.9), st.floats(-3.9, 1.1))
TORQUES = st.tuples(st.floats(-300.0, 300.0), st.floats(-600.0, 600.0), st.floats(-150.0, 150.0))


def close(a, b, rel=1e-12):
    """Equal to rounding: the compiler may contract a * b + c into one rounding (FMA)."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return np.allclose(a, b, rtol=rel, atol=rel * (1.0 + np.abs(b).max()))


@pytest.mark.skipif(PURE, reason="IRB140_PURE_PYTHON is set")
def test_the_install_builds_the_kernel_where_there_is_a_c_compiler():
    if not (os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")):
        pytest.skip("no C compiler: the pure-Python code is the whole plant")
    assert kernel.KERNEL is not None, "setup.py did not build irb140.model._kernel (or it is stale)"
    assert kernel.KERNEL.DIGEST == kernel.sources_digest()
    assert kernel.KERNEL.HOISTED == len(IRB140().params.hoisted_vector())


@needs_kernel
@settings(max_examples=300, deadline=None)
@given(q=angles, qd=rates, w=rates, a=st.tuples(*[st.floats(-50.0, 50.0)] * 3))
def test_kernel_dynamics_equal_the_generated_python(q, qd, w, a):
    params = IRB140().params
    k, kb = params.hoisted_vector(), params.hoisted_bytes()
    m, b = kernel.KERNEL.mass_matrix_and_bias(kb, q, qd)
    m_py, b_py = gen.mass_matrix_and_bias_k(q, qd, k)
    assert close(m, m_py) and close(b, b_py)
    assert np.array_equal(np.asarray(m), np.asarray(m).T)
    assert close(kernel.KERNEL.torque(kb, q, qd, w, a), gen.torque_k(q, qd, w, a, k))


@needs_kernel
@settings(max_examples=300, deadline=None)
@given(
    q=st.tuples(st.floats(-2.0, 2.0), st.floats(-1.5, 1.5), st.floats(-2.0, 0.8)),
    qd=rates,
    tau=TORQUES,
    modes=st.tuples(*[st.sampled_from((-1, 0, 1))] * 3),
    friction=st.booleans(),
)
def test_kernel_runge_kutta_step_equals_the_python_one_in_every_mode(q, qd, tau, modes, friction):
    """Every friction mode (0 to 3 joints moving) with and without friction, 4 ms and 0.1 ms."""
    cfg = plant.PlantConfig(IRB140().params, friction=friction)
    for h in (SAMPLE_TIME, 1e-4):
        fast = plant._rk4(cfg, list(q), list(qd), tau, modes, h)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(kernel, "KERNEL", None)
            slow = plant._rk4(cfg, list(q), list(qd), tau, modes, h)
        assert close(fast[0], slow[0]) and close(fast[1], slow[1])


def _run(robot, case, steps):
    """The plant and the orbital controller in a loop (with friction events on hc-r)."""
    planned = plan(load_scenario(SCENARIOS / f"{case}.toml"))
    segs = motion.segments_of(planned)
    gains = feedback_design(SAMPLE_TIME).gains
    cfg = plant.PlantConfig(robot.params, friction=True)
    q0, _ = motion.start_configuration(segs)
    state, ref_state = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0)), motion.initial_state(segs)
    memory = ControllerState()
    out = []
    for _ in range(steps):
        ref, ref_state = motion.reference(segs, ref_state, state.q, SAMPLE_TIME, motion.PHASE_WINDOW)
        if ref.done:
            break
        tau, memory = orbital_torque(robot.params, gains, memory, state.q, state.qd, ref.q, ref.qd, ref.qdd, SAMPLE_TIME)
        state = plant.step(cfg, state, tau, SAMPLE_TIME)
        out.append((state.q + state.qd, state.modes, tau))
    return out


@needs_kernel
@pytest.mark.parametrize("case", ["hc-s", "hc-r"])
def test_closed_loop_with_the_kernel_follows_the_pure_python_loop(robot, monkeypatch, case):
    """The whole loop (plant steps, friction events, controller torques) to the end of the path:
    the same modes at every step and states equal to rounding."""
    fast = _run(robot, case, 2000)
    monkeypatch.setattr(kernel, "KERNEL", None)
    slow = _run(robot, case, 2000)
    assert len(fast) == len(slow) > 300
    assert [m for _, m, _ in fast] == [m for _, m, _ in slow]
    assert max(np.abs(np.subtract(a, b)).max() for (a, _, _), (b, _, _) in zip(fast, slow)) <= 1e-11
    assert max(np.abs(np.subtract(a, b)).max() for (_, _, a), (_, _, b) in zip(fast, slow)) <= 1e-8
    if case == "hc-r":  # a joint reverses within a step: an event located inside the Runge-Kutta step
        qd = np.array([x[3:] for x, _, _ in fast])
        assert np.any(qd[1:] * qd[:-1] < 0.0), "no joint reversed: the friction events were not exercised"


def test_pure_python_is_chosen_by_the_environment(monkeypatch):
    monkeypatch.setenv("IRB140_PURE_PYTHON", "1")
    assert kernel.load() is None


@needs_kernel
def test_a_stale_kernel_is_not_used_and_says_so(monkeypatch, caplog):
    """A kernel built from other sources (an edit of _kernel.c or a regeneration since the
    install) is refused with a warning that says how to rebuild it."""
    monkeypatch.delenv("IRB140_PURE_PYTHON", raising=False)
    monkeypatch.setattr(kernel.KERNEL, "DIGEST", "0" * 64)
    with caplog.at_level(logging.WARNING, logger="irb140.model.kernel"):
        assert kernel.load() is None
    assert "stale" in caplog.text and "pip install -e ." in caplog.text


@needs_kernel
def test_kernel_refuses_malformed_arguments():
    params = IRB140().params
    kb = params.hoisted_bytes()
    with pytest.raises(TypeError, match="bytes of"):
        kernel.KERNEL.mass_matrix_and_bias(kb[:-8], (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="q must hold 3"):
        kernel.KERNEL.torque(kb, (0.0, 0.0), (0.0,) * 3, (0.0,) * 3, (0.0,) * 3)
    with pytest.raises(TypeError):
        kernel.KERNEL.rk4(kb, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, (0.0,) * 3, 7)


@needs_kernel
@settings(max_examples=300, deadline=None)
@given(
    p=st.tuples(st.floats(-0.9, 0.9), st.floats(-0.9, 0.9), st.floats(-0.4, 1.3)),
    dp=st.tuples(*[st.floats(-2.0, 2.0)] * 3),
    ddp=st.tuples(*[st.floats(-20.0, 20.0)] * 3),
    elbow=st.sampled_from(("up", "down")),
)
def test_kernel_joint_point_equals_ik_and_path_rates(robot, p, dp, ddp, elbow):
    """Phi, Phi', Phi'' at a tool point: the compiled joint_point and the Python ik and path_rates
    agree to rounding where the point is reachable and regular, and the kernel declines (None)
    exactly where the Python code raises, so that the caller raises its error."""
    from irb140.errors import KinematicsError
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import Line

    joint_path = JointPath(robot.params, Line((0.5, 0.0, 0.6), (0.5, 0.1, 0.6)), elbow)
    fast = kernel.KERNEL.joint_point(*joint_path._kinematic_constants, p, dp, ddp)
    try:
        slow = joint_path._point_python(p, dp, ddp)
    except KinematicsError:
        assert fast is None
        return
    assert fast is not None
    # The kernel takes sin q1, cos q1 as y / r, x / r (r the distance from the axis), Python as
    # sin, cos of atan2(y, x): a rounding of 1e-16 that Phi' divides by r and Phi'' by r^2 (near
    # the axis, where the Jacobian turns singular; there the kernel's cos q1 = 0 at x = 0 is exact).
    reach = min(1.0, math.hypot(p[0], p[1]))
    for a, b, order in zip(fast, slow, (0, 1, 2)):
        assert close(a, b, rel=1e-11 / reach**order)


@needs_kernel
@settings(max_examples=200, deadline=None)
@given(
    sd=st.lists(st.floats(0.001, 3.0), min_size=4, max_size=9),
    where=st.lists(st.floats(-0.2, 1.2), min_size=1, max_size=8),
    dt=st.floats(1e-4, 0.02),
    floor=st.sampled_from((0.0, 0.001, 0.5)),
    interpolant=st.sampled_from(("natural", "pchip")),
)
def test_kernel_piece_evaluation_equals_the_python_profile(sd, where, dt, floor, interpolant):
    """h(s), h'(s) and one step of the time law of a spline profile, inside its range and beyond
    both ends (clamped), and at its knots: the compiled and the Python code agree."""
    from irb140.errors import ProfileError
    from irb140.planning.profiles import SplineProfile

    s = list(np.linspace(0.0, 1.0, len(sd)))
    try:
        profile = SplineProfile(s, sd, interpolant)
    except ProfileError:  # a natural spline through these points dips below zero
        return
    for x in where + s:
        assert close(profile.evaluate(x), profile._evaluate_python(x))
        assert close(profile.advance(x, dt, floor), profile._advance_python(x, dt, floor))


def _assert_the_python_step(cfg, start, tau, dt):
    """plant.step with the kernel gives the pure-Python step's state, modes, stops and first limit
    (to rounding); returns the kernel's."""
    fast = plant.step(cfg, start, tau, dt)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = plant.step(cfg, start, tau, dt)
    assert (fast.modes, fast.stops, fast.limit_hit) == (slow.modes, slow.stops, slow.limit_hit)
    assert close(fast.q, slow.q, rel=1e-10) and close(fast.qd, slow.qd, rel=1e-9)
    return fast


@needs_kernel
@settings(max_examples=300, deadline=None)
@given(
    q=CONFIGURATIONS,
    qd=st.tuples(*[st.floats(-3.0, 3.0).filter(lambda v: abs(v) > 1e-3)] * 3),
    tau=TORQUES,
    friction=st.booleans(),
    substeps=st.integers(1, 3),
    dt=st.sampled_from((SAMPLE_TIME, 0.02)),
)
def test_kernel_plant_step_equals_the_python_step(robot, q, qd, tau, friction, substeps, dt):
    """A whole plant step from a moving state, with friction or without, one to three sub-steps,
    near the joint limits and across them (a stop) and with joints stopping (a friction event):
    the kernel's free_step, or the Python events where it declines, give the state, modes, stops
    and first limit of the pure-Python step, to rounding."""
    cfg = plant.PlantConfig(robot.params, friction=friction, substeps=substeps)
    try:
        start = plant.initial_state(cfg, q, qd)
    except Exception:  # outside the joint limits
        return
    _assert_the_python_step(cfg, start, tau, dt)


@needs_kernel
@settings(max_examples=300, deadline=None)
@given(
    q=CONFIGURATIONS,
    qd=st.tuples(*[st.one_of(st.just(0.0), st.floats(-3.0, 3.0).filter(lambda v: abs(v) > 1e-3))] * 3),
    stuck=st.integers(0, 2),
    tau=TORQUES,
    hold=st.one_of(st.floats(0.0, 1.2), st.floats(0.97, 1.03)),  # near 1: breaking away during the step
    substeps=st.integers(1, 3),
    dt=st.sampled_from((SAMPLE_TIME, 0.02)),
)
def test_kernel_plant_step_with_joints_stuck_equals_the_python_step(robot, q, qd, stuck, tau, hold, substeps,
                                                                     dt):
    """A plant step from a state with one or more joints at rest: held by friction (the drive on
    a stuck joint set to its gravity and coupling torque plus ``hold`` F_c: stuck through the step,
    breaking away at its start, or during it), the others moving or at rest too. The kernel's
    free_step, or the Python events where it declines, give the state, modes, stops and first
    limit of the pure-Python step, to rounding."""
    cfg = plant.PlantConfig(robot.params, friction=True, substeps=substeps)
    qd = tuple(0.0 if i == stuck else v for i, v in enumerate(qd))
    try:
        start = plant.initial_state(cfg, q, qd)
    except Exception:  # outside the joint limits
        return
    # The stuck joint's drive: what holds it at rest with the others free, plus hold * F_c.
    modes = tuple(1 if v > 0.0 else (-1 if v < 0.0 else 0) for v in qd)
    _, holding = plant.accelerations(cfg, q, qd, tau, modes)
    tau = tuple(t - h + (hold * robot.params.coulomb[i] if i == stuck else 0.0) for i, (t, h) in
                enumerate(zip(tau, holding)))
    _assert_the_python_step(cfg, start, tau, dt)


@needs_kernel
@settings(max_examples=300, deadline=None)
@given(
    q=CONFIGURATIONS,
    qd=st.tuples(*[st.one_of(st.just(0.0), st.floats(-0.3, 0.3).filter(lambda v: abs(v) > 1e-6))] * 3),
    tau=TORQUES,
    friction=st.booleans(),
    quiet=st.frozensets(st.integers(0, 2), max_size=2),
    hh=st.sampled_from((1e-3, SAMPLE_TIME, 0.02)),
)
def test_kernel_event_location_equals_the_python_one(robot, q, qd, tau, friction, quiet, hh):
    """Where a sub-step ends with an event function <= 0 (slipping joints stopping, stuck ones
    breaking away, a joint limit), the kernel's event functions and its regula falsi with Newton's
    steps give the earliest crossing, the state there and the events of the pure-Python code, to
    rounding; joints held quiet for the rest of the step included."""
    cfg = plant.PlantConfig(robot.params, friction=friction)
    modes = tuple(1 if v > 0.0 else (-1 if v < 0.0 else 0) for v in qd) if friction else (1, 1, 1)
    quiet = frozenset(i for i in quiet if friction and modes[i] == 0)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        q_end, v_end = plant._rk4(cfg, q, qd, tau, modes, hh)
        g_end = plant.event_functions(cfg, q_end, v_end, tau, modes, quiet)
        assume(min(g_end) <= 0.0)
        slow = plant._locate_event(cfg, q, qd, tau, modes, hh, g_end, quiet)
        g_slow = plant.event_functions(cfg, q, qd, tau, modes, quiet)
    assert close(plant.event_functions(cfg, q, qd, tau, modes, quiet), g_slow, rel=1e-9)
    fast = plant._locate_event(cfg, q, qd, tau, modes, hh, g_end, quiet)
    assert fast[3] == slow[3]
    assert fast[0] == pytest.approx(slow[0], rel=1e-7, abs=1e-12)
    assert close(fast[1], slow[1], rel=1e-9) and close(fast[2], slow[2], rel=1e-7)


def test_a_step_with_a_joint_stuck_throughout_runs_in_the_kernel(robot, monkeypatch):
    """A joint held by friction through the whole step, the others moving: the kernel's
    free_step takes the step (the Python event loop is not entered), and it is the pure-Python
    step's to rounding, the stuck joint exactly at rest."""
    if kernel.KERNEL is None:
        pytest.skip("no compiled kernel")
    cfg = plant.PlantConfig(robot.params, friction=True)
    q, qd = (0.3, 0.2, -0.4), (0.5, 0.0, -0.3)
    modes = (1, 0, -1)
    _, holding = plant.accelerations(cfg, q, qd, (10.0, 0.0, 5.0), modes)
    tau = (10.0, -holding[1] + 0.5 * robot.params.coulomb[1], 5.0)  # joint 2 held with F_c / 2 to spare
    start = plant.initial_state(cfg, q, qd)
    fast = plant.step(cfg, start, tau, SAMPLE_TIME)
    slow_calls = []
    monkeypatch.setattr(plant, "settle_modes", lambda *a, **k: slow_calls.append(a) or (1, 0, -1))
    assert plant.step(cfg, start, tau, SAMPLE_TIME) == fast and not slow_calls
    monkeypatch.undo()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = plant.step(cfg, start, tau, SAMPLE_TIME)
    assert fast.modes == slow.modes == (1, 0, -1) and fast.qd[1] == 0.0 and fast.q[1] == q[1]
    assert close(fast.q, slow.q, rel=1e-12) and close(fast.qd, slow.qd, rel=1e-10)


def test_a_joint_breaking_away_at_the_start_of_a_step_gives_the_python_step_s_state(robot):
    """Joint 2 at rest with a holding torque of 1.001 F_c at the start of the step, the arm's
    motion taking it back to 0.97 F_c by the step's end had it stayed stuck: settle_modes releases
    it at the start (it stops again at once, its coupling braking it). The kernel's step declines
    at the start as settle_modes' test says, and the state is the pure-Python step's."""
    if kernel.KERNEL is None:
        pytest.skip("no compiled kernel")
    cfg = plant.PlantConfig(robot.params, friction=True)
    q, qd, modes = (0.8217701239287258, -0.636682515955615, -3.3156191422871237), (-2.9, 0.0, 2.48), (-1, 0, 1)
    _, holding = plant.accelerations(cfg, q, qd, (0.0, 0.0, 0.0), modes)
    tau = (0.0, -1.001 * robot.params.coulomb[1] - holding[1], 0.0)
    assert plant.settle_modes(cfg, q, qd, tau) == (-1, -1, 1)  # released at the start
    q_end, v_end = plant._rk4(cfg, q, qd, tau, modes, SAMPLE_TIME)
    assert abs(plant.accelerations(cfg, q_end, v_end, tau, modes)[1][1]) < robot.params.coulomb[1]  # falls back
    k, fc, beta, lo, hi = cfg.kernel_constants
    assert kernel.KERNEL.free_step(k, q, qd, tau, modes, fc, beta, SAMPLE_TIME, 1, lo, hi) is None
    _assert_the_python_step(cfg, plant.initial_state(cfg, q, qd), tau, SAMPLE_TIME)


@pytest.fixture(scope="module")
def optimal_profiles(robot):
    """Time-optimal profiles with every kind of interval: rest intervals at both ends, curved
    intervals at rest at an end, curved, linear and constant sdd (hc, vc and sl, zero ends)."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp.optimal import OptimalProfile, PathLimits, solve

    limits = PathLimits((3.4907, 3.4907, 4.5379), qdd_max=(20.0, 20.0, 20.0))
    out = []
    for name, rng in (("hc", (-3.14159, 3.14159)), ("vc", (-3.14159, 3.14159)), ("sl", (0.45, 0.65))):
        out.append(solve(JointPath(robot.params, preset(name)), rng, limits, "zero", "zero", intervals=40))
    # Rest intervals at both ends (the jerk-limited planner's kind), linear sdd between.
    grid = np.linspace(0.0, 1.0, 11)
    x = 4.0 * grid * (1.0 - grid)
    x[0] = x[-1] = 0.0
    out.append(OptimalProfile(tuple(grid), tuple(x), w=tuple(np.linspace(-0.5, 0.5, 10)), rest_ends=(True, True)))
    return out


@needs_kernel
@settings(max_examples=200, deadline=None)
@given(which=st.integers(0, 3), where=st.floats(-0.05, 1.05), dt=st.sampled_from((1e-4, SAMPLE_TIME, 0.02, 0.3)),
       floor=st.sampled_from((0.0, 0.001)))
def test_kernel_optimal_time_law_equals_the_python_one(optimal_profiles, which, where, dt, floor):
    """A time-optimal profile's h, h' and time law (its state, curved steps, steps at rest and
    crossing times compiled) from anywhere on it, over short and long times: the same as the
    pure-Python profile."""
    profile = optimal_profiles[which]
    if which < 3:  # curved intervals, the first and last at rest at their outer end
        assert profile._curved and profile._vl[0] != 0.0 and profile._xl[0] == 0.0
    else:
        assert all(profile.rest_ends)
    s = profile.s_start + where * (profile.s_end - profile.s_start)
    fast = profile.evaluate(s), profile.advance(s, dt, floor)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = profile.evaluate(s), profile.advance(s, dt, floor)
    assert close(fast[0], slow[0]) and close(fast[1], slow[1], rel=1e-11)


def _with_and_without_kernel(fn, *args):
    """``fn(*args)`` with the compiled kernel, and again with the pure-Python code."""
    fast = fn(*args)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = fn(*args)
    return fast, slow


def _planner_case(case: str):
    """(path name, s range, limits) of a planner test case: "hc", "vc" or "sl" under q'' <= 20
    rad/s^2, "torque" hc under the rigid-body torque limits."""
    from irb140.planning.topp.optimal import PathLimits

    name = "hc" if case == "torque" else case
    rng = (0.45, 0.65) if name == "sl" else (-3.14159, 3.14159)
    qd = (3.4907, 3.4907, 4.5379)
    limits = (PathLimits(qd, tau_max=(300.0, 600.0, 150.0), friction=False) if case == "torque"
              else PathLimits(qd, qdd_max=(20.0, 20.0, 20.0)))
    return name, rng, limits


@needs_kernel
@pytest.mark.parametrize("case", ["hc", "vc", "sl", "torque"])
def test_kernel_binding_limits_equal_the_python_selection(robot, case):
    """Which limit binds each interval, and how (switches._view, with the rows' slack and x at the
    samples), and the envelope of the binding
    limits at the samples (switches._envelopes): the compiled and the numpy code agree exactly on
    every interval, along the planner's own passes (uniform and moved grids,
    first-order and shaped profiles) on hc, vc and sl under acceleration limits and hc under
    torque limits."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp import optimal, switches
    from irb140.planning.topp.optimal import solve

    name, rng, limits = _planner_case(case)
    seen = []
    real_view = switches._view

    def both(rows, x, w, v=None):
        fast, slow = _with_and_without_kernel(real_view, rows, x, w, v)
        seen.append(len(x) - 1)
        assert np.array_equal(fast.limit, slow.limit) and np.array_equal(fast.kind, slow.kind)
        assert fast.limit.dtype == slow.limit.dtype and (fast.limit >= 0).any()
        # The rows' slack and x at the samples (profile_slack): the same operations, the same numbers.
        assert np.array_equal(fast.slack, slow.slack) and np.array_equal(fast.xs, slow.xs)
        env = switches._envelopes(fast, fast.xs)
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(kernel, "KERNEL", None)
            env_py = switches._envelopes(slow, slow.xs)
        assert np.array_equal(env, env_py, equal_nan=True) and np.isfinite(env).any()
        return fast

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(switches, "_view", both)
        for n in (12, 60):
            solve(JointPath(robot.params, preset(name)), rng, limits, "zero", "zero", intervals=n)
    assert len(seen) >= 8 and optimal.SLOPE_PASSES > 1


@needs_kernel
@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_kernel_joint_path_samples_equal_the_numpy_batch(robot, name):
    """Phi, Phi', Phi'' on a grid (JointPath.sample): the kernel's joint_points and the numpy batch
    agree to rounding; on a path that leaves the workspace both raise the same error."""
    from irb140.errors import KinematicsError
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import Line, preset

    jp = JointPath(robot.params, preset(name))
    s = np.linspace(0.45, 0.65, 401) if name == "sl" else np.linspace(-3.14, 3.14, 401)
    fast = jp.sample(s)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = jp.sample(s)
    for a, b in zip(fast, slow):
        assert close(a, b, rel=1e-13)
    away = JointPath(robot.params, Line((0.5, 0.0, 0.6), (3.0, 0.0, 0.6)))
    errors = []
    for off in (False, True):
        with pytest.MonkeyPatch.context() as mp:
            if off:
                mp.setattr(kernel, "KERNEL", None)
            with pytest.raises(KinematicsError) as err:
                away.sample(np.linspace(0.0, 1.0, 11))
            errors.append(str(err.value))
    assert errors[0] == errors[1]


@needs_kernel
@pytest.mark.parametrize("name", ["hc", "vc", "sl"])
def test_kernel_path_dynamics_equal_the_numpy_closed_forms(robot, name):
    """alpha = M Phi', beta = M Phi'' + C(Phi, Phi') Phi', gamma = G along a path
    (dynamics.path_dynamics): the kernel's hoisted expressions and the numpy closed forms agree
    to rounding (beta is a difference of the bias and gravity: 1e-12 of its largest value)."""
    from irb140.model.dynamics import path_dynamics
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset

    jp = JointPath(robot.params, preset(name))
    s = np.linspace(0.45, 0.65, 301) if name == "sl" else np.linspace(-3.14, 3.14, 301)
    derivatives = jp.sample(s)
    fast = path_dynamics(robot.params, *derivatives)
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = path_dynamics(robot.params, *derivatives)
    for a, b in zip(fast, slow):
        assert np.allclose(a, b, rtol=0.0, atol=1e-12 * np.abs(b).max())


@needs_kernel
@pytest.mark.parametrize("case", ["hc", "torque"])
def test_kernel_excess_equals_the_python_refinement(robot, case):
    """How far each limit rises above its bound between sub-samples (reachability.overshoot) and the
    rows' tightening made of it (optimal._excess: spread to the neighbouring stages, the velocity
    rows between sub-samples lowered with their samples), at every profile the planner refines: the
    compiled (excess) and the numpy code agree to rounding, and some rows are tightened, under torque
    limits velocity rows between sub-samples among them (the whole rule is exercised)."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp import optimal
    from irb140.planning.topp.optimal import PathLimits, solve

    qd = (3.4907, 3.4907, 4.5379)
    limits = (PathLimits(qd, tau_max=(300.0, 600.0, 150.0), friction=False) if case == "torque"
              else PathLimits(qd, qdd_max=(20.0, 20.0, 20.0)))
    real = optimal._excess
    cut, between = [], []

    def both(rows, x):
        fast, slow = _with_and_without_kernel(real, rows, x)
        assert (fast is None) == (slow is None)
        if slow is not None:
            assert fast.shape == slow.shape
            assert np.allclose(fast, slow, rtol=1e-12, atol=1e-15 * max(np.abs(slow).max(), 1.0))
            between.append(bool(slow[:, rows.blocks:rows.blocks + 3 * (rows.samples - 1)].any()))
        cut.append(slow is not None)
        return fast

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(optimal, "_excess", both)
        solve(JointPath(robot.params, preset("hc")), (-3.14159, 3.14159), limits, "zero", "zero", intervals=50)
    assert any(cut) and not all(cut) and (any(between) or case == "hc")  # (on hc the velocity rows are not cut)


@needs_kernel
@pytest.mark.parametrize("case", ["acceleration", "torque", "tool"])
def test_kernel_row_codes_equal_the_row_kinds(robot, case):
    """The rows' kinds as the kernel reads them (StageRows.selection_codes): made by the kernel
    from q and a, and by numpy from row_kinds, equal, under acceleration, torque and tool limits."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp.optimal import PathLimits
    from irb140.planning.topp.reachability import stage_rows

    qd = (3.4907, 3.4907, 4.5379)
    limits = {"acceleration": PathLimits(qd, qdd_max=(20.0, 20.0, 20.0)),
              "torque": PathLimits(qd, tau_max=(300.0, 600.0, 150.0)),
              "tool": PathLimits(qd, qdd_max=(20.0, 20.0, 20.0), tool_speed_max=1.0, tool_acceleration_max=5.0)}[case]
    jp = JointPath(robot.params, preset("hc"))
    grid = np.linspace(-3.14159, 3.14159, 31)
    fast = stage_rows(jp, grid, 4, limits).selection_codes
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        slow = stage_rows(jp, grid, 4, limits).selection_codes
    for a, b in zip(fast, slow):
        assert a.shape == b.shape and np.array_equal(a, b)
    assert set(np.unique(fast[0])) >= {1.0, -1.0}


@needs_kernel
@pytest.mark.parametrize("case", ["hc", "vc", "sl", "torque"])
@pytest.mark.parametrize("intervals", [40, 200])
def test_kernel_switch_points_equal_the_python_search(robot, case, intervals):
    """Where the binding limit switches (switches.switch_points: the gap between the two arcs over
    their sub-samples, its sign change refined by a quadratic), compiled and in Python, at the
    planner's own profile on hc, vc, sl (acceleration limits) and hc under torque limits: the same
    points, bit for bit; switches are found on the circles."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp import optimal, switches
    from irb140.planning.topp.optimal import solve

    name, rng, limits = _planner_case(case)
    real = switches.switch_points
    found = []

    def both(rows, x, w, v=None):
        fast, slow = _with_and_without_kernel(real, rows, x, w, v)
        assert fast.shape == slow.shape and np.array_equal(fast, slow)
        found.append(len(slow))
        return fast

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(optimal, "switch_points", both)
        solve(JointPath(robot.params, preset(name)), rng, limits, "zero", "zero", intervals=intervals)
    assert found and (name == "sl" or max(found) > 0)


@needs_kernel
@pytest.mark.parametrize("case", ["hc", "vc", "sl", "torque"])
def test_kernel_binding_shapes_equal_the_numpy_shapes(robot, case):
    """The slope and curvature of sdd along the binding limits (switches.binding_shapes: envelope,
    fits, chords, the rest rules) compiled (shapes_fit) and in numpy, along the planner's own passes
    on hc, vc, sl (acceleration limits, from rest to rest) and hc under torque limits at 40 and 80
    intervals: equal to rounding (the numpy fits solve with LAPACK, the normal equations are
    ill-conditioned: 1e-7 relative to the largest shape); on the circles intervals of every kind are shaped
    (curved, linear along a velocity limit or a chord, kept at the fallback), on sl all curved."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp import optimal, switches
    from irb140.planning.topp.optimal import solve

    name, rng, limits = _planner_case(case)
    real = switches.binding_shapes
    kinds = set()

    def both(rows, x, w, v, fallback):
        fast, slow = _with_and_without_kernel(real, rows, x, w, v, fallback)
        for a, b in zip(fast, slow):  # (the normal equations of [1, Y1(d), Y2(d)] are ill-conditioned)
            assert a.shape == b.shape and np.allclose(a, b, rtol=1e-7, atol=1e-7 * max(np.abs(b).max(), 1e-12))
        kinds.update({"curved" if c else "linear" for c in slow[1] != 0.0} | {"fallback" for f in fast[0] == fallback if f})
        return fast

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(optimal, "binding_shapes", both)
        for n in (40, 80):
            solve(JointPath(robot.params, preset(name)), rng, limits, "zero", "zero", intervals=n)
    assert kinds == ({"curved"} if name == "sl" else {"curved", "linear", "fallback"})


@needs_kernel
@pytest.mark.parametrize("case", ["acceleration", "torque", "friction", "tool"])
@pytest.mark.parametrize("moved", [False, True])
def test_kernel_stage_rows_equal_the_numpy_rows(robot, case, moved):
    """The discretised problem (reachability.stage_rows: the limit families' rows, the velocity rows
    between sub-samples and their curved right-hand sides, x >= 0, all scaled) assembled by the
    kernel and by numpy: equal (the same formulas in the same order), on a uniform grid and on one
    with gridpoints moved, under acceleration, torque (with friction) and tool limits; some velocity
    rows between sub-samples are set (the tangent construction is exercised). So are the rows'
    sdd coefficients and shift basis the kernel makes with them, and the shaped right-hand sides
    (with_slopes) of slopes and curvatures, some zero."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp.optimal import PathLimits
    from irb140.planning.topp import reachability
    from irb140.planning.topp.reachability import stage_rows

    qd = (3.4907, 3.4907, 4.5379)
    limits = {"acceleration": PathLimits(qd, qdd_max=(20.0, 20.0, 20.0)),
              "torque": PathLimits(qd, tau_max=(300.0, 600.0, 150.0), friction=False),
              "friction": PathLimits(qd, tau_max=(300.0, 600.0, 150.0)),
              "tool": PathLimits(qd, qdd_max=(20.0, 20.0, 20.0), tool_speed_max=1.0, tool_acceleration_max=5.0)}[case]
    jp = JointPath(robot.params, preset("hc"))
    grid = np.linspace(-3.14159, 3.14159, 41)
    if moved:
        grid[7] += 0.3 * (grid[8] - grid[7])
        grid[20] -= 0.45 * (grid[20] - grid[19])
    fast = stage_rows(jp, grid, 3, limits)
    with pytest.MonkeyPatch.context() as mp:  # the path and its dynamics still sampled by the kernel: only the assembly differs
        mp.setattr(reachability, "_kernel", types.SimpleNamespace(KERNEL=None))
        slow = stage_rows(jp, grid, 3, limits)
    assert (fast.samples, fast.blocks) == (slow.samples, slow.blocks)
    for name in ("grid", "a", "b", "c", "scale", "limit", "offset", "curved_c", "sdd_coefficient"):
        got, want = getattr(fast, name), getattr(slow, name)
        assert got.shape == want.shape and np.array_equal(got, want), name
    assert slow.a[:, slow.blocks:slow.blocks + 9].any()
    # The shift basis the kernel made with the rows, and the shaped right-hand sides (with_slopes) from it.
    for got, want in zip(fast.shift_basis, slow.shift_basis):
        assert np.array_equal(got, want)
    rng = np.random.default_rng(3)
    n = len(grid) - 1
    w = np.where(rng.random(n) < 0.3, 0.0, rng.normal(0.0, 5.0, n))
    for v in (None, np.where(rng.random(n) < 0.3, 0.0, rng.normal(0.0, 50.0, n))):
        shaped = reachability.with_slopes(fast, w, v).c
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(reachability, "_kernel", types.SimpleNamespace(KERNEL=None))
            assert np.array_equal(shaped, reachability.with_slopes(slow, w, v).c)


@needs_kernel
@pytest.mark.parametrize("case", ["velocity", "acceleration", "torque", "friction", "tool", "tool speed"])
def test_kernel_dense_worst_equals_the_numpy_check(robot, optimal_profiles, case):
    """The planner's dense check (optimal._dense_excess): per interval, the kernel's largest joint
    limit ratio at the points and between them, and numpy's (limit_ratios.joint_ratios modelled by
    optimal._interval_peaks), on profiles with every kind of interval (rest, curved, linear), under
    velocity, acceleration and torque limits with and without friction and tool speed and
    acceleration limits: equal to rounding; the limits bind somewhere and the model between
    points raises some interval's worst."""
    from irb140.model.dynamics import path_dynamics
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp.limit_ratios import joint_ratios
    from irb140.planning.topp.optimal import PathLimits, _dense_points, _interval_peaks

    qd = (3.4907, 3.4907, 4.5379)
    limits = {"velocity": PathLimits(qd), "acceleration": PathLimits(qd, qdd_max=(20.0, 20.0, 20.0)),
              "torque": PathLimits(qd, tau_max=(300.0, 600.0, 150.0), friction=False),
              "friction": PathLimits(qd, tau_max=(300.0, 600.0, 150.0)),
              "tool": PathLimits(qd, qdd_max=(20.0, 20.0, 20.0), tool_speed_max=0.3, tool_acceleration_max=2.0),
              "tool speed": PathLimits(qd, tool_speed_max=0.3)}[case]
    jp = JointPath(robot.params, preset("hc"))
    peak, raised = [], []
    for profile in optimal_profiles:  # their path coordinates taken as the circle's
        s = _dense_points(np.asarray(profile.grid), 8)
        q, dq, ddq = jp.sample(s)
        dynamics = path_dynamics(robot.params, q, dq, ddq)
        ratios = np.stack(list(joint_ratios(jp, profile, limits, s, (q, dq, ddq), dynamics).values()))
        want = _interval_peaks(ratios, 8)
        got = np.empty(len(want))
        tool = limits.tool_speed_max is not None
        _, dp, ddp = jp.path.derivatives_batch(s)
        kernel.KERNEL.dense_worst(*profile._kernel_profile, s, dq, ddq, np.ascontiguousarray(np.stack(dynamics)),
                                  robot.params.coulomb if case == "friction" else None, robot.params.viscous,
                                  limits.qd_max, limits.qdd_max, limits.tau_max, dp if tool else None,
                                  ddp if tool else None, limits.tool_speed_max, limits.tool_acceleration_max, 8, got)
        # (at rest, x = 0 in one formula is 1e-19 in the other: sd = sqrt(x) differs by 3e-10)
        bad = ~np.isclose(got, want, rtol=1e-12, atol=1e-9)
        assert not bad.any(), (np.nonzero(bad)[0][:5], got[bad][:5], want[bad][:5])
        peak.append(want.max())
        raised.append(np.any(want > ratios.max(axis=0).reshape(len(want), 9).max(axis=1) + 1e-9))
    assert max(peak) > 0.5 and (any(raised) or case == "tool speed")  # (the tool speed peaks at the points here)


@needs_kernel
@pytest.mark.parametrize("name", ["hc", "sl"])
def test_the_planner_s_linear_period_is_the_profile_s_period(robot, name):
    """optimal._linear_period (the kernel's quadrature of packed numbers, no profile built) and the
    period of the OptimalProfile of the same grid, x and slopes: the same number; and with the
    pure-Python code, the profile's own."""
    from irb140.path.joint_path import JointPath
    from irb140.path.paths import preset
    from irb140.planning.topp import optimal

    name_, rng, limits = _planner_case(name)
    profile = optimal.solve(JointPath(robot.params, preset(name_)), rng, limits, intervals=100, slope_passes=1)
    assert profile.w is not None  # the slope pass won
    g, x, w = (np.asarray(v, dtype=float) for v in (profile.grid, profile.x, profile.w))
    assert optimal._linear_period(g, x, w) == profile.period()
    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(kernel, "KERNEL", None)
        assert optimal._linear_period(g, x, w) == profile.period()


@needs_kernel
def test_kernel_optimal_period_equals_the_python_quadrature(optimal_profiles):
    """A time-optimal profile's period (the whole profile): the compiled quadrature and the numpy
    one agree to rounding on planned hc, vc, sl profiles and on one with rest intervals; a part
    of a profile stays with the numpy code."""
    for profile in optimal_profiles:
        fast = profile.period()
        with pytest.MonkeyPatch.context() as mp:
            mp.setattr(kernel, "KERNEL", None)
            slow = profile.period()
            part = profile.period(profile.s_start, 0.5 * (profile.s_start + profile.s_end))
        assert fast == pytest.approx(slow, rel=1e-14) and 0.0 < part < slow
        assert profile.period(profile.s_start, 0.5 * (profile.s_start + profile.s_end)) == part

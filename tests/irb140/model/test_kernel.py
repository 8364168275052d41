"""The planner's compiled passes against the numpy code they replace (until the planner is written once)."""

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

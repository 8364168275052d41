"""The delayed loop: a predicting law on a delayed plant against the same law without delay.

A closed loop written here from the domain blocks (the plant, the motion generator, the law),
with a measurement delay line and, for Jacobi timing, the torque applied one step after it was
computed: the same timing the co-simulation gives, without the FMUs.
"""

from __future__ import annotations

import dataclasses
from collections import deque

import numpy as np
import pytest

from irb140.control import motion
from irb140.control.controllers import ControllerState, orbital_torque
from irb140.control.gains import feedback_design
from irb140.model.kinematics import fk
from irb140.model.parameters import SAMPLE_TIME
from irb140.planning.plans import plan
from irb140.scenario import load_scenario
from irb140.sim import plant
from tests.helpers import SCENARIOS

DT = SAMPLE_TIME


def run_loop(robot, case, gains, delay=0, jacobi=False, friction=False, truth=None, max_steps=1500):
    """Max distance of the tool from the path (m) over a run, or inf if the run diverges."""
    planned = plan(load_scenario(SCENARIOS / f"{case}.toml"))
    segs = motion.segments_of(planned)
    cfg = plant.PlantConfig(truth or robot.params, friction=friction)
    q0, _ = motion.start_configuration(segs)
    state = plant.initial_state(cfg, q0, (0.0, 0.0, 0.0))
    gen, memory = motion.initial_state(segs), ControllerState()
    line = deque([(state.q, state.qd)] * (delay + 1), maxlen=delay + 1)
    lead = (gains.loop_delay + 0.5) * DT
    pending = None
    worst = 0.0
    for k in range(max_steps):
        line.append((state.q, state.qd))
        q_meas, qd_meas = line[0]
        ref, gen = motion.reference(segs, gen, q_meas, DT if k else 0.0, motion.PHASE_WINDOW, lead)
        if ref.done:
            return worst
        tau, memory = orbital_torque(
            robot.params,
            gains,
            memory,
            q_meas,
            qd_meas,
            ref.q,
            ref.qd,
            ref.qdd,
            DT,
            friction,
            (ref.q_ff, ref.qd_ff, ref.qdd_ff),
        )
        applied = (pending if pending is not None else tau) if jacobi else tau
        pending = tau
        state = plant.step(cfg, state, applied, DT)
        if not np.all(np.abs(state.qd) < 100.0):
            return np.inf
        seg = planned.segments[ref.segment]
        p = np.array(fk(robot.params, state.q))
        s = seg.joint_path.path.project(tuple(p), ref.s)
        worst = max(worst, float(np.linalg.norm(p - np.array(seg.joint_path.path.point(s)))))
    raise AssertionError(f"{case} did not reach its end in {max_steps} steps")


@pytest.mark.parametrize("case", ["hc-s", "sl-s"])
def test_a_delayed_plant_with_a_perfect_model_is_tracked_as_well_as_the_undelayed_one(robot, case):
    # One design for every delay (the undelayed one's gains), the law told the delay: the prediction
    # over the commands in flight makes the delayed loop the undelayed one, later.
    # (What grows, by about a quarter of the undelayed deviation per sample, is a few micrometres.)
    base = dataclasses.replace(feedback_design(DT, noise_q=0.0).gains, payload_window=0.0)
    undelayed = run_loop(robot, case, base)
    deviations = {}
    for delay, jacobi in ((1, False), (3, False), (2, True)):
        told = dataclasses.replace(base, delay_steps=delay, timing="jacobi" if jacobi else "gauss-seidel")
        deviations[delay, jacobi] = run_loop(robot, case, told, delay, jacobi)
        assert deviations[delay, jacobi] <= 2.0 * undelayed, (delay, jacobi)
    # A Jacobi master's sample is one more sample of delay like any other.
    assert deviations[2, True] == pytest.approx(deviations[3, False], rel=1e-3)
    # Not told (no prediction), one sample of delay costs twenty times the deviation, three diverge.
    assert run_loop(robot, case, base, 1) > 20 * undelayed
    assert run_loop(robot, case, base, 3) == np.inf


def test_an_undeclared_sample_of_delay_keeps_the_default_design_on_the_path(robot):
    for jacobi in (False, True):
        gains = feedback_design(DT, timing="jacobi" if jacobi else "gauss-seidel").gains
        assert run_loop(robot, "hc-s", gains, 1, jacobi, friction=True) < 3e-3

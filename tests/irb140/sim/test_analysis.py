"""A run's status, its limit excess and whether it went as planned, and the exit codes they give."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from irb140.cosim import EXIT_CODES
from irb140.sim.analysis import LIMIT_TOLERANCE, LimitExcess, Status, as_planned, limit_excess, run_status

QD_MAX = (2.0, 3.0, 4.0)


def expected_status(error, limit_joint, reached_end, tracking_failed, limits_exceeded):
    """The documented precedence, written as a table: what stopped the run first names it."""
    rules = [
        (error == "interrupted", Status.INTERRUPTED),
        (error == "divergence", Status.DIVERGED),
        (bool(error), Status.UNIT_FAILED),
        (limit_joint != 0, Status.JOINT_LIMIT),
        (not reached_end, Status.NOT_REACHED),
        (tracking_failed, Status.TRACKING_FAILED),
        (limits_exceeded, Status.LIMITS_EXCEEDED),
    ]
    return next((status for hit, status in rules if hit), Status.COMPLETED)


@pytest.mark.parametrize(
    "case",
    list(
        itertools.product(
            ["", "interrupted", "divergence", "unit"], [0, 2, -3], [True, False], [True, False], [True, False]
        )
    ),
)
def test_the_status_follows_the_documented_precedence(case):
    assert run_status(*case) is expected_status(*case)


def test_every_status_has_its_exit_code():
    assert set(EXIT_CODES) == set(Status)
    assert EXIT_CODES[Status.COMPLETED] == 0 and EXIT_CODES[Status.INTERRUPTED] == 130
    failed = {Status.TRACKING_FAILED, Status.NOT_REACHED, Status.JOINT_LIMIT, Status.LIMITS_EXCEEDED}
    assert {EXIT_CODES[s] for s in failed} == {1}  # the run ended: the motion fell short
    assert EXIT_CODES[Status.DIVERGED] == EXIT_CODES[Status.UNIT_FAILED] == 3  # the simulation broke


def trace(n=50, dt=0.004):
    time = dt * np.arange(n)
    qd = np.zeros((n, 3))
    tau = np.zeros((n, 3))
    qd_ref = np.ones((n, 3))
    return time, qd, tau, qd_ref


def test_no_excess_within_the_tolerance():
    time, qd, tau, _ = trace()
    qd[10] = [LIMIT_TOLERANCE * v for v in QD_MAX]  # at the tolerance exactly: not beyond it
    assert limit_excess(time, qd, QD_MAX) is None
    assert limit_excess(time[:0], qd[:0], QD_MAX) is None


def test_the_worst_speed_excess_is_reported_by_its_ratio():
    time, qd, _, _ = trace()
    qd[7, 0] = -2.2  # 1.10 x joint 1's limit, negative: the size counts
    qd[30, 2] = 4.8  # 1.20 x joint 3's, the worst by ratio though joint 1's is not the largest speed
    qd[31, 1] = 3.4  # 1.133 x
    got = limit_excess(time, qd, QD_MAX)
    assert got == LimitExcess("joint speed", 3, 4.8, 4.0, time[30])
    assert got.ratio == pytest.approx(1.2)
    assert "joint 3's joint speed reached 4.8 rad/s, 1.200 times its limit 4 rad/s, at t = 0.120 s" == str(got)


def test_a_torque_excess_beats_a_smaller_speed_excess_and_limits_of_zero_are_none():
    time, qd, tau, qd_ref = trace()
    qd[5, 0] = 2.3  # 1.15 x
    tau[20:23, 1] = [-130.0, -150.0, -140.0]  # 1.5 x a limit of 100, three samples
    tau[40, 2] = 1e6  # joint 3 has no limit (0)
    got = limit_excess(time, qd, QD_MAX, tau, (50.0, 100.0, 0.0), qd_ref)
    assert got == LimitExcess("torque", 2, 150.0, 100.0, time[21])
    assert limit_excess(time, qd, QD_MAX, tau, None, qd_ref).quantity == "joint speed"  # no limits: speeds only


def test_a_lone_torque_sample_at_a_velocity_reversal_is_not_an_excess():
    time, qd, tau, qd_ref = trace()
    qd_ref[25:, 0] = -1.0  # joint 1's reference reverses between samples 24 and 25
    for k in (24, 25):  # the last sample before the reversal and the first after it
        tau[:] = 0.0
        tau[k, 0] = 200.0
        assert limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0), qd_ref) is None, k
    tau[:] = 0.0
    tau[26, 0] = 200.0  # one sample further: counted
    assert limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0), qd_ref).joint == 1
    tau[:] = 0.0
    tau[24:26, 0] = 200.0  # two samples in a row at the reversal: not alone, counted
    assert limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0), qd_ref).peak == 200.0
    tau[:] = 0.0
    tau[25, 0] = 200.0  # without the reference velocities there is no reversal to excuse it
    assert limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0)).peak == 200.0


def test_as_planned_only_for_the_speed_excess_the_plan_asks_for():
    speed = LimitExcess("joint speed", 3, 1.10 * 4.0, 4.0, 0.1)
    assert as_planned(Status.COMPLETED, None, 0.5)
    assert as_planned(Status.LIMITS_EXCEEDED, speed, 1.085)  # the thesis's hc splines
    assert not as_planned(Status.LIMITS_EXCEEDED, speed, LIMIT_TOLERANCE)  # a plan within the tolerance
    assert not as_planned(Status.LIMITS_EXCEEDED, speed, 1.0)
    over = LimitExcess("joint speed", 3, 1.2 * 4.0, 4.0, 0.1)
    assert not as_planned(Status.LIMITS_EXCEEDED, over, 1.1)  # 1.2 > 1.05 x 1.1: beyond what was planned
    at = LimitExcess("joint speed", 3, LIMIT_TOLERANCE * 1.1 * 4.0, 4.0, 0.1)
    assert as_planned(Status.LIMITS_EXCEEDED, at, 1.1)  # at the tolerance of the plan exactly
    assert not as_planned(Status.LIMITS_EXCEEDED, LimitExcess("torque", 2, 700.0, 600.0, 0.1), 1.085)
    assert not as_planned(Status.LIMITS_EXCEEDED, None, 1.085)
    for status in set(Status) - {Status.COMPLETED, Status.LIMITS_EXCEEDED}:
        assert not as_planned(status, speed, 1.085), status


def test_without_a_limit_flag_a_run_that_reached_its_end_completed():
    assert run_status("", 0, True, False) is Status.COMPLETED


def test_the_worst_excess_is_the_largest_ratio_not_the_largest_value_and_ties_keep_the_first():
    time, qd, tau, qd_ref = trace()
    qd[3, 0], qd[4, 2] = 2.4, 4.4  # joint 1 at 1.2 x its 2 rad/s, joint 3 at 1.1 x its 4 rad/s
    assert limit_excess(time, qd, QD_MAX).joint == 1
    qd[4, 1] = 3.6  # joint 2 at 1.2 x too: the first joint of a tie is kept
    assert limit_excess(time, qd, QD_MAX).joint == 1
    tau[10, 0], tau[11, 1] = 150.0, 720.0  # 1.5 x 100 on joint 1, 1.2 x 600 on joint 2
    got = limit_excess(time, qd, QD_MAX, tau, (100.0, 600.0, 0.0), qd_ref)
    assert (got.quantity, got.joint) == ("torque", 1)
    tau[10, 0] = 120.0  # 1.2 x: a torque tying the speed's ratio does not replace it
    assert limit_excess(time, qd, QD_MAX, tau, (100.0, 600.0, 0.0), qd_ref).quantity == "joint speed"


def test_every_joints_torque_is_checked_and_a_joint_without_a_limit_is_skipped():
    time, qd, tau, qd_ref = trace()
    tau[10, 2] = 2.0  # joint 3 over a limit of 1 N m
    assert limit_excess(time, qd, QD_MAX, tau, (0.0, 0.0, 1.0), qd_ref).joint == 3
    tau[10, 1] = 400.0  # joint 2 past 300 N m, after joint 1 without a limit
    assert limit_excess(time, qd, QD_MAX, tau, (0.0, 300.0, 0.0), qd_ref).joint == 2


def test_a_torque_within_its_tolerance_is_no_excess():
    time, qd, tau, qd_ref = trace()
    tau[10] = [50.0, -LIMIT_TOLERANCE * 100.0, 99.0]  # below, at the tolerance exactly, below
    assert limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0), qd_ref) is None


@pytest.mark.parametrize(
    "first, last, spike",
    [(0, 1, 0), (48, 49, 49)],  # a reversal at either end of the recording, the spike beside it
)
def test_a_reversal_at_an_end_of_the_recording_excuses_its_lone_sample(first, last, spike):
    time, qd, tau, qd_ref = trace()
    qd_ref[last:, 0] = -1.0  # reverses between samples `first` and `last`
    tau[spike, 0] = 200.0
    assert limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0), qd_ref) is None


@pytest.mark.parametrize(
    "pair, values",
    [((24, 25), (300.0, 200.0)), ((23, 24), (200.0, 300.0)), ((25, 26), (300.0, 200.0))],
)
def test_an_excess_of_two_samples_beside_a_reversal_counts_at_its_peak(pair, values):
    # Joint 1's reference reverses between samples 24 and 25 (24 and 25 are "at" it): a pair is
    # no lone sample, whichever of its samples is at the reversal, and its peak is reported.
    time, qd, tau, qd_ref = trace()
    qd_ref[25:, 0] = -1.0
    tau[list(pair), 0] = values
    got = limit_excess(time, qd, QD_MAX, tau, (100.0, 100.0, 100.0), qd_ref)
    assert got.peak == 300.0 and got.time == time[pair[values.index(300.0)]]

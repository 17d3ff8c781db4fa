"""Hostile inputs to the execution core: bad tracked poses, implausible jumps, bad time scales."""

import math

import numpy as np
import pytest

from dmp_lfd.execution import (
    TIME_SCALE_RANGE,
    ExecuteErrorCode,
    ExecutionError,
    ExecutionSettings,
    ExecutionState,
    TaskExecution,
    observation_fault,
    segments_from_task,
)
from dmp_lfd.kinematics.ik import CartesianIK
from sim_bridge.line_task import DOWN, IDENTITY, line_task

CAN = np.array([0.45, -0.15, 0.0])
OFFSET = np.array([0.0, 0.0, 0.25])
START = np.array([0.40, 0.0, 0.35])


def _approach(**settings):
    """An approach to above the can (2 s), referring to the can, started at t = 0."""
    task = line_task(START, CAN + OFFSET, 2.0, "can", OFFSET, n_basis=20, rate=100.0)
    ex = TaskExecution(segments_from_task(task), 0.08, settings=ExecutionSettings(**settings))
    ex.update_object("can", CAN, IDENTITY, 0.0, now=0.0)
    ex.start(0.0, START, DOWN)
    return ex


def _step(ex, now, dt=0.002):
    return ex.step(now, dt, START, DOWN)


def test_observation_fault_names_what_is_wrong():
    assert observation_fault(CAN, IDENTITY, 1.0, 1.0, 0.2) == ""
    assert observation_fault(CAN + [math.nan, 0, 0], IDENTITY, 1.0, 1.0, 0.2) == "non-finite"
    assert observation_fault(CAN, IDENTITY, math.inf, 1.0, 0.2) == "non-finite"
    assert observation_fault(CAN, np.zeros(4), 1.0, 1.0, 0.2) == "zero quaternion"
    assert "future" in observation_fault(CAN, IDENTITY, 1.5, 1.0, 0.2)
    assert observation_fault(CAN, IDENTITY, 1.5, None, 0.2) == ""  # no clock: no future check


def test_nan_and_future_poses_are_dropped_counted_and_hide_nothing():
    ex = _approach()
    assert not ex.update_object("can", CAN + [math.nan, 0, 0], IDENTITY, 0.1, now=0.1)
    assert not ex.update_object("can", CAN + [0.02, 0, 0], IDENTITY, 1000.0, now=0.1)
    assert ex.poses_dropped == 2
    # Later real poses are still taken (the future one did not become the newest): the can
    # moved 3 cm, seen twice.
    assert ex.update_object("can", CAN + [0.03, 0, 0], IDENTITY, 0.2, now=0.2)
    assert ex.update_object("can", CAN + [0.03, 0, 0], IDENTITY, 0.23, now=0.23)
    _step(ex, 0.23)
    assert ex.goal[0] == pytest.approx(CAN + [0.03, 0, 0] + OFFSET)


def test_a_stored_pose_from_before_a_clock_reset_is_replaced():
    ex = TaskExecution(_approach().segments, 0.08)
    ex.update_object(
        "can", CAN, IDENTITY, 50.0
    )  # seen before the clock went back (no `now` given)
    assert ex.update_object("can", CAN + [0.01, 0, 0], IDENTITY, 0.5, now=0.5)
    assert ex.objects["can"][2] == 0.5


def test_a_reference_object_jumping_faster_than_plausible_holds_the_arm():
    ex = _approach()
    held = _step(ex, 0.002).position
    assert not ex.update_object("can", CAN + [2.0, 0, 0], IDENTITY, 0.1, now=0.1)
    assert ex.state == ExecutionState.FAILED
    assert ex.error.code == ExecuteErrorCode.OBJECT_IMPLAUSIBLE
    assert "jumped 2.000 m" in str(ex.error)
    assert _step(ex, 0.104).position == pytest.approx(held)  # the command holds
    assert ex.goal[0] == pytest.approx(CAN + OFFSET)  # the goal did not follow the glitch


def test_a_push_at_a_plausible_speed_is_followed():
    ex = _approach()
    for k in range(1, 31):  # 15 cm in 1 s, tracked at 30 Hz with 5 mm noise
        noise = np.random.default_rng(k).normal(0.0, 0.005, 3)
        ex.update_object("can", CAN + [0.15 * k / 30, 0, 0] + noise, IDENTITY, k / 30, now=k / 30)
        _step(ex, k / 30)
    assert ex.state != ExecutionState.FAILED, ex.error


def test_a_goal_out_of_reach_is_implausible():
    ex = _approach(reach_radius=1.0, reach_center=(0.0, 0.0, 0.333), max_object_speed=0.0)
    for stamp in (0.1, 0.13):  # no speed check: reach only
        ex.update_object("can", CAN + [1.5, 0, 0], IDENTITY, stamp, now=stamp)
    with pytest.raises(ExecutionError) as info:
        _step(ex, 0.13)
    assert info.value.code == ExecuteErrorCode.OBJECT_IMPLAUSIBLE
    assert "beyond its reach" in str(info.value)


@pytest.mark.parametrize("scale", [1e9, 4.01, 0.24, 1e-3, 0.0, -1.0, math.nan, math.inf])
def test_time_scale_outside_its_range_is_refused(scale):
    with pytest.raises(ExecutionError) as info:
        TaskExecution(_approach().segments, 0.08, settings=ExecutionSettings(time_scale=scale))
    assert info.value.code == ExecuteErrorCode.INVALID_TIME_SCALE


@pytest.mark.parametrize("scale", TIME_SCALE_RANGE)
def test_time_scale_range_ends_are_accepted(scale):
    TaskExecution(_approach().segments, 0.08, settings=ExecutionSettings(time_scale=scale))


@pytest.mark.parametrize(
    "offset, quaternion",
    [((math.nan, 0, 0), IDENTITY), ((0, 0, 0), IDENTITY * 2), ((0, 0, 0), [math.inf, 0, 0, 0])],
)
def test_a_task_with_a_bad_goal_offset_is_invalid(offset, quaternion):
    task = line_task(START, CAN + OFFSET, 2.0, "can", offset, quaternion)
    with pytest.raises(ExecutionError) as info:
        segments_from_task(task)
    assert info.value.code == ExecuteErrorCode.INVALID_TASK
    assert "segments[0].goal_offset" in str(info.value)


@pytest.mark.parametrize("robot", ["panda", "ur5e"])
def test_reach_bounds_every_configuration(robot):
    ik = CartesianIK.from_description(robot, "tcp")
    center, radius = ik.reach()
    rng = np.random.default_rng(7)
    farthest = max(
        np.linalg.norm(
            ik.forward_kinematics(rng.uniform(ik.lower_limits, ik.upper_limits))[0] - center
        )
        for _ in range(2000)
    )
    assert farthest <= radius
    assert farthest > 0.75 * radius  # a bound that still catches a glitch 2 m away

"""A reference object that the arm carries along must stop the execution, not be chased."""

import numpy as np
import pytest

from dmp_core import CartesianDMP
from dmp_lfd.execution import (
    ExecuteErrorCode,
    ExecutionError,
    ExecutionSegment,
    ExecutionSettings,
    ExecutionState,
    TaskExecution,
)
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path

DOWN = np.array([0.0, 1.0, 0.0, 0.0])
UNIT = np.array([1.0, 0.0, 0.0, 0.0])
CUP = np.array([0.45, 0.15, 0.0])
OFFSET = np.array([0.0, 0.0, 0.2])  # goal above the cup (release of the held can)


def _carry(settings=None):
    """A carry of the can from right above the cup to its release pose, referring to the cup."""
    t, p = minimum_jerk_path(CUP + [0.0, -0.05, 0.12], [(CUP + OFFSET, 2.0)])
    seg = ExecutionSegment(
        CartesianDMP(n_basis=20).fit(t, p, np.tile(DOWN, (t.size, 1))),
        reference_object="cup",
        goal_offset_position=OFFSET,
        goal_offset_quaternion=DOWN,
        gripper_action=GripperAction.RELEASE,
        held_object="can",
    )
    ex = TaskExecution([seg], 0.08, settings=settings)
    ex.update_object("cup", CUP, UNIT, 0.0)
    ex.start(0.0, p[0], DOWN)
    return ex, p[0]


def _run(ex, start, cup_at, steps=1000, dt=0.002):
    """Step ``ex`` with the cup where ``cup_at(k, target)`` puts it (target: the last command)."""
    now, target = 0.0, start
    for k in range(steps):
        now += dt
        ex.update_object("cup", cup_at(k, target), UNIT, now)
        target = ex.step(now, dt, start, DOWN).position


def _attached(k, target):
    """The cup hanging on the carried can: it rises with the target."""
    return target - (CUP + [0.0, -0.05, 0.12]) + CUP


def test_a_cup_that_rises_with_the_arm_stops_with_reference_carried():
    ex, start = _carry()
    with pytest.raises(ExecutionError) as info:
        _run(ex, start, _attached)
    assert info.value.code == ExecuteErrorCode.REFERENCE_CARRIED
    assert "'cup'" in str(info.value) and "'can'" in str(info.value)
    assert ex.state == ExecutionState.FAILED
    assert ex.goal[0][2] < CUP[2] + OFFSET[2] + 0.04  # the goal did not chase it up


def test_a_cup_standing_tilted_from_the_start_is_not_taken_for_carried():
    """A cup knocked onto its rim before the segment (base 3 cm up) stays where it is."""
    ex, start = _carry()
    _run(ex, start, lambda k, target: CUP + [0.0, 0.0, 0.035])
    assert ex.state != ExecutionState.FAILED


def test_a_cup_pushed_across_the_table_is_followed():
    ex, start = _carry()

    def pushed(k, target):  # 10 cm sideways over the first 0.2 s, on the table
        return CUP + [0.0, 0.001 * min(k, 100), 0.0]

    _run(ex, start, pushed, steps=800)  # it then stands still for longer than tracking_window
    assert ex.state != ExecutionState.FAILED
    # Followed to within the goal update threshold (1 mm).
    assert ex.goal[0] == pytest.approx(pushed(100, None) + OFFSET, abs=1e-3)
    assert ex.goal_updates > 10


def test_the_guard_can_be_switched_off():
    ex, start = _carry(ExecutionSettings(carried_height=0.0))
    _run(ex, start, _attached)
    assert ex.state != ExecutionState.FAILED

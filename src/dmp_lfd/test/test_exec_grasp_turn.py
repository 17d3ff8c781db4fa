"""Grasps and releases of a symmetric object turn so the fingers do not reach into a neighbour."""

import math

import numpy as np
import pytest

from dmp_core import CartesianDMP
from dmp_lfd.execution import ExecutionSegment, ExecutionSettings, TaskExecution, grasp_turn
from dmp_lfd.execution.goals import compose as _compose
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down; its y axis (the fingers) along world -y
UNIT = np.array([1.0, 0.0, 0.0, 0.0])
CAN = np.array([0.45, -0.15, 0.0])
GRASP = np.array([0.0, 0.0, 0.09])


def _closing(q):
    """Closing direction (tool y) in the world."""
    return _compose(np.zeros(3), q, np.array([0.0, 1.0, 0.0]), UNIT)[0]


@pytest.mark.parametrize("bearing", np.radians([0, 30, 89, 90, 135, 180, -60]))
def test_the_fingers_close_across_the_line_to_the_neighbour(bearing):
    neighbour = CAN + 0.12 * np.array([math.cos(bearing), math.sin(bearing), 0.0])
    p, q = grasp_turn(CAN + GRASP, DOWN, CAN, neighbour)
    away = (neighbour - CAN)[:2] / 0.12
    assert abs(float(_closing(q)[:2] @ away)) < 1e-9  # at right angles to the neighbour
    np.testing.assert_allclose(p, CAN + GRASP, atol=1e-12)  # on the axis: the position stays
    # The smallest turn: at most 90 deg from the demonstrated closing direction.
    assert float(_closing(q) @ _closing(DOWN)) >= -1e-9
    np.testing.assert_allclose(
        _compose(np.zeros(3), q, [0, 0, 1.0], UNIT)[0], [0, 0, -1.0], atol=1e-12
    )  # still approaching from above


def test_an_off_axis_grasp_turns_about_the_object_axis():
    side = CAN + [0.04, 0.0, 0.06]
    p, _ = grasp_turn(side, DOWN, CAN, CAN + [0.0, 0.12, 0.0])
    assert np.linalg.norm(p[:2] - CAN[:2]) == pytest.approx(0.04)
    assert p[2] == pytest.approx(side[2])


def test_a_vertical_closing_direction_is_left_as_it_is():
    up = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])  # tool y up
    p, q = grasp_turn(CAN + GRASP, up, CAN, CAN + [0.0, 0.12, 0.0])
    np.testing.assert_array_equal(q, up)


def _execution(action, held, settings):
    t, path = minimum_jerk_path(CAN + GRASP + [0, 0, 0.2], [(CAN + GRASP, 2.0)])
    seg = ExecutionSegment(
        CartesianDMP(n_basis=10).fit(t, path, np.tile(DOWN, (t.size, 1))),
        reference_object="can" if action == GripperAction.GRASP else "cup",
        goal_offset_position=GRASP
        if action == GripperAction.GRASP
        else np.array([0.0, -0.12, 0.09]),
        goal_offset_quaternion=DOWN,
        gripper_action=action,
        held_object=held,
    )
    ex = TaskExecution([seg], 0.14, settings=settings)
    return ex, seg


@pytest.mark.parametrize("cup_offset, turned", [(0.12, True), (0.25, False)])
def test_a_grasp_next_to_the_cup_turns_only_within_grasp_clearance(cup_offset, turned):
    ex, _ = _execution(
        GripperAction.GRASP, "", ExecutionSettings(symmetric_objects=("can", "cup"))
    )
    ex.update_object("cup", CAN + [0.0, cup_offset, 0.0], UNIT, 0.0)
    ex.update_object("can", CAN, UNIT, 0.0)
    ex.start(0.0, CAN + GRASP + [0, 0, 0.2], DOWN)
    closing = _closing(ex.goal[1])
    assert abs(closing[1]) < 1e-6 if turned else abs(closing[1]) == pytest.approx(1.0)


def test_a_put_down_beside_the_cup_turns_the_opening_fingers_away_from_it():
    ex, _ = _execution(
        GripperAction.RELEASE, "can", ExecutionSettings(symmetric_objects=("can", "cup"))
    )
    ex.update_object("cup", CAN + [0.0, 0.12, 0.0], UNIT, 0.0)
    ex.start(0.0, CAN + GRASP + [0, 0, 0.2], DOWN)
    assert abs(_closing(ex.goal[1])[1]) < 1e-6


def test_a_release_into_the_cup_or_of_an_asymmetric_object_is_as_demonstrated():
    ex, seg = _execution(
        GripperAction.RELEASE, "can", ExecutionSettings(symmetric_objects=("can", "cup"))
    )
    seg.goal_offset_position = np.array([0.0, 0.0, 0.2])  # over the cup: released into it
    ex.update_object("cup", CAN, UNIT, 0.0)
    ex.start(0.0, CAN + GRASP + [0, 0, 0.2], DOWN)
    np.testing.assert_allclose(ex.goal[1], DOWN, atol=1e-12)
    ex, _ = _execution(GripperAction.RELEASE, "box", ExecutionSettings(symmetric_objects=("cup",)))
    ex.update_object("cup", CAN + [0.0, 0.12, 0.0], UNIT, 0.0)
    ex.start(0.0, CAN + GRASP + [0, 0, 0.2], DOWN)
    np.testing.assert_allclose(ex.goal[1], DOWN, atol=1e-12)

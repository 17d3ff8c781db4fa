"""A segment whose reference object is the object it holds puts it back where it was grasped."""

import numpy as np

from dmp_core import CartesianDMP
from dmp_lfd.execution import ExecutionSegment, ExecutionState, TaskExecution
from dmp_lfd.learning.segmentation import GripperAction

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down (wxyz)
UNIT = np.array([1.0, 0.0, 0.0, 0.0])
CAN = np.array([0.45, -0.12, 0.0])  # the can in the demonstration
GRASP = np.array([0.0, 0.0, 0.09])  # tool in the can's frame when grasping


def _line_dmp(a, b, duration=1.5, rate=100.0):
    t = np.arange(int(duration * rate) + 1) / rate
    u = t / duration
    p = a + np.outer(10 * u**3 - 15 * u**4 + 6 * u**5, b - a)
    return CartesianDMP(n_basis=20).fit(t, p, np.tile(DOWN, (t.size, 1)))


def _segment(start, end, reference, offset, gripper_action=GripperAction.NONE, held=""):
    """A line from ``start`` to ``end`` whose goal is ``offset`` in ``reference``, tool down."""
    return ExecutionSegment(
        _line_dmp(start, end),
        reference_object=reference,
        goal_offset_position=offset,
        goal_offset_quaternion=DOWN,
        gripper_action=gripper_action,
        held_object=held,
    )


def _task():
    start = CAN + [0.0, 0.1, 0.3]
    carried = CAN + GRASP + [0.0, 0.25, 0.15]
    return [
        _segment(start, CAN + GRASP, "can", GRASP, GripperAction.GRASP),
        _segment(CAN + GRASP, carried, "cup", [0.0, -0.07, 0.24], held="can"),
        _segment(carried, CAN + GRASP, "can", GRASP, GripperAction.RELEASE, held="can"),
    ]


def _run(can_at, cup_at, cup_pushed_to):
    """A perfect arm; the can moves with the hand once grasped, the cup is pushed mid-way."""
    ex = TaskExecution(_task(), 0.08)
    now, dt = 0.0, 0.002
    ex.update_objects({"can": (can_at, UNIT), "cup": (cup_at, UNIT)}, now)
    p, q = CAN + [0.0, 0.1, 0.3], DOWN.copy()
    ex.start(now, p, q)
    places = []
    while ex.state not in (ExecutionState.SUCCEEDED, ExecutionState.FAILED) and now < 20.0:
        held = ex.index >= 1
        can = p - GRASP if held else can_at
        cup = cup_pushed_to if ex.index == 2 else cup_at
        ex.update_objects({"can": (can, UNIT), "cup": (cup, UNIT)}, now)
        cmd = ex.step(now, dt, p, q)
        p, q = cmd.position, cmd.quaternion
        if ex.index == 2:
            places.append(ex.reference_pose()[0])
        now += dt
    return ex, p, places


def test_put_back_returns_to_the_grasp_place_whatever_the_cup_does():
    can_at = CAN + [0.06, -0.04, 0.0]
    ex, p, places = _run(can_at, np.array([0.43, 0.14, 0.0]), np.array([0.50, 0.25, 0.0]))
    assert ex.state == ExecutionState.SUCCEEDED, ex.error
    np.testing.assert_allclose(p, can_at + GRASP, atol=0.004)
    np.testing.assert_allclose(places[-1], can_at, atol=1e-12)  # the place, not the can in hand


def test_put_back_without_a_grasp_keeps_the_learned_goal():
    seg = _task()[2]
    ex = TaskExecution([seg], 0.08)
    ex.update_object("can", CAN + [0.1, 0.0, 0.0], UNIT, 0.0)
    ex.start(0.0, CAN + GRASP + [0.0, 0.25, 0.15], DOWN)
    np.testing.assert_allclose(ex.goal[0], seg.dmp.goal_position, atol=1e-12)

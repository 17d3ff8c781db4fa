"""A segment that starts after a grasp departs as demonstrated before its goal adapts to a moved
reference object; a segment that starts free adapts at once."""

import numpy as np

from dmp_core import CartesianDMP
from dmp_lfd.execution import ExecutionSegment, ExecutionSettings, ExecutionState, TaskExecution
from dmp_lfd.execution.goals import departure_profile
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down (wxyz)
START = np.array([0.4, -0.1, 0.1])
OBJECT = np.array([0.4, 0.2, 0.0])  # reference object in the demonstration
OFFSET = np.array([0.0, -0.05, 0.25])  # goal in the object's frame


def _lift_then_carry_dmp():
    """Hold 0.5 s (the gripper closes), lift 10 cm in 1 s, then carry to the goal in 1.5 s."""
    lift = START + [0.0, 0.0, 0.10]
    t, p = minimum_jerk_path(START, [(START, 0.5), (lift, 1.0), (OBJECT + OFFSET, 1.5)])
    return CartesianDMP(n_basis=40).fit(t, p, np.tile(DOWN, (len(t), 1)))


def _grasp_segment():
    """Stand still at START for 0.5 s, then grasp (no reference object)."""
    t = np.linspace(0.0, 0.5, 51)
    dmp = CartesianDMP(n_basis=10).fit(t, np.tile(START, (t.size, 1)), np.tile(DOWN, (t.size, 1)))
    return ExecutionSegment(dmp, gripper_action=GripperAction.GRASP)


def _run(departure_distance, moved_by, after_grasp=True):
    seg = ExecutionSegment(
        _lift_then_carry_dmp(),
        reference_object="cup",
        goal_offset_position=OFFSET,
        goal_offset_quaternion=DOWN,
    )
    segments = [_grasp_segment(), seg] if after_grasp else [seg]
    ex = TaskExecution(
        segments, 0.08, settings=ExecutionSettings(departure_distance=departure_distance)
    )
    ex.update_object("cup", OBJECT + moved_by, [1.0, 0.0, 0.0, 0.0], 0.0)
    p, q = START.copy(), DOWN.copy()
    ex.start(0.0, p, q)
    path, now, dt = [], 0.0, 0.002
    while ex.state not in (ExecutionState.SUCCEEDED, ExecutionState.FAILED) and now < 10.0:
        ex.update_object("cup", OBJECT + moved_by, [1.0, 0.0, 0.0, 0.0], now)
        cmd = ex.step(now, dt, p, q)
        p, q = cmd.position, cmd.quaternion  # a perfect arm
        path.append(p.copy())
        now += dt
    return ex, np.array(path)


def _sideways_while_low(path):
    low = path[:, 2] < START[2] + 0.02  # before the lift has cleared 2 cm
    return float(np.max(np.linalg.norm(path[low, :2] - START[:2], axis=1)))


def test_the_lift_stays_vertical_and_the_goal_still_adapts():
    moved = np.array([0.15, 0.10, 0.0])
    ex, path = _run(0.05, moved)
    assert ex.state == ExecutionState.SUCCEEDED
    assert _sideways_while_low(path) < 0.005
    np.testing.assert_allclose(path[-1], OBJECT + moved + OFFSET, atol=0.005)


def test_without_departure_the_plain_dmp_moves_sideways_at_once():
    ex, path = _run(0.0, np.array([0.15, 0.10, 0.0]))
    assert ex.state == ExecutionState.SUCCEEDED
    assert _sideways_while_low(path) > 0.05


def test_a_segment_that_starts_free_adapts_at_once():
    ex, path = _run(0.05, np.array([0.15, 0.10, 0.0]), after_grasp=False)
    assert ex.state == ExecutionState.SUCCEEDED
    assert _sideways_while_low(path) > 0.05


def test_unmoved_scene_reproduces_the_demonstration():
    _, blended = _run(0.05, np.zeros(3))
    _, plain = _run(0.0, np.zeros(3))
    n = min(len(blended), len(plain))
    assert np.max(np.linalg.norm(blended[:n] - plain[:n], axis=1)) < 1e-3


def test_profile_rises_over_the_departure_distance():
    dmp = _lift_then_carry_dmp()
    u, m = departure_profile(dmp, 0.05)
    assert m[0] == 0.0 and m[-1] == 1.0 and np.all(np.diff(m) >= 0.0)
    t_full = u[np.argmax(m >= 1.0)] * dmp.tau
    assert 0.5 < t_full < 1.5  # during the lift, after the hold
    assert departure_profile(dmp, 0.0) is None

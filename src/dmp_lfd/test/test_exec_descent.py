"""A grasp approach whose object moved late gets above it before its final vertical descent."""

import numpy as np

from dmp_core import CartesianDMP
from dmp_lfd.execution import ExecutionSegment, ExecutionSettings, ExecutionState, TaskExecution
from dmp_lfd.execution.goals import descent_profile
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down (wxyz)
UNIT = np.array([1.0, 0.0, 0.0, 0.0])
HOME = np.array([0.40, 0.0, 0.35])
CAN = np.array([0.45, -0.12, 0.0])
GRASP = np.array([0.0, 0.0, 0.09])  # tool in the can's frame when grasping
ABOVE = 0.12  # the demonstrated descent starts this high [m]


def _approach_dmp(rate=100.0):
    """Home to 12 cm above the can in 2 s, then straight down in 1.2 s (the teacher's approach)."""
    goal = CAN + GRASP
    t, p = minimum_jerk_path(HOME, [(goal + [0, 0, ABOVE], 2.0), (goal, 1.2)], rate)
    return CartesianDMP(n_basis=40).fit(t, p, np.tile(DOWN, (len(t), 1)))


def _run(slope, push_at=1.6, push=(0.0, 0.08, 0.0)):
    seg = ExecutionSegment(
        _approach_dmp(),
        reference_object="can",
        goal_offset_position=GRASP,
        goal_offset_quaternion=DOWN,
        gripper_action=GripperAction.GRASP,
    )
    ex = TaskExecution([seg], 0.08, settings=ExecutionSettings(descent_slope=slope))
    now, dt = 0.0, 0.002
    ex.update_object("can", CAN, UNIT, now)
    p, q = HOME.copy(), DOWN.copy()
    ex.start(now, p, q)
    path = []
    while ex.state not in (ExecutionState.SUCCEEDED, ExecutionState.FAILED) and now < 10.0:
        can = CAN + (np.asarray(push) if now >= push_at else 0.0)
        ex.update_object("can", can, UNIT, now)
        cmd = ex.step(now, dt, p, q)
        p, q = cmd.position, cmd.quaternion  # a perfect arm
        path.append(p.copy())
        now += dt
    return ex, np.array(path), CAN + np.asarray(push)


def _worst_offset_low(path, can):
    """Largest horizontal distance from the can while the tool is less than 4 cm above its
    grasp height (where open fingers reach down to the can's top)."""
    low = path[:, 2] < can[2] + GRASP[2] + 0.04
    return float(np.max(np.linalg.norm(path[low, :2] - can[:2], axis=1)))


def test_profile_finds_the_demonstrated_descent():
    u, clearance = descent_profile(_approach_dmp(), 0.003)
    assert 0.5 < u * 3.2 < 2.3  # the corner above the can, 2 s into 3.2 s
    assert abs(clearance - ABOVE) < 0.01
    assert descent_profile(_approach_dmp(), 0.0) is None


def test_a_late_push_is_caught_up_above_the_object():
    ex, path, can = _run(8.0)
    assert ex.state == ExecutionState.SUCCEEDED
    assert _worst_offset_low(path, can) < 0.008
    np.testing.assert_allclose(path[-1], can + GRASP, atol=0.005)


def test_without_the_guard_the_descent_is_diagonal():
    ex, path, can = _run(0.0)
    assert _worst_offset_low(path, can) > 0.015


def test_an_unmoved_object_is_approached_as_demonstrated():
    _, guarded, _ = _run(8.0, push=(0.0, 0.0, 0.0))
    _, plain, _ = _run(0.0, push=(0.0, 0.0, 0.0))
    n = min(len(guarded), len(plain))
    assert np.max(np.linalg.norm(guarded[:n] - plain[:n], axis=1)) < 1e-3

"""Task learning: one DMP per segment that reproduces it, goals restorable from the references."""

import numpy as np
import pytest

from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.learning import synthetic_demos as sd
from dmp_lfd.learning.segmentation import EventKind, GripperAction
from dmp_lfd.learning.task_learning import learn_task
from dmp_lfd.transforms import pose_compose


@pytest.fixture(scope="module")
def pouring():
    return learn_task(sd.pouring(rate=250.0, noise=False).demonstration, "pouring")


def test_segments_follow_the_events(pouring):
    task = pouring.task
    assert [
        (s.event_kind, s.gripper_action, s.reference_object, s.held_object) for s in task.segments
    ] == [
        (EventKind.GRIPPER, GripperAction.GRASP, "can", ""),
        (EventKind.ROTATION, GripperAction.NONE, "cup", "can"),  # the pour starts
        (EventKind.ROTATION, GripperAction.NONE, "cup", "can"),  # it stops
        (EventKind.ROTATION, GripperAction.NONE, "cup", "can"),  # the roll back starts
        (EventKind.ROTATION, GripperAction.NONE, "cup", "can"),  # it stops
        (EventKind.GRIPPER, GripperAction.RELEASE, "can", "can"),  # back where it was grasped
        (EventKind.END, GripperAction.NONE, "", ""),
    ]
    for a, b in zip(task.segments[:-1], task.segments[1:]):
        assert a.end_time == b.start_time
    assert task.segments[0].start_time == 0.0
    assert task.segments[-1].end_time == pytest.approx(pouring.demonstration.t[-1])


def test_dmps_reproduce_their_segments(pouring):
    t = pouring.demonstration.t
    for s in pouring.task.segments:
        sel = (t >= s.start_time) & (t <= s.end_time)
        T, P, V, A, Q, W = s.dmp.rollout(dt=0.004)
        ref = np.array(
            [np.interp(T, t[sel] - s.start_time, pouring.positions[sel, k]) for k in range(3)]
        ).T
        assert np.max(np.linalg.norm(P - ref, axis=1)) < 0.01  # 1 cm along the whole segment
        np.testing.assert_allclose(P[-1], pouring.positions[sel][-1], atol=2e-3)


def test_goal_is_reference_pose_times_offset(pouring):
    seg = pouring.segmentation
    for s, ev in zip(pouring.task.segments, seg.events):
        at = ev.index
        if s.reference_object == s.held_object:  # a put-back: the place of the grasp
            at = next(m.start_index for m in seg.manipulations if m.end_index == ev.index)
        op, oq = seg.tracks[s.reference_object].pose_at(at)
        gp, gq = pose_compose(op, oq, s.offset_position, s.offset_quaternion)
        d = s.dmp.to_dict()
        np.testing.assert_allclose(gp, d["goal_position"], atol=1e-9)
        assert abs(abs(np.dot(gq, d["goal_quaternion"])) - 1.0) < 1e-9


def test_moved_object_goal_uses_updated_pose():
    """Coke in cup: the second grasp's goal follows the can where it was put down."""
    result = learn_task(sd.coke_in_cup(rate=250.0, noise=False).demonstration, "coke")
    second_grasp = result.task.segments[2]
    assert second_grasp.reference_object == "can"
    place = sd.CUP + [0.0, -0.11, 0.02]
    goal = np.array(second_grasp.dmp.to_dict()["goal_position"])
    np.testing.assert_allclose(goal - second_grasp.offset_position, place, atol=1e-3)


def test_joint_demonstration_goes_through_forward_kinematics():
    robot = RobotModel.from_description("panda", "right_hand")
    truth = sd.joint_space_demo(robot, duration=24.0, rate=250.0, seed=1)
    demo = truth.demonstration
    result = learn_task(demo, "joints")
    p, q = robot.forward_kinematics(demo.joint_names, demo.joint_positions)
    np.testing.assert_allclose(result.positions, p, atol=1e-12)
    events = result.segmentation.events
    grasp = next(e for e in events if e.gripper_action == GripperAction.GRASP)
    release = next(e for e in events if e.gripper_action == GripperAction.RELEASE)
    assert abs(grasp.time - truth.events[0].time) < 0.1 and grasp.reference_object == "can"
    assert release.reference_object == "can"  # put back at the grasp configuration: its place


def test_core_does_not_import_rclpy():
    import subprocess
    import sys

    code = (
        "import sys; import dmp_lfd.learning.task_learning, dmp_lfd.learning.segmentation, "
        "dmp_lfd.io.bags, "
        "dmp_lfd.io.conversions, dmp_lfd.learning.figures, dmp_lfd.learn_cli, "
        "dmp_lfd.kinematics.robot_model; "
        "print('rclpy' in sys.modules)"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"

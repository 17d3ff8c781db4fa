"""/learn_dmp_lfd across processes: learn_node as a subprocess, an rclpy client in this process."""

import copy
import os

import numpy as np
from ros_testing import spin_until, start_learn_node

from dmp_lfd.io import bags
from dmp_lfd.io.conversions import RclpyTypes, demonstration_msg_from_demonstration
from dmp_lfd.learning import synthetic_demos as sd
from lfd_msgs.srv import LearnDMPLfD


def _call(node, client, demo_msg, name, save=False):
    request = LearnDMPLfD.Request(demonstration=demo_msg, task_name=name, save=save)
    return spin_until(node, client.call_async(request), timeout_sec=30.0)


def _bad_requests(good, good_msg, types):
    """(message, task name, save, expected error code) of each malformed request, derived
    from the good demonstration ``good`` (``good_msg`` as a message)."""
    bad = []
    empty = copy.deepcopy(good)
    empty.t, empty.joint_positions, empty.gripper_width = (
        empty.t[:1],
        empty.joint_positions[:1],
        empty.gripper_width[:1],
    )
    empty.positions, empty.quaternions = empty.positions[:1], empty.quaternions[:1]
    bad.append(
        (
            demonstration_msg_from_demonstration(empty, types),
            "e",
            False,
            LearnDMPLfD.Response.EMPTY_DEMONSTRATION,
        )
    )
    nan = copy.deepcopy(good)
    nan.gripper_width[100] = np.nan
    bad.append(
        (
            demonstration_msg_from_demonstration(nan, types),
            "n",
            False,
            LearnDMPLfD.Response.NON_FINITE_VALUES,
        )
    )
    dup = copy.deepcopy(good)
    dup.object_names = ["can", "can"]
    bad.append(
        (
            demonstration_msg_from_demonstration(dup, types),
            "d",
            False,
            LearnDMPLfD.Response.DUPLICATE_OBJECT_NAME,
        )
    )
    still = copy.deepcopy(good)
    still.gripper_width[:] = sd.OPEN
    bad.append(
        (
            demonstration_msg_from_demonstration(still, types),
            "s",
            False,
            LearnDMPLfD.Response.NO_GRIPPER_EVENT,
        )
    )
    bad.append((good_msg, "../outside", True, LearnDMPLfD.Response.INVALID_TASK_NAME))
    big = sd.coke_in_cup(rate=2000.0, noise=False).demonstration  # 63,000 > max_samples
    bad.append(
        (
            demonstration_msg_from_demonstration(big, types),
            "big",
            False,
            LearnDMPLfD.Response.DEMONSTRATION_TOO_LARGE,
        )
    )
    joints = copy.deepcopy(good)
    joints.positions = joints.quaternions = None
    joints.joint_names = ["joint1", "nonexistent_joint"]
    joints.joint_positions = np.zeros((joints.n_samples, 2))
    joints.robot_description, joints.end_effector_frame = "panda", "right_hand"
    bad.append(
        (
            demonstration_msg_from_demonstration(joints, types),
            "j",
            False,
            LearnDMPLfD.Response.UNKNOWN_JOINT,
        )
    )
    return bad


def test_learn_service_good_and_bad_requests(ros_node, start_process, tmp_path):
    out = tmp_path / "tasks"
    node_process, client = start_learn_node(
        ros_node, start_process, {"output_directory": out, "max_samples": 50000}
    )
    types = RclpyTypes()
    good = sd.coke_in_cup(rate=200.0).demonstration
    good_msg = demonstration_msg_from_demonstration(good, types)

    response = _call(ros_node, client, good_msg, "coke", save=True)
    assert response.success, response.error_msg
    assert response.error_code == LearnDMPLfD.Response.SUCCESS
    assert [s.reference_object for s in response.task.segments] == ["can", "cup", "can", "cup", ""]
    assert response.bag_path == str(out / "coke") and os.path.isdir(response.bag_path)
    saved = bags.read_task(response.bag_path)
    assert [s.reference_object for s in saved.segments] == ["can", "cup", "can", "cup", ""]

    bad = _bad_requests(good, good_msg, types)
    for msg, name, save, code in bad:
        response = _call(ros_node, client, msg, name, save)
        assert not response.success
        assert response.error_code == code, (name, response.error_code, response.error_msg)
        assert response.error_msg
    assert not (tmp_path / "outside").exists()

    response = _call(ros_node, client, good_msg, "coke_again")  # still serving
    assert response.success and response.bag_path == ""
    assert node_process.poll() is None

"""Every kind of bad input gets its LearnDMPLfD error code and a message naming the problem."""

import copy

import numpy as np
import pytest

from dmp_lfd import synthetic_demos as sd
from dmp_lfd.bag_io import lfd_typestore
from dmp_lfd.conversions import RosbagsTypes, demonstration_from_msg, demonstration_to_msg
from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.parameters import SegmentationParameters
from dmp_lfd.task_learning import learn_task, validate_task_name

URDF = """<?xml version="1.0"?>
<robot name="arm"><link name="base"/><link name="l1"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tool"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""


@pytest.fixture(scope="module")
def types():
    return RosbagsTypes(lfd_typestore())


@pytest.fixture(scope="module")
def good(types):
    return sd.touch(rate=100.0, noise=False).demonstration


def _learn_from(demo, types, compact=True, **kwargs):
    msg = demonstration_to_msg(demo, types, compact=compact)
    return learn_task(demonstration_from_msg(msg), **kwargs)


def _expect(code, fn, *words):
    with pytest.raises(LearningError) as info:
        fn()
    assert info.value.code == code, str(info.value)
    for w in words:
        assert w in str(info.value), str(info.value)


def test_good_demonstration_both_forms(good, types):
    for compact in (True, False):
        result = _learn_from(copy.deepcopy(good), types, compact=compact, name="ok")
        assert len(result.task.segments) == 4


@pytest.mark.parametrize("n", [0, 1])
def test_empty_and_one_sample(good, types, n):
    demo = copy.deepcopy(good)
    demo.t, demo.joint_positions = demo.t[:n], demo.joint_positions[:n]
    demo.gripper_width, demo.positions, demo.quaternions = (
        demo.gripper_width[:n], demo.positions[:n], demo.quaternions[:n])
    _expect(ErrorCode.EMPTY_DEMONSTRATION, lambda: _learn_from(demo, types), "at least 2")


def test_unequal_lengths(good, types):
    demo = copy.deepcopy(good)
    demo.gripper_width = demo.gripper_width[:-3]
    _expect(ErrorCode.INCONSISTENT_LENGTHS, lambda: _learn_from(demo, types), "gripper_width")
    demo = copy.deepcopy(good)
    demo.positions, demo.quaternions = demo.positions[:-1], demo.quaternions[:-1]
    _expect(ErrorCode.INCONSISTENT_LENGTHS, lambda: _learn_from(demo, types), "end_effector_poses")


def test_point_with_wrong_joint_count(types):
    store = lfd_typestore()
    demo = sd.touch(rate=20.0, noise=False).demonstration
    demo.joint_names = ["j1", "j2"]
    demo.joint_positions = np.zeros((demo.n_samples, 2))
    msg = demonstration_to_msg(demo, types, compact=False)
    msg.joint_trajectory.points[5].positions = np.zeros(3)
    _expect(ErrorCode.INCONSISTENT_LENGTHS, lambda: demonstration_from_msg(msg), "points[5]")
    msg = demonstration_to_msg(demo, types, compact=True)
    msg.joint_positions = np.zeros(7)
    _expect(ErrorCode.INCONSISTENT_LENGTHS, lambda: demonstration_from_msg(msg), "joint_positions")
    assert store is not None


@pytest.mark.parametrize("field,value", [("gripper_width", np.nan), ("positions", np.inf),
                                         ("t", np.nan), ("object_positions", -np.inf)])
def test_non_finite(good, types, field, value):
    demo = copy.deepcopy(good)
    arr = getattr(demo, field)
    arr.flat[min(7, arr.size - 1)] = value
    _expect(ErrorCode.NON_FINITE_VALUES, lambda: _learn_from(demo, types), "non-finite")


def test_time_backwards(good, types):
    demo = copy.deepcopy(good)
    demo.t[50] = demo.t[48]
    _expect(ErrorCode.TIME_NOT_INCREASING, lambda: _learn_from(demo, types), "points[50]")


@pytest.fixture
def joint_demo(tmp_path):
    path = tmp_path / "arm.urdf"
    path.write_text(URDF)
    demo = sd.touch(rate=50.0, noise=False).demonstration
    n = demo.n_samples
    demo.positions = demo.quaternions = None
    demo.joint_names = ["j1", "j2"]
    demo.joint_positions = np.zeros((n, 2))
    demo.robot_description = str(path)
    demo.end_effector_frame = "tool"
    return demo


def test_unknown_joint(joint_demo, types):
    joint_demo.joint_names = ["j1", "wrist"]
    _expect(ErrorCode.UNKNOWN_JOINT, lambda: _learn_from(joint_demo, types), "wrist", "j2")


def test_unknown_frame(joint_demo, types):
    joint_demo.end_effector_frame = "flange"
    _expect(ErrorCode.UNKNOWN_FRAME, lambda: _learn_from(joint_demo, types), "flange", "tool")


@pytest.mark.parametrize("description", ["", "/no/such/robot.urdf", "not_a_robot"])
def test_invalid_robot_description(joint_demo, types, description):
    joint_demo.robot_description = description
    _expect(ErrorCode.INVALID_ROBOT_DESCRIPTION, lambda: _learn_from(joint_demo, types),
            "robot_description")


def test_joint_demo_without_gripper_motion(joint_demo, types):
    joint_demo.gripper_width[:] = sd.OPEN
    _expect(ErrorCode.NO_GRIPPER_EVENT, lambda: _learn_from(joint_demo, types), "gripper_width")


@pytest.mark.parametrize("which", ["end_effector", "object"])
def test_non_unit_quaternion(good, types, which):
    demo = copy.deepcopy(good)
    if which == "end_effector":
        demo.quaternions[10] *= 1.1
        words = ("end_effector_poses.orientation[10]",)
    else:
        demo.object_quaternions[1] = [0.0, 0.0, 0.0, 0.0]
        words = ("objects[].pose.orientation[1]",)
    _expect(ErrorCode.INVALID_QUATERNION, lambda: _learn_from(demo, types), *words)


def test_no_objects(good, types):
    demo = copy.deepcopy(good)
    demo.object_names, demo.object_positions = [], np.zeros((0, 3))
    demo.object_quaternions = np.zeros((0, 4))
    _expect(ErrorCode.NO_OBJECTS, lambda: _learn_from(demo, types), "objects")


@pytest.mark.parametrize("names", [["can", "can"], ["can", ""]])
def test_duplicate_or_empty_object_names(good, types, names):
    demo = copy.deepcopy(good)
    demo.object_names = names
    _expect(ErrorCode.DUPLICATE_OBJECT_NAME, lambda: _learn_from(demo, types), "objects[1].name")


def test_no_gripper_event(good, types):
    demo = copy.deepcopy(good)
    demo.gripper_width[:] = sd.OPEN
    _expect(ErrorCode.NO_GRIPPER_EVENT, lambda: _learn_from(demo, types), "no grasp or release")


@pytest.mark.parametrize("name", ["", "../up", "/abs", "a/b", ".hidden", "x..y", "sp ace",
                                  "a" * 200])
def test_invalid_task_name(name):
    _expect(ErrorCode.INVALID_TASK_NAME, lambda: validate_task_name(name), "task_name")


def test_too_large(good, types):
    _expect(ErrorCode.DEMONSTRATION_TOO_LARGE,
            lambda: _learn_from(copy.deepcopy(good), types, max_samples=100), "max_samples")


def test_invalid_parameters(good, types):
    params = SegmentationParameters(min_segment_duration=-1.0)
    _expect(ErrorCode.INVALID_PARAMETERS,
            lambda: _learn_from(copy.deepcopy(good), types, parameters=params), "min_segment_duration")


def test_error_codes_match_the_service():
    srv = pytest.importorskip("lfd_msgs.srv")
    for code in ErrorCode:
        assert getattr(srv.LearnDMPLfD.Response, code.name) == int(code)

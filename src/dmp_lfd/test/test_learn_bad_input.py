"""Every kind of bad input gets its LearnDMPLfD error code and a message naming the problem."""

import copy
import hashlib
import os
import time

import numpy as np
import pytest

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io import bags
from dmp_lfd.io.bags import lfd_typestore
from dmp_lfd.io.conversions import (
    RosbagsTypes,
    demonstration_from_msg,
    demonstration_msg_from_demonstration,
)
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.learn_cli import run as learn_cli
from dmp_lfd.learning import synthetic_demos as sd
from dmp_lfd.learning.demonstration import validate_demonstration
from dmp_lfd.learning.parameters import LearningLimits, SegmentationParameters
from dmp_lfd.learning.segmentation import detect_gripper_events, smooth
from dmp_lfd.learning.task_learning import learn_task, validate_task_name

URDF = sd.TWO_JOINT_URDF


@pytest.fixture(scope="module")
def types():
    return RosbagsTypes(lfd_typestore())


@pytest.fixture(scope="module")
def good(types):
    return sd.touch(rate=100.0, noise=False).demonstration


def _learn_from(demo, types, compact=True, **kwargs):
    msg = demonstration_msg_from_demonstration(demo, types, compact=compact)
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
        demo.gripper_width[:n],
        demo.positions[:n],
        demo.quaternions[:n],
    )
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
    msg = demonstration_msg_from_demonstration(demo, types, compact=False)
    msg.joint_trajectory.points[5].positions = np.zeros(3)
    _expect(ErrorCode.INCONSISTENT_LENGTHS, lambda: demonstration_from_msg(msg), "points[5]")
    msg = demonstration_msg_from_demonstration(demo, types, compact=True)
    msg.joint_positions = np.zeros(7)
    _expect(ErrorCode.INCONSISTENT_LENGTHS, lambda: demonstration_from_msg(msg), "joint_positions")
    assert store is not None


@pytest.mark.parametrize(
    "field,value",
    [
        ("gripper_width", np.nan),
        ("positions", np.inf),
        ("t", np.nan),
        ("object_positions", -np.inf),
    ],
)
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
    _expect(
        ErrorCode.INVALID_ROBOT_DESCRIPTION,
        lambda: _learn_from(joint_demo, types),
        "robot_description",
    )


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


@pytest.mark.parametrize(
    "name", ["", "../up", "/abs", "a/b", ".hidden", "x..y", "sp ace", "a" * 200]
)
def test_invalid_task_name(name):
    _expect(ErrorCode.INVALID_TASK_NAME, lambda: validate_task_name(name), "task_name")


def test_too_large(good, types):
    _expect(
        ErrorCode.DEMONSTRATION_TOO_LARGE,
        lambda: _learn_from(copy.deepcopy(good), types, max_samples=100),
        "max_samples",
    )


def test_invalid_parameters(good, types):
    params = SegmentationParameters(min_segment_duration=-1.0)
    _expect(
        ErrorCode.INVALID_PARAMETERS,
        lambda: _learn_from(copy.deepcopy(good), types, parameters=params),
        "min_segment_duration",
    )


def test_error_codes_match_the_service():
    srv = pytest.importorskip("lfd_msgs.srv")
    for code in ErrorCode:
        assert getattr(srv.LearnDMPLfD.Response, code.name) == int(code)


# -- request limits and the defects of the fault run ---------------------------------------------


def _scaled_times(demo, factor):
    demo.t = demo.t * factor
    return demo


@pytest.mark.parametrize("spacing", [2e-7, 1e-12])  # [s]: a 2e6-tap kernel; INTERNAL_ERROR
def test_sample_spacing_too_small(good, types, spacing):
    demo = _scaled_times(copy.deepcopy(good), spacing / np.median(np.diff(good.t)))
    t0 = time.perf_counter()
    _expect(
        ErrorCode.SAMPLE_SPACING_TOO_SMALL, lambda: _learn_from(demo, types), "min_sample_spacing"
    )
    assert time.perf_counter() - t0 < 2.0


def test_smoothing_cost_does_not_grow_with_tiny_dt():
    x = np.random.default_rng(3).normal(size=(20_000, 3))
    t0 = time.perf_counter()
    y = smooth(x, 0.05, 1e-12)  # a kernel of 4e11 taps if built
    assert time.perf_counter() - t0 < 2.0
    assert np.allclose(y, x.mean(axis=0), atol=1e-9)


def test_demonstration_too_long(good, types):
    demo = _scaled_times(copy.deepcopy(good), 1e300)
    _expect(ErrorCode.DEMONSTRATION_TOO_LONG, lambda: _learn_from(demo, types), "max_duration")


def test_too_many_joints_or_objects(good, types):
    limits = LearningLimits()
    demo = copy.deepcopy(good)
    demo.joint_names = [f"j{k}" for k in range(limits.max_joints + 1)]
    demo.joint_positions = np.zeros((demo.n_samples, limits.max_joints + 1))
    _expect(ErrorCode.DEMONSTRATION_TOO_LARGE, lambda: validate_demonstration(demo), "max_joints")
    demo = copy.deepcopy(good)
    extra = limits.max_objects + 1 - len(demo.object_names)
    demo.object_names = list(demo.object_names) + [f"o{k}" for k in range(extra)]
    demo.object_positions = np.vstack([demo.object_positions, np.ones((extra, 3))])
    demo.object_quaternions = np.vstack(
        [demo.object_quaternions, np.tile([1.0, 0.0, 0.0, 0.0], (extra, 1))]
    )
    _expect(ErrorCode.DEMONSTRATION_TOO_LARGE, lambda: _learn_from(demo, types), "max_objects")


def _chain_mjcf(n):
    bodies = "".join(f'<body name="b{k}"><joint name="j{k}" axis="0 0 1"/>' for k in range(n))
    return f"<mujoco><worldbody>{bodies}<site name='tool'/>{'</body>' * n}</worldbody></mujoco>"


def test_robot_description_too_large(joint_demo, types, tmp_path):
    limits = LearningLimits(model_directories=(str(tmp_path),))
    huge = tmp_path / "huge.urdf"
    with open(huge, "wb") as handle:
        handle.truncate(1 << 30)  # a sparse 1 GiB file: its size is refused before reading
    joint_demo.robot_description = str(huge)
    t0 = time.perf_counter()
    _expect(
        ErrorCode.ROBOT_DESCRIPTION_TOO_LARGE,
        lambda: _learn_from(joint_demo, types, limits=limits),
        "max_description_size",
    )
    assert time.perf_counter() - t0 < 2.0
    joint_demo.robot_description = URDF.replace("<robot", "<!--" + " " * (2 << 20) + "--><robot")
    _expect(
        ErrorCode.ROBOT_DESCRIPTION_TOO_LARGE,
        lambda: _learn_from(joint_demo, types, limits=limits),
        "max_description_size",
    )
    # A small text that Pinocchio's MJCF parser would need gigabytes for (301 joints).
    joint_demo.robot_description = _chain_mjcf(301)
    _expect(
        ErrorCode.ROBOT_DESCRIPTION_TOO_LARGE,
        lambda: _learn_from(joint_demo, types, limits=limits),
        "max_description_joints",
    )
    # Nesting that would overflow the parser's stack.
    joint_demo.robot_description = (
        "<mujoco><worldbody>" + "<body>" * 20_000 + "</body>" * 20_000 + "</worldbody></mujoco>"
    )
    _expect(
        ErrorCode.INVALID_ROBOT_DESCRIPTION,
        lambda: _learn_from(joint_demo, types, limits=limits),
        "deeper",
    )


def test_description_paths_only_under_model_directories(joint_demo, types, tmp_path):
    models = tmp_path / "models"
    models.mkdir()
    (models / "arm.urdf").write_text(URDF)
    outside = tmp_path / "outside.urdf"
    outside.write_text(URDF)
    (models / "link.urdf").symlink_to(outside)
    limits = LearningLimits(model_directories=(str(models),))
    messages = []
    for description in (
        str(outside),
        str(tmp_path / "missing.urdf"),
        "/etc/hostname",
        f"{models}/../outside.urdf",
        str(models / "link.urdf"),
        "../outside.urdf",
    ):
        joint_demo.robot_description = description
        with pytest.raises(LearningError) as info:
            _learn_from(joint_demo, types, limits=limits)
        assert info.value.code == ErrorCode.INVALID_ROBOT_DESCRIPTION, str(info.value)
        messages.append(str(info.value))
    assert len(set(messages)) == 1, messages
    assert str(models) in messages[0] and "outside" not in messages[0]
    # Files under the directory (absolute or relative to it), URDF and MJCF text.
    for description, joints in (
        (str(models / "arm.urdf"), ["j1", "j2"]),
        ("arm.urdf", ["j1", "j2"]),
        (URDF, ["j1", "j2"]),
        (_chain_mjcf(2), ["j0", "j1"]),
    ):
        joint_demo.robot_description, joint_demo.joint_names = description, joints
        assert _learn_from(copy.deepcopy(joint_demo), types, limits=limits).task.segments
    # Trusted callers (the controller, the execution node, learn_cli) keep any path.
    assert RobotModel.from_description(str(outside), "tool").joint_names == ["j1", "j2"]


def _demo_bag(tmp_path, seed):
    robot = RobotModel.from_description("panda", "right_hand")
    demo = sd.joint_space_demo(robot, duration=12.0, rate=100.0, seed=seed).demonstration
    return bags.write_demonstration(demo, tmp_path / f"demo{seed}"), robot.description_path


def _tree_digest(path):
    digest = hashlib.sha256()
    for root, _, files in sorted(os.walk(path)):
        for name in sorted(files):
            digest.update(name.encode())
            with open(os.path.join(root, name), "rb") as handle:
                digest.update(handle.read())
    return digest.hexdigest()


def test_learn_cli_does_not_replace_a_task_bag(tmp_path, capsys):
    first, robot = _demo_bag(tmp_path, 1)
    second, _ = _demo_bag(tmp_path, 2)
    out = tmp_path / "tasks"
    args = ["--robot", robot, "--ee-frame", "right_hand", "--out", str(out), "--name", "t"]
    assert learn_cli([first, *args]) == 0
    before = _tree_digest(out / "t")
    capsys.readouterr()
    assert learn_cli([second, *args]) == 2
    err = capsys.readouterr().err
    assert "TASK_EXISTS" in err and err.count("\n") == 1, err
    assert _tree_digest(out / "t") == before
    assert learn_cli([second, *args, "--overwrite"]) == 0
    assert _tree_digest(out / "t") != before


def test_two_samples_have_no_segment(good, types):
    demo = sd.two_samples(good)  # a grasp between them: learned with 0 segments before
    _expect(ErrorCode.NO_SEGMENTS, lambda: _learn_from(demo, types), "segment")


def test_missing_or_duplicate_joint(types):
    robot = RobotModel.from_description("panda", "right_hand")
    demo = sd.joint_space_demo(robot, duration=12.0, rate=100.0, seed=0).demonstration
    demo.robot_description = "panda"
    assert "gripper_finger_joint1" not in demo.joint_names  # fingers may be left out
    assert _learn_from(copy.deepcopy(demo), types).task.segments
    dropped = copy.deepcopy(demo)
    dropped.joint_names = demo.joint_names[:-1]
    dropped.joint_positions = demo.joint_positions[:, :-1]
    _expect(ErrorCode.MISSING_JOINT, lambda: _learn_from(dropped, types), "joint7")
    doubled = copy.deepcopy(demo)
    doubled.joint_names = demo.joint_names + ["joint1"]
    doubled.joint_positions = np.hstack([demo.joint_positions, demo.joint_positions[:, :1]])
    _expect(ErrorCode.DUPLICATE_JOINT_NAME, lambda: _learn_from(doubled, types), "'joint1'")


@pytest.mark.parametrize("width", [1e30, -0.01, 0.6])
def test_gripper_width_outside_range(good, types, width):
    demo = copy.deepcopy(good)
    demo.gripper_width[:] = width
    _expect(ErrorCode.INVALID_GRIPPER_WIDTH, lambda: _learn_from(demo, types), "max_gripper_width")


@pytest.mark.parametrize("width", [0.0, 0.085, 0.5, 1e30])
def test_constant_gripper_width_has_no_event(good, width):
    t = good.t + np.random.default_rng(0).uniform(0.0, 1e-3, good.n_samples)  # not uniform
    events = detect_gripper_events(
        np.sort(t), np.full(good.n_samples, width), SegmentationParameters()
    )[-1]
    assert events == []

"""Faults at the learning service's process boundary: requests that were unbounded, overwrote a
recorded bag, probed files or were learned wrongly. Each test reproduces a defect of the
fault-injection run against a real learn_node process and an rclpy client in this process, and
checks what a client sees: the specific error code, an answer within 2 s, a node still serving.

One learn_node (default limits, a model directory and an output directory of its own) serves the
whole module.
"""

import copy
import hashlib
import os
import signal
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")

from ros_testing import PYTHON, spin_until  # noqa: E402

from dmp_lfd.io.conversions import RclpyTypes, demonstration_msg_from_demonstration  # noqa: E402
from dmp_lfd.kinematics.robot_model import RobotModel  # noqa: E402
from dmp_lfd.learning import synthetic_demos as sd  # noqa: E402
from dmp_lfd.ros.client import LearnFailed, LfdClient  # noqa: E402
from dmp_lfd.ros.pipeline import ros_args  # noqa: E402
from dmp_lfd.ros.processes import start_process, stop_processes  # noqa: E402
from lfd_msgs.srv import LearnDMPLfD  # noqa: E402

R = LearnDMPLfD.Response
FAST = 2.0  # [s] a generous bound: a refusal is checked before any work

URDF = sd.TWO_JOINT_URDF


@pytest.fixture(scope="module")
def service(tmp_path_factory):
    root = tmp_path_factory.mktemp("learn")
    models, tasks = root / "models", root / "tasks"
    models.mkdir()
    (models / "arm.urdf").write_text(URDF)
    command = [
        PYTHON,
        "-m",
        "dmp_lfd.ros.learn_node",
        *ros_args({"output_directory": str(tasks), "model_directories": [str(models)]}),
    ]
    process = start_process(command, root / "learn_node.log", append=True)
    yield {"root": root, "models": models, "tasks": tasks, "process": process}
    stop_processes([process], signal.SIGINT)


@pytest.fixture
def learn(service, ros_node):
    """``learn(demo_or_msg, name, ...)`` -> (response, seconds); waits for the service once."""
    client = ros_node.create_client(LearnDMPLfD, "/learn_dmp_lfd")
    assert client.wait_for_service(timeout_sec=60.0), "learn_node did not come up"
    types = RclpyTypes()

    def call(demo, name="t", save=False, overwrite=False):
        request = LearnDMPLfD.Request(
            demonstration=demonstration_msg_from_demonstration(demo, types),
            task_name=name,
            save=save,
            overwrite=overwrite,
        )
        t0 = time.monotonic()
        response = spin_until(ros_node, client.call_async(request), timeout_sec=60.0)
        return response, time.monotonic() - t0

    call.types = types
    yield call
    ros_node.destroy_client(client)


@pytest.fixture(scope="module")
def small():
    """A demonstration that learns in milliseconds (poses given)."""
    return sd.touch(rate=50.0, noise=False).demonstration


def _refused(learn, small, demo, code, *words):
    """The request gets ``code`` fast and a message with ``words``; the node learns after it."""
    response, seconds = learn(demo)
    assert response.error_code == code, (response.error_code, response.error_msg)
    assert not response.success and seconds < FAST, seconds
    for word in words:
        assert word in response.error_msg, response.error_msg
    after, _ = learn(small)
    assert after.success, after.error_msg
    return response


def _joint_demo(small, description, joints=("j1", "j2")):
    demo = copy.deepcopy(small)
    demo.positions = demo.quaternions = None
    demo.joint_names = list(joints)
    demo.joint_positions = np.zeros((demo.n_samples, len(joints)))
    demo.robot_description, demo.end_effector_frame = description, "tool"
    return demo


def test_unbounded_requests_are_refused_fast(service, learn, small):
    """Tiny spacing, huge times, too many objects, huge descriptions: each its code, at once."""
    for factor in (1e-10, 1e-5):  # 2 ps apart: INTERNAL_ERROR before; 200 ns: a 2e6-tap kernel
        spacing = copy.deepcopy(small)
        spacing.t = spacing.t * factor  # small is at 50 Hz
        _refused(learn, small, spacing, R.SAMPLE_SPACING_TOO_SMALL, "min_sample_spacing")
    long = copy.deepcopy(small)
    long.t = long.t * 1e300
    _refused(learn, small, long, R.DEMONSTRATION_TOO_LONG, "max_duration")
    poses = sd.touch(rate=1200.0, noise=False).demonstration  # 25,321 poses, one message each
    _refused(learn, small, poses, R.DEMONSTRATION_TOO_LARGE, "max_message_samples")
    crowd = copy.deepcopy(small)
    crowd.object_names = [f"o{k}" for k in range(1000)]
    crowd.object_positions = np.random.default_rng(0).uniform(-1.0, 1.0, (1000, 3))
    crowd.object_quaternions = np.tile([1.0, 0.0, 0.0, 0.0], (1000, 1))
    _refused(learn, small, crowd, R.DEMONSTRATION_TOO_LARGE, "max_objects")
    big_file = service["models"] / "big.urdf"
    big_file.write_text(URDF.replace("<robot", "<!--" + "x" * (2 << 20) + "--><robot"))
    _refused(
        learn,
        small,
        _joint_demo(small, str(big_file)),
        R.ROBOT_DESCRIPTION_TOO_LARGE,
        "max_description_size",
    )
    text = URDF.replace("<robot", "<!--" + "x" * (2 << 20) + "--><robot")
    _refused(
        learn,
        small,
        _joint_demo(small, text),
        R.ROBOT_DESCRIPTION_TOO_LARGE,
        "max_description_size",
    )
    bodies = "".join(f'<body name="b{k}"><joint name="j{k}"/>' for k in range(301))
    mjcf = f"<mujoco><worldbody>{bodies}<site name='tool'/>{'</body>' * 301}</worldbody></mujoco>"
    _refused(
        learn,
        small,
        _joint_demo(small, mjcf),
        R.ROBOT_DESCRIPTION_TOO_LARGE,
        "max_description_joints",
    )  # 14 kB that Pinocchio's MJCF parser needs 1 GB for
    assert service["process"].poll() is None


def _digest(path):
    digest = hashlib.sha256()
    for root, _, files in sorted(os.walk(path)):
        for name in sorted(files):
            with open(os.path.join(root, name), "rb") as handle:
                digest.update(name.encode() + handle.read())
    return digest.hexdigest()


def test_existing_task_bag_is_kept(service, learn, small, ros_node):
    first, _ = learn(small, "kept", save=True)
    assert first.success, first.error_msg
    before = _digest(first.bag_path)
    other = sd.coke_in_cup(rate=50.0, noise=False).demonstration  # a different task
    client = LfdClient(node=ros_node, executor=ros_node.executor_for_test)
    try:
        t0 = time.monotonic()
        with pytest.raises(LearnFailed) as info:
            client.learn(
                demonstration_msg_from_demonstration(other, learn.types), "kept", save=True
            )
        assert info.value.code == R.TASK_EXISTS, str(info.value)
        assert time.monotonic() - t0 < FAST
        assert _digest(first.bag_path) == before  # byte for byte
        _, bag = client.learn(
            demonstration_msg_from_demonstration(other, learn.types),
            "kept",
            save=True,
            overwrite=True,
        )  # still serving, and replaces when asked
        assert bag == first.bag_path and _digest(bag) != before
    finally:
        client.close()


def test_description_paths_do_not_probe_files(service, learn, small):
    outside = service["root"] / "outside.urdf"
    outside.write_text(URDF)
    messages = []
    for description in (
        str(outside),
        str(service["root"] / "missing.urdf"),
        f"{service['models']}/../outside.urdf",
        "../outside.urdf",
    ):
        response = _refused(
            learn,
            small,
            _joint_demo(small, description),
            R.INVALID_ROBOT_DESCRIPTION,
            str(service["models"]),
        )
        messages.append(response.error_msg)
    assert len(set(messages)) == 1, messages  # existing or not: the same answer
    for description in ("arm.urdf", str(service["models"] / "arm.urdf"), URDF):
        response, _ = learn(_joint_demo(small, description))
        assert response.success, response.error_msg


def test_two_samples_have_no_segment(learn, small):
    demo = sd.two_samples(small)  # a grasp between them: learned with 0 segments before
    _refused(learn, small, demo, R.NO_SEGMENTS, "segment")


def test_missing_or_duplicate_joint(learn, small):
    robot = RobotModel.from_description("panda", "right_hand")
    demo = sd.joint_space_demo(robot, duration=12.0, rate=50.0, seed=0).demonstration
    demo.robot_description = "panda"
    dropped = copy.deepcopy(demo)  # an arm joint left out: learned at its neutral position before
    dropped.joint_names, dropped.joint_positions = (
        demo.joint_names[1:],
        demo.joint_positions[:, 1:],
    )
    _refused(learn, small, dropped, R.MISSING_JOINT, "joint1")
    doubled = copy.deepcopy(demo)
    doubled.joint_names = demo.joint_names + ["joint3"]
    doubled.joint_positions = np.hstack([demo.joint_positions, demo.joint_positions[:, 2:3]])
    _refused(learn, small, doubled, R.DUPLICATE_JOINT_NAME, "'joint3'")


def test_absurd_gripper_width_is_refused(learn, small):
    demo = copy.deepcopy(small)
    demo.gripper_width[:] = 1e30  # three events from FFT rounding before
    _refused(learn, small, demo, R.INVALID_GRIPPER_WIDTH, "max_gripper_width")

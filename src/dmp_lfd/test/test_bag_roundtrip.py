"""Bags both ways: a recorded demonstration (MCAP and sqlite3) in, a task bag out and back."""

import os

import numpy as np
import pytest
import yaml

from dmp_lfd.io import bags
from dmp_lfd.io.demonstration_reader import read_demonstration
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.learn_cli import run as learn_cli
from dmp_lfd.learning import synthetic_demos as sd
from dmp_lfd.learning.parameters import SegmentationParameters
from dmp_lfd.learning.task_learning import chain_joint_names, learn_task


@pytest.fixture(scope="module")
def robot():
    return RobotModel.from_description("panda", "right_hand")


@pytest.fixture(scope="module")
def joint_demo(robot):
    return sd.joint_space_demo(robot, duration=24.0, rate=200.0, seed=2)


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_demonstration_bag_round_trip(tmp_path, robot, joint_demo, storage):
    demo = joint_demo.demonstration
    path = bags.write_demonstration(demo, tmp_path / "demo", storage=storage, gripper_rate=50.0)
    meta = yaml.safe_load(open(os.path.join(path, "metadata.yaml")))["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == storage
    read = read_demonstration(
        path, robot.description_path, "right_hand", joint_names=chain_joint_names(robot)
    )
    assert read.joint_names == demo.joint_names
    np.testing.assert_allclose(read.t, demo.t, atol=1e-6)
    np.testing.assert_array_equal(read.joint_positions, demo.joint_positions)
    # The gripper, recorded at 50 Hz, is interpolated onto the 200 Hz joint stamps.
    assert np.max(np.abs(read.gripper_width - demo.gripper_width)) < 1e-3
    assert read.object_names == ["can", "cup"]
    np.testing.assert_allclose(read.object_positions, demo.object_positions, atol=1e-12)
    assert read.object_trajectories["can"][0].shape == (demo.n_samples, 3)
    a = learn_task(demo, "a")
    b = learn_task(read, "b")
    assert [(e.kind, e.gripper_action, e.reference_object) for e in a.segmentation.events] == [
        (e.kind, e.gripper_action, e.reference_object) for e in b.segmentation.events
    ]
    for ea, eb in zip(a.segmentation.events, b.segmentation.events):
        assert abs(ea.time - eb.time) <= 0.05


def test_demonstration_bag_writer_records_message_by_message(tmp_path, robot):
    """What the teacher records while simulating: sim-time stamps from 0, velocities and efforts,
    objects stamped when observed and logged when published, quaternions xyzw in the messages."""
    from rosbags.rosbag2 import Reader

    names = robot.joint_names
    q_can = np.array([0.5, 0.5, 0.5, 0.5])  # wxyz
    with bags.DemonstrationBagWriter(tmp_path / "rec") as writer:
        for k in range(50):
            t = 0.01 * k
            writer.joint_state(
                t, names, np.full(len(names), t), np.ones(len(names)), np.zeros(len(names))
            )
            writer.gripper_width(t, 0.08 - 0.001 * k)
            if k % 5 == 0:
                writer.tracked_objects(
                    t,
                    {"can": ([0.4, 0.0, t], q_can), "cup": ([0.5, 0.2, 0.0], [1.0, 0, 0, 0])},
                    stamp=max(t - 0.02, 0.0),
                )
    meta = yaml.safe_load(open(writer.path / "metadata.yaml"))["rosbag2_bagfile_information"]
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    store = bags.lfd_typestore()
    with Reader(writer.path) as reader:
        assert {c.topic: (c.msgtype, c.msgcount) for c in reader.connections} == {
            "/joint_states": ("sensor_msgs/msg/JointState", 50),
            "/gripper_width": ("sensor_msgs/msg/JointState", 50),
            "/tracked_objects": ("lfd_msgs/msg/TrackedObjects", 10),
        }
        for conn, log_ns, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            stamp_ns = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            if conn.topic == "/tracked_objects":
                assert msg.header.frame_id == "world"
                assert stamp_ns == max(log_ns - 20_000_000, 0)
                o = msg.objects[0].pose.orientation
                assert msg.objects[0].name == "can" and [o.x, o.y, o.z, o.w] == [0.5] * 4
            else:
                assert stamp_ns == log_ns and msg.header.frame_id == ""
            if conn.topic == "/gripper_width":
                assert list(msg.name) == ["gripper_width"] and len(msg.velocity) == 0
            if conn.topic == "/joint_states":
                assert list(msg.name) == names and list(msg.velocity) == [1.0] * len(names)
    read = read_demonstration(writer.path)
    np.testing.assert_allclose(read.t, 0.01 * np.arange(50), atol=1e-9)
    np.testing.assert_allclose(read.gripper_width, 0.08 - 0.001 * np.arange(50), atol=1e-12)
    assert read.object_names == ["can", "cup"] and read.frame_id == "world"
    np.testing.assert_allclose(read.object_quaternions[0], q_can)


def test_task_bag_round_trip(tmp_path):
    result = learn_task(sd.pouring(rate=200.0).demonstration, "pouring")
    path = bags.write_task(result.task, tmp_path / "pouring")
    meta = yaml.safe_load(open(os.path.join(path, "metadata.yaml")))["rosbag2_bagfile_information"]
    assert sorted(os.listdir(path)) == sorted(["metadata.yaml"] + meta["relative_file_paths"])
    assert meta["storage_identifier"] == "mcap" and meta["message_count"] == 1
    topic = meta["topics_with_message_count"][0]["topic_metadata"]
    assert topic["type"] == "lfd_msgs/msg/DMPLfDTask" and topic["serialization_format"] == "cdr"
    task = bags.read_task(path)
    assert task.name == "pouring" and task.object_names == ["can", "cup"]
    assert len(task.segments) == len(result.task.segments) == 7
    for a, b in zip(result.task.segments, task.segments):
        assert (a.reference_object, a.gripper_action, a.event_kind, a.held_object) == (
            b.reference_object,
            b.gripper_action,
            b.event_kind,
            b.held_object,
        )
        np.testing.assert_allclose(b.offset_position, a.offset_position, atol=1e-12)
        np.testing.assert_allclose(b.offset_quaternion, a.offset_quaternion, atol=1e-12)
        ra, rb = a.dmp.rollout(0.01), b.dmp.rollout(0.01)
        for x, y in zip(ra, rb):
            np.testing.assert_array_equal(x, y)
    # Saving again replaces the bag.
    assert bags.write_task(result.task, tmp_path / "pouring") == path


def test_task_bag_readable_by_mcap(tmp_path):
    from mcap.reader import make_reader

    result = learn_task(sd.coke_in_cup(rate=100.0).demonstration, "coke")
    path = bags.write_task(result.task, tmp_path / "coke")
    meta = yaml.safe_load(open(os.path.join(path, "metadata.yaml")))["rosbag2_bagfile_information"]
    with open(os.path.join(path, meta["relative_file_paths"][0]), "rb") as f:
        reader = make_reader(f)
        schemas = [s.name for s in reader.get_summary().schemas.values()]
        channels = [c.topic for c in reader.get_summary().channels.values()]
    assert schemas == ["lfd_msgs/msg/DMPLfDTask"] and channels == [bags.TASK_TOPIC]


def test_read_task_msg_as_rclpy_message(tmp_path):
    pytest.importorskip("rclpy")
    lfd_msgs = pytest.importorskip("lfd_msgs.msg")
    result = learn_task(sd.coke_in_cup(rate=100.0).demonstration, "coke")
    msg = bags.read_task_msg(bags.write_task(result.task, tmp_path / "coke"))
    assert isinstance(msg, lfd_msgs.DMPLfDTask)
    assert [s.reference_object for s in msg.segments] == ["can", "cup", "can", "cup", ""]


def test_learn_cli_bag_to_task_and_figures(tmp_path, robot, joint_demo, capsys):
    demo_bag = bags.write_demonstration(joint_demo.demonstration, tmp_path / "demo")
    code = learn_cli(
        [
            demo_bag,
            "--robot",
            robot.description_path,
            "--ee-frame",
            "right_hand",
            "--out",
            str(tmp_path / "tasks"),
            "--name",
            "demo",
            "--figures",
            str(tmp_path / "figs"),
        ]
    )
    assert code == 0
    task = bags.read_task(tmp_path / "tasks" / "demo")
    assert task.segments[0].reference_object == "can"
    assert sorted(os.listdir(tmp_path / "figs")) == [
        "demo_distance.png",
        "demo_gripper.png",
        "demo_roll.png",
        "demo_trajectory.png",
    ]
    capsys.readouterr()
    assert (
        learn_cli(
            [
                demo_bag,
                "--robot",
                robot.description_path,
                "--ee-frame",
                "nope",
                "--out",
                str(tmp_path / "tasks"),
                "--name",
                "other",
            ]
        )
        == 2
    )
    assert "'nope'" in capsys.readouterr().err


def test_task_bag_records_roll_axis_put_back_reference_and_rotation_end_events(tmp_path):
    for rule in (False, True):  # False is also the message's default: both must round-trip
        params = SegmentationParameters(
            roll_axis=0, put_back_reference=False, rotation_end_events=rule
        )
        result = learn_task(sd.coke_in_cup(rate=100.0).demonstration, "coke", params)
        task = bags.read_task(bags.write_task(result.task, tmp_path / f"coke_{rule}"))
        p = task.parameters
        assert (p.roll_axis, p.put_back_reference, p.rotation_end_events) == (0, False, rule)


def test_a_task_bag_written_before_those_fields_still_reads():
    """``data/task_bag_without_roll_axis`` was written by the version before ``roll_axis`` and
    ``put_back_reference`` were in SegmentationParameters: read with the bag's own definitions."""
    task = bags.read_task(
        os.path.join(os.path.dirname(__file__), "data", "task_bag_without_roll_axis")
    )
    assert [s.reference_object for s in task.segments] == ["can", "cup", "can", "cup", ""]
    assert task.parameters.roll_axis == SegmentationParameters.roll_axis
    assert task.parameters.min_segment_duration == SegmentationParameters.min_segment_duration
    assert task.parameters.rotation_end_events is False  # its segmentation had no such rule

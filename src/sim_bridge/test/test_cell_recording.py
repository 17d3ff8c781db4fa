"""A simulated demonstration recorded as a real cell records it (Jazzy ``ros2 bag record -a``)."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader, AnyReaderError
from scipy.spatial.transform import Rotation

from dmp_lfd.kinematics.robots import ROBOTS
from sim_bridge.cell_recording import SERVICE_EVENT_TOPIC, SERVICE_EVENT_TYPE, cell_typestore
from sim_bridge.teacher import TeacherConfig, record_demonstration

TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/tf_static": "tf2_msgs/msg/TFMessage",
    "/tf": "tf2_msgs/msg/TFMessage",
    "/camera/color/image_raw": "sensor_msgs/msg/Image",
    "/rosout": "rcl_interfaces/msg/Log",
    SERVICE_EVENT_TOPIC: SERVICE_EVENT_TYPE,
}
TRACKING_NOISE = TeacherConfig().tracking_noise


@pytest.fixture(scope="module")
def cell(tmp_path_factory):
    """The coke_in_cup seed-0 run (as test_teacher records it), as a cell records it."""
    out = tmp_path_factory.mktemp("cell")
    bag_path, truth = record_demonstration(
        "coke_in_cup", seed=0, out_dir=str(out), config=TeacherConfig(recording="cell")
    )
    meta = yaml.safe_load(open(os.path.join(bag_path, "metadata.yaml")))
    meta = meta["rosbag2_bagfile_information"]
    (mcap_name,) = meta["relative_file_paths"]
    store = cell_typestore()
    messages = {}  # topic -> [(log time ns, decoded message)]
    with open(os.path.join(bag_path, mcap_name), "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            msg = store.deserialize_cdr(message.data, schema.name)
            messages.setdefault(channel.topic, []).append((message.log_time, msg))
    return dict(path=bag_path, truth=truth, meta=meta, summary=summary, messages=messages)


def _stamp(header_or_time):
    stamp = getattr(header_or_time, "stamp", header_or_time)
    return stamp.sec + 1e-9 * stamp.nanosec


def _matrix(transform):
    t, r = transform.translation, transform.rotation
    out = np.eye(4)
    out[:3, :3] = Rotation.from_quat([r.x, r.y, r.z, r.w]).as_matrix()
    out[:3, 3] = [t.x, t.y, t.z]
    return out


def test_cell_bag_has_a_real_cells_topics_and_the_same_ground_truth(cell):
    topics = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["type"]
        for t in cell["meta"]["topics_with_message_count"]
    }
    assert topics == TOPICS
    counts = {
        t["topic_metadata"]["name"]: t["message_count"]
        for t in cell["meta"]["topics_with_message_count"]
    }
    assert counts["/tf_static"] == 1 and 2 <= counts["/rosout"] <= 10
    assert counts[SERVICE_EVENT_TOPIC] == 2
    assert {k: len(v) for k, v in cell["messages"].items()} == counts
    truth = cell["truth"]
    assert truth["success"] and [e["kind"] for e in truth["events"]] == [
        "grasp",
        "release",
        "grasp",
        "release",
    ]
    with open(cell["path"] + ".json") as handle:
        assert json.load(handle) == truth
    assert truth["time_origin"] == "first /joint_states sample"


def test_joint_states_come_from_an_arm_and_a_gripper_publisher(cell):
    joints = [m for _, m in cell["messages"]["/joint_states"]]
    arm = [m for m in joints if len(m.name) > 1]
    gripper = [m for m in joints if len(m.name) == 1]
    assert {tuple(m.name) for m in joints} == {
        tuple(ROBOTS["ur5e"].arm_joint_names),
        ("finger_joint",),
    }
    assert all(len(m.velocity) == 6 and len(m.effort) == 6 for m in arm)
    t_arm = np.array([_stamp(m.header) for m in arm])
    t_grip = np.array([_stamp(m.header) for m in gripper])
    assert 495 < 1 / np.median(np.diff(t_arm)) < 505
    assert 49 < 1 / np.median(np.diff(t_grip)) < 51
    assert not np.isin(np.round(t_grip, 6), np.round(t_arm, 6)).any(), "its own stamps"
    assert t_arm[0] == 0.0, "the ground truth's time origin"
    profiles = next(
        t["topic_metadata"]["offered_qos_profiles"]
        for t in cell["meta"]["topics_with_message_count"]
        if t["topic_metadata"]["name"] == "/joint_states"
    )
    assert len(profiles) == 2, "rosbag2 records one offered profile per publisher"
    # finger_joint [rad] closes (grows) on each grasp and opens on each release.
    finger = np.array([m.position[0] for m in gripper])
    lo, hi = ROBOTS["ur5e"].gripper_coordinate_range
    assert lo - 0.01 <= finger.min() and finger.max() <= hi + 0.01
    for event in cell["truth"]["events"]:
        before = np.interp(event["t"] - 0.05, t_grip, finger)
        after = np.interp(event["t_end"] + 0.3, t_grip, finger)
        assert (after > before + 0.05) if event["kind"] == "grasp" else (after < before - 0.05)


def test_tf_chain_composes_back_to_the_object_poses(cell):
    ((_, static),) = cell["messages"]["/tf_static"]
    chain = {(t.header.frame_id, t.child_frame_id): t.transform for t in static.transforms}
    assert set(chain) == {("world", "camera_link"), ("camera_link", "camera_color_optical_frame")}
    world_to_optical = _matrix(chain["world", "camera_link"]) @ _matrix(
        chain["camera_link", "camera_color_optical_frame"]
    )
    assert world_to_optical[2, 2] < -0.9, "the optical z axis looks down at the table"
    tags = [m for _, m in cell["messages"]["/tf"]]
    assert all(
        t.header.frame_id == "camera_color_optical_frame" for m in tags for t in m.transforms
    )

    def object_poses(msg):
        return {t.child_frame_id: world_to_optical @ _matrix(t.transform) for t in msg.transforms}

    truth = cell["truth"]
    # The first tags carry the tracker sample of initial_objects; the last ones a noisy, slightly
    # older view of the settled final_objects.
    for poses, expected, tolerance, angle_tolerance in (
        (object_poses(tags[0]), truth["initial_objects"], 2e-6, 1e-5),
        (object_poses(tags[-1]), truth["final_objects"], 5 * TRACKING_NOISE, 1e-3),
    ):
        assert set(poses) == {f"{name}_tag" for name in expected}
        for name, pose in expected.items():
            got = poses[f"{name}_tag"]
            assert np.linalg.norm(got[:3, 3] - pose["position"]) < tolerance, name
            w, x, y, z = pose["quaternion_wxyz"]
            rotation = Rotation.from_quat([x, y, z, w]).as_matrix()
            assert np.allclose(got[:3, :3], rotation, atol=angle_tolerance), name
    # Stamped when observed, published (logged) at or after that.
    for log_ns, msg in cell["messages"]["/tf"]:
        assert _stamp(msg.transforms[0].header) <= log_ns * 1e-9


def test_static_frames_are_latched_and_sensors_best_effort(cell):
    qos = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in cell["meta"]["topics_with_message_count"]
    }
    assert [p["durability"] for p in qos["/tf_static"]] == ["transient_local"]
    assert [p["durability"] for p in qos["/tf"]] == ["volatile"]
    assert [p["reliability"] for p in qos["/camera/color/image_raw"]] == ["best_effort"]
    channels = {c.topic: c for c in cell["summary"].channels.values()}
    static_qos = yaml.safe_load(channels["/tf_static"].metadata["offered_qos_profiles"])
    assert static_qos == qos["/tf_static"]
    ((log_ns, _),) = cell["messages"]["/tf_static"]
    start = cell["meta"]["starting_time"]["nanoseconds_since_epoch"]
    assert log_ns - start < 1_000_000, "published once, at the start"
    images = cell["messages"]["/camera/color/image_raw"]
    image = images[0][1]
    assert (image.width, image.height, image.encoding, image.step) == (32, 24, "rgb8", 96)
    assert image.data.size == 32 * 24 * 3
    assert 4.5 < 1e9 / np.median(np.diff([t for t, _ in images])) < 5.5


def test_anyreader_cannot_open_it_but_the_mcap_reader_reads_everything(cell):
    with pytest.raises(AnyReaderError, match="GetParameters_Event"):
        with AnyReader([Path(cell["path"])]):
            pass
    schemas = {s.name: s for s in cell["summary"].schemas.values()}
    event_schema = schemas[SERVICE_EVENT_TYPE]
    assert event_schema.encoding == "ros2msg"
    assert event_schema.data.decode().startswith(
        "=" * 80 + "\nSRV: rcl_interfaces/srv/GetParameters\n"
    )
    events = [m for _, m in cell["messages"][SERVICE_EVENT_TOPIC]]
    assert [e.info.event_type for e in events] == [1, 2]  # request received, response sent
    assert list(events[0].request[0].names) == ["update_rate"]
    assert events[1].response[0].values[0].integer_value == 500
    # The mcap library's own ROS 2 decoder decodes the regular topics.
    mcap_name = cell["meta"]["relative_file_paths"][0]
    with open(os.path.join(cell["path"], mcap_name), "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        decoded = [
            msg
            for _, _, _, msg in reader.iter_decoded_messages(topics=["/joint_states", "/rosout"])
        ]
    assert len(decoded) == len(cell["messages"]["/joint_states"]) + len(
        cell["messages"]["/rosout"]
    )
    assert {tuple(m.name) for m in decoded if hasattr(m, "position")} == {
        tuple(ROBOTS["ur5e"].arm_joint_names),
        ("finger_joint",),
    }


def test_an_unknown_recording_is_refused_before_the_run(tmp_path):
    with pytest.raises(ValueError, match="recording"):
        record_demonstration("coke_in_cup", 0, str(tmp_path), TeacherConfig(recording="rosbag1"))
    assert not os.listdir(tmp_path)

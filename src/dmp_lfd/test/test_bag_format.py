"""Bags as Jazzy's ``ros2 bag record`` writes them: metadata.yaml v9, QoS, hashes, schemas."""

import os
import sqlite3
from pathlib import Path

import numpy as np
import pytest
import yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader

from dmp_lfd.io import bags
from dmp_lfd.io.bag_writer import Rosbag2Writer
from dmp_lfd.io.message_definitions import message_definition
from dmp_lfd.io.qos import QOS_PRESETS, qos_profile
from dmp_lfd.learning import synthetic_demos as sd
from dmp_lfd.learning.task_learning import learn_task

# Hashes rosidl gives these types (a real Jazzy bag carries the same, e.g. /tf's TFMessage).
JOINT_STATE_HASH = "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e"
TF_MESSAGE_HASH = "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087"
# rosbag2_storage yaml.hpp, convert<BagMetadata>::encode, in order.
METADATA_KEYS = [
    "version",
    "storage_identifier",
    "duration",
    "starting_time",
    "message_count",
    "topics_with_message_count",
    "compression_format",
    "compression_mode",
    "relative_file_paths",
    "files",
    "custom_data",
    "ros_distro",
]
TOPIC_KEYS = ["name", "type", "serialization_format", "offered_qos_profiles"]
TOPIC_KEYS += ["type_description_hash"]
QOS_KEYS = ["history", "depth", "reliability", "durability", "deadline", "lifespan"]
QOS_KEYS += ["liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"]
DELIMITER = "\n" + "=" * 80 + "\n"


def _store():
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _joint_state(store, t_ns, k, padding=0):
    types = store.types
    sec, nanosec = divmod(t_ns, 10**9)
    return types["sensor_msgs/msg/JointState"](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id=""
        ),
        name=["a", "b"],
        position=np.array([0.1 * k, -0.2 * k]),
        velocity=np.array([1.0, 2.0]),
        effort=np.zeros(padding),  # padding makes messages big enough to split files
    )


def _tf(store, t_ns, z):
    types = store.types
    sec, nanosec = divmod(t_ns, 10**9)
    transform = types["geometry_msgs/msg/TransformStamped"](
        header=types["std_msgs/msg/Header"](
            stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id="world"
        ),
        child_frame_id="camera_link",
        transform=types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](x=0.5, y=0.0, z=z),
            rotation=types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0),
        ),
    )
    return types["tf2_msgs/msg/TFMessage"](transforms=[transform])


# Log times [ns] given out of order: the metadata takes the earliest and the latest.
JOINT_TIMES = [1_700_000_000_200_000_000 + k * 10_000_000 for k in range(20)]
JOINT_TIMES[0], JOINT_TIMES[1] = JOINT_TIMES[1], JOINT_TIMES[0]
STATIC_TIME = 1_700_000_000_150_000_000


def _write_sample_bag(path, storage="mcap", padding=0, **options):
    store = _store()
    with Rosbag2Writer(path, storage, typestore=store, **options) as writer:
        writer.add_topic("/tf_static", "tf2_msgs/msg/TFMessage")
        writer.add_topic("/joint_states", "sensor_msgs/msg/JointState", [qos_profile()] * 2)
        writer.write("/tf_static", STATIC_TIME, _tf(store, STATIC_TIME, 1.0))
        for k, t in enumerate(JOINT_TIMES):
            writer.write("/joint_states", t, _joint_state(store, t, k, padding))
    return writer, store


def _metadata(path):
    text = (Path(path) / "metadata.yaml").read_text()
    return text, yaml.safe_load(text)["rosbag2_bagfile_information"]


def _check_qos_list(profiles):
    assert isinstance(profiles, list) and profiles
    for profile in profiles:
        assert list(profile) == QOS_KEYS
        assert profile["history"] in ("unknown", "keep_last", "keep_all", "system_default")
        assert profile["reliability"] in ("reliable", "best_effort")
        assert profile["durability"] in ("volatile", "transient_local")
        assert profile["liveliness"] in ("automatic", "manual_by_topic")
        assert isinstance(profile["depth"], int)
        assert profile["avoid_ros_namespace_conventions"] is False
        for key in ("deadline", "lifespan", "liveliness_lease_duration"):
            assert list(profile[key]) == ["sec", "nsec"]
            assert all(isinstance(v, int) for v in profile[key].values())


def test_metadata_yaml_is_the_jazzy_version_9_format_field_by_field(tmp_path):
    writer, _ = _write_sample_bag(tmp_path / "sample")
    text, meta = _metadata(writer.path)
    assert list(yaml.safe_load(text)) == ["rosbag2_bagfile_information"]
    assert list(meta) == METADATA_KEYS
    assert meta["version"] == 9 and meta["storage_identifier"] == "mcap"
    assert meta["ros_distro"] == "jazzy" and meta["custom_data"] is None
    assert meta["compression_format"] == "" and meta["compression_mode"] == ""
    # yaml-cpp's style, as rosbag2 writes it.
    assert "  custom_data: ~\n" in text and '  compression_format: ""\n' in text
    assert "  relative_file_paths:\n    - sample_0.mcap\n" in text
    first, last = min(JOINT_TIMES + [STATIC_TIME]), max(JOINT_TIMES)
    assert first == STATIC_TIME, "the earliest message was not the first written"
    assert meta["starting_time"] == {"nanoseconds_since_epoch": first}
    assert meta["duration"] == {"nanoseconds": last - first}
    assert meta["message_count"] == 21
    topics = meta["topics_with_message_count"]
    assert [list(t) for t in topics] == [["topic_metadata", "message_count"]] * 2
    assert [list(t["topic_metadata"]) for t in topics] == [TOPIC_KEYS] * 2
    by_name = {t["topic_metadata"]["name"]: t for t in topics}
    assert by_name["/joint_states"]["message_count"] == 20
    assert by_name["/tf_static"]["message_count"] == 1
    joints = by_name["/joint_states"]["topic_metadata"]
    assert joints["type"] == "sensor_msgs/msg/JointState"
    assert joints["serialization_format"] == "cdr"
    assert joints["type_description_hash"] == JOINT_STATE_HASH
    assert by_name["/tf_static"]["topic_metadata"]["type_description_hash"] == TF_MESSAGE_HASH
    for topic in topics:
        _check_qos_list(topic["topic_metadata"]["offered_qos_profiles"])
    assert len(joints["offered_qos_profiles"]) == 2, "one profile per publisher"
    static = by_name["/tf_static"]["topic_metadata"]["offered_qos_profiles"]
    assert [(p["reliability"], p["durability"]) for p in static] == [
        ("reliable", "transient_local")
    ]
    assert meta["relative_file_paths"] == ["sample_0.mcap"]
    assert meta["files"] == [
        {
            "path": "sample_0.mcap",
            "starting_time": {"nanoseconds_since_epoch": first},
            "duration": {"nanoseconds": last - first},
            "message_count": 21,
        }
    ]
    assert sorted(os.listdir(writer.path)) == ["metadata.yaml", "sample_0.mcap"]


def test_mcap_channels_schemas_and_metadata_record_are_rosbag2s(tmp_path):
    writer, _ = _write_sample_bag(tmp_path / "sample")
    _, meta = _metadata(writer.path)
    qos_of = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"]
        for t in meta["topics_with_message_count"]
    }
    with open(writer.path / "sample_0.mcap", "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        summary = reader.get_summary()
        records = {m.name: m.metadata for m in reader.iter_metadata()}
    schemas = {s.id: s for s in summary.schemas.values()}
    for channel in summary.channels.values():
        assert channel.message_encoding == "cdr"
        assert set(channel.metadata) == {"offered_qos_profiles", "topic_type_hash"}
        # The QoS text is the YAML list of profiles metadata.yaml holds.
        assert yaml.safe_load(channel.metadata["offered_qos_profiles"]) == qos_of[channel.topic]
        assert channel.metadata["offered_qos_profiles"].startswith("- history: unknown\n  depth:")
        schema = schemas[channel.schema_id]
        assert schema.encoding == "ros2msg"
        assert (
            channel.metadata["topic_type_hash"]
            == {
                "sensor_msgs/msg/JointState": JOINT_STATE_HASH,
                "tf2_msgs/msg/TFMessage": TF_MESSAGE_HASH,
            }[schema.name]
        )
    joint_schema = next(s for s in schemas.values() if s.name == "sensor_msgs/msg/JointState")
    text = joint_schema.data.decode()
    # The installed .msg text first (comments and all), then each dependency once.
    from ament_index_python.packages import get_package_share_directory

    installed = Path(get_package_share_directory("sensor_msgs"), "msg", "JointState.msg")
    assert text.startswith(installed.read_text())
    assert text.count(DELIMITER + "MSG: std_msgs/Header\n") == 1
    assert text.count(DELIMITER + "MSG: builtin_interfaces/Time\n") == 1
    assert text.index("MSG: std_msgs/Header") < text.index("MSG: builtin_interfaces/Time")
    stored = yaml.safe_load(records["rosbag2"]["serialized_metadata"])
    assert stored["ros_distro"] == "jazzy" and stored["message_count"] == 21


@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_anyreader_and_mcap_read_the_messages_back_equal(tmp_path, storage):
    writer, store = _write_sample_bag(tmp_path / "sample", storage)
    with AnyReader([writer.path]) as reader:
        read = [
            (c.topic, t, reader.deserialize(raw, c.msgtype)) for c, t, raw in reader.messages()
        ]
    assert [t for _, t, _ in read] == sorted(JOINT_TIMES + [STATIC_TIME])
    joints = {t: m for topic, t, m in read if topic == "/joint_states"}
    for k, t in enumerate(JOINT_TIMES):
        assert list(joints[t].name) == ["a", "b"]
        np.testing.assert_array_equal(joints[t].position, [0.1 * k, -0.2 * k])
        assert joints[t].header.stamp.sec * 10**9 + joints[t].header.stamp.nanosec == t
    (static,) = [m for topic, _, m in read if topic == "/tf_static"]
    assert static.transforms[0].child_frame_id == "camera_link"
    if storage == "mcap":
        with open(writer.path / "sample_0.mcap", "rb") as stream:
            decoded = [
                (channel.topic, message.log_time, message.publish_time, msg)
                for _, channel, message, msg in make_reader(
                    stream, decoder_factories=[DecoderFactory()]
                ).iter_decoded_messages(log_time_order=False)
            ]
        assert [d[1] for d in decoded] == [STATIC_TIME] + JOINT_TIMES, "as written"
        assert all(log == publish for _, log, publish, _ in decoded)
        for k, (_, t, _, msg) in enumerate(decoded[1:]):
            assert msg.name == ["a", "b"] and list(msg.position) == [0.1 * k, -0.2 * k]
        assert decoded[0][3].transforms[0].transform.translation.z == 1.0


def test_sqlite3_storage_has_rosbag2s_schema_version_4(tmp_path):
    writer, _ = _write_sample_bag(tmp_path / "sample", "sqlite3")
    _, meta = _metadata(writer.path)
    assert meta["storage_identifier"] == "sqlite3"
    assert meta["relative_file_paths"] == ["sample_0.db3"]
    db = sqlite3.connect(writer.path / "sample_0.db3")
    tables = {r[0] for r in db.execute("SELECT name FROM sqlite_master WHERE type='table'")}
    assert tables == {"schema", "metadata", "topics", "message_definitions", "messages"}
    assert db.execute("SELECT schema_version, ros_distro FROM schema").fetchall() == [(4, "jazzy")]
    rows = db.execute(
        "SELECT name, type, serialization_format, offered_qos_profiles, type_description_hash "
        "FROM topics ORDER BY id"
    ).fetchall()
    assert [r[:3] for r in rows] == [
        ("/tf_static", "tf2_msgs/msg/TFMessage", "cdr"),
        ("/joint_states", "sensor_msgs/msg/JointState", "cdr"),
    ]
    assert [len(yaml.safe_load(r[3])) for r in rows] == [1, 2]
    assert rows[1][4] == JOINT_STATE_HASH
    definitions = db.execute(
        "SELECT topic_type, encoding, type_description_hash FROM message_definitions"
    ).fetchall()
    assert ("sensor_msgs/msg/JointState", "ros2msg", JOINT_STATE_HASH) in definitions
    ((version, stored),) = db.execute("SELECT metadata_version, metadata FROM metadata")
    assert version == 9 and yaml.safe_load(stored)["message_count"] == 21
    assert db.execute("SELECT COUNT(*) FROM messages").fetchone() == (21,)


def _file_stats(path):
    """(message count, first log time, last log time, topics) of one storage file."""
    if path.suffix == ".mcap":
        with open(path, "rb") as stream:
            summary = make_reader(stream).get_summary()
        stats = summary.statistics
        topics = {c.topic for c in summary.channels.values()}
        return stats.message_count, stats.message_start_time, stats.message_end_time, topics
    db = sqlite3.connect(path)
    count, first, last = db.execute(
        "SELECT COUNT(*), MIN(timestamp), MAX(timestamp) FROM messages"
    ).fetchone()
    return count, first, last, {r[0] for r in db.execute("SELECT name FROM topics")}


@pytest.mark.parametrize("storage, max_size", [("mcap", 1024), ("sqlite3", 86016)])
def test_split_bag_lists_every_file_with_its_own_times(tmp_path, storage, max_size):
    # 160 kB messages: an MCAP file grows at chunk boundaries (768 KiB, libmcap's default), so
    # it splits there, as rosbag2's MCAP plugin does; a sqlite3 file grows page by page.
    writer, _ = _write_sample_bag(tmp_path / "split", storage, 20000, max_bag_size=max_size)
    _, meta = _metadata(writer.path)
    files = meta["files"]
    assert len(files) > 1
    extension = {"mcap": "mcap", "sqlite3": "db3"}[storage]
    assert meta["relative_file_paths"] == [f["path"] for f in files]
    assert meta["relative_file_paths"] == [f"split_{i}.{extension}" for i in range(len(files))]
    assert sum(f["message_count"] for f in files) == meta["message_count"] == 21
    for f in files:
        count, first, last, topics = _file_stats(writer.path / f["path"])
        assert count == f["message_count"]
        assert first == f["starting_time"]["nanoseconds_since_epoch"]
        assert last - first == f["duration"]["nanoseconds"]
        assert topics == {"/tf_static", "/joint_states"}, "every file declares every topic"
    with AnyReader([writer.path]) as reader:
        assert sum(1 for _ in reader.messages()) == 21
    with pytest.raises(ValueError, match=str(max_size)):
        Rosbag2Writer(tmp_path / "tiny", storage, max_bag_size=max_size - 1)


@pytest.mark.parametrize("compression", ["zstd", "lz4"])
def test_chunk_compression_stays_inside_the_mcap_file(tmp_path, compression):
    writer, _ = _write_sample_bag(tmp_path / "packed", chunk_compression=compression)
    _, meta = _metadata(writer.path)
    assert meta["compression_format"] == "" and meta["compression_mode"] == ""
    with open(writer.path / "packed_0.mcap", "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {compression}
    with AnyReader([writer.path]) as reader:
        assert sum(1 for _ in reader.messages()) == 21


def test_default_qos_follows_what_real_publishers_offer(tmp_path):
    with Rosbag2Writer(tmp_path / "q") as writer:
        for topic, msgtype in (
            ("/tf_static", "tf2_msgs/msg/TFMessage"),
            ("/tf", "tf2_msgs/msg/TFMessage"),
            ("/rosout", "rcl_interfaces/msg/Log"),
            ("/camera/color/image_raw", "sensor_msgs/msg/Image"),
            ("/joint_states", "sensor_msgs/msg/JointState"),
        ):
            writer.add_topic(topic, msgtype)
        with pytest.raises(ValueError, match="preset"):
            writer.add_topic("/x", "std_msgs/msg/String", "latched")
        with pytest.raises(ValueError, match="added already"):
            writer.add_topic("/tf", "tf2_msgs/msg/TFMessage")
        with pytest.raises(ValueError, match="not added"):
            writer.write_raw("/nope", 1, b"")
    _, meta = _metadata(writer.path)
    offered = {
        t["topic_metadata"]["name"]: t["topic_metadata"]["offered_qos_profiles"][0]
        for t in meta["topics_with_message_count"]
    }
    assert offered["/tf_static"] == QOS_PRESETS["transient_local"]
    assert offered["/camera/color/image_raw"]["reliability"] == "best_effort"
    assert offered["/rosout"]["lifespan"] == {"sec": 10, "nsec": 0}
    assert offered["/rosout"]["durability"] == "transient_local"
    assert offered["/tf"]["depth"] == 100 and offered["/joint_states"]["depth"] == 10
    # A bag without messages keeps rosbag2's initial start and a zero duration.
    assert meta["message_count"] == 0 and meta["duration"] == {"nanoseconds": 0}
    assert meta["starting_time"] == {"nanoseconds_since_epoch": 2**63 - 1}
    with pytest.raises(FileExistsError):
        Rosbag2Writer(writer.path)


def test_service_event_definition_is_the_srv_text_jazzy_writes():
    encoding, text = message_definition("rcl_interfaces/srv/GetParameters_Event")
    from ament_index_python.packages import get_package_share_directory

    srv = Path(get_package_share_directory("rcl_interfaces"), "srv", "GetParameters.srv")
    assert encoding == "ros2msg"
    assert text.startswith(
        "=" * 80 + "\nSRV: rcl_interfaces/srv/GetParameters\n" + srv.read_text()
    )
    assert text.count(DELIMITER + "MSG: rcl_interfaces/ParameterValue\n") == 1


def test_task_and_demonstration_bags_carry_the_jazzy_fields(tmp_path):
    result = learn_task(sd.coke_in_cup(rate=100.0).demonstration, "coke")
    task_path = bags.write_task(result.task, tmp_path / "coke")
    with bags.DemonstrationBagWriter(tmp_path / "demo") as demo:
        demo.joint_state(1.0, ["j1"], [0.5])
        demo.gripper_width(1.001, 0.08)
        demo.tracked_objects(1.002, {"can": ([0.4, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0])}, 0.99)
    for path, n_messages in ((task_path, 1), (demo.path, 3)):
        _, meta = _metadata(path)
        assert list(meta) == METADATA_KEYS and meta["ros_distro"] == "jazzy"
        assert meta["message_count"] == n_messages
        (storage_file,) = meta["relative_file_paths"]
        with open(Path(path) / storage_file, "rb") as stream:
            summary = make_reader(stream).get_summary()
        hashes = {c.topic: c.metadata["topic_type_hash"] for c in summary.channels.values()}
        for topic in meta["topics_with_message_count"]:
            topic_meta = topic["topic_metadata"]
            _check_qos_list(topic_meta["offered_qos_profiles"])
            assert topic_meta["type_description_hash"].startswith("RIHS01_")
            assert hashes[topic_meta["name"]] == topic_meta["type_description_hash"]
            assert topic["message_count"] == 1
    _, meta = _metadata(demo.path)
    assert meta["starting_time"] == {"nanoseconds_since_epoch": 1_000_000_000}
    assert meta["duration"] == {"nanoseconds": 2_000_000}
    objects_schema = next(s for s in summary.schemas.values() if s.name.endswith("Objects"))
    assert DELIMITER + "MSG: lfd_msgs/SceneObject\n" in objects_schema.data.decode()
    assert bags.read_task(task_path).name == "coke"
    with AnyReader([Path(demo.path)], default_typestore=bags.lfd_typestore()) as reader:
        assert {c.topic for c in reader.connections} == {
            "/joint_states",
            "/gripper_width",
            "/tracked_objects",
        }

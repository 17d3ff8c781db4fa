"""Raw bag storage: every rosbag2 storage and compression kind, damaged bags and bad paths."""

import sqlite3
import struct
from pathlib import Path

import numpy as np
import pytest
import yaml
import zstandard
from mcap.reader import make_reader
from mcap.writer import CompressionType, IndexType
from mcap.writer import Writer as McapWriter
from rosbags.rosbag2 import Writer as BagWriter
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode, StoragePlugin
from rosbags.typesys import Stores, get_typestore

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.bag_storage import RawMessages, open_bag

TYPES = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/gripper_width": "sensor_msgs/msg/JointState",
    "/object_pose": "geometry_msgs/msg/PoseStamped",
}
HASH = "RIHS01_" + "ab" * 32
T0 = 1_700_000_000_000_000_000


@pytest.fixture(scope="module")
def typestore():
    return get_typestore(Stores.ROS2_JAZZY)


def recording(n=240, seed=0):
    """(topic, log_ns, payload) in write order: joint states every 5 ms, the others slower.

    Payloads are CDR-like (encapsulation header, then the message number and random bytes) and
    150-250 bytes long, all different.
    """
    rng = np.random.default_rng(seed)
    messages = []
    for k in range(n):
        topic = "/joint_states" if k % 3 else ("/gripper_width" if k % 2 else "/object_pose")
        body = struct.pack("<I", k) + rng.bytes(int(rng.integers(146, 247)))
        messages.append((topic, T0 + 5_000_000 * k, b"\x00\x01\x00\x00" + body))
    return messages


def expected(messages):
    """{topic: (log_ns, payloads)} sorted stably by log time, as the reader must return them."""
    out = {}
    for topic in TYPES:
        mine = [(t, d) for top, t, d in messages if top == topic]
        mine.sort(key=lambda m: m[0])  # list.sort is stable
        out[topic] = ([t for t, _ in mine], [d for _, d in mine])
    return out


def assert_messages(got, messages):
    """``got`` (what ``read`` returned for every topic) holds exactly ``messages``, sorted."""
    for topic, (log_ns, data) in expected(messages).items():
        assert got[topic].log_ns.dtype == np.int64
        np.testing.assert_array_equal(got[topic].log_ns, log_ns, err_msg=topic)
        assert [bytes(d) for d in got[topic].data] == data, topic


def assert_reads(bag, messages):
    assert_messages(bag.read(list(TYPES)), messages)


def write_rosbags(path, messages, typestore, storage, mode=None):
    """A bag directory written by rosbags' rosbag2 writer (metadata.yaml version 9)."""
    writer = BagWriter(path, version=9, storage_plugin=storage)
    if mode is not None:
        writer.set_compression(mode, CompressionFormat.ZSTD)
    with writer:
        connections = {
            t: writer.add_connection(t, m, typestore=typestore) for t, m in TYPES.items()
        }
        for topic, log_ns, data in messages:
            writer.write(connections[topic], log_ns, data)
    return path


def write_mcap(file, messages, topics=TYPES, positions=None, **options):
    """An MCAP file from the mcap library's writer, with rosbag2's channel metadata.

    ``positions``, when a list, receives the stream position after each message (the end of
    its record for an unchunked file).
    """
    stream = open(file, "wb")
    writer = McapWriter(stream, **options)
    writer.start("ros2", "test")
    channels = {}
    for topic, type_name in topics.items():
        schema = writer.register_schema(type_name, "ros2msg", b"")
        metadata = {"offered_qos_profiles": "- depth: 10", "topic_type_hash": HASH}
        channels[topic] = writer.register_channel(topic, "cdr", schema, metadata)
    for k, (topic, log_ns, data) in enumerate(messages):
        writer.add_message(channels[topic], log_ns, data, log_ns, k)
        if positions is not None:
            positions.append(stream.tell())
    writer.finish()
    stream.close()
    return file


def write_sqlite(file, messages, with_hash=True):
    """A .db3 file as rosbag2 writes it (older bags have no type_description_hash column)."""
    db = sqlite3.connect(file)
    hash_column = ", type_description_hash TEXT" if with_hash else ""
    db.execute(
        "CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT, type TEXT, "
        f"serialization_format TEXT, offered_qos_profiles TEXT{hash_column})"
    )
    db.execute(
        "CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER, timestamp INTEGER, "
        "data BLOB)"
    )
    for k, (topic, type_name) in enumerate(TYPES.items(), start=1):
        row = (k, topic, type_name, "cdr", "- depth: 10") + ((HASH,) if with_hash else ())
        db.execute(f"INSERT INTO topics VALUES ({', '.join('?' * len(row))})", row)
    ids = {topic: k for k, topic in enumerate(TYPES, start=1)}
    db.executemany(
        "INSERT INTO messages(topic_id, timestamp, data) VALUES (?, ?, ?)",
        [(ids[topic], log_ns, data) for topic, log_ns, data in messages],
    )
    db.commit()
    db.close()
    return file


def write_metadata(directory, files, storage, messages, version=9, **fields):
    """A metadata.yaml by hand: ``rosbag2_bagfile_information`` with the given version."""
    counts = {t: sum(1 for m in messages if m[0] == t) for t in TYPES}
    qos = [{"history": "keep_last", "depth": 10}] if version >= 9 else "- depth: 10"
    info = {
        "version": version,
        "storage_identifier": storage,
        "relative_file_paths": files,
        "message_count": len(messages),
        "topics_with_message_count": [
            {
                "topic_metadata": {
                    "name": topic,
                    "type": type_name,
                    "serialization_format": "cdr",
                    "offered_qos_profiles": qos,
                    **({"type_description_hash": HASH} if version >= 7 else {}),
                },
                "message_count": counts[topic],
            }
            for topic, type_name in TYPES.items()
        ],
        "compression_format": "",
        "compression_mode": "",
        **fields,
    }
    text = yaml.safe_dump({"rosbag2_bagfile_information": info})
    (Path(directory) / "metadata.yaml").write_text(text)


MESSAGES = recording()

ROSBAGS_KINDS = {
    "rosbags mcap": (StoragePlugin.MCAP, None),
    "rosbags mcap zstd chunks": (StoragePlugin.MCAP, CompressionMode.STORAGE),
    "rosbags mcap file zstd": (StoragePlugin.MCAP, CompressionMode.FILE),
    "rosbags mcap message zstd": (StoragePlugin.MCAP, CompressionMode.MESSAGE),
    "rosbags sqlite3": (StoragePlugin.SQLITE3, None),
    "rosbags sqlite3 file zstd": (StoragePlugin.SQLITE3, CompressionMode.FILE),
    "rosbags sqlite3 message zstd": (StoragePlugin.SQLITE3, CompressionMode.MESSAGE),
}


@pytest.mark.parametrize("kind", list(ROSBAGS_KINDS))
def test_every_rosbag2_storage_and_compression_reads_the_same_messages(tmp_path, typestore, kind):
    storage, mode = ROSBAGS_KINDS[kind]
    path = write_rosbags(tmp_path / "bag", MESSAGES, typestore, storage, mode)
    bag = open_bag(path)
    assert bag.storage == ("mcap" if storage == StoragePlugin.MCAP else "sqlite3")
    assert bag.warnings == []
    assert {name: t.type for name, t in bag.topics.items()} == TYPES
    assert bag.topics["/joint_states"].message_count == 160
    assert bag.topics["/joint_states"].type_description_hash.startswith("RIHS01_")
    assert bag.topics["/joint_states"].offered_qos_profiles == ""  # rosbags stores none
    assert_reads(bag, MESSAGES)


MCAP_KINDS = {
    "zstd chunks": dict(compression=CompressionType.ZSTD, chunk_size=2048),
    "lz4 chunks": dict(compression=CompressionType.LZ4, chunk_size=2048),
    "uncompressed chunks": dict(compression=CompressionType.NONE, chunk_size=2048),
    "unchunked": dict(use_chunking=False),
    "no message indexes": dict(chunk_size=2048, index_types=IndexType.CHUNK),
    "no summary": dict(
        chunk_size=2048,
        index_types=IndexType.NONE,
        use_statistics=False,
        repeat_channels=False,
        repeat_schemas=False,
        use_summary_offsets=False,
    ),
}


@pytest.mark.parametrize("kind", list(MCAP_KINDS))
def test_every_mcap_layout_reads_the_same_messages(tmp_path, kind):
    file = write_mcap(tmp_path / "x_0.mcap", MESSAGES, **MCAP_KINDS[kind])
    bag = open_bag(file)
    assert bag.storage == "mcap" and bag.warnings == []
    topic = bag.topics["/joint_states"]
    assert (topic.type, topic.serialization_format) == ("sensor_msgs/msg/JointState", "cdr")
    assert topic.type_description_hash == HASH
    assert topic.offered_qos_profiles == "- depth: 10"
    assert topic.message_count == (-1 if kind == "no summary" else 160)
    assert_reads(bag, MESSAGES)
    # One topic only: the chunks without it are skipped, the result is the same.
    only = bag.read(["/object_pose"])
    assert list(only) == ["/object_pose"]
    assert [bytes(d) for d in only["/object_pose"].data] == expected(MESSAGES)["/object_pose"][1]


def test_hand_written_sqlite3_of_an_older_rosbag2_without_hash_column(tmp_path):
    write_sqlite(tmp_path / "old_0.db3", MESSAGES, with_hash=False)
    write_metadata(tmp_path, ["old_0.db3"], "sqlite3", MESSAGES, version=5)
    bag = open_bag(tmp_path)
    assert bag.storage == "sqlite3"
    assert bag.topics["/joint_states"].offered_qos_profiles == "- depth: 10"
    assert bag.topics["/joint_states"].type_description_hash == ""
    assert_reads(bag, MESSAGES)


def test_split_bag_is_merged_by_log_time(tmp_path):
    """Three files, MCAP and compressed MCAP, whose time ranges overlap."""
    parts = [MESSAGES[0::3], MESSAGES[1::3], MESSAGES[2::3]]
    write_mcap(tmp_path / "split_0.mcap", parts[0], chunk_size=1024)
    write_mcap(tmp_path / "split_1.mcap", parts[1], use_chunking=False)
    write_mcap(tmp_path / "plain.mcap", parts[2])
    data = (tmp_path / "plain.mcap").read_bytes()
    (tmp_path / "split_2.mcap.zstd").write_bytes(zstandard.ZstdCompressor().compress(data))
    (tmp_path / "plain.mcap").unlink()
    files = ["split_0.mcap", "split_1.mcap", "split_2.mcap.zstd"]
    write_metadata(
        tmp_path, files, "mcap", MESSAGES, compression_mode="FILE", compression_format="zstd"
    )
    bag = open_bag(tmp_path)
    assert bag.topics["/joint_states"].message_count == 160
    assert_reads(bag, MESSAGES)


def test_out_of_order_messages_are_sorted_stably(tmp_path):
    times = [5, 3, 3, 9, 1, 3, 0, 9]
    shuffled = [
        ("/joint_states", T0 + t, b"\x00\x01\x00\x00" + bytes([k])) for k, t in enumerate(times)
    ]
    want = [d for _, _, d in sorted(shuffled, key=lambda m: m[1])]  # sorted() is stable
    write_mcap(tmp_path / "a.mcap", shuffled, chunk_size=40)
    write_sqlite(tmp_path / "b.db3", shuffled)
    split = tmp_path / "split"
    split.mkdir()
    write_mcap(split / "s_0.mcap", shuffled[:5], use_chunking=False)
    write_mcap(split / "s_1.mcap", shuffled[5:])
    write_metadata(split, ["s_0.mcap", "s_1.mcap"], "mcap", shuffled)
    for path in (tmp_path / "a.mcap", tmp_path / "b.db3", split):
        got = open_bag(path).read("/joint_states")["/joint_states"]
        assert [bytes(d) for d in got.data] == want, path
        np.testing.assert_array_equal(got.log_ns, T0 + np.sort(times))


def test_service_event_topic_that_rosbags_cannot_parse_does_not_stop_the_read(tmp_path, typestore):
    """A `ros2 bag record -a` bag on Jazzy has service-event topics with `*_Event` schemas."""
    from rosbags.highlevel import AnyReader

    event_definition = (
        "service_msgs/ServiceEventInfo info\n"
        "GetParameters_Request[<=1] request\n"
        "GetParameters_Response[<=1] response\n"
    )
    path = tmp_path / "record_all"
    with BagWriter(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        joints = writer.add_connection(
            "/joint_states", TYPES["/joint_states"], typestore=typestore
        )
        event = writer.add_connection(
            "/robot/get_parameters/_service_event",
            "rcl_interfaces/srv/GetParameters_Event",
            msgdef=event_definition,
            rihs01=HASH,
        )
        for topic, log_ns, data in MESSAGES[:30]:
            if topic == "/joint_states":
                writer.write(joints, log_ns, data)
        writer.write(event, T0, b"\x00\x01\x00\x00event")
    with pytest.raises(Exception):  # what the old reader does with such a bag
        with AnyReader([path], default_typestore=typestore):
            pass
    bag = open_bag(path)
    assert bag.topics["/robot/get_parameters/_service_event"].type.endswith("_Event")
    got = bag.read(["/joint_states", "/robot/get_parameters/_service_event"])
    assert [bytes(d) for d in got["/joint_states"].data] == [
        d for t, _, d in MESSAGES[:30] if t == "/joint_states"
    ]
    assert got["/robot/get_parameters/_service_event"].data == [b"\x00\x01\x00\x00event"]


def cut_file(source: Path, target: Path, size: int) -> Path:
    target.write_bytes(source.read_bytes()[:size])
    return target


def test_truncated_unchunked_mcap_gives_every_message_before_the_cut(tmp_path):
    positions = []
    full = write_mcap(tmp_path / "full.mcap", MESSAGES, use_chunking=False, positions=positions)
    size = full.stat().st_size
    first_end = positions[0]
    cuts = [first_end - 7, positions[99] + 3, positions[-1], size - 37, size - 1]
    cuts += np.linspace(first_end, size, 9, endpoint=False).astype(int).tolist()
    for cut in cuts:
        warnings = []
        bag = open_bag(cut_file(full, tmp_path / "cut.mcap", cut), log=warnings.append)
        got = bag.read(list(TYPES))
        n = sum(1 for p in positions if p <= cut)
        assert_messages(got, MESSAGES[:n])
        assert len(warnings) == 1 and warnings == bag.warnings
        assert "truncated MCAP (no footer)" in warnings[0] and f"read {n} messages" in warnings[0]
        assert f"from the first {cut / 1e3:.1f} kB" in warnings[0] and "\n" not in warnings[0]


@pytest.mark.parametrize("compression", [CompressionType.ZSTD, CompressionType.NONE])
def test_truncated_chunked_mcap_loses_only_the_chunk_at_the_cut(tmp_path, compression):
    full = write_mcap(tmp_path / "full.mcap", MESSAGES, chunk_size=4096, compression=compression)
    size = full.stat().st_size
    with open(full, "rb") as stream:
        chunks = make_reader(stream).get_summary().chunk_indexes
    assert len(chunks) > 4
    inside = chunks[2].chunk_start_offset + chunks[2].chunk_length // 2
    cuts = [inside, chunks[3].chunk_start_offset + 5, size - 37, size - 200]
    cuts += np.linspace(100, size, 11, endpoint=False).astype(int).tolist()
    for cut in cuts:
        bag = open_bag(cut_file(full, tmp_path / "cut.mcap", cut))
        got = bag.read(list(TYPES))
        done = [c for c in chunks if c.chunk_start_offset + c.chunk_length <= cut]
        last = max((c.message_end_time for c in done), default=-1)
        whole_chunks = [m for m in MESSAGES if m[1] <= last]
        n = sum(len(got[t].data) for t in TYPES)
        if compression == CompressionType.ZSTD:
            assert n == len(whole_chunks)
        else:  # the complete messages of an uncompressed chunk at the cut are kept
            assert n >= len(whole_chunks)
        assert_messages(got, MESSAGES[:n])
        (warning,) = bag.warnings
        assert "truncated MCAP (no footer)" in warning and f"read {n} messages" in warning
        cut_in_chunk = any(
            c.chunk_start_offset < cut < c.chunk_start_offset + c.chunk_length for c in chunks
        )
        if compression == CompressionType.ZSTD:
            assert ("chunk at the cut is lost" in warning) == cut_in_chunk, warning


def test_killed_recorder_bag_without_metadata_reads_from_the_files(tmp_path, typestore):
    path = write_rosbags(tmp_path / "bag", MESSAGES, typestore, StoragePlugin.MCAP)
    (path / "metadata.yaml").unlink()
    (file,) = path.glob("*.mcap")
    data = file.read_bytes()
    file.write_bytes(data[: len(data) // 2])  # no footer, no summary
    log = []
    bag = open_bag(path, log=log.append)
    assert "no metadata.yaml" in log[0]
    assert {name: t.type for name, t in bag.topics.items()} == TYPES
    assert all(t.message_count == -1 for t in bag.topics.values())
    got = bag.read(list(TYPES))
    n = sum(len(got[t].data) for t in TYPES)
    assert 0 < n < len(MESSAGES)
    assert_messages(got, MESSAGES[:n])
    assert "truncated MCAP" in log[1] and log == bag.warnings


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3])
def test_missing_metadata_takes_topics_from_the_storage_files(tmp_path, typestore, storage):
    path = write_rosbags(tmp_path / "bag", MESSAGES, typestore, storage, CompressionMode.MESSAGE)
    (path / "metadata.yaml").unlink()
    bag = open_bag(path)
    assert len(bag.warnings) == 1 and "no metadata.yaml" in bag.warnings[0]
    assert {name: t.type for name, t in bag.topics.items()} == TYPES
    assert bag.topics["/joint_states"].message_count == 160
    assert bag.topics["/joint_states"].serialization_format == "cdr"
    # The compressed payloads are recognised by the zstd magic number and decompressed.
    assert_reads(bag, MESSAGES)


def test_empty_and_unknown_topics_give_empty_messages(tmp_path):
    file = write_mcap(tmp_path / "x.mcap", [m for m in MESSAGES if m[0] != "/object_pose"])
    got = open_bag(file).read(["/object_pose", "/not_recorded"])
    for topic in ("/object_pose", "/not_recorded"):
        assert isinstance(got[topic], RawMessages) and got[topic].data == []
        assert got[topic].log_ns.shape == (0,) and got[topic].log_ns.dtype == np.int64


def bad_bag(tmp_path, kind):
    """A path that is no bag, or a bag whose metadata or files are broken."""
    directory = tmp_path / "bag"
    directory.mkdir()
    if kind == "wrong path":
        return tmp_path / "no_such_bag"
    if kind == "empty directory":
        return directory
    if kind == "no storage files":
        (directory / "notes.txt").write_text("not a bag")
        return directory
    if kind == "garbage file":
        (directory / "x_0.mcap").write_bytes(b"this is not a bag at all" * 10)
        return directory / "x_0.mcap"
    write_mcap(directory / "x_0.mcap", MESSAGES[:10])
    if kind == "corrupt metadata":
        (directory / "metadata.yaml").write_text("rosbag2_bagfile_information: {version: [9\n")
    elif kind == "metadata not rosbag2":
        (directory / "metadata.yaml").write_text("- just\n- a list\n")
    elif kind == "unknown storage":
        write_metadata(directory, ["x_0.mcap"], "bagfile3", MESSAGES)
    elif kind == "unknown compression":
        write_metadata(
            directory,
            ["x_0.mcap"],
            "mcap",
            MESSAGES,
            compression_mode="file",
            compression_format="lzma",
        )
    elif kind == "missing listed file":
        write_metadata(directory, ["x_0.mcap", "x_1.mcap"], "mcap", MESSAGES)
    return directory


BAD_BAGS = {
    "wrong path": ErrorCode.BAG_NOT_FOUND,
    "empty directory": ErrorCode.BAG_NOT_FOUND,
    "no storage files": ErrorCode.BAG_NOT_FOUND,
    "garbage file": ErrorCode.BAG_UNREADABLE,
    "corrupt metadata": ErrorCode.BAG_UNREADABLE,
    "metadata not rosbag2": ErrorCode.BAG_UNREADABLE,
    "unknown storage": ErrorCode.BAG_UNREADABLE,
    "unknown compression": ErrorCode.BAG_UNREADABLE,
    "missing listed file": ErrorCode.BAG_UNREADABLE,
}


@pytest.mark.parametrize("kind", list(BAD_BAGS))
def test_bad_bags_raise_one_line_coded_errors(tmp_path, kind):
    path = bad_bag(tmp_path, kind)
    with pytest.raises(LearningError) as raised:
        open_bag(path)
    assert raised.value.code == BAD_BAGS[kind]
    message = str(raised.value)
    assert "\n" not in message and str(tmp_path) in message, message


def test_garbage_inside_a_bag_directory_and_a_zstd_file_that_is_not_zstd(tmp_path):
    (tmp_path / "x_0.db3").write_bytes(b"\x00" * 100)
    (tmp_path / "x_1.mcap.zstd").write_bytes(b"not zstd")
    for name in ("x_0.db3", "x_1.mcap.zstd"):
        with pytest.raises(LearningError) as raised:
            open_bag(tmp_path / name)
        assert raised.value.code == ErrorCode.BAG_UNREADABLE and name in str(raised.value)
    with pytest.raises(LearningError) as raised:
        open_bag(tmp_path)
    assert raised.value.code == ErrorCode.BAG_UNREADABLE


def test_metadata_listing_a_compressed_file_that_the_recorder_left_uncompressed(tmp_path):
    write_mcap(tmp_path / "x_0.mcap", MESSAGES)
    write_metadata(
        tmp_path,
        ["x_0.mcap.zstd"],
        "mcap",
        MESSAGES,
        compression_mode="file",
        compression_format="zstd",
    )
    bag = open_bag(tmp_path)
    assert "x_0.mcap.zstd listed in metadata.yaml is missing; reading x_0.mcap" in bag.warnings[0]
    assert_reads(bag, MESSAGES)


def test_single_file_path_and_metadata_path_open_the_bag(tmp_path):
    write_mcap(tmp_path / "x_0.mcap", MESSAGES)
    write_metadata(tmp_path, ["x_0.mcap"], "mcap", MESSAGES, version=4)
    for path in (tmp_path / "x_0.mcap", tmp_path / "metadata.yaml", str(tmp_path)):
        assert_reads(open_bag(path), MESSAGES)
    # Version 4-8 metadata stores the QoS profiles as YAML text, version 9 as a list.
    assert open_bag(tmp_path).topics["/joint_states"].offered_qos_profiles == "- depth: 10"
    write_metadata(tmp_path, ["x_0.mcap"], "mcap", MESSAGES, version=9)
    qos = yaml.safe_load(open_bag(tmp_path).topics["/joint_states"].offered_qos_profiles)
    assert qos == [{"history": "keep_last", "depth": 10}]


def test_mcap_chunk_with_corrupt_compressed_data_is_skipped_with_a_warning(tmp_path):
    file = write_mcap(tmp_path / "x.mcap", MESSAGES, chunk_size=4096)
    with open(file, "rb") as stream:
        chunk = make_reader(stream).get_summary().chunk_indexes[1]
    data = bytearray(file.read_bytes())
    # Chunk record: opcode, length, 3 x u64, u32 crc, "zstd" (u32 length + 4), u64, then a frame.
    frame = chunk.chunk_start_offset + 9 + 28 + 8 + 8
    assert data[frame : frame + 4] == b"\x28\xb5\x2f\xfd"
    data[frame : frame + 4] = b"\xff\xff\xff\xff"
    file.write_bytes(bytes(data))
    bag = open_bag(file)
    got = bag.read(list(TYPES))
    lost = {m[2] for m in MESSAGES if chunk.message_start_time <= m[1] <= chunk.message_end_time}
    kept = [m for m in MESSAGES if m[2] not in lost]
    assert_messages(got, kept)
    assert (
        len(bag.warnings) == 1 and f"chunk at byte {chunk.chunk_start_offset}" in bag.warnings[0]
    )


def test_reader_returns_bytes_that_outlive_the_file(tmp_path):
    file = write_mcap(tmp_path / "x.mcap", MESSAGES, use_chunking=False)
    got = open_bag(file).read(["/joint_states"])["/joint_states"]
    file.unlink()
    assert all(isinstance(d, bytes) for d in got.data)
    assert got.data == expected(MESSAGES)["/joint_states"][1]

"""Batch CDR decoders against rosbags' per-message deserialisation, bit for bit.

Payloads are serialised with rosbags inside the tests. Run as a script to measure the decoders
against rosbags: ``python src/dmp_lfd/test/test_cdr_batch.py``.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("rosbags")

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io import cdr_batch
from dmp_lfd.io.bags import lfd_typestore

STORE = lfd_typestore()
T = STORE.types
JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
TRACKED = "lfd_msgs/msg/TrackedObjects"
ARM = tuple(f"arm_joint_{i + 1}" for i in range(6))
EPOCH_SEC = 1_700_000_123
# Bits a float comparison would hide: NaN, -0.0, infinities, subnormals.
ODD_FLOATS = np.array([np.nan, -0.0, np.inf, -np.inf, 5e-324, 1.0 / 3.0])


def serialize(msg, typename: str, little_endian: bool = True) -> bytes:
    return bytes(STORE.serialize_cdr(msg, typename, little_endian=little_endian))


def header(sec: int, nanosec: int, frame_id: str):
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def joint_state(names, stamp, frame_id="", position=None, velocity=(), effort=()):
    n = len(names)
    return T[JOINT_STATE](
        header=header(*stamp, frame_id),
        name=list(names),
        position=np.asarray(np.arange(n) if position is None else position, dtype=np.float64),
        velocity=np.asarray(velocity, dtype=np.float64),
        effort=np.asarray(effort, dtype=np.float64),
    )


def pose(rng):
    p, q = rng.normal(size=3), rng.normal(size=4)
    return T["geometry_msgs/msg/Pose"](
        position=T["geometry_msgs/msg/Point"](x=p[0], y=p[1], z=p[2]),
        orientation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
    )


def stamp_ns(msg) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def bits(values) -> np.ndarray:
    return np.ascontiguousarray(values, dtype=np.float64).view(np.uint64)


def wxyz(quaternion) -> list[float]:
    return [quaternion.w, quaternion.x, quaternion.y, quaternion.z]


def xyz(point) -> list[float]:
    return [point.x, point.y, point.z]


def mixed_joint_states(count: int, seed: int = 0) -> list[bytes]:
    """Arm (6 joints, position/velocity/effort), two one-joint fingers without velocity, a
    big-endian arm and frame ids of several lengths, interleaved on one topic."""
    rng = np.random.default_rng(seed)
    frames = ["", "b", "base", "base_link_0"]
    data = []
    for i in range(count):
        stamp = (EPOCH_SEC + i // 7, (2 * i + 1) * 7_777 % 1_000_000_000)
        if i == 0:
            stamp = (0, 0)
        kind = i % 4
        if kind in (0, 3):
            values = rng.normal(size=(3, 6))
            if i % 8 == 0:
                values[0] = ODD_FLOATS
            msg = joint_state(ARM, stamp, frames[i // 4 % 4], *values)
            data.append(serialize(msg, JOINT_STATE, little_endian=kind == 0 or i % 12 != 3))
        else:
            # Same length, other name: only the layout bytes tell these two apart.
            name = "finger_l" if kind == 1 else "finger_r"
            msg = joint_state([name], stamp, "", rng.normal(size=1), (), [0.5] if i % 3 else [])
            data.append(serialize(msg, JOINT_STATE))
    return data


def check_joint_batches(batches, data) -> None:
    """Every message decoded once, equal to rosbags' deserialisation."""
    seen = np.concatenate([batch.index for batch in batches])
    assert sorted(seen.tolist()) == list(range(len(data)))
    for batch in batches:
        assert batch.index.dtype == np.int64 and batch.stamp_ns.dtype == np.int64
        assert np.all(np.diff(batch.index) > 0)
        for row, i in enumerate(batch.index.tolist()):
            msg = STORE.deserialize_cdr(data[i], JOINT_STATE)
            assert batch.names == tuple(msg.name)
            assert batch.frame_id == msg.header.frame_id
            assert int(batch.stamp_ns[row]) == stamp_ns(msg)
            for ours, theirs in (
                (batch.position, msg.position),
                (batch.velocity, msg.velocity),
                (batch.effort, msg.effort),
            ):
                assert ours.shape[1] in (0, len(msg.name))
                np.testing.assert_array_equal(bits(ours[row]), bits(theirs))


@pytest.mark.parametrize("block_bytes", [None, 700])
def test_interleaved_joint_states_equal_rosbags(monkeypatch, block_bytes):
    if block_bytes:  # a few payloads per block: layouts change within and across blocks
        monkeypatch.setattr(cdr_batch, "_BLOCK_BYTES", block_bytes)
    data = mixed_joint_states(400)
    batches = cdr_batch.joint_states_from_cdr(data)
    check_joint_batches(batches, data)
    by_names = {}
    for batch in batches:
        by_names.setdefault(batch.names, []).append(batch)
    assert set(by_names) == {ARM, ("finger_l",), ("finger_r",)}
    # One arm batch per frame id (big-endian arm messages joined into their batch).
    assert [b.frame_id for b in by_names[ARM]] == ["", "b", "base", "base_link_0"]
    arm = by_names[ARM][0]
    assert arm.index[0] == 0 and arm.stamp_ns[0] == 0  # stamp 0 is a stamp
    assert arm.position.shape[1] == arm.velocity.shape[1] == arm.effort.shape[1] == 6
    assert all(b.velocity.shape == (len(b.index), 0) for b in by_names[("finger_l",)])
    # An epoch stamp keeps its odd nanoseconds exactly (a float64 of seconds would not).
    i = int(arm.index[1])
    exact = (EPOCH_SEC + i // 7) * 1_000_000_000 + (2 * i + 1) * 7_777 % 1_000_000_000
    assert int(arm.stamp_ns[1]) == exact and int(float(exact)) != exact


def test_many_layouts_of_one_length_equal_rosbags():
    """More distinct name lists of one payload length than layouts tried at once."""
    names = [f"joint_{i:02d}" for i in range(40)]
    data = [
        serialize(joint_state([names[i % 40]], (i, i), "", [float(i)]), JOINT_STATE)
        for i in range(200)
    ]
    batches = cdr_batch.joint_states_from_cdr(data)
    assert len(batches) == 40
    check_joint_batches(batches, data)


def test_position_length_mismatch_names_the_joints():
    good = serialize(joint_state(ARM, (1, 2)), JOINT_STATE)
    bad = serialize(joint_state(ARM, (1, 3), position=[0.0] * 5), JOINT_STATE)
    with pytest.raises(LearningError) as error:
        cdr_batch.joint_states_from_cdr([good, good, bad])
    assert error.value.code == ErrorCode.INCONSISTENT_LENGTHS
    assert "arm_joint_6" in str(error.value) and "5 positions" in str(error.value)
    assert "message 2" in str(error.value)


def some_tf_messages(count: int, seed: int = 1, little_endian=None) -> list[bytes]:
    rng = np.random.default_rng(seed)
    data = []
    for i in range(count):
        transforms = []
        for j in range(1 + i % 5):
            t, q = rng.normal(size=3), rng.normal(size=4)
            if i % 6 == 0:
                t[0] = ODD_FLOATS[j % len(ODD_FLOATS)]
            transforms.append(
                T["geometry_msgs/msg/TransformStamped"](
                    header=header(
                        EPOCH_SEC + i, 999_999_999 - i, ("/" if j % 2 else "") + "world"
                    ),
                    child_frame_id=("/" if i % 3 == 0 else "") + f"obj_{j}" * (1 + i % 3),
                    transform=T["geometry_msgs/msg/Transform"](
                        translation=T["geometry_msgs/msg/Vector3"](x=t[0], y=t[1], z=t[2]),
                        rotation=T["geometry_msgs/msg/Quaternion"](x=q[0], y=q[1], z=q[2], w=q[3]),
                    ),
                )
            )
        msg = T[TF_MESSAGE](transforms=transforms)
        le = i % 7 != 5 if little_endian is None else little_endian
        data.append(serialize(msg, TF_MESSAGE, little_endian=le))
    return data


def test_transforms_equal_rosbags():
    data = some_tf_messages(60)
    data.append(serialize(T[TF_MESSAGE](transforms=[]), TF_MESSAGE))
    rows = cdr_batch.transforms_from_cdr(data)
    expected = [
        (i, ts)
        for i, payload in enumerate(data)
        for ts in STORE.deserialize_cdr(payload, TF_MESSAGE).transforms
    ]
    assert rows.message_index.tolist() == [i for i, _ in expected]
    assert rows.stamp_ns.tolist() == [stamp_ns(ts) for _, ts in expected]
    assert rows.parent.tolist() == [ts.header.frame_id.removeprefix("/") for _, ts in expected]
    assert rows.child.tolist() == [ts.child_frame_id.removeprefix("/") for _, ts in expected]
    assert "world" in rows.parent.tolist() and not any(c.startswith("/") for c in rows.child)
    tr = [xyz(ts.transform.translation) for _, ts in expected]
    q = [wxyz(ts.transform.rotation) for _, ts in expected]
    np.testing.assert_array_equal(bits(rows.translation), bits(tr))
    np.testing.assert_array_equal(bits(rows.quaternion_wxyz), bits(q))


def test_pose_stamped_equal_rosbags():
    rng = np.random.default_rng(2)
    frames = ["", "w", "world", "/camera_optical"]
    msgs = [
        T[POSE_STAMPED](header=header(i * 1000, i * 997 + 1, frames[i % 4]), pose=pose(rng))
        for i in range(30)
    ]
    msgs[0] = T[POSE_STAMPED](header=header(0, 0, ""), pose=pose(rng))
    data = [serialize(m, POSE_STAMPED, little_endian=i % 5 != 2) for i, m in enumerate(msgs)]
    rows = cdr_batch.pose_stamped_from_cdr(data)
    msgs = [STORE.deserialize_cdr(payload, POSE_STAMPED) for payload in data]
    assert rows.stamp_ns.tolist() == [stamp_ns(m) for m in msgs]
    assert rows.frame_id.tolist() == [m.header.frame_id for m in msgs]
    np.testing.assert_array_equal(bits(rows.position), bits([xyz(m.pose.position) for m in msgs]))
    np.testing.assert_array_equal(
        bits(rows.quaternion_wxyz), bits([wxyz(m.pose.orientation) for m in msgs])
    )


def test_tracked_objects_equal_rosbags():
    rng = np.random.default_rng(3)
    names = ["can", "cup", "box_with_long_name"]
    data = []
    for i in range(40):
        objects = [
            T["lfd_msgs/msg/SceneObject"](name=names[(i + j) % 3], pose=pose(rng))
            for j in range(i % 4)
        ]
        msg = T[TRACKED](header=header(EPOCH_SEC, 2 * i + 1, "world"[: i % 6]), objects=objects)
        data.append(serialize(msg, TRACKED, little_endian=i % 9 != 4))
    rows = cdr_batch.tracked_objects_from_cdr(data)
    expected = [
        (i, m, obj)
        for i, payload in enumerate(data)
        for m in [STORE.deserialize_cdr(payload, TRACKED)]
        for obj in m.objects
    ]
    assert rows.message_index.tolist() == [i for i, _, _ in expected]
    assert rows.stamp_ns.tolist() == [stamp_ns(m) for _, m, _ in expected]
    assert rows.frame_id.tolist() == [m.header.frame_id for _, m, _ in expected]
    assert rows.name.tolist() == [obj.name for _, _, obj in expected]
    np.testing.assert_array_equal(
        bits(rows.position), bits([xyz(obj.pose.position) for _, _, obj in expected])
    )
    np.testing.assert_array_equal(
        bits(rows.quaternion_wxyz), bits([wxyz(obj.pose.orientation) for _, _, obj in expected])
    )


def test_header_stamps_of_mixed_types_and_byte_orders():
    data = mixed_joint_states(12)
    rng = np.random.default_rng(4)
    poses = [
        serialize(
            T[POSE_STAMPED](header=header(EPOCH_SEC, 123_456_789 + i, "w" * i), pose=pose(rng)),
            POSE_STAMPED,
            little_endian=i % 2 == 0,
        )
        for i in range(4)
    ]
    stamps = cdr_batch.header_stamps_ns(data + poses)
    assert stamps.dtype == np.int64
    expected = [stamp_ns(STORE.deserialize_cdr(p, JOINT_STATE)) for p in data] + [
        EPOCH_SEC * 1_000_000_000 + 123_456_789 + i for i in range(4)
    ]
    assert stamps.tolist() == expected


def test_empty_input_gives_empty_arrays():
    assert cdr_batch.joint_states_from_cdr([]) == []
    assert cdr_batch.transforms_from_cdr([]).translation.shape == (0, 3)
    assert cdr_batch.pose_stamped_from_cdr([]).quaternion_wxyz.shape == (0, 4)
    assert cdr_batch.tracked_objects_from_cdr([]).name.shape == (0,)
    assert cdr_batch.header_stamps_ns([]).shape == (0,)


DECODERS = [
    (cdr_batch.joint_states_from_cdr, lambda: mixed_joint_states(4)[:2]),
    (cdr_batch.transforms_from_cdr, lambda: some_tf_messages(4, little_endian=True)[2:4]),
    (
        cdr_batch.tracked_objects_from_cdr,
        lambda: [
            serialize(
                T[TRACKED](
                    header=header(1, 2, "world"),
                    objects=[
                        T["lfd_msgs/msg/SceneObject"](
                            name="cup", pose=pose(np.random.default_rng())
                        )
                    ],
                ),
                TRACKED,
            )
        ],
    ),
    (
        cdr_batch.pose_stamped_from_cdr,
        lambda: [
            serialize(
                T[POSE_STAMPED](header=header(1, 2, "w"), pose=pose(np.random.default_rng())),
                POSE_STAMPED,
            )
        ],
    ),
]


@pytest.mark.parametrize("decode, make", DECODERS)
def test_every_truncation_is_a_learning_error(decode, make):
    good = make()
    victim = good[-1]
    for cut in range(len(victim)):
        with pytest.raises(LearningError) as error:
            decode(good + good + [victim[:cut]])
        assert error.value.code == ErrorCode.BAG_UNREADABLE
        assert f"message {2 * len(good)}" in str(error.value)


def test_malformed_payloads_are_learning_errors():
    good = serialize(joint_state(["a", "b"], (1, 2)), JOINT_STATE)
    parameter_list_cdr = b"\x00\x03" + good[2:]
    no_nul = good.replace(b"a\x00", b"ax")
    not_utf8 = good.replace(b"a\x00", b"\xff\x00")
    huge_count = good[:20] + (2**32 - 1).to_bytes(4, "little") + good[24:]
    for bad, words in (
        (parameter_list_cdr, "not plain CDR"),
        (no_nul, "NUL"),
        (not_utf8, "UTF-8"),
        (huge_count, "ends inside"),
    ):
        with pytest.raises(LearningError, match=words) as error:
            cdr_batch.joint_states_from_cdr([good, bad])
        assert error.value.code == ErrorCode.BAG_UNREADABLE
    with pytest.raises(LearningError, match="message 1"):
        cdr_batch.header_stamps_ns([good, good[:9]])
    with pytest.raises(LearningError, match="not plain CDR"):
        cdr_batch.header_stamps_ns([good, parameter_list_cdr])

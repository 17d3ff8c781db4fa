"""Poses through the tf tree of a bag, checked against homogeneous matrices."""

from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.tf_tree import TfTree

EPOCH_NS = 1_700_000_000_000_000_000
SECOND = 1_000_000_000


def _rows(*transforms):
    """Transform rows from ``(stamp_ns, parent, child, translation, rotation)`` tuples."""
    return SimpleNamespace(
        stamp_ns=np.array([t[0] for t in transforms], dtype=np.int64),
        parent=np.array([t[1] for t in transforms], dtype=object),
        child=np.array([t[2] for t in transforms], dtype=object),
        translation=np.array([t[3] for t in transforms], dtype=float).reshape(-1, 3),
        quaternion_wxyz=np.array(
            [t[4].as_quat(scalar_first=True) for t in transforms], dtype=float
        ).reshape(-1, 4),
    )


def _matrix(translation, rotation) -> np.ndarray:
    m = np.eye(4)
    m[:3, :3] = rotation.as_matrix()
    m[:3, 3] = translation
    return m


def _pose_matrix(position, quaternion_wxyz) -> np.ndarray:
    return _matrix(position, Rotation.from_quat(quaternion_wxyz, scalar_first=True))


CAMERA_IN_BASE = ([0.5, -0.2, 1.1], Rotation.from_euler("xyz", [180, 10, -90], degrees=True))
TAG_START = ([0.1, 0.0, 0.8], Rotation.from_euler("xyz", [5, -3, 20], degrees=True))
TAG_END = ([-0.1, 0.2, 0.7], Rotation.from_euler("xyz", [5, -3, 80], degrees=True))
GRIPPER_IN_FLANGE = ([0.0, 0.0, 0.15], Rotation.from_euler("z", 45, degrees=True))


def _cell() -> TfTree:
    """base -> camera (static, stamped 0) -> tag (dynamic, moving over 1 s);
    base -> flange (dynamic, still) -> gripper (static)."""
    static = _rows(
        (0, "base", "camera", *CAMERA_IN_BASE), (0, "flange", "gripper", *GRIPPER_IN_FLANGE)
    )
    flange = ([0.4, 0.1, 0.3], Rotation.from_euler("y", 180, degrees=True))
    dynamic = _rows(
        (EPOCH_NS, "camera", "tag", *TAG_START),
        (EPOCH_NS + SECOND, "camera", "tag", *TAG_END),
        (EPOCH_NS, "base", "flange", *flange),
        (EPOCH_NS + SECOND, "base", "flange", *flange),
    )
    return TfTree(static=static, dynamic=dynamic)


def test_a_static_camera_and_a_moving_tag_compose_like_matrices():
    tree = _cell()
    p, q = tree.pose_of("tag", "base", [EPOCH_NS, EPOCH_NS + SECOND])
    for k, tag in enumerate((TAG_START, TAG_END)):
        expected = _matrix(*CAMERA_IN_BASE) @ _matrix(*tag)
        np.testing.assert_allclose(_pose_matrix(p[k], q[k]), expected, atol=1e-12)
    np.testing.assert_allclose(np.linalg.norm(q, axis=1), 1.0)


def test_between_samples_the_tag_is_interpolated_and_held_outside():
    tree = _cell()
    stamps = EPOCH_NS + np.array([-SECOND, SECOND // 4, 5 * SECOND])
    p, q = tree.pose_of("tag", "camera", stamps)
    np.testing.assert_allclose(p[1], 0.75 * np.array(TAG_START[0]) + 0.25 * np.array(TAG_END[0]))
    # The end is the start turned 60 deg about the camera's z (extrinsic angles): a quarter is 15.
    quarter = Rotation.from_euler("z", 15, degrees=True) * TAG_START[1]
    assert (Rotation.from_quat(q[1], scalar_first=True) * quarter.inv()).magnitude() < 1e-9
    np.testing.assert_allclose(_pose_matrix(p[0], q[0]), _matrix(*TAG_START), atol=1e-12)
    np.testing.assert_allclose(_pose_matrix(p[2], q[2]), _matrix(*TAG_END), atol=1e-12)


def test_a_branch_goes_up_to_the_common_ancestor_and_down():
    tree = _cell()
    p, q = tree.pose_of("tag", "gripper", EPOCH_NS + SECOND)
    flange = _matrix([0.4, 0.1, 0.3], Rotation.from_euler("y", 180, degrees=True))
    gripper_in_base = flange @ _matrix(*GRIPPER_IN_FLANGE)
    tag_in_base = _matrix(*CAMERA_IN_BASE) @ _matrix(*TAG_END)
    expected = np.linalg.inv(gripper_in_base) @ tag_in_base
    np.testing.assert_allclose(_pose_matrix(p[0], q[0]), expected, atol=1e-12)
    p_back, q_back = tree.pose_of("gripper", "tag", EPOCH_NS + SECOND)
    np.testing.assert_allclose(
        _pose_matrix(p_back[0], q_back[0]), np.linalg.inv(expected), atol=1e-12
    )


def test_a_frame_in_itself_is_the_identity_and_roots_are_found():
    tree = _cell()
    p, q = tree.pose_of("tag", "tag", [0, 1, 2])
    np.testing.assert_array_equal(p, np.zeros((3, 3)))
    np.testing.assert_array_equal(q, np.tile([1.0, 0, 0, 0], (3, 1)))
    assert tree.root_of("tag") == "base" and tree.root_of("base") == "base"
    assert tree.frames == ["base", "camera", "flange", "gripper", "tag"]


def test_a_republished_static_transform_keeps_its_last_value_and_equal_stamps_the_last_row():
    moved = ([9.0, 9.0, 9.0], Rotation.identity())
    static = _rows((5, "base", "camera", *moved), (0, "base", "camera", *CAMERA_IN_BASE))
    dynamic = _rows((EPOCH_NS, "camera", "tag", *TAG_END), (EPOCH_NS, "camera", "tag", *TAG_START))
    tree = TfTree(static=static, dynamic=dynamic)
    p, q = tree.pose_of("tag", "base", EPOCH_NS)
    expected = _matrix(*CAMERA_IN_BASE) @ _matrix(*TAG_START)
    np.testing.assert_allclose(_pose_matrix(p[0], q[0]), expected, atol=1e-12)


def _error(excinfo) -> tuple:
    return excinfo.value.code, str(excinfo.value)


def test_an_unknown_frame_lists_the_known_frames():
    with pytest.raises(LearningError) as excinfo:
        _cell().pose_of("tag_7", "base", EPOCH_NS)
    code, message = _error(excinfo)
    assert code == ErrorCode.UNKNOWN_FRAME
    assert "'tag_7'" in message and "'camera'" in message and "'gripper'" in message
    with pytest.raises(LearningError) as excinfo:
        _cell().root_of("world")
    assert excinfo.value.code == ErrorCode.UNKNOWN_FRAME


def test_frames_of_two_trees_are_not_connected():
    static = _rows((0, "base", "camera", *CAMERA_IN_BASE), (0, "map", "mocap", *TAG_START))
    with pytest.raises(LearningError) as excinfo:
        TfTree(static=static).pose_of("mocap", "camera", 0)
    code, message = _error(excinfo)
    assert code == ErrorCode.UNKNOWN_FRAME and "not connected" in message
    assert "'map'" in message and "'base'" in message


def test_a_frame_with_two_parents_or_in_both_topics_or_a_cycle_is_refused():
    two_parents = _rows((0, "base", "tag", *TAG_START), (1, "camera", "tag", *TAG_END))
    both = (_rows((0, "base", "camera", *CAMERA_IN_BASE)), _rows((0, "world", "camera", *TAG_END)))
    cycle = _rows((0, "a", "b", *TAG_START), (0, "b", "a", *TAG_END))
    for static, dynamic in ((None, two_parents), both, (cycle, None)):
        with pytest.raises(LearningError) as excinfo:
            TfTree(static=static, dynamic=dynamic)
        assert excinfo.value.code == ErrorCode.INVALID_SOURCES
    with pytest.raises(LearningError, match="two parents"):
        TfTree(dynamic=two_parents)


def test_a_zero_quaternion_is_refused():
    rows = _rows((0, "base", "camera", *CAMERA_IN_BASE))
    rows.quaternion_wxyz[0] = 0.0
    with pytest.raises(LearningError) as excinfo:
        TfTree(static=rows)
    assert excinfo.value.code == ErrorCode.INVALID_QUATERNION
    assert "'base' -> 'camera'" in str(excinfo.value)


def test_empty_rows_make_an_empty_tree():
    empty = _rows()
    tree = TfTree(static=empty, dynamic=empty)
    assert tree.frames == []
    with pytest.raises(LearningError) as excinfo:
        tree.pose_of("tag", "base", 0)
    assert excinfo.value.code == ErrorCode.UNKNOWN_FRAME

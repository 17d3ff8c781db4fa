"""Joint states of several publishers merged by name, gripper openings, resampling."""

from types import SimpleNamespace

import numpy as np
import pytest

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.signals import (
    check_width_topic,
    gripper_width_from_joint,
    merge_joint_states,
    resample_quaternions,
    resample_rows,
    seconds_from_stamps,
)
from dmp_lfd.kinematics.robots import ROBOTS

ARM = [f"joint{i}" for i in range(1, 7)]
EPOCH_NS = 1_700_000_000_123_456_789  # a wall-clock stamp [ns]


def _batch(names, index, stamp_ns, position):
    return SimpleNamespace(
        names=tuple(names),
        index=np.asarray(index, dtype=np.int64),
        stamp_ns=np.asarray(stamp_ns, dtype=np.int64),
        position=np.asarray(position, dtype=float).reshape(len(index), len(names)),
    )


def _interleaved(rates_hz: dict, duration_s: float = 1.0, offsets_ns=None):
    """Messages of several publishers ``{names: rate}`` in stamp order: (batches, stamps each)."""
    offsets_ns = offsets_ns or {}
    stamps = {
        names: EPOCH_NS
        + offsets_ns.get(names, 0)
        + np.arange(0, int(duration_s * rate)) * int(1e9 / rate)
        for names, rate in rates_hz.items()
    }
    every = sorted((int(s), names) for names, ss in stamps.items() for s in ss)
    batches = []
    for names, ss in stamps.items():
        index = [i for i, (_, n) in enumerate(every) if n == names]
        position = (ss - EPOCH_NS)[:, None] * 1e-9 + np.arange(len(names))[None, :]
        batches.append(_batch(names, index, ss, position))
    return batches, stamps


def _code(excinfo) -> ErrorCode:
    return excinfo.value.code


def test_arm_and_gripper_drivers_on_one_topic_keep_the_arm_rate():
    arm, gripper = tuple(ARM), ("finger_joint",)
    batches, stamps = _interleaved({arm: 500, gripper: 50})
    stamp_ns, q, report = merge_joint_states(batches, ARM, "/joint_states")
    np.testing.assert_array_equal(stamp_ns, stamps[arm])
    assert q.shape == (500, 6)
    np.testing.assert_allclose(q[:, 2], (stamps[arm] - EPOCH_NS) * 1e-9 + 2.0)
    assert report.samples == 500 and report.publishers == 1
    assert report.rate_hz == pytest.approx(500.0)
    assert report.dropped_incomplete == 0 and report.duplicate_stamps == 0


def test_a_gripper_joint_merges_at_its_own_rate():
    batches, stamps = _interleaved({tuple(ARM): 500, ("finger_joint",): 50})
    stamp_ns, q, report = merge_joint_states(batches, ["finger_joint"], "/joint_states")
    assert report.samples == 50 and report.rate_hz == pytest.approx(50.0)
    np.testing.assert_array_equal(stamp_ns, stamps[("finger_joint",)])


def test_an_arm_split_over_two_publishers_merges_by_name_and_drops_the_incomplete_start():
    first, second = tuple(ARM[:3]), tuple(ARM[3:])
    batches, stamps = _interleaved(
        {first: 100, second: 100}, offsets_ns={second: 5_000_000}
    )  # the second driver starts 5 ms later
    stamp_ns, q, report = merge_joint_states(batches, ARM, "/joint_states")
    assert report.dropped_incomplete == 1  # first driver's first message: joints 4-6 unknown
    assert report.samples == 199 and report.publishers == 2
    assert report.rate_hz == pytest.approx(200.0)
    # A sample of the first driver holds the second driver's previous message, and vice versa.
    k = int(np.searchsorted(stamp_ns, stamps[first][10]))
    np.testing.assert_allclose(q[k, :3], 10 * 0.01 + np.arange(3))
    np.testing.assert_allclose(q[k, 3:], 9 * 0.01 + 0.005 + np.arange(3))
    assert "dropped" in str(report)


def test_batches_with_the_same_names_are_one_publisher():
    names = tuple(ARM)
    a = _batch(names, [0, 2], [10, 30], np.zeros((2, 6)))
    b = _batch(names, [1, 3], [20, 40], np.ones((2, 6)))
    stamp_ns, q, report = merge_joint_states([a, b], ARM, "/joint_states")
    np.testing.assert_array_equal(stamp_ns, [10, 20, 30, 40])
    np.testing.assert_array_equal(q[:, 0], [0, 1, 0, 1])
    assert report.publishers == 1


def test_repeated_stamps_merge_into_one_sample_with_the_later_values():
    names = tuple(ARM)
    position = np.arange(5)[:, None] + np.zeros((5, 6))
    batch = _batch(names, range(5), [100, 200, 200, 150, 300], position)
    stamp_ns, q, report = merge_joint_states([batch], ARM, "/joint_states")
    np.testing.assert_array_equal(stamp_ns, [100, 150, 200, 300])
    np.testing.assert_array_equal(q[:, 0], [0, 3, 2, 4])  # stamp 200: the second message's
    assert report.duplicate_stamps == 1 and report.out_of_order == 1
    assert np.all(np.diff(stamp_ns) > 0)


def test_a_joint_never_published_is_missing_and_the_topic_joints_are_listed():
    batches, _ = _interleaved({tuple(ARM[:5]): 100})
    with pytest.raises(LearningError) as excinfo:
        merge_joint_states(batches, ARM, "/joint_states")
    assert _code(excinfo) == ErrorCode.MISSING_JOINT
    assert "['joint6']" in str(excinfo.value) and "joint5" in str(excinfo.value)


def test_a_joint_from_two_publishers_or_twice_in_a_message_is_a_duplicate():
    batches, _ = _interleaved({tuple(ARM): 100, ("joint1", "finger_joint"): 50})
    with pytest.raises(LearningError) as excinfo:
        merge_joint_states(batches, ARM, "/joint_states")
    assert _code(excinfo) == ErrorCode.DUPLICATE_JOINT_NAME
    assert "'joint1'" in str(excinfo.value) and "two publishers" in str(excinfo.value)
    twice = _batch(ARM + ["joint3"], [0], [0], np.zeros(7))
    with pytest.raises(LearningError) as excinfo:
        merge_joint_states([twice], ARM, "/joint_states")
    assert _code(excinfo) == ErrorCode.DUPLICATE_JOINT_NAME
    assert "twice in one message" in str(excinfo.value)


def test_a_nan_position_is_refused_with_the_joint_named():
    position = np.zeros((3, 6))
    position[1, 4] = np.nan
    with pytest.raises(LearningError) as excinfo:
        merge_joint_states([_batch(ARM, range(3), [0, 1, 2], position)], ARM, "/joint_states")
    assert _code(excinfo) == ErrorCode.NON_FINITE_VALUES and "'joint5'" in str(excinfo.value)


def test_epoch_stamps_keep_nanoseconds_only_as_integers():
    stamps = EPOCH_NS + np.array([0, 1, 2, 3], dtype=np.int64)
    np.testing.assert_allclose(
        seconds_from_stamps(stamps, EPOCH_NS), [0, 1e-9, 2e-9, 3e-9], atol=0
    )
    as_float_seconds = stamps.astype(float) / 1e9  # 2.4e-7 s resolution at this epoch
    np.testing.assert_array_equal(np.diff(as_float_seconds), 0.0)  # all four are one float
    assert seconds_from_stamps(stamps, EPOCH_NS).dtype == np.float64


def test_linear_mapping_and_its_bound():
    width = gripper_width_from_joint([0.0, 0.02, 0.04], "linear", "panda_finger_joint1", 2.0)
    np.testing.assert_allclose(width, [0.0, 0.04, 0.08])
    with pytest.raises(LearningError) as excinfo:  # a joint in rad taken as metres
        gripper_width_from_joint([0.0, 0.7], "linear", "finger_joint", scale=1.0)
    assert _code(excinfo) == ErrorCode.INVALID_GRIPPER_WIDTH
    assert "0.7" in str(excinfo.value) and "'finger_joint'" in str(excinfo.value)
    panda = ROBOTS["panda"]
    with pytest.raises(LearningError) as excinfo:  # wider than the robot's hand opens
        gripper_width_from_joint([0.1], "linear", "j", robot=panda)
    assert _code(excinfo) == ErrorCode.INVALID_GRIPPER_WIDTH


@pytest.mark.parametrize(
    "joint, robot", [("finger_joint", "ur5e"), ("gripper_finger_joint", "ur5e"),
                     ("panda_finger_joint1", "panda"), ("gripper_finger_joint1", "panda")]
)  # fmt: skip
def test_auto_finds_the_gripper_of_the_joint_and_interpolates_its_table(joint, robot):
    table = np.asarray(ROBOTS[robot].gripper_opening_table)
    np.testing.assert_allclose(gripper_width_from_joint(table[:, 0], "auto", joint), table[:, 1])
    middle = 0.5 * (table[3, 0] + table[4, 0])
    assert gripper_width_from_joint([middle], "auto", joint)[0] == pytest.approx(
        0.5 * (table[3, 1] + table[4, 1])
    )
    assert gripper_width_from_joint(
        [ROBOTS[robot].gripper_coordinate_range[0]], ROBOTS[robot].gripper_model, joint
    )[0] == pytest.approx(ROBOTS[robot].gripper_open_width, abs=1e-4)


def test_a_real_panda_hand_half_open_is_4_cm():
    width = gripper_width_from_joint([0.02], "auto", "panda_finger_joint1", robot="panda")
    assert width[0] == pytest.approx(0.04, abs=1.5e-3)


def test_auto_with_an_unknown_joint_says_to_use_linear():
    with pytest.raises(LearningError) as excinfo:
        gripper_width_from_joint([0.1], "auto", "robotiq_85_left_knuckle_joint")
    assert _code(excinfo) == ErrorCode.INVALID_SOURCES
    message = str(excinfo.value)
    assert "linear" in message and "gripper_scale" in message and "gripper_offset" in message


def test_a_joint_value_outside_the_grippers_range_is_refused_not_clamped():
    assert gripper_width_from_joint([0.46], "robotiq_2f140", "finger_joint")[0] >= 0  # tolerance
    for value in (0.7, -0.1, np.nan):
        with pytest.raises(LearningError) as excinfo:
            gripper_width_from_joint([0.1, value], "auto", "finger_joint")
        assert _code(excinfo) == ErrorCode.INVALID_GRIPPER_WIDTH
        message = str(excinfo.value)
        assert "'finger_joint'" in message and "[0, 0.45] rad" in message
        assert f"{value:.6g}" in message


def test_a_gripper_that_is_not_the_robots_and_an_unknown_mapping_are_refused():
    with pytest.raises(LearningError) as excinfo:
        gripper_width_from_joint([0.1], "auto", "finger_joint", robot=ROBOTS["panda"])
    assert _code(excinfo) == ErrorCode.INVALID_SOURCES and "panda_hand" in str(excinfo.value)
    with pytest.raises(LearningError) as excinfo:
        gripper_width_from_joint([0.1], "robotiq_2f85", "finger_joint")
    assert _code(excinfo) == ErrorCode.INVALID_SOURCES


def test_a_width_topic_carrying_a_finger_joint_says_which_setting_to_use():
    check_width_topic("gripper_width", [0.0, 0.05, 0.08], "/gripper_width")
    with pytest.raises(LearningError) as excinfo:
        check_width_topic("finger_joint", [0.0, 0.3], "/gripper_state")
    assert _code(excinfo) == ErrorCode.INVALID_SOURCES
    assert str(excinfo.value) == (
        "/gripper_state: topic carries joint 'finger_joint', not an opening width: "
        "set gripper_joint=finger_joint (and gripper_mapping)"
    )
    for widths in ([0.0, 0.5], [-0.05, 0.02]):
        with pytest.raises(LearningError) as excinfo:
            check_width_topic("gripper_width", widths, "/gripper_width")
        assert _code(excinfo) == ErrorCode.INVALID_GRIPPER_WIDTH
    with pytest.raises(LearningError):
        check_width_topic("gripper_width", [0.1], "/gripper_width", open_width=0.079)


def test_resample_rows_interpolates_and_holds_the_ends():
    t = np.array([0.0, 1.0, 3.0])
    values = np.array([[0.0, 10.0], [1.0, 20.0], [5.0, 0.0]])
    t_new = np.array([-1.0, 0.5, 2.0, 3.0, 9.0])
    expected = [[0.0, 10.0], [0.5, 15.0], [3.0, 10.0], [5.0, 0.0], [5.0, 0.0]]
    np.testing.assert_allclose(resample_rows(t_new, t, values), expected)
    np.testing.assert_allclose(resample_rows(t_new, t, values[:, 0]), np.array(expected)[:, 0])
    np.testing.assert_allclose(resample_rows([0.0, 7.0], [2.0], [[4.0, 5.0]]), [[4, 5], [4, 5]])


def test_resample_rows_at_a_repeated_time_takes_the_later_row_and_refuses_going_back():
    out = resample_rows([1.0, 1.5], [0.0, 1.0, 1.0, 2.0], [0.0, 5.0, 7.0, 9.0])
    np.testing.assert_allclose(out, [7.0, 8.0])
    with pytest.raises(LearningError) as excinfo:
        resample_rows([0.5], [0.0, 1.0, 0.5], [0.0, 1.0, 2.0])
    assert _code(excinfo) == ErrorCode.TIME_NOT_INCREASING
    with pytest.raises(LearningError) as excinfo:
        resample_rows([0.5], [], np.zeros((0, 3)))
    assert _code(excinfo) == ErrorCode.EMPTY_DEMONSTRATION


def test_resample_quaternions_is_continuous_and_unit():
    half = np.sqrt(0.5)
    q = np.array([[1.0, 0, 0, 0], [-half, 0, 0, -half]])  # 90 deg about z, stored with -w
    out = resample_quaternions([0.0, 0.5, 1.0, 2.0], [0.0, 1.0], q)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0)
    angle = np.radians(22.5)  # the midpoint is 45 deg about z
    np.testing.assert_allclose(out[1], [np.cos(angle), 0, 0, np.sin(angle)], atol=1e-12)
    np.testing.assert_allclose(out[3], [half, 0, 0, half])  # held, on the first sample's side
    with pytest.raises(LearningError) as excinfo:
        resample_quaternions([0.0], [0.0, 1.0], [[1.0, 0, 0, 0], [0, 0, 0, 0]])
    assert _code(excinfo) == ErrorCode.INVALID_QUATERNION

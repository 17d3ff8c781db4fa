"""Messages <-> numpy: quaternion order (xyzw in messages, wxyz here), poses and stamps."""

import numpy as np

from dmp_lfd.io.bags import lfd_typestore
from dmp_lfd.io.conversions import (
    RosbagsTypes,
    arrays_from_poses,
    pose_from_msg,
    pose_msg_from_pose,
    seconds_from_time,
    stamp_fields_from_seconds,
    time_from_seconds,
    wxyz_from_xyzw,
    xyzw_from_wxyz,
)


def test_quaternion_order_conversions_round_trip():
    q_wxyz = np.array([0.9, 0.1, -0.2, 0.3])
    np.testing.assert_array_equal(xyzw_from_wxyz(q_wxyz), [0.1, -0.2, 0.3, 0.9])
    np.testing.assert_array_equal(wxyz_from_xyzw(xyzw_from_wxyz(q_wxyz)), q_wxyz)
    batch = np.random.default_rng(0).normal(size=(5, 4))
    np.testing.assert_array_equal(wxyz_from_xyzw(xyzw_from_wxyz(batch)), batch)


def test_pose_message_is_xyzw_and_round_trips():
    types = RosbagsTypes(lfd_typestore())
    rng = np.random.default_rng(3)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    p = rng.normal(size=3)
    msg = pose_msg_from_pose(types, p, q)
    o = msg.orientation
    np.testing.assert_array_equal([o.x, o.y, o.z, o.w], xyzw_from_wxyz(q))
    position, quaternion = pose_from_msg(msg)
    np.testing.assert_array_equal(position, p)
    np.testing.assert_array_equal(quaternion, q)
    positions, quaternions = arrays_from_poses([msg, pose_msg_from_pose(types, -p, -q)])
    np.testing.assert_array_equal(positions, [p, -p])
    np.testing.assert_array_equal(quaternions, [q, -q])


def test_stamps_from_and_to_seconds():
    assert stamp_fields_from_seconds(0.0) == (0, 0)
    assert stamp_fields_from_seconds(12.25) == (12, 250_000_000)
    assert stamp_fields_from_seconds(2.9999999999) == (3, 0)  # rounded to the nanosecond
    types = RosbagsTypes(lfd_typestore())
    for t in (0.002, 1_700_000_123.456789):
        stamp = time_from_seconds(types, t)
        assert (stamp.sec, stamp.nanosec) == stamp_fields_from_seconds(t)
        assert abs(seconds_from_time(stamp) - t) < 1e-6
    assert seconds_from_time(time_from_seconds(types, 1.5, "Duration")) == 1.5

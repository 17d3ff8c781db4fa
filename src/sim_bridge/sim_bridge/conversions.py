"""The one place where ROS messages become numpy and back.

ROS (geometry_msgs) quaternions are x y z w (scalar last); MuJoCo's and this package's are
w x y z (scalar first). Functions are named ``<target>_from_<source>``.

The quaternion helpers need no ROS; the message helpers take the message classes' instances and
import nothing from ROS themselves.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "quaternion_xyzw_from_wxyz",
    "quaternion_wxyz_from_xyzw",
    "pose_msg_from_pose",
    "pose_from_pose_msg",
    "seconds_from_stamp",
    "stamp_fields_from_seconds",
]


def quaternion_xyzw_from_wxyz(q) -> np.ndarray:
    """(4,) x y z w quaternion from a (4,) w x y z one.

    Raises
    ------
    ValueError
        If ``q`` does not have 4 entries.
    """
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (4,):
        raise ValueError(f"quaternion must have shape (4,), got {q.shape}")
    return np.array([q[1], q[2], q[3], q[0]])


def quaternion_wxyz_from_xyzw(q) -> np.ndarray:
    """(4,) w x y z quaternion from a (4,) x y z w one."""
    q = np.asarray(q, dtype=float).reshape(-1)
    if q.shape != (4,):
        raise ValueError(f"quaternion must have shape (4,), got {q.shape}")
    return np.array([q[3], q[0], q[1], q[2]])


def pose_msg_from_pose(msg, position, quaternion_wxyz):
    """Fill a ``geometry_msgs/Pose`` instance from a position (3,) [m] and a wxyz quaternion."""
    x, y, z, w = quaternion_xyzw_from_wxyz(quaternion_wxyz)
    msg.position.x, msg.position.y, msg.position.z = (float(v) for v in position)
    msg.orientation.x, msg.orientation.y = float(x), float(y)
    msg.orientation.z, msg.orientation.w = float(z), float(w)
    return msg


def pose_from_pose_msg(msg):
    """(position (3,), quaternion wxyz (4,)) from a ``geometry_msgs/Pose``."""
    p = np.array([msg.position.x, msg.position.y, msg.position.z], dtype=float)
    o = msg.orientation
    return p, quaternion_wxyz_from_xyzw([o.x, o.y, o.z, o.w])


def seconds_from_stamp(stamp) -> float:
    """Seconds from a ``builtin_interfaces/Time``."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def stamp_fields_from_seconds(t: float):
    """(sec, nanosec) of a time in seconds (non-negative)."""
    ns = int(round(float(t) * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000

"""How the simulator judges a task: predicates of the objects' true poses.

The can in the cup, the can pouring into the cup, an object inside an open box, on a tray, or
resting on another; upright on the table. Pure functions of object poses (position [m],
quaternion **wxyz**; object frames at the centre of the base, ``sim_bridge.scene``) and the
objects' sizes, so the in-process trials and the ROS demo (ground-truth poses from
``/sim/object_poses``) judge alike; each task kind (:mod:`sim_bridge.tasks`) names its facts.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .scene import CAN, CUP, BoxSpec, ObjectSpec

__all__ = [
    "can_in_cup",
    "can_pours_into_cup",
    "can_upright_on_table",
    "inside_box",
    "resting_on",
    "aligned",
    "on_tray",
    "upright",
    "up_axis",
]

#: A can counts as pouring when its axis is tilted more than this from vertical [deg].
POUR_TILT_DEG = 60.0
#: ... and its mouth is within the cup's opening widened by this [m] (the stream leaves the lip).
POUR_MARGIN = 0.03


def _rotation_wxyz(q) -> np.ndarray:
    r = np.empty(9)
    mujoco.mju_quat2Mat(r, np.asarray(q, dtype=float) / np.linalg.norm(q))
    return r.reshape(3, 3)


def up_axis(quaternion_wxyz) -> np.ndarray:
    """The object's z axis in the world frame, shape (3,)."""
    return _rotation_wxyz(quaternion_wxyz)[:, 2]


def _in_cup_frame(point, cup_position, cup_quaternion) -> np.ndarray:
    return _rotation_wxyz(cup_quaternion).T @ (np.asarray(point, float) - cup_position)


def can_in_cup(can_pose, cup_pose, can: ObjectSpec = CAN, cup: ObjectSpec = CUP) -> bool:
    """Whether the can's centre is inside the cup: within its inner radius, below its rim.

    Object frames sit at the centre of the object's base (``sim_bridge.scene``).
    """
    (can_p, can_q), (cup_p, cup_q) = can_pose, cup_pose
    centre = np.asarray(can_p, float) + up_axis(can_q) * can.height / 2
    local = _in_cup_frame(centre, cup_p, cup_q)
    return bool(np.hypot(local[0], local[1]) < cup.inner_radius and 0.0 < local[2] < cup.height)


def can_pours_into_cup(can_pose, cup_pose, can: ObjectSpec = CAN, cup: ObjectSpec = CUP) -> bool:
    """Whether the can pours into the cup now: tilted past `POUR_TILT_DEG`, its mouth above the rim
    and within the cup's opening widened by `POUR_MARGIN`."""
    (can_p, can_q), (cup_p, cup_q) = can_pose, cup_pose
    up = up_axis(can_q)
    mouth = _in_cup_frame(np.asarray(can_p, float) + up * can.height, cup_p, cup_q)
    return bool(
        up[2] < np.cos(np.radians(POUR_TILT_DEG))
        and mouth[2] > cup.height
        and np.hypot(mouth[0], mouth[1]) < cup.inner_radius + POUR_MARGIN
    )


def can_upright_on_table(can_pose) -> bool:
    """Whether the can stands on the table (base within 1 cm of z = 0), tilted less than
    ~18 deg."""
    can_p, can_q = can_pose
    return bool(up_axis(can_q)[2] > 0.95 and abs(can_p[2]) < 0.01)


def upright(pose, tilt: float = 0.95) -> bool:
    """Whether the object's axis is within ~18 deg of vertical (its z axis's z above ``tilt``)."""
    return bool(up_axis(pose[1])[2] > tilt)


def _local(point, frame_pose) -> np.ndarray:
    return _in_cup_frame(point, np.asarray(frame_pose[0], float), frame_pose[1])


def _base_corners(pose, spec) -> np.ndarray:
    """The corners (4, 3) of a box's base, or 8 points round a cylinder's base, in the world."""
    if isinstance(spec, BoxSpec):
        hx, hy = spec.length / 2, spec.width / 2
        local = np.array([[hx, hy, 0], [hx, -hy, 0], [-hx, hy, 0], [-hx, -hy, 0]])
    else:
        a = np.linspace(0, 2 * np.pi, 8, endpoint=False)
        local = np.stack([spec.radius * np.cos(a), spec.radius * np.sin(a), 0 * a], axis=1)
    return np.asarray(pose[0], float) + local @ _rotation_wxyz(pose[1]).T


def inside_box(item_pose, box_pose, item, box: BoxSpec) -> bool:
    """Whether the item stands upright inside the open box: its centre within the inside walls
    and below the rim, its base on the box's bottom (within 1.5 cm)."""
    centre = np.asarray(item_pose[0], float) + up_axis(item_pose[1]) * item.height / 2
    local = _local(centre, box_pose)
    base = _local(item_pose[0], box_pose)
    return bool(
        np.all(np.abs(local[:2]) < box.inner_half_size)
        and 0.0 < local[2] < box.height
        and abs(base[2] - box.wall) < 0.015
        and upright(item_pose)
    )


def on_tray(item_pose, tray_pose, item, tray: BoxSpec) -> bool:
    """Whether the item stands upright on the tray's floor (within 1.5 cm), every corner of its
    base inside the tray's rim."""
    corners = np.array([_local(c, tray_pose) for c in _base_corners(item_pose, item)])
    return bool(
        np.all(np.abs(corners[:, :2]) < tray.inner_half_size)
        and np.all(np.abs(corners[:, 2] - tray.wall) < 0.015)
        and upright(item_pose)
    )


def aligned(pose_a, pose_b, tolerance_deg: float = 15.0) -> bool:
    """Whether two objects that look the same turned half a turn (boxes, bricks) point the same
    way about the vertical: their x axes within ``tolerance_deg`` of each other, modulo half a
    turn."""
    xa, xb = (_rotation_wxyz(pose[1])[:2, 0] for pose in (pose_a, pose_b))
    angle = abs(np.arctan2(xa[0] * xb[1] - xa[1] * xb[0], xa @ xb))
    return bool(min(angle, np.pi - angle) < np.radians(tolerance_deg))


def resting_on(upper_pose, lower_pose, upper, lower, tolerance: float = 0.01) -> bool:
    """Whether ``upper`` rests on top of ``lower``: its base within ``tolerance`` [m] of the
    lower's top face and its base centre above that face, both upright."""
    base = _local(upper_pose[0], lower_pose)
    half = np.array([lower.length, lower.width]) / 2 if isinstance(lower, BoxSpec) else None
    over = (
        np.all(np.abs(base[:2]) < half)
        if half is not None
        else np.hypot(base[0], base[1]) < lower.radius
    )
    return bool(
        over
        and abs(base[2] - lower.height) < tolerance
        and upright(upper_pose)
        and upright(lower_pose)
    )

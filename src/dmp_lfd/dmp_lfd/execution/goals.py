"""Goal geometry of a segment (thesis section 3.2.2): object frame composition, the departure
and descent profiles of a demonstrated motion, the turned grasp, the reading of an object that
looks the same turned half a turn. Quaternions are wxyz."""

from __future__ import annotations

import math

import numpy as np

from dmp_lfd.transforms import quaternion_multiply

#: [m/rad] a rotation counts as this lever times its angle when measuring the departure of a
#: segment from its start (a point 10 cm from the tool centre).
DEPARTURE_LEVER = 0.1

#: Half a turn about z (wxyz).
_HALF_TURN_Z = np.array([0.0, 0.0, 0.0, 1.0])

__all__ = [
    "DEPARTURE_LEVER",
    "departure_profile",
    "descent_profile",
    "compose",
    "grasp_turn",
    "rotation_angle",
    "nearest_half_turn",
]


def departure_profile(dmp, distance: float, dt: float = 0.01):
    """Goal blend of a segment over its normalised time: ``(u, m)`` or None (adapt at once).

    ``m(u)`` rises from 0 to 1 (minimum jerk) while the learned motion, rolled out from its own
    start to its own goal, first gets ``distance`` [m] away from its start (position plus
    :data:`DEPARTURE_LEVER` times the angle); a segment that moves less than that over its
    whole duration uses its largest departure instead. ``u = t / tau`` in ``[0, 1]``.
    """
    if distance <= 0.0:
        return None
    dmp.reset()
    t, positions, _, _, quaternions, _ = dmp.rollout(dt)
    dmp.reset()
    angle = np.array([rotation_angle(q, quaternions[0]) for q in quaternions])
    away = np.maximum.accumulate(
        np.linalg.norm(positions - positions[0], axis=1) + DEPARTURE_LEVER * angle
    )
    reach = min(distance, float(away[-1]))
    if reach < 1e-4:
        return None
    x = np.clip(away / reach, 0.0, 1.0)
    m = x**3 * (10.0 - 15.0 * x + 6.0 * x**2)
    m[-1] = 1.0
    return t / t[-1], m


def descent_profile(dmp, tolerance: float, dt: float = 0.01):
    """Final vertical descent of a learned approach: ``(u, clearance)`` or None.

    Rolled out from its own start to its own goal, ``u = t / tau`` is the last moment the learned
    motion is more than ``tolerance`` [m] from its goal horizontally (from then on it descends
    vertically) and ``clearance`` [m] the lowest it was above its goal until then. None for
    ``tolerance <= 0`` or a motion that is never higher than its goal before its final approach
    (a clearance below 1 cm).
    """
    if tolerance <= 0.0:
        return None
    dmp.reset()
    t, positions, _, _, _, _ = dmp.rollout(dt)
    dmp.reset()
    goal = positions[-1]
    away = np.flatnonzero(np.linalg.norm(positions[:, :2] - goal[:2], axis=1) > tolerance)
    if away.size == 0:
        return None
    last = int(away[-1])
    clearance = float(np.min(positions[: last + 1, 2] - goal[2]))
    if clearance < 0.01:
        return None
    return float(t[last] / t[-1]), clearance


def compose(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    """``T1 * T2`` for single poses (3,), (4,) wxyz; scalar code, ~50x faster than the batched
    :func:`dmp_lfd.transforms.pose_compose` on one pose (this runs inside the control tick)."""
    w1, x1, y1, z1 = (float(v) for v in q1)
    w2, x2, y2, z2 = (float(v) for v in q2)
    vx, vy, vz = (float(v) for v in p2)
    # t = 2 u x v ; v' = v + w t + u x t
    tx = 2.0 * (y1 * vz - z1 * vy)
    ty = 2.0 * (z1 * vx - x1 * vz)
    tz = 2.0 * (x1 * vy - y1 * vx)
    p = np.array(
        (
            float(p1[0]) + vx + w1 * tx + (y1 * tz - z1 * ty),
            float(p1[1]) + vy + w1 * ty + (z1 * tx - x1 * tz),
            float(p1[2]) + vz + w1 * tz + (x1 * ty - y1 * tx),
        )
    )
    q = np.array(
        (
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        )
    )
    return p, q / math.sqrt(float(q @ q))


def grasp_turn(
    goal_position, goal_quaternion, object_position, neighbour_position, finger_axis: int = 1
) -> tuple[np.ndarray, np.ndarray]:
    """A grasp of an object symmetric about its vertical axis, turned about that axis so that the
    fingers close across the line to a neighbouring object, not towards it.

    Any turn about the axis grasps the object the same way; the turn chosen is the smallest
    (at most 90 deg) that puts the closing direction, seen from above, at right angles to the
    direction from the object to the neighbour, so the open fingers straddle the object beside
    the neighbour instead of reaching into it.

    Parameters
    ----------
    goal_position : array_like, shape (3,)
        [m] the grasp pose's position in the task frame.
    goal_quaternion : array_like, shape (4,)
        Its orientation, wxyz.
    object_position, neighbour_position : array_like, shape (3,)
        [m] the grasped object's axis (its position) and the neighbour's position.
    finger_axis : int
        Axis of the tool frame (0, 1, 2: x, y, z) along which the fingers close.

    Returns
    -------
    position (3,) [m], quaternion (4,) wxyz
        The turned grasp; the given one when the closing direction is nearly vertical (turning
        does not move it) or the neighbour stands on the axis.
    """
    unit = np.zeros(3)
    unit[finger_axis] = 1.0
    closing = compose(np.zeros(3), goal_quaternion, unit, (1.0, 0.0, 0.0, 0.0))[0]
    away = np.asarray(neighbour_position, float)[:2] - np.asarray(object_position, float)[:2]
    if np.linalg.norm(closing[:2]) < 0.3 or np.linalg.norm(away) < 1e-6:
        return np.asarray(goal_position, float), np.asarray(goal_quaternion, float)
    theta = math.atan2(
        closing[0] * away[1] - closing[1] * away[0], closing[0] * away[0] + closing[1] * away[1]
    )  # from closing to away
    delta = theta - math.copysign(0.5 * math.pi, theta)
    turn = np.array((math.cos(0.5 * delta), 0.0, 0.0, math.sin(0.5 * delta)))
    center = np.asarray(object_position, float)
    return compose(center, turn, np.asarray(goal_position, float) - center, goal_quaternion)


def rotation_angle(q1: np.ndarray, q2: np.ndarray) -> float:
    """Angle [rad] of the rotation between two unit quaternions (wxyz); q and -q are the same."""
    d = abs(float(np.dot(q1, q2)))
    return 2.0 * math.acos(min(1.0, d))


def nearest_half_turn(tracked_quaternion, reference_quaternion, offset_quaternion=None):
    """The reading of an object that looks the same turned half a turn about its own z axis (a
    box, a brick, a tray) whose goal orientation is nearest a reference.

    The tracked orientation and the same turned by half a turn describe one and the same scene,
    so either reading is as right as the other for a goal in the object's frame (thesis 3.2.2):
    ``goal = reading (x) offset``. The one whose goal is nearer ``reference_quaternion`` (the
    hand now, or the previous goal) turns the gripper least; the other may turn it by up to half a
    turn more and into a wrist limit.

    Parameters
    ----------
    tracked_quaternion : array_like, shape (4,)
        The tracked orientation (wxyz), object to task frame.
    reference_quaternion : array_like, shape (4,)
        Orientation (wxyz) the goal should stay nearest.
    offset_quaternion : array_like, shape (4,), optional
        The goal's orientation in the object's frame; default: none (compare the readings
        themselves).

    Returns
    -------
    numpy.ndarray, shape (4,)
        ``tracked_quaternion`` or ``tracked_quaternion (x) (0, 0, 0, 1)`` (turned by pi about the
        object's z).
    """
    tracked = np.asarray(tracked_quaternion, dtype=float)
    turned = quaternion_multiply(tracked, _HALF_TURN_Z)
    reference = np.asarray(reference_quaternion, dtype=float)
    goals = (tracked, turned)
    if offset_quaternion is not None:
        goals = tuple(quaternion_multiply(r, offset_quaternion) for r in goals)
    near_tracked, near_turned = (rotation_angle(g, reference) for g in goals)
    return turned if near_turned < near_tracked else tracked

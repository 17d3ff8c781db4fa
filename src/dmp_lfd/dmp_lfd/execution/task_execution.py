"""Reproduction of a learned task with reference objects (thesis section 3.2.2), without ROS.

A task is a sequence of Cartesian DMP segments. :class:`TaskExecution` runs them in order as a state
machine that :class:`dmp_lfd.execution.control_loop.ControlLoop` ticks at the control rate (for
``execute_node`` and for the in-process runner :func:`sim_bridge.in_process.run_in_simulation`):

1. A segment starts from the robot's current commanded pose and velocity (the previous segment's
   final DMP state, so the hand-over is smooth; the first segment starts from the measured pose at
   rest).
2. Its goal is the newest pose of the segment's reference object composed with the stored offset,
   ``goal = object2world (x) goal_offset`` (offset in the object's frame). Whenever a new object
   pose moves the goal by more than a threshold, the DMP gets the new goal; its goal filter makes
   the change smooth. A later segment uses the newest pose when it starts. Segments without a
   reference object keep the learned goal (task frame). A segment whose reference object is the
   object it holds puts that object back: its goal refers to where the object was when it was
   grasped (recorded when the grasp closed; see ``put_back_reference`` in
   :mod:`dmp_lfd.learning.parameters`), so it does not follow the tracked object in the hand.
   A segment that starts right after a grasp or a release waits for its departure before it
   adapts: until the demonstrated motion has left its start by ``departure_distance``, the DMP's
   goal is the start plus the demonstrated displacement, so the segment begins exactly as
   demonstrated (translated); over that distance the goal blends into the adapted one. Without
   this, the modified DMP (eq. 2.5) applies most of a start-to-goal change in the first tenth of
   the segment (its attractor moves with ``1 - s``): sideways while a grasped can still stands
   on the table, or while the open fingers are still around a released one, which drags or
   knocks it over. A segment that starts free (the first one, or after a segment without a
   gripper action) adapts at once, so the correction is done early, far from any object.
   A grasp approach keeps its demonstrated final vertical descent: from the moment the
   demonstration descended, the goal is raised while the DMP is not yet above the object
   (``descent_slope``), so an object moved late is caught up above it, not with the fingers on
   its rim. The phase slows while the measured end effector lags the command (phase stopping,
   ``phase_stop_gain``), so an arm slowed down near a singularity is waited for.
3. When the DMP has run its duration and its pose has converged to the goal, and the measured end
   effector has arrived, the segment's gripper action is commanded; the next segment starts when
   the gripper has finished (its opening stopped changing).
4. A reference object that is not seen keeps its last pose (the goal holds); if it stays unseen for
   longer than ``object_timeout`` the execution aborts with ``OBJECT_LOST``.
5. A still object's tracked positions are averaged (:mod:`dmp_lfd.execution.object_estimate`), so a
   camera's noise does not keep moving the goal; the descent guard and the grasp act on that
   estimate. A grasp of a symmetric object next to another one, and the release of a held
   symmetric object beside one, turn about the object's axis so that the fingers close and open
   across the line to that neighbour (:func:`grasp_turn`, ``grasp_clearance``): the wide fingers
   of a parallel gripper do not push or hook it.
6. Tracked poses are checked before they count (:func:`observation_fault`): non-finite ones and
   ones stamped in the future are dropped and counted (``poses_dropped``). The running segment's
   reference object jumping faster than ``max_object_speed``, or a goal derived from an object
   out of the arm's reach (``reach_radius``), stops the execution with ``OBJECT_IMPLAUSIBLE``: the
   arm holds instead of lunging after a tracking glitch.

Poses are ``(position (3,) [m], quaternion (4,) wxyz)`` in the task frame, which is the world frame
of the simulation and the base frame of the arm.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from enum import IntEnum
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from dmp_lfd.errors import CodedError
from dmp_lfd.execution.object_estimate import StillObjectEstimate
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.settings import spec, validate

__all__ = [
    "ExecuteErrorCode",
    "ExecutionError",
    "ExecutionState",
    "ExecutionSettings",
    "ExecutionSegment",
    "ExecutionCommand",
    "ExecutionResult",
    "TaskExecution",
    "rotation_angle",
    "segments_from_task",
    "observation_fault",
    "grasp_turn",
    "TIME_SCALE_RANGE",
]


#: [m] a lifted reference object this close to the target moves with the arm
#: (:attr:`ExecutionSettings.carried_height`).
CARRY_RADIUS = 0.2

#: Accepted :attr:`ExecutionSettings.time_scale` (inclusive): a quarter to four times the
#: demonstrated duration. Faster drives the arm into its velocity limits (at 1e-3 it missed the
#: grasp), slower than 4x makes a task of minutes take hours (1e9 never progressed).
TIME_SCALE_RANGE = (0.25, 4.0)


class ExecuteErrorCode(IntEnum):
    """Result codes of an execution, the same numbers as ``lfd_msgs/action/ExecuteTask`` Result."""

    SUCCESS = 0
    INVALID_TASK = 1
    TASK_BAG_NOT_FOUND = 2
    TASK_BAG_UNREADABLE = 3
    OBJECT_LOST = 4
    IK_FAILED = 5
    JOINT_STATES_STALE = 6
    GRIPPER_FAILED = 7
    CANCELED = 8
    PREEMPTED = 9
    INVALID_TIME_SCALE = 10
    REFERENCE_CARRIED = 11
    TIME_WENT_BACKWARDS = 12
    OBJECT_IMPLAUSIBLE = 13
    INTERNAL_ERROR = 99


class ExecutionError(CodedError, RuntimeError):
    """An execution fault; ``code`` is an :class:`ExecuteErrorCode`, the message says what happened."""

    codes = ExecuteErrorCode


class ExecutionState(IntEnum):
    """Where a :class:`TaskExecution` is."""

    IDLE = 0
    WAITING = 1      # holding the pose until the segment's reference object is first seen
    MOVING = 2       # stepping the segment's DMP towards its goal
    SETTLING = 3     # DMP converged; waiting for the arm to arrive
    GRIPPER = 4      # waiting for the gripper action to finish
    SUCCEEDED = 5
    FAILED = 6


#: [m/rad] a rotation counts as this lever times its angle when measuring the departure of a
#: segment from its start (a point 10 cm from the tool centre).
DEPARTURE_LEVER = 0.1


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
    away = np.maximum.accumulate(np.linalg.norm(positions - positions[0], axis=1)
                                 + DEPARTURE_LEVER * angle)
    reach = min(distance, float(away[-1]))
    if reach < 1e-4:
        return None
    x = np.clip(away / reach, 0.0, 1.0)
    m = x ** 3 * (10.0 - 15.0 * x + 6.0 * x ** 2)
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
    clearance = float(np.min(positions[:last + 1, 2] - goal[2]))
    if clearance < 0.01:
        return None
    return float(t[last] / t[-1]), clearance


@dataclass
class ExecutionSettings:
    """Tunable numbers of an execution, each with its spec (:mod:`dmp_lfd.settings`).

    ``execute_node`` declares each as a read-only parameter of the same name, but ``time_scale``
    (per goal) and ``reach_radius``, ``reach_center`` (derived from its kinematic chain).

    Attributes
    ----------
    time_scale : float
        Multiplier of every segment's demonstrated duration (2 = half speed), within
        :data:`TIME_SCALE_RANGE`.
    object_timeout : float
        [s] a reference object may go unseen (goal held) before the execution aborts.
    goal_update_position, goal_update_angle : float
        [m], [rad] a new object pose must move the goal by to be passed to the DMP.
    goal_filter_gain : float
        Goal filter gain ``alpha_g`` set on DMPs learned without one (``tau gdot = alpha_g (g* - g)``).
    goal_position_tolerance, goal_angle_tolerance : float
        [m], [rad] the DMP pose must be within of its goal for the segment to end.
    arrival_position_tolerance, arrival_angle_tolerance : float
        [m], [rad] the measured end effector must be within of the commanded pose before the
        gripper acts.
    settle_timeout : float
        [s] longest wait for convergence and arrival after the DMP's duration; then the segment
        ends anyway (the gripper acts where the arm is).
    gripper_timeout : float
        [s] longest wait for a gripper action.
    gripper_min_time : float
        [s] a gripper action lasts at least this long.
    gripper_still_speed : float
        [m/s] below this opening speed the gripper counts as still.
    gripper_still_time : float
        [s] the gripper must stay still this long for the action to be finished.
    grasp_min_width : float
        [m] a grasp that closes below this opening held nothing: ``GRIPPER_FAILED``. 0 disables the
        check.
    symmetric_objects : tuple of str
        Objects symmetric about their own z axis (a can, a cup): their tracked orientation is
        ignored and the orientation they had in the demonstration is used with their tracked
        position, so that yaw noise or a can spun by a push does not turn the gripper.
    departure_distance : float
        [m] how far the demonstrated motion of a segment that starts right after a gripper action
        must have left its start (position, plus :data:`DEPARTURE_LEVER` times the rotation
        angle) before the goal adapts to the scene; 0 adapts from the first tick (the plain DMP).
        Other segments always adapt from the first tick.
    descent_tolerance : float
        [m] horizontal distance from its goal within which a grasp approach is descending
        vertically (:func:`descent_profile`); 0 disables the descent guard.
    descent_slope : float
        During the final descent of a grasp approach, the goal is raised by this times the
        horizontal distance of the DMP from its goal beyond ``descent_tolerance`` (at most the
        demonstrated clearance): an approach whose object moved late first gets above it, then
        goes down, instead of landing its fingers on the object's rim.
    phase_stop_gain : float
        Phase-stopping gain ``alpha_e`` [1 / (m^2 + rad^2)] set on DMPs learned without one: the
        phase slows by ``1 + alpha_e * error^2`` while the measured end effector lags the command
        (an arm slowed down near a singularity); 0 disables it.
    carried_height : float
        [m] a reference object (other than the held one) that has risen this far during its
        segment, together with the target and within :data:`CARRY_RADIUS` of it, moves with the
        arm: grasped or dragged along with the held object. Its goal would chase it (into a
        joint limit or singularity), so the execution stops with ``REFERENCE_CARRIED``; 0 = off.
    future_stamp_tolerance : float
        [s] an object pose stamped later than this after the current time is dropped (a clock
        error; kept, it would hide every later pose of the object).
    max_object_speed : float
        [m/s] the running segment's reference object moving faster than this between two poses
        (beyond ``object_jump_tolerance``) is a tracking glitch: ``OBJECT_IMPLAUSIBLE``; 0 = off.
    object_jump_tolerance : float
        [m] jump allowed on top of ``max_object_speed`` times the time between two poses
        (tracking noise, a late pose).
    reach_radius : float
        [m] a goal derived from an object farther than this from ``reach_center`` is out of the
        arm's reach: ``OBJECT_IMPLAUSIBLE``; 0 = off. The ROS node sets it from the kinematic
        chain (:meth:`dmp_lfd.kinematics.ik.CartesianIK.reach`).
    reach_center : tuple of float
        [m] centre of the reachable sphere (the arm's first joint) in the task frame.
    tracking_gate : float
        [m] tracked positions of an object are averaged while it stands still
        (:class:`~dmp_lfd.execution.object_estimate.StillObjectEstimate`); an observation farther than this
        from the average means it moved, and the average restarts from it. 0 uses every
        observation as it comes.
    tracking_window : float
        [s] how far back (from the newest observation) a still object's positions are averaged.
    grasp_clearance : float
        [m] a grasp of a symmetric object (``symmetric_objects``) with another object's centre
        nearer than this (horizontally) turns about the object's axis so that the fingers close
        across the line to that neighbour (:func:`grasp_turn`), and so does the release of a held
        symmetric object (turning it about its axis, taken through the tool: a parallel gripper
        centres what it holds), so that the opening fingers do not push the neighbour; 0 = as
        demonstrated.
    release_into_radius : float
        [m] a release whose goal lies this close (horizontally) to another object's centre puts
        the held object into or onto it: that object is no neighbour to turn away from.
    finger_axis : int
        Tool axis (0, 1, 2: x, y, z) along which the gripper's fingers close.
    """

    time_scale: float = field(default=1.0, metadata=spec(
        "Multiplier of every segment's demonstrated duration (2 = half speed); per goal",
        "1", *TIME_SCALE_RANGE))
    object_timeout: float = field(default=1.0, metadata=spec(
        "A reference object unseen this long aborts (the goal is held meanwhile)",
        "s", 0.01, 60.0))
    goal_update_position: float = field(default=0.001, metadata=spec(
        "Goal change passed to the DMP", "m", 0.0, 0.1))
    goal_update_angle: float = field(default=0.01, metadata=spec(
        "Goal change passed to the DMP", "rad", 0.0, 1.0))
    goal_filter_gain: float = field(default=8.0, metadata=spec(
        "Goal filter gain for DMPs learned without one", "1", 0.0, 100.0))
    goal_position_tolerance: float = field(default=0.004, metadata=spec(
        "The DMP must be this close to its goal to end a segment", "m", 0.0001, 0.1))
    goal_angle_tolerance: float = field(default=0.03, metadata=spec(
        "The DMP must be this close to its goal to end a segment", "rad", 0.001, 1.0))
    arrival_position_tolerance: float = field(default=0.006, metadata=spec(
        "The arm must be this close to the target before the gripper acts", "m", 0.0001, 0.1))
    arrival_angle_tolerance: float = field(default=0.05, metadata=spec(
        "The arm must be this close to the target before the gripper acts", "rad", 0.001, 1.0))
    settle_timeout: float = field(default=2.0, metadata=spec(
        "Longest wait for arrival at a segment's end", "s", 0.0, 30.0))
    gripper_timeout: float = field(default=3.0, metadata=spec(
        "Longest wait for a gripper action", "s", 0.1, 60.0))
    gripper_min_time: float = field(default=0.3, metadata=spec(
        "A gripper action lasts at least this long", "s", 0.0, 10.0))
    gripper_still_speed: float = field(default=0.005, metadata=spec(
        "Below this opening speed the gripper is still", "m/s", 0.0, 1.0))
    gripper_still_time: float = field(default=0.2, metadata=spec(
        "The gripper must be still this long to have finished", "s", 0.0, 10.0))
    grasp_min_width: float = field(default=0.01, metadata=spec(
        "A grasp closing below this held nothing; 0 = off", "m", 0.0, 0.2))
    symmetric_objects: tuple = field(default=(), metadata=spec(
        "Objects symmetric about their z axis (e.g. can, cup): their tracked orientation is "
        "ignored, the demonstration's is used", type=tuple[str, ...]))
    departure_distance: float = field(default=0.05, metadata=spec(
        "How far a segment after a gripper action departs as demonstrated before its goal "
        "adapts; 0 = at once", "m", 0.0, 1.0))
    descent_tolerance: float = field(default=0.003, metadata=spec(
        "Horizontal distance from the goal within which a grasp approach descends vertically; "
        "0 = no descent guard", "m", 0.0, 0.1))
    descent_slope: float = field(default=8.0, metadata=spec(
        "Goal raised by this times the horizontal miss during a grasp's final descent",
        "1", 0.0, 100.0))
    phase_stop_gain: float = field(default=200.0, metadata=spec(
        "Phase-stopping gain for DMPs learned without one; 0 = off", "1/(m^2 + rad^2)",
        0.0, 1e6))
    carried_height: float = field(default=0.03, metadata=spec(
        "A reference object risen this far off the table next to the gripper moves with the "
        "arm: REFERENCE_CARRIED; 0 = off", "m", 0.0, 1.0))
    future_stamp_tolerance: float = field(default=0.2, metadata=spec(
        "Object poses stamped further than this in the future are dropped", "s", 0.0, 10.0))
    max_object_speed: float = field(default=2.0, metadata=spec(
        "The running segment's reference object moving faster is a tracking glitch: "
        "OBJECT_IMPLAUSIBLE; 0 = off", "m/s", 0.0, 100.0))
    object_jump_tolerance: float = field(default=0.1, metadata=spec(
        "Jump allowed on top of max_object_speed times the time between two poses",
        "m", 0.0, 1.0))
    reach_radius: float = field(default=0.0, metadata=spec(
        "A goal derived from an object farther than this from reach_center is implausible: "
        "OBJECT_IMPLAUSIBLE; 0 = off", "m", 0.0, 100.0))
    reach_center: tuple = field(default=(0.0, 0.0, 0.0), metadata=spec(
        "Centre of the reachable sphere (the arm's first joint) in the task frame", "m"))
    tracking_gate: float = field(default=0.02, metadata=spec(
        "A still object's tracked positions are averaged; one this far from the average means "
        "it moved; 0 = no averaging", "m", 0.0, 1.0))
    tracking_window: float = field(default=1.0, metadata=spec(
        "How far back a still object's positions are averaged", "s", 0.0, 60.0))
    grasp_clearance: float = field(default=0.2, metadata=spec(
        "A grasp or release of a symmetric object with another object's centre this close "
        "turns about its axis so the fingers close across the line to that neighbour; "
        "0 = as demonstrated", "m", 0.0, 1.0))
    release_into_radius: float = field(default=0.05, metadata=spec(
        "A release this close to an object's centre puts the held object into or onto it: no "
        "neighbour to turn from", "m", 0.0, 0.5))
    finger_axis: int = field(default=1, metadata=spec(
        "Tool axis along which the fingers close: 0 = x, 1 = y, 2 = z", "1", 0, 2,
        choices=(0, 1, 2)))

    def validate(self) -> None:
        """Check every field against its spec (:func:`dmp_lfd.settings.validate`).

        Raises
        ------
        ExecutionError
            ``INVALID_TIME_SCALE`` for a time scale outside :data:`TIME_SCALE_RANGE`.
        ValueError
            Naming another field outside its range.
        """
        lo, hi = TIME_SCALE_RANGE
        if not (math.isfinite(self.time_scale) and lo <= self.time_scale <= hi):
            raise ExecutionError(ExecuteErrorCode.INVALID_TIME_SCALE,
                                 f"time_scale must be within {lo:g} .. {hi:g} (0 = 1), "
                                 f"got {self.time_scale}")
        validate(self, exclude=("time_scale",))


@dataclass
class ExecutionSegment:
    """One segment ready to run.

    Attributes
    ----------
    dmp : dmp_core.CartesianDMP
        The learned DMP (its learned goal is used when there is no reference object).
    reference_object : str
        Object whose pose moves the goal; empty = none. The held object means the place it was
        grasped from (a put-back).
    goal_offset_position : ndarray, shape (3,)
        Goal position [m] in the reference object's frame.
    goal_offset_quaternion : ndarray, shape (4,)
        Goal orientation relative to the object, wxyz.
    gripper_action : GripperAction
        Gripper command when the segment ends.
    held_object : str
        Object in the gripper during the segment (empty = none).
    reference_demo_quaternion : ndarray, shape (4,), optional
        Orientation (wxyz) of the reference object in the demonstration (used for symmetric
        objects, see :attr:`ExecutionSettings.symmetric_objects`).
    """

    dmp: object
    reference_object: str = ""
    goal_offset_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    goal_offset_quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    gripper_action: GripperAction = GripperAction.NONE
    held_object: str = ""
    reference_demo_quaternion: np.ndarray | None = None


def segments_from_task(task) -> list[ExecutionSegment]:
    """Execution segments of a learned :class:`dmp_lfd.learning.task_learning.Task` (DMPs are copied).

    Raises
    ------
    ExecutionError
        ``INVALID_TASK`` when the task has no segments, or a goal offset that is not finite or
        not a unit quaternion.
    """
    from dmp_core import CartesianDMP

    if not task.segments:
        raise ExecutionError(ExecuteErrorCode.INVALID_TASK, "the task has no segments")
    out = []
    demo_orientation = {name: np.asarray(q, dtype=float)
                        for name, q in zip(task.object_names, task.object_quaternions)}
    for i, s in enumerate(task.segments):
        offset = np.r_[np.asarray(s.offset_position, float), np.asarray(s.offset_quaternion, float)]
        if offset.shape != (7,) or not np.all(np.isfinite(offset)) or \
                abs(np.linalg.norm(offset[3:]) - 1.0) > 1e-3:
            raise ExecutionError(ExecuteErrorCode.INVALID_TASK,
                                 f"segments[{i}].goal_offset must be a finite position and a unit "
                                 f"quaternion, got {offset.tolist()}")
        out.append(ExecutionSegment(
            dmp=CartesianDMP.from_dict(s.dmp.to_dict()),
            reference_object=s.reference_object,
            goal_offset_position=np.asarray(s.offset_position, dtype=float).copy(),
            goal_offset_quaternion=np.asarray(s.offset_quaternion, dtype=float).copy(),
            gripper_action=GripperAction(int(s.gripper_action)),
            held_object=s.held_object,
            reference_demo_quaternion=demo_orientation.get(s.reference_object),
        ))
    return out


@dataclass
class ExecutionCommand:
    """What to command this tick (arrays are copies).

    ``gripper_width`` is the opening [m] to command, or None to leave the gripper as it is.
    """

    position: np.ndarray
    quaternion: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    gripper_width: float | None
    state: ExecutionState
    segment_index: int
    phase: float


@dataclass
class ExecutionResult:
    """How an execution ended."""

    success: bool
    error_code: ExecuteErrorCode
    error_msg: str
    segments_completed: int
    final_position_error: float
    final_orientation_error: float
    goal_updates: int
    duration: float


def _compose(p1, q1, p2, q2) -> tuple[np.ndarray, np.ndarray]:
    """``T1 * T2`` for single poses (3,), (4,) wxyz; scalar code, ~50x faster than the batched
    :func:`dmp_lfd.transforms.pose_compose` on one pose (this runs inside the control tick)."""
    w1, x1, y1, z1 = (float(v) for v in q1)
    w2, x2, y2, z2 = (float(v) for v in q2)
    vx, vy, vz = (float(v) for v in p2)
    # t = 2 u x v ; v' = v + w t + u x t
    tx = 2.0 * (y1 * vz - z1 * vy)
    ty = 2.0 * (z1 * vx - x1 * vz)
    tz = 2.0 * (x1 * vy - y1 * vx)
    p = np.array((float(p1[0]) + vx + w1 * tx + (y1 * tz - z1 * ty),
                  float(p1[1]) + vy + w1 * ty + (z1 * tx - x1 * tz),
                  float(p1[2]) + vz + w1 * tz + (x1 * ty - y1 * tx)))
    q = np.array((w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
                  w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
                  w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
                  w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2))
    return p, q / math.sqrt(float(q @ q))


def grasp_turn(goal_position, goal_quaternion, object_position, neighbour_position,
               finger_axis: int = 1) -> tuple[np.ndarray, np.ndarray]:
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
    closing = _compose(np.zeros(3), goal_quaternion, unit, (1.0, 0.0, 0.0, 0.0))[0]
    away = np.asarray(neighbour_position, float)[:2] - np.asarray(object_position, float)[:2]
    if np.linalg.norm(closing[:2]) < 0.3 or np.linalg.norm(away) < 1e-6:
        return np.asarray(goal_position, float), np.asarray(goal_quaternion, float)
    theta = math.atan2(closing[0] * away[1] - closing[1] * away[0],
                       closing[0] * away[0] + closing[1] * away[1])  # from closing to away
    delta = theta - math.copysign(0.5 * math.pi, theta)
    turn = np.array((math.cos(0.5 * delta), 0.0, 0.0, math.sin(0.5 * delta)))
    center = np.asarray(object_position, float)
    return _compose(center, turn, np.asarray(goal_position, float) - center, goal_quaternion)


def _normalised_time(dmp) -> float:
    """How far the DMP is through its movement, ``t / tau`` from its phase ``s = exp(-alpha_s t /
    tau)`` (thesis eq. 2.2), so phase stopping slows it too; 1 once the phase reaches 0."""
    s = dmp.phase
    return math.log(s) / -dmp.alpha_s if s > 0.0 else 1.0


def _puts_back(seg: ExecutionSegment) -> bool:
    """Whether ``seg`` puts its held object back where it was grasped (reference = held)."""
    return bool(seg.reference_object) and seg.reference_object == seg.held_object


def observation_fault(position, quaternion, stamp: float, now: float | None,
                      future_tolerance: float) -> str:
    """Why a tracked pose must be dropped, or ``""`` when it may be used.

    Parameters
    ----------
    position : array_like, shape (3,)
        [m]
    quaternion : array_like, shape (4,)
        wxyz; its norm is not checked (the trackers' quaternions are normalised on use).
    stamp : float
        [s] when the pose was observed.
    now : float or None
        [s] current time on the same clock; None skips the future check.
    future_tolerance : float
        [s] how far ``stamp`` may lie after ``now``.
    """
    if not (np.all(np.isfinite(position)) and np.all(np.isfinite(quaternion))
            and math.isfinite(stamp)):
        return "non-finite"
    if np.linalg.norm(quaternion) < 1e-6:
        return "zero quaternion"
    if now is not None and stamp > now + future_tolerance:
        return f"stamped {stamp - now:.3f} s in the future"
    return ""


def rotation_angle(q1: np.ndarray, q2: np.ndarray) -> float:
    """Angle [rad] of the rotation between two unit quaternions (wxyz); q and -q are the same."""
    d = abs(float(np.dot(q1, q2)))
    return 2.0 * math.acos(min(1.0, d))


class TaskExecution:
    """State machine running a task's segments; tick :meth:`step` at the control rate.

    Parameters
    ----------
    segments : sequence of ExecutionSegment
        In execution order, at least one.
    gripper_open_width, gripper_closed_width : float
        Openings [m] commanded to release and to grasp.
    settings : ExecutionSettings, optional

    Raises
    ------
    ExecutionError
        ``INVALID_TASK`` for an empty task, ``INVALID_TIME_SCALE`` for a bad time scale.
    """

    def __init__(self, segments: Sequence[ExecutionSegment], gripper_open_width: float,
                 gripper_closed_width: float = 0.0, settings: ExecutionSettings | None = None):
        self.settings = settings or ExecutionSettings()
        self.settings.validate()
        self.segments = list(segments)
        if not self.segments:
            raise ExecutionError(ExecuteErrorCode.INVALID_TASK, "the task has no segments")
        self.gripper_open_width = float(gripper_open_width)
        self.gripper_closed_width = float(gripper_closed_width)
        self._durations = []
        for i, seg in enumerate(self.segments):
            tau = float(seg.dmp.tau)
            if not (math.isfinite(tau) and tau > 0.0):
                raise ExecutionError(ExecuteErrorCode.INVALID_TASK,
                                     f"segments[{i}].dmp.duration must be > 0, got {tau}")
            self._durations.append(tau)
            if seg.dmp.goal_filter_gain == 0.0 and self.settings.goal_filter_gain > 0.0:
                seg.dmp.goal_filter_gain = self.settings.goal_filter_gain
            if seg.dmp.phase_stop_gain == 0.0 and self.settings.phase_stop_gain > 0.0:
                seg.dmp.phase_stop_gain = self.settings.phase_stop_gain
        # Demonstrated displacement (goal - start) and departure blend of every segment; only a
        # segment that starts in contact (after a grasp or a release) departs as demonstrated.
        self._displacements = [np.asarray(seg.dmp.goal_position, dtype=float)
                               - np.asarray(seg.dmp.start_position_, dtype=float)
                               for seg in self.segments]
        self._departures = [
            departure_profile(seg.dmp, self.settings.departure_distance)
            if i > 0 and self.segments[i - 1].gripper_action != GripperAction.NONE else None
            for i, seg in enumerate(self.segments)]
        self._blend_start = np.zeros(3)  # start + demonstrated displacement of the running segment
        self._blending = False
        # Final vertical descent of every grasp approach, and the current raise of its goal [m].
        self._descents = [
            descent_profile(seg.dmp, self.settings.descent_tolerance)
            if seg.gripper_action == GripperAction.GRASP and self.settings.descent_slope > 0.0
            else None for seg in self.segments]
        self._lift = 0.0
        self.state = ExecutionState.IDLE
        self.index = 0
        self.goal_updates = 0
        self.error: ExecutionError | None = None
        self.poses_dropped = 0  # tracked poses refused by :func:`observation_fault`
        # name -> (estimated position, quaternion wxyz, stamp [s]) of the newest observation
        self.objects: dict[str, tuple[np.ndarray, np.ndarray, float]] = {}
        self._estimates: dict[str, StillObjectEstimate] = {}
        self._observed: dict[str, np.ndarray] = {}  # name -> newest observed position
        # Heights [m] of the running segment's reference object and of the target when the
        # segment's first pose of that object came (:meth:`_check_not_carried`).
        self._carry_start: tuple[float, float] | None = None
        # name -> pose (as in ``objects``) where the object was when a grasp of it closed
        self.grasp_places: dict[str, tuple[np.ndarray, np.ndarray, float]] = {}
        self._goal = (np.zeros(3), np.array([1.0, 0.0, 0.0, 0.0]))
        self._goal_stamp = -math.inf
        self._target = None
        self._segment_start = 0.0
        self._phase_start = 0.0
        self._start_time = 0.0
        self._gripper_command: float | None = None
        self._last_width = None
        self._still_since = None
        self.segments_completed = 0

    # -- inputs ---------------------------------------------------------------------------------

    def update_object(self, name: str, position, quaternion, stamp: float,
                      now: float | None = None) -> bool:
        """Record a tracked object pose observed at ``stamp`` [s]; True if it was taken.

        A pose older than the stored one is ignored, unless the stored one lies in the future
        (a clock that went back). A non-finite pose, or one stamped more than
        ``future_stamp_tolerance`` after ``now``, is dropped and counted in ``poses_dropped``.
        The running segment's reference object moving faster than ``max_object_speed`` fails the
        execution with ``OBJECT_IMPLAUSIBLE`` (see :meth:`step`).
        """
        s = self.settings
        p = np.array(position, dtype=float)
        q = np.array(quaternion, dtype=float)
        stamp = float(stamp)
        if observation_fault(p, q, stamp, now, s.future_stamp_tolerance):
            self.poses_dropped += 1
            return False
        old = self.objects.get(name)
        if old is not None and stamp < old[2] and not (
                now is not None and old[2] > now + s.future_stamp_tolerance):
            return False
        if old is not None and s.max_object_speed > 0.0 and self._is_running_reference(name):
            jump = float(np.linalg.norm(p - old[0]))
            allowed = s.max_object_speed * max(stamp - old[2], 0.0) + s.object_jump_tolerance
            if jump > allowed and self.state not in (ExecutionState.FAILED,
                                                     ExecutionState.SUCCEEDED):
                self._fail(ExecutionError(
                    ExecuteErrorCode.OBJECT_IMPLAUSIBLE,
                    f"reference object {name!r} of segment {self.index} jumped {jump:.3f} m in "
                    f"{stamp - old[2]:.3f} s (at most {allowed:.3f} m at max_object_speed "
                    f"{s.max_object_speed:g} m/s): a tracking glitch; the arm holds"))
                return False
        estimate = self._estimates.get(name)
        if estimate is None:
            estimate = self._estimates[name] = StillObjectEstimate(s.tracking_gate,
                                                                   s.tracking_window)
        self.objects[name] = (estimate.update(p, stamp), q, stamp)
        self._observed[name] = p
        return True

    def update_objects(self, poses: Mapping[str, tuple], stamp: float,
                       now: float | None = None) -> None:
        """Record several poses observed at the same ``stamp``: name -> (position, quaternion)."""
        for name, (p, q) in poses.items():
            self.update_object(name, p, q, stamp, now)

    def _is_running_reference(self, name: str) -> bool:
        """Whether ``name`` is the tracked reference of the segment running now."""
        if self.state == ExecutionState.IDLE:
            return False
        seg = self.current_segment
        return seg.reference_object == name and not _puts_back(seg)

    # -- helpers --------------------------------------------------------------------------------

    @property
    def current_segment(self) -> ExecutionSegment:
        return self.segments[min(self.index, len(self.segments) - 1)]

    @property
    def goal(self) -> tuple[np.ndarray, np.ndarray]:
        """Goal target (position, quaternion wxyz) of the running segment (copies)."""
        return self._goal[0].copy(), self._goal[1].copy()

    def reference_pose(self) -> tuple[np.ndarray, np.ndarray, float] | None:
        """Newest (position, quaternion, stamp) of the running segment's reference object (for a
        put-back, the place it was grasped from)."""
        seg = self.current_segment
        if not seg.reference_object:
            return None
        if _puts_back(seg):
            return self.grasp_places.get(seg.reference_object)
        return self.objects.get(seg.reference_object)

    def _segment_goal(self, seg: ExecutionSegment, now: float):
        """(position, quaternion, stamp) of the goal from the newest object pose.

        None while the object has not been seen yet (within the timeout); raises OBJECT_LOST when
        its newest pose is older than the timeout or it was not seen within it.
        """
        if not seg.reference_object:
            return seg.dmp.goal_position, seg.dmp.goal_quaternion, math.inf
        if _puts_back(seg):
            return self._put_back_goal(seg)
        seen = self.objects.get(seg.reference_object)
        age = now - self._segment_start if seen is None else now - seen[2]
        if age > self.settings.object_timeout:
            what = (f"never seen in {age:.2f} s" if seen is None
                    else f"not seen for {age:.2f} s")
            raise ExecutionError(
                ExecuteErrorCode.OBJECT_LOST,
                f"reference object {seg.reference_object!r} of segment {self.index} {what} "
                f"(timeout {self.settings.object_timeout:.2f} s)")
        if seen is None:
            return None  # not seen yet, still within the timeout
        p, q = _compose(seen[0], self._object_orientation(seg, seen[1]), seg.goal_offset_position,
                        seg.goal_offset_quaternion)
        p, q = self._clear_neighbour(seg, seen[0], p, q)
        self._check_reach(seg, p)
        return p, q, seen[2]

    def _clear_neighbour(self, seg: ExecutionSegment, object_position, p, q):
        """A grasp or release goal turned away from the nearest other object within
        ``grasp_clearance`` (see :attr:`ExecutionSettings.grasp_clearance`)."""
        s = self.settings
        if s.grasp_clearance <= 0.0:
            return p, q
        if seg.gripper_action == GripperAction.GRASP and seg.reference_object in s.symmetric_objects:
            axis, skip, inside = object_position, (seg.reference_object, seg.held_object), 0.0
        elif seg.gripper_action == GripperAction.RELEASE and seg.held_object in s.symmetric_objects:
            axis, skip, inside = p, (seg.held_object,), s.release_into_radius
        else:
            return p, q
        near = [(float(np.linalg.norm(pose[0][:2] - axis[:2])), pose[0])
                for name, pose in self.objects.items() if name not in skip]
        near = [(gap, o) for gap, o in near if inside < gap < s.grasp_clearance]
        if not near:
            return p, q
        return grasp_turn(p, q, axis, min(near, key=lambda item: item[0])[1], s.finger_axis)

    def _check_reach(self, seg: ExecutionSegment, goal_position: np.ndarray) -> None:
        """Raise ``OBJECT_IMPLAUSIBLE`` for a goal out of the arm's reach
        (:attr:`ExecutionSettings.reach_radius`)."""
        radius = self.settings.reach_radius
        if radius <= 0.0:
            return
        distance = float(np.linalg.norm(goal_position - np.asarray(self.settings.reach_center)))
        if distance > radius:
            raise ExecutionError(
                ExecuteErrorCode.OBJECT_IMPLAUSIBLE,
                f"segment {self.index}: the goal from {seg.reference_object!r} lies {distance:.2f} m "
                f"from the arm's base, beyond its reach of {radius:.2f} m; the arm holds")

    def _put_back_goal(self, seg: ExecutionSegment):
        """Goal (position, quaternion, inf) of a put-back: the grasp place composed with the
        offset; the learned goal when the object was not grasped in this execution."""
        place = self.grasp_places.get(seg.reference_object)
        if place is None:
            return seg.dmp.goal_position, seg.dmp.goal_quaternion, math.inf
        p, q = _compose(place[0], self._object_orientation(seg, place[1]),
                        seg.goal_offset_position, seg.goal_offset_quaternion)
        return p, q, math.inf

    def _object_orientation(self, seg: ExecutionSegment, tracked_quaternion):
        """The tracked orientation, or the demonstration's for a symmetric object."""
        if seg.reference_object in self.settings.symmetric_objects and \
                seg.reference_demo_quaternion is not None:
            return seg.reference_demo_quaternion
        return tracked_quaternion

    def _fail(self, error: ExecutionError) -> ExecutionError:
        self.state = ExecutionState.FAILED
        self.error = error
        return error

    def abort(self, code: ExecuteErrorCode, message: str) -> None:
        """End from outside (cancel, stale sensors, the IK): FAILED with ``code`` unless the
        execution already ended."""
        if self.state not in (ExecutionState.SUCCEEDED, ExecutionState.FAILED):
            self._fail(ExecutionError(code, message))

    # -- running --------------------------------------------------------------------------------

    def start(self, now: float, position, quaternion, velocity=None, angular_velocity=None) -> None:
        """Begin with the first segment from the measured pose (at rest unless velocities are given).

        Raises
        ------
        ExecutionError
            ``OBJECT_LOST`` when the first reference object has not been seen within the timeout.
        """
        self._start_time = float(now)
        self.index = 0
        self.goal_updates = 0
        self.segments_completed = 0
        self.grasp_places = {}
        v = np.zeros(3) if velocity is None else np.asarray(velocity, dtype=float)
        w = np.zeros(3) if angular_velocity is None else np.asarray(angular_velocity, dtype=float)
        self._begin_segment(now, np.asarray(position, dtype=float),
                            np.asarray(quaternion, dtype=float), v, w)

    def _begin_segment(self, now, p, q, v, w):
        self._carry_start = None
        self._segment_start = now
        self._phase_start = now
        self._target = (p.copy(), q.copy(), v.copy(), w.copy())
        self.state = ExecutionState.WAITING
        self._try_start_motion(now)

    def _try_start_motion(self, now) -> None:
        """Start the DMP once the reference object has been seen (WAITING -> MOVING)."""
        seg = self.segments[self.index]
        try:
            goal = self._segment_goal(seg, now)  # raises once the wait exceeds the timeout
        except ExecutionError as exc:
            raise self._fail(exc)
        if goal is None:
            return
        gp, gq, stamp = goal
        p, q, v, w = self._target
        dmp = seg.dmp
        dmp.tau = self._durations[self.index] * self.settings.time_scale
        dmp.reset(position=p, quaternion=q, velocity=v, angular_velocity=w)
        self._goal = (gp, gq)
        self._blend_start = p + self._displacements[self.index]
        self._blending = self._departures[self.index] is not None
        self._lift = 0.0
        self._apply_goal()
        self._goal_stamp = stamp
        self._segment_start = now
        self._phase_start = now
        self.state = ExecutionState.MOVING

    def _maybe_update_goal(self, now: float) -> None:
        seg = self.segments[self.index]
        if not seg.reference_object or _puts_back(seg):
            return
        seen = self.objects.get(seg.reference_object)
        if seen is not None and seen[2] <= self._goal_stamp:
            # Nothing new: only the age matters (tracking loss).
            if now - seen[2] > self.settings.object_timeout:
                self._segment_goal(seg, now)
            return
        gp, gq, stamp = self._segment_goal(seg, now)
        self._check_not_carried(seg)
        self._goal_stamp = stamp
        moved = np.linalg.norm(gp - self._goal[0]) > self.settings.goal_update_position or \
            rotation_angle(gq, self._goal[1]) > self.settings.goal_update_angle
        if moved:
            self._goal = (gp, gq)
            self._apply_goal()
            self.goal_updates += 1

    def _check_not_carried(self, seg: ExecutionSegment) -> None:
        """Raise ``REFERENCE_CARRIED`` when the reference object moves with the arm
        (:attr:`ExecutionSettings.carried_height`)."""
        limit = self.settings.carried_height
        name = seg.reference_object
        if limit <= 0.0 or name == seg.held_object:
            return
        # The observation, not the estimate: that waits for a second observation to follow a move.
        p, tool = self._observed[name], self._target[0]
        if self._carry_start is None:
            self._carry_start = (float(p[2]), float(tool[2]))
            return
        rise = float(p[2]) - self._carry_start[0]
        tool_rise = float(tool[2]) - self._carry_start[1]
        if rise > limit and tool_rise > limit and np.linalg.norm(p - tool) < CARRY_RADIUS:
            raise ExecutionError(
                ExecuteErrorCode.REFERENCE_CARRIED,
                f"reference object {name!r} of segment {self.index} rose {rise * 100:.1f} cm next "
                f"to the gripper: it moves with the arm (taken along with "
                f"{seg.held_object or 'the gripper'!r}), so its goal cannot follow it")

    def _apply_goal(self) -> None:
        """Pass the goal to the DMP, its position blended from the demonstrated displacement
        into the adapted goal while the segment departs (:func:`departure_profile`)."""
        seg = self.segments[self.index]
        gp, gq = self._goal
        if self._blending:
            u_grid, m_grid = self._departures[self.index]
            m = float(np.interp(_normalised_time(seg.dmp), u_grid, m_grid))
            if m >= 1.0:
                self._blending = False
            gp = self._blend_start + m * (gp - self._blend_start)
        if self._lift > 0.0:
            gp = gp + (0.0, 0.0, self._lift)
        seg.dmp.set_goal(position=gp, quaternion=gq)

    def _guard_descent(self) -> None:
        """Raise the goal of a grasp approach in its final descent while the DMP is not yet above
        it (:attr:`ExecutionSettings.descent_slope`); the goal filter makes the change smooth."""
        u_descent, clearance = self._descents[self.index]
        if _normalised_time(self.segments[self.index].dmp) < u_descent:
            return  # not yet descending in the demonstration
        off = float(np.linalg.norm(self._target[0][:2] - self._goal[0][:2]))
        lift = min(clearance, self.settings.descent_slope
                   * max(off - self.settings.descent_tolerance, 0.0))
        if abs(lift - self._lift) > 1e-4:
            self._lift = lift
            self._apply_goal()

    def step(self, now: float, dt: float, position, quaternion,
             gripper_width: float | None = None) -> ExecutionCommand:
        """Advance by one control period.

        Parameters
        ----------
        now : float
            Current time [s] (simulated or wall clock, the same clock as object stamps).
        dt : float
            Control period [s].
        position, quaternion : array_like
            Measured end-effector pose (m, wxyz).
        gripper_width : float, optional
            Measured opening [m] (needed to finish gripper actions).

        Returns
        -------
        ExecutionCommand
            The pose to command (held when finished or failed) and the gripper command.

        Raises
        ------
        ExecutionError
            On a fault (object lost, gripper failed); the state becomes ``FAILED`` and the
            command to hold is still available from :meth:`hold_command`.
        """
        if self.state in (ExecutionState.SUCCEEDED, ExecutionState.FAILED, ExecutionState.IDLE):
            return self.hold_command()
        s = self.settings
        if self.state == ExecutionState.WAITING:
            self._try_start_motion(now)
            if self.state == ExecutionState.WAITING:
                return self.hold_command()
        seg = self.segments[self.index]
        dmp = seg.dmp
        try:
            self._maybe_update_goal(now)
        except ExecutionError as exc:
            raise self._fail(exc)
        if self._blending:
            self._apply_goal()
        if self._descents[self.index] is not None and self.state == ExecutionState.MOVING:
            self._guard_descent()
        p_meas = np.asarray(position, dtype=float)
        q_meas = np.asarray(quaternion, dtype=float)
        tp, tv, _, tq, tw = dmp.step(dt, p_meas, q_meas)
        self._target = (tp.copy(), tq.copy(), tv.copy(), tw.copy())
        elapsed = now - self._segment_start
        duration = dmp.tau
        if self.state == ExecutionState.MOVING:
            if elapsed >= duration:
                converged = (np.linalg.norm(tp - self._goal[0]) < s.goal_position_tolerance and
                             rotation_angle(tq, self._goal[1]) < s.goal_angle_tolerance)
                if converged or elapsed >= duration + s.settle_timeout:
                    self.state = ExecutionState.SETTLING
                    self._phase_start = now
        if self.state == ExecutionState.SETTLING:
            arrived = (np.linalg.norm(p_meas - tp) < s.arrival_position_tolerance and
                       rotation_angle(q_meas, tq) < s.arrival_angle_tolerance)
            if arrived or now - self._phase_start >= s.settle_timeout:
                self._finish_motion(now)
        elif self.state == ExecutionState.GRIPPER:
            try:
                self._check_gripper(now, dt, gripper_width)
            except ExecutionError as exc:
                raise self._fail(exc)
        return self._command()

    def _finish_motion(self, now: float) -> None:
        seg = self.segments[self.index]
        if seg.gripper_action == GripperAction.NONE:
            self._next_segment(now)
            return
        if seg.gripper_action == GripperAction.GRASP and seg.reference_object in self.objects:
            # Where the grasped object stands now is where a put-back returns it.
            self.grasp_places[seg.reference_object] = self.objects[seg.reference_object]
        self._gripper_command = (self.gripper_closed_width if seg.gripper_action == GripperAction.GRASP
                                 else self.gripper_open_width)
        self.state = ExecutionState.GRIPPER
        self._phase_start = now
        self._last_width = None
        self._still_since = None

    def _check_gripper(self, now: float, dt: float, width: float | None) -> None:
        s = self.settings
        seg = self.segments[self.index]
        waited = now - self._phase_start
        if width is not None:
            if self._last_width is not None and dt > 0:
                speed = abs(width - self._last_width) / dt
                if speed < s.gripper_still_speed:
                    self._still_since = now if self._still_since is None else self._still_since
                else:
                    self._still_since = None
            self._last_width = float(width)
        done = (waited >= s.gripper_min_time and self._still_since is not None
                and now - self._still_since >= s.gripper_still_time)
        if width is None and waited >= s.gripper_min_time + s.gripper_still_time:
            done = True  # no width feedback: wait the minimum and go on
        if done:
            if (seg.gripper_action == GripperAction.GRASP and width is not None
                    and width < s.grasp_min_width):
                raise ExecutionError(
                    ExecuteErrorCode.GRIPPER_FAILED,
                    f"segment {self.index}: the grasp closed to {width * 1e3:.1f} mm: "
                    f"nothing held")
            self._next_segment(now)
        elif waited >= s.gripper_timeout:
            raise ExecutionError(
                ExecuteErrorCode.GRIPPER_FAILED,
                f"segment {self.index}: the gripper did not finish within {s.gripper_timeout:.1f} s")

    def _next_segment(self, now: float) -> None:
        self.segments_completed += 1
        self.index += 1
        if self.index >= len(self.segments):
            self.index = len(self.segments) - 1
            self.state = ExecutionState.SUCCEEDED
            return
        p, q, v, w = self._target
        self._begin_segment(now, p, q, v, w)

    def _command(self) -> ExecutionCommand:
        p, q, v, w = self._target
        return ExecutionCommand(p, q, v, w, self._gripper_command, self.state, self.index,
                                float(self.segments[self.index].dmp.phase))

    def hold_command(self) -> ExecutionCommand:
        """The last commanded pose with zero velocity (what to hold after an end or a fault)."""
        if self._target is None:
            raise RuntimeError("start() was not called")
        p, q, _, _ = self._target
        return ExecutionCommand(p.copy(), q.copy(), np.zeros(3), np.zeros(3), self._gripper_command,
                                self.state, self.index, float(self.segments[self.index].dmp.phase))

    def result(self, now: float, position, quaternion) -> ExecutionResult:
        """Summary at ``now`` with the measured end-effector pose (errors to the last goal)."""
        gp, gq = self._goal
        ok = self.state == ExecutionState.SUCCEEDED
        err = self.error
        return ExecutionResult(
            success=ok,
            error_code=ExecuteErrorCode.SUCCESS if ok else (
                err.code if err else ExecuteErrorCode.INTERNAL_ERROR),
            error_msg="" if ok else (str(err) if err else f"execution ended in state {self.state.name}"),
            segments_completed=self.segments_completed,
            final_position_error=float(np.linalg.norm(np.asarray(position) - gp)),
            final_orientation_error=rotation_angle(np.asarray(quaternion), gq),
            goal_updates=self.goal_updates,
            duration=float(now - self._start_time),
        )

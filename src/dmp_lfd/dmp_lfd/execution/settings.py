"""The tunable numbers of an execution, with units and ranges (the one schema,
:mod:`dmp_lfd.settings`); ``execute_node`` declares each as a parameter."""

from __future__ import annotations

import math
from dataclasses import dataclass

from dmp_lfd.execution.codes import ExecuteErrorCode, ExecutionError
from dmp_lfd.settings import setting, validate

__all__ = ["CARRY_RADIUS", "TIME_SCALE_RANGE", "ExecutionSettings"]


#: [m] a lifted reference object this close to the target moves with the arm
#: (:attr:`ExecutionSettings.carried_height`).
CARRY_RADIUS = 0.2


#: Accepted :attr:`ExecutionSettings.time_scale` (inclusive): a quarter to four times the
#: demonstrated duration. Faster drives the arm into its velocity limits (at 1e-3 it missed the
#: grasp), slower than 4x makes a task of minutes take hours (1e9 never progressed).
TIME_SCALE_RANGE = (0.25, 4.0)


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
        Goal filter gain ``alpha_g`` set on DMPs learned without one
        (``tau gdot = alpha_g (g* - g)``).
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
        (:class:`~dmp_lfd.execution.object_estimate.StillObjectEstimate`); an observation farther
        than this from the average means it moved, and the average restarts from it. 0 uses every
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

    time_scale: float = setting(
        1.0,
        "Multiplier of every segment's demonstrated duration (2 = half speed); per goal",
        "1",
        *TIME_SCALE_RANGE,
    )
    object_timeout: float = setting(
        1.0,
        "A reference object unseen this long aborts (the goal is held meanwhile)",
        "s",
        0.01,
        60.0,
    )
    goal_update_position: float = setting(0.001, "Goal change passed to the DMP", "m", 0.0, 0.1)
    goal_update_angle: float = setting(0.01, "Goal change passed to the DMP", "rad", 0.0, 1.0)
    goal_filter_gain: float = setting(
        8.0, "Goal filter gain for DMPs learned without one", "1", 0.0, 100.0
    )
    goal_position_tolerance: float = setting(
        0.004, "The DMP must be this close to its goal to end a segment", "m", 0.0001, 0.1
    )
    goal_angle_tolerance: float = setting(
        0.03, "The DMP must be this close to its goal to end a segment", "rad", 0.001, 1.0
    )
    arrival_position_tolerance: float = setting(
        0.006, "The arm must be this close to the target before the gripper acts", "m", 0.0001, 0.1
    )
    arrival_angle_tolerance: float = setting(
        0.05, "The arm must be this close to the target before the gripper acts", "rad", 0.001, 1.0
    )
    settle_timeout: float = setting(
        2.0, "Longest wait for arrival at a segment's end", "s", 0.0, 30.0
    )
    gripper_timeout: float = setting(3.0, "Longest wait for a gripper action", "s", 0.1, 60.0)
    gripper_min_time: float = setting(
        0.3, "A gripper action lasts at least this long", "s", 0.0, 10.0
    )
    gripper_still_speed: float = setting(
        0.005, "Below this opening speed the gripper is still", "m/s", 0.0, 1.0
    )
    gripper_still_time: float = setting(
        0.2, "The gripper must be still this long to have finished", "s", 0.0, 10.0
    )
    grasp_min_width: float = setting(
        0.01, "A grasp closing below this held nothing; 0 = off", "m", 0.0, 0.2
    )
    symmetric_objects: tuple = setting(
        (),
        "Objects symmetric about their z axis (e.g. can, cup): their tracked orientation is "
        "ignored, the demonstration's is used",
        type=tuple[str, ...],
    )
    departure_distance: float = setting(
        0.05,
        "How far a segment after a gripper action departs as demonstrated before its goal "
        "adapts; 0 = at once",
        "m",
        0.0,
        1.0,
    )
    descent_tolerance: float = setting(
        0.003,
        "Horizontal distance from the goal within which a grasp approach descends vertically; "
        "0 = no descent guard",
        "m",
        0.0,
        0.1,
    )
    descent_slope: float = setting(
        8.0,
        "Goal raised by this times the horizontal miss during a grasp's final descent",
        "1",
        0.0,
        100.0,
    )
    phase_stop_gain: float = setting(
        200.0,
        "Phase-stopping gain for DMPs learned without one; 0 = off",
        "1/(m^2 + rad^2)",
        0.0,
        1e6,
    )
    carried_height: float = setting(
        0.03,
        "A reference object risen this far off the table next to the gripper moves with the "
        "arm: REFERENCE_CARRIED; 0 = off",
        "m",
        0.0,
        1.0,
    )
    future_stamp_tolerance: float = setting(
        0.2, "Object poses stamped further than this in the future are dropped", "s", 0.0, 10.0
    )
    max_object_speed: float = setting(
        2.0,
        "The running segment's reference object moving faster is a tracking glitch: "
        "OBJECT_IMPLAUSIBLE; 0 = off",
        "m/s",
        0.0,
        100.0,
    )
    object_jump_tolerance: float = setting(
        0.1,
        "Jump allowed on top of max_object_speed times the time between two poses",
        "m",
        0.0,
        1.0,
    )
    reach_radius: float = setting(
        0.0,
        "A goal derived from an object farther than this from reach_center is implausible: "
        "OBJECT_IMPLAUSIBLE; 0 = off",
        "m",
        0.0,
        100.0,
    )
    reach_center: tuple = setting(
        (0.0, 0.0, 0.0),
        "Centre of the reachable sphere (the arm's first joint) in the task frame",
        "m",
    )
    tracking_gate: float = setting(
        0.02,
        "A still object's tracked positions are averaged; one this far from the average means "
        "it moved; 0 = no averaging",
        "m",
        0.0,
        1.0,
    )
    tracking_window: float = setting(
        1.0, "How far back a still object's positions are averaged", "s", 0.0, 60.0
    )
    grasp_clearance: float = setting(
        0.2,
        "A grasp or release of a symmetric object with another object's centre this close "
        "turns about its axis so the fingers close across the line to that neighbour; "
        "0 = as demonstrated",
        "m",
        0.0,
        1.0,
    )
    release_into_radius: float = setting(
        0.05,
        "A release this close to an object's centre puts the held object into or onto it: no "
        "neighbour to turn from",
        "m",
        0.0,
        0.5,
    )
    finger_axis: int = setting(
        1,
        "Tool axis along which the fingers close: 0 = x, 1 = y, 2 = z",
        "1",
        0,
        2,
        choices=(0, 1, 2),
    )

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
            raise ExecutionError(
                ExecuteErrorCode.INVALID_TIME_SCALE,
                f"time_scale must be within {lo:g} .. {hi:g} (0 = 1), got {self.time_scale}",
            )
        validate(self, exclude=("time_scale",))

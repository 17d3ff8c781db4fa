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
        [1] Multiplier of every segment's demonstrated duration (2 = half speed), set per goal,
        within :data:`TIME_SCALE_RANGE` (else ``INVALID_TIME_SCALE``).
    object_timeout : float
        [s] A reference object unseen this long (its goal held meanwhile) aborts the execution:
        ``OBJECT_LOST``.
    goal_update_position, goal_update_angle : float
        [m], [rad] Goal change a new object pose must make to be passed to the DMP.
    goal_filter_gain : float
        [1] Goal filter gain ``alpha_g`` set on DMPs learned without one
        (``tau gdot = alpha_g (g* - g)``).
    goal_position_tolerance, goal_angle_tolerance : float
        [m], [rad] The DMP pose must be this close to its goal for the segment to end.
    arrival_position_tolerance, arrival_angle_tolerance : float
        [m], [rad] The measured end effector must be this close to the commanded pose (the
        target) before the gripper acts.
    settle_timeout : float
        [s] Longest wait for convergence and arrival after the DMP's duration (at a segment's
        end); then the segment ends anyway (the gripper acts where the arm is).
    gripper_timeout : float
        [s] Longest wait for a gripper action to finish, then ``GRIPPER_FAILED``.
    gripper_min_time : float
        [s] A gripper action lasts at least this long.
    gripper_still_speed : float
        [m/s] Below this opening speed the gripper counts as still.
    gripper_still_time : float
        [s] The gripper must stay still this long for its action to be finished.
    grasp_min_width : float
        [m] A grasp that closes below this opening held nothing: ``GRIPPER_FAILED``; 0 = off.
    symmetric_objects : tuple of str
        Objects symmetric about their own z axis (e.g. a can, a cup): their tracked orientation
        is ignored and the orientation they had in the demonstration is used with their tracked
        position, so that yaw noise or a can spun by a push does not turn the gripper.
    half_turn_objects : tuple of str
        Objects that look the same turned half a turn about their own z axis (e.g. a box, a
        brick, a tray): the tracked orientation and the same turned by half a turn are one scene,
        and the reading whose goal turns the hand least is used (:func:`nearest_half_turn`:
        nearest the hand at the segment's start, then the segment's previous goal), so an object
        standing the other way round does not turn the gripper by up to half a turn more than
        needed (into a wrist limit), nor flips the goal while it is turned. Empty = every
        tracked orientation as it comes.
    departure_distance : float
        [m] How far the demonstrated motion of a segment that starts right after a gripper action
        must have left its start (position, plus :data:`DEPARTURE_LEVER` times the rotation
        angle) before its goal adapts to the scene; 0 = from the first tick (the plain DMP).
        Other segments always adapt from the first tick.
    descent_tolerance : float
        [m] Horizontal distance from its goal within which a grasp approach descends vertically
        (:func:`descent_profile`); 0 = no descent guard.
    descent_slope : float
        [1] During the final descent of a grasp approach, the goal is raised by this times the
        horizontal distance (miss) of the DMP from its goal beyond ``descent_tolerance`` (at
        most the demonstrated clearance): an approach whose object moved late first gets above
        it, then goes down, instead of landing its fingers on the object's rim.
    phase_stop_gain : float
        [1/(m^2 + rad^2)] Phase-stopping gain ``alpha_e`` set on DMPs learned without one: the
        phase slows by ``1 + alpha_e * error^2`` while the measured end effector lags the command
        (an arm slowed down near a singularity); 0 = off.
    carried_height : float
        [m] A reference object (other than the held one) that has risen this far off the table
        during its segment, together with the target and within :data:`CARRY_RADIUS` of it,
        moves with the arm (grasped or dragged along with the held object); its goal would chase
        it (into a joint limit or singularity), so the execution stops: ``REFERENCE_CARRIED``;
        0 = off.
    future_stamp_tolerance : float
        [s] An object pose stamped further than this after the current time (in the future) is
        dropped: a clock error; kept, it would hide every later pose of the object.
    max_object_speed : float
        [m/s] The running segment's reference object moving faster than this between two poses
        (beyond ``object_jump_tolerance``) is a tracking glitch: ``OBJECT_IMPLAUSIBLE``; 0 = off.
    object_jump_tolerance : float
        [m] Jump allowed on top of ``max_object_speed`` times the time between two poses
        (tracking noise, a late pose).
    reach_radius : float
        [m] A goal derived from an object farther than this from ``reach_center`` is out of the
        arm's reach: ``OBJECT_IMPLAUSIBLE``; 0 = off. The ROS node sets it from the kinematic
        chain (:meth:`dmp_lfd.kinematics.ik.CartesianIK.reach`).
    reach_center : tuple of float
        [m] Centre of the reachable sphere (the arm's first joint) in the task frame.
    tracking_gate : float
        [m] Tracked positions of a still object are averaged
        (:class:`~dmp_lfd.execution.object_estimate.StillObjectEstimate`); an observation
        farther than this from the average means it moved, and the average restarts from it;
        0 = no averaging (every observation used as it comes).
    tracking_window : float
        [s] How far back (from the newest observation) a still object's positions are averaged.
    grasp_clearance : float
        [m] A grasp of a symmetric object (``symmetric_objects``) with another object's centre
        nearer than this (horizontally) turns about the object's axis so that the fingers close
        across the line to that neighbour (:func:`grasp_turn`), and so does the release of a held
        symmetric object (turning it about its axis, taken through the tool: a parallel gripper
        centres what it holds), so that the opening fingers do not push the neighbour; 0 = as
        demonstrated.
    release_into_radius : float
        [m] A release whose goal lies this close (horizontally) to another object's centre puts
        the held object into or onto it: that object is no neighbour to turn away from.
    finger_axis : int
        [1] Tool axis along which the gripper's fingers close: 0 = x, 1 = y, 2 = z.
    """

    time_scale: float = setting(1.0, *TIME_SCALE_RANGE)
    object_timeout: float = setting(1.0, 0.01, 60.0)
    goal_update_position: float = setting(0.001, 0.0, 0.1)
    goal_update_angle: float = setting(0.01, 0.0, 1.0)
    goal_filter_gain: float = setting(8.0, 0.0, 100.0)
    goal_position_tolerance: float = setting(0.004, 0.0001, 0.1)
    goal_angle_tolerance: float = setting(0.03, 0.001, 1.0)
    arrival_position_tolerance: float = setting(0.006, 0.0001, 0.1)
    arrival_angle_tolerance: float = setting(0.05, 0.001, 1.0)
    settle_timeout: float = setting(2.0, 0.0, 30.0)
    gripper_timeout: float = setting(3.0, 0.1, 60.0)
    gripper_min_time: float = setting(0.3, 0.0, 10.0)
    gripper_still_speed: float = setting(0.005, 0.0, 1.0)
    gripper_still_time: float = setting(0.2, 0.0, 10.0)
    grasp_min_width: float = setting(0.01, 0.0, 0.2)
    symmetric_objects: tuple = setting((), type=tuple[str, ...])
    half_turn_objects: tuple = setting((), type=tuple[str, ...])
    departure_distance: float = setting(0.05, 0.0, 1.0)
    descent_tolerance: float = setting(0.003, 0.0, 0.1)
    descent_slope: float = setting(8.0, 0.0, 100.0)
    phase_stop_gain: float = setting(200.0, 0.0, 1e6)
    carried_height: float = setting(0.03, 0.0, 1.0)
    future_stamp_tolerance: float = setting(0.2, 0.0, 10.0)
    max_object_speed: float = setting(2.0, 0.0, 100.0)
    object_jump_tolerance: float = setting(0.1, 0.0, 1.0)
    reach_radius: float = setting(0.0, 0.0, 100.0)
    reach_center: tuple = setting((0.0, 0.0, 0.0))
    tracking_gate: float = setting(0.02, 0.0, 1.0)
    tracking_window: float = setting(1.0, 0.0, 60.0)
    grasp_clearance: float = setting(0.2, 0.0, 1.0)
    release_into_radius: float = setting(0.05, 0.0, 0.5)
    finger_axis: int = setting(1, 0, 2, choices=(0, 1, 2))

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

"""Reproduction of a learned task with reference objects (thesis section 3.2.2), without ROS.

A task is a sequence of Cartesian DMP segments. :class:`TaskExecution` runs them in order as a
state machine that :class:`dmp_lfd.execution.control_loop.ControlLoop` ticks at the control rate
(for ``execute_node`` and for the in-process runner
:func:`sim_bridge.in_process.run_in_simulation`):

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
from typing import Mapping, Sequence

import numpy as np

from dmp_lfd.execution.codes import ExecuteErrorCode, ExecutionError, ExecutionState
from dmp_lfd.execution.goals import (
    compose,
    departure_profile,
    descent_profile,
    grasp_turn,
    nearest_half_turn,
    rotation_angle,
)
from dmp_lfd.execution.guards import observation_fault
from dmp_lfd.execution.object_estimate import StillObjectEstimate
from dmp_lfd.execution.segments import ExecutionCommand, ExecutionResult, ExecutionSegment
from dmp_lfd.execution.settings import CARRY_RADIUS, ExecutionSettings
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.transforms import quaternion_multiply

__all__ = ["TaskExecution"]


def _normalised_time(dmp) -> float:
    """How far the DMP is through its movement, ``t / tau`` from its phase ``s = exp(-alpha_s t /
    tau)`` (thesis eq. 2.2), so phase stopping slows it too; 1 once the phase reaches 0."""
    s = dmp.phase
    return math.log(s) / -dmp.alpha_s if s > 0.0 else 1.0


def _puts_back(seg: ExecutionSegment) -> bool:
    """Whether ``seg`` puts its held object back where it was grasped (reference = held)."""
    return bool(seg.reference_object) and seg.reference_object == seg.held_object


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

    def __init__(
        self,
        segments: Sequence[ExecutionSegment],
        gripper_open_width: float,
        gripper_closed_width: float = 0.0,
        settings: ExecutionSettings | None = None,
    ):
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
                raise ExecutionError(
                    ExecuteErrorCode.INVALID_TASK,
                    f"segments[{i}].dmp.duration must be > 0, got {tau}",
                )
            self._durations.append(tau)
            if seg.dmp.goal_filter_gain == 0.0 and self.settings.goal_filter_gain > 0.0:
                seg.dmp.goal_filter_gain = self.settings.goal_filter_gain
            if seg.dmp.phase_stop_gain == 0.0 and self.settings.phase_stop_gain > 0.0:
                seg.dmp.phase_stop_gain = self.settings.phase_stop_gain
        # Demonstrated displacement (goal - start) and departure blend of every segment; only a
        # segment that starts in contact (after a grasp or a release) departs as demonstrated.
        self._displacements = [
            np.asarray(seg.dmp.goal_position, dtype=float)
            - np.asarray(seg.dmp.start_position_, dtype=float)
            for seg in self.segments
        ]
        self._departures = [
            departure_profile(seg.dmp, self.settings.departure_distance)
            if i > 0 and self.segments[i - 1].gripper_action != GripperAction.NONE
            else None
            for i, seg in enumerate(self.segments)
        ]
        self._blend_start = np.zeros(3)  # start + demonstrated displacement of the running segment
        self._blending = False
        # Final vertical descent of every grasp approach, and the current raise of its goal [m].
        self._descents = [
            descent_profile(seg.dmp, self.settings.descent_tolerance)
            if seg.gripper_action == GripperAction.GRASP and self.settings.descent_slope > 0.0
            else None
            for seg in self.segments
        ]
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
        # Goal orientation (wxyz) last derived from a half-turn symmetric object in the running
        # segment (:func:`nearest_half_turn`)
        self._half_turn_goal: np.ndarray | None = None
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

    def update_object(
        self, name: str, position, quaternion, stamp: float, now: float | None = None
    ) -> bool:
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
        if (
            old is not None
            and stamp < old[2]
            and not (now is not None and old[2] > now + s.future_stamp_tolerance)
        ):
            return False
        if old is not None and s.max_object_speed > 0.0 and self._is_running_reference(name):
            jump = float(np.linalg.norm(p - old[0]))
            allowed = s.max_object_speed * max(stamp - old[2], 0.0) + s.object_jump_tolerance
            if jump > allowed and self.state not in (
                ExecutionState.FAILED,
                ExecutionState.SUCCEEDED,
            ):
                self._fail(
                    ExecutionError(
                        ExecuteErrorCode.OBJECT_IMPLAUSIBLE,
                        f"reference object {name!r} of segment {self.index} "
                        f"jumped {jump:.3f} m in "
                        f"{stamp - old[2]:.3f} s (at most {allowed:.3f} m at max_object_speed "
                        f"{s.max_object_speed:g} m/s): a tracking glitch; the arm holds",
                    )
                )
                return False
        estimate = self._estimates.get(name)
        if estimate is None:
            estimate = self._estimates[name] = StillObjectEstimate(
                s.tracking_gate, s.tracking_window
            )
        self.objects[name] = (estimate.update(p, stamp), q, stamp)
        self._observed[name] = p
        return True

    def update_objects(
        self, poses: Mapping[str, tuple], stamp: float, now: float | None = None
    ) -> None:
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
            what = f"never seen in {age:.2f} s" if seen is None else f"not seen for {age:.2f} s"
            raise ExecutionError(
                ExecuteErrorCode.OBJECT_LOST,
                f"reference object {seg.reference_object!r} of segment {self.index} {what} "
                f"(timeout {self.settings.object_timeout:.2f} s)",
            )
        if seen is None:
            return None  # not seen yet, still within the timeout
        p, q = compose(
            seen[0],
            self._object_orientation(seg, seen[1]),
            seg.goal_offset_position,
            seg.goal_offset_quaternion,
        )
        p, q = self._clear_neighbour(seg, seen[0], p, q)
        self._check_reach(seg, p)
        return p, q, seen[2]

    def _clear_neighbour(self, seg: ExecutionSegment, object_position, p, q):
        """A grasp or release goal turned away from the nearest other object within
        ``grasp_clearance`` (see :attr:`ExecutionSettings.grasp_clearance`)."""
        s = self.settings
        if s.grasp_clearance <= 0.0:
            return p, q
        if (
            seg.gripper_action == GripperAction.GRASP
            and seg.reference_object in s.symmetric_objects
        ):
            axis, skip, inside = object_position, (seg.reference_object, seg.held_object), 0.0
        elif (
            seg.gripper_action == GripperAction.RELEASE and seg.held_object in s.symmetric_objects
        ):
            axis, skip, inside = p, (seg.held_object,), s.release_into_radius
        else:
            return p, q
        near = [
            (float(np.linalg.norm(pose[0][:2] - axis[:2])), pose[0])
            for name, pose in self.objects.items()
            if name not in skip
        ]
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
                f"segment {self.index}: the goal from {seg.reference_object!r} "
                f"lies {distance:.2f} m "
                f"from the arm's base, beyond its reach of {radius:.2f} m; the arm holds",
            )

    def _put_back_goal(self, seg: ExecutionSegment):
        """Goal (position, quaternion, inf) of a put-back: the grasp place composed with the
        offset; the learned goal when the object was not grasped in this execution."""
        place = self.grasp_places.get(seg.reference_object)
        if place is None:
            return seg.dmp.goal_position, seg.dmp.goal_quaternion, math.inf
        p, q = compose(
            place[0],
            self._object_orientation(seg, place[1]),
            seg.goal_offset_position,
            seg.goal_offset_quaternion,
        )
        return p, q, math.inf

    def _object_orientation(self, seg: ExecutionSegment, tracked_quaternion):
        """The tracked orientation; the demonstration's for a symmetric object; of the two
        readings of a half-turn symmetric one, the one that turns the hand least."""
        demonstrated = seg.reference_demo_quaternion
        if seg.reference_object in self.settings.symmetric_objects and demonstrated is not None:
            return demonstrated
        if seg.reference_object in self.settings.half_turn_objects:
            # The reading whose goal turns the hand least: nearest the previous goal of the
            # segment, or the hand's orientation at its start.
            reference = (
                self._half_turn_goal if self._half_turn_goal is not None else self._target[1]
            )
            reading = nearest_half_turn(tracked_quaternion, reference, seg.goal_offset_quaternion)
            self._half_turn_goal = quaternion_multiply(reading, seg.goal_offset_quaternion)
            return reading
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

    def start(
        self, now: float, position, quaternion, velocity=None, angular_velocity=None
    ) -> None:
        """Begin with the first segment from the measured pose (at rest unless velocities are
        given).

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
        self._begin_segment(
            now, np.asarray(position, dtype=float), np.asarray(quaternion, dtype=float), v, w
        )

    def _begin_segment(self, now, p, q, v, w):
        self._carry_start = None
        self._half_turn_goal = None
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
        moved = (
            np.linalg.norm(gp - self._goal[0]) > self.settings.goal_update_position
            or rotation_angle(gq, self._goal[1]) > self.settings.goal_update_angle
        )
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
                f"{seg.held_object or 'the gripper'!r}), so its goal cannot follow it",
            )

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
        lift = min(
            clearance,
            self.settings.descent_slope * max(off - self.settings.descent_tolerance, 0.0),
        )
        if abs(lift - self._lift) > 1e-4:
            self._lift = lift
            self._apply_goal()

    def step(
        self, now: float, dt: float, position, quaternion, gripper_width: float | None = None
    ) -> ExecutionCommand:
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
                converged = (
                    np.linalg.norm(tp - self._goal[0]) < s.goal_position_tolerance
                    and rotation_angle(tq, self._goal[1]) < s.goal_angle_tolerance
                )
                if converged or elapsed >= duration + s.settle_timeout:
                    self.state = ExecutionState.SETTLING
                    self._phase_start = now
        if self.state == ExecutionState.SETTLING:
            arrived = (
                np.linalg.norm(p_meas - tp) < s.arrival_position_tolerance
                and rotation_angle(q_meas, tq) < s.arrival_angle_tolerance
            )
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
        self._gripper_command = (
            self.gripper_closed_width
            if seg.gripper_action == GripperAction.GRASP
            else self.gripper_open_width
        )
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
        done = (
            waited >= s.gripper_min_time
            and self._still_since is not None
            and now - self._still_since >= s.gripper_still_time
        )
        if width is None and waited >= s.gripper_min_time + s.gripper_still_time:
            done = True  # no width feedback: wait the minimum and go on
        if done:
            if (
                seg.gripper_action == GripperAction.GRASP
                and width is not None
                and width < s.grasp_min_width
            ):
                raise ExecutionError(
                    ExecuteErrorCode.GRIPPER_FAILED,
                    f"segment {self.index}: the grasp closed to {width * 1e3:.1f} mm: "
                    f"nothing held",
                )
            self._next_segment(now)
        elif waited >= s.gripper_timeout:
            raise ExecutionError(
                ExecuteErrorCode.GRIPPER_FAILED,
                f"segment {self.index}: the gripper did not finish "
                f"within {s.gripper_timeout:.1f} s",
            )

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
        return ExecutionCommand(
            p,
            q,
            v,
            w,
            self._gripper_command,
            self.state,
            self.index,
            float(self.segments[self.index].dmp.phase),
        )

    def hold_command(self) -> ExecutionCommand:
        """The last commanded pose with zero velocity (what to hold after an end or a fault)."""
        if self._target is None:
            raise RuntimeError("start() was not called")
        p, q, _, _ = self._target
        return ExecutionCommand(
            p.copy(),
            q.copy(),
            np.zeros(3),
            np.zeros(3),
            self._gripper_command,
            self.state,
            self.index,
            float(self.segments[self.index].dmp.phase),
        )

    def result(self, now: float, position, quaternion) -> ExecutionResult:
        """Summary at ``now`` with the measured end-effector pose (errors to the last goal)."""
        gp, gq = self._goal
        ok = self.state == ExecutionState.SUCCEEDED
        err = self.error
        return ExecutionResult(
            success=ok,
            error_code=ExecuteErrorCode.SUCCESS
            if ok
            else (err.code if err else ExecuteErrorCode.INTERNAL_ERROR),
            error_msg=""
            if ok
            else (str(err) if err else f"execution ended in state {self.state.name}"),
            segments_completed=self.segments_completed,
            final_position_error=float(np.linalg.norm(np.asarray(position) - gp)),
            final_orientation_error=rotation_angle(np.asarray(quaternion), gq),
            goal_updates=self.goal_updates,
            duration=float(now - self._start_time),
        )

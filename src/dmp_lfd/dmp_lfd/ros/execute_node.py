"""ROS 2 node ``execute_dmp_lfd``: the ``/execute_task`` action (thesis section 3.2.2,
reproduction).

Action
    ``/execute_task`` (lfd_msgs/action/ExecuteTask): a task message or a task bag path, a time
    scale. Feedback at ``feedback_rate``; result with an ``error_code`` and an ``error_msg``.
Subscribes
    ``/joint_states`` (arm joints, for the measured end-effector pose), ``/gripper_width``
    (sensor_msgs/JointState, opening [m]), ``/tracked_objects`` (lfd_msgs/TrackedObjects),
    ``/cartesian_controller/status`` (std_msgs/String: the controller could not follow).
Publishes
    ``target_topic`` (geometry_msgs/PoseStamped, default ``/cartesian_controller/target``): the
    DMP's end-effector pose every control period, for :mod:`dmp_lfd.ros.cartesian_controller_node`;
    ``/<gripper_controller>/commands`` (std_msgs/Float64MultiArray, [opening m]);
    ``/execute_dmp_lfd/goal`` (geometry_msgs/PoseStamped): the running segment's goal each time it
    changes (segment start, moved reference object), stamped with the object observation.

The node is a thin adapter around :class:`dmp_lfd.execution.task_execution.TaskExecution`. A timer
on the node's clock (simulated time with ``use_sim_time``) steps it at ``control_rate`` while a
goal runs, and a tracked-object message for the running segment's reference object steps it at
once, so a moved object reaches the target without waiting for the next tick. The subscriptions and
the control timer belong to a companion node ``<name>_loop`` (no parameter services) that a
:class:`~dmp_lfd.ros.wait_loop.WaitLoop` serves in a thread of its own: rclpy's executors cost
about five times as much CPU a message (``bench/bench_execution.py``). The action server and the
parameters stay on this node, spun by an rclpy executor; its execute callback is a coroutine that
reads the task in a worker thread and waits for the control loop to end the goal.

Goal policy (parameter ``goal_policy``): ``preempt`` (default) aborts a running goal when a new one
is accepted (its result has ``PREEMPTED``), ``reject`` refuses new goals while one runs. Never two
run at once: a new goal starts only after the old one has stopped.

Faults end the goal with an error code and leave the arm holding still (no new targets: the
controller keeps the last command): a reference object lost past ``object_timeout``, the controller
reporting an unreachable target (``IK_FAILED``), joint states older than ``joint_state_timeout``
of control ticks or ``joint_state_wall_timeout`` of wall time (``JOINT_STATES_STALE``: the wall
clock catches a dead simulator or driver, whose ``/clock`` stops with its joint states), the
node's clock going back (``TIME_WENT_BACKWARDS``: the world restarted under the goal), an
implausible reference object (``OBJECT_IMPLAUSIBLE``), a missing or unreadable task bag, a gripper
that does not finish. A cancel stops the targets at the next control tick.

Parameters: :class:`~dmp_lfd.ros.parameters.ArmSettings`, :class:`ExecuteNodeSettings`,
:class:`~dmp_lfd.execution.control_loop.LoopSettings` and every field of
:class:`~dmp_lfd.execution.ExecutionSettings` but
:data:`UNDECLARED_EXECUTION_SETTINGS`, each declared read-only from its spec
(:func:`dmp_lfd.ros.parameters.declare_settings`).

Task bags are read only from under ``task_directories``: a path elsewhere gets
``TASK_BAG_NOT_FOUND`` with the same message whether or not it exists, so the action cannot be
used to probe the file system.
"""

from __future__ import annotations

import math
import os
import threading
import time
from dataclasses import dataclass, replace

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.task import Future
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from dmp_lfd.execution import (
    ExecuteErrorCode,
    ExecutionError,
    ExecutionSettings,
    TaskExecution,
    segments_from_task,
)
from dmp_lfd.execution.control_loop import ControlLoop, LoopSettings
from dmp_lfd.io.conversions import (
    RclpyTypes,
    arrays_from_poses,
    pose_msg_from_pose,
    seconds_from_time,
    task_from_msg,
)
from dmp_lfd.kinematics.robots import builtin_robot
from dmp_lfd.ros.allowed_paths import real_directories, real_path_under
from dmp_lfd.ros.lean_topics import lean_publisher, lean_subscription
from dmp_lfd.ros.parameters import ArmSettings, declare_arm_settings, declare_settings
from dmp_lfd.ros.run import run_node
from dmp_lfd.ros.wait_loop import WaitLoop, loop_node
from dmp_lfd.settings import setting
from lfd_msgs.action import ExecuteTask
from lfd_msgs.msg import TrackedObjects

__all__ = ["ExecuteNode", "ExecuteNodeSettings", "main", "load_task"]

#: Fields of ExecutionSettings the node does not declare: per goal, or from its kinematics.
UNDECLARED_EXECUTION_SETTINGS = ("time_scale", "reach_radius", "reach_center")
PREEMPTED_STOP_TIMEOUT = 5.0  # [s] a new goal waits for a preempted one to stop (next tick)
FIRST_JOINT_STATE_TIMEOUT = 2.0  # [s] a goal right after start-up waits for joint states


@dataclass
class ExecuteNodeSettings:
    """The node's own parameters (besides :class:`~dmp_lfd.ros.parameters.ArmSettings`,
    :class:`LoopSettings` and :class:`ExecutionSettings`); see the module docstring.

    Attributes
    ----------
    joint_names : tuple of str
        Arm joints (empty: the chain to the end-effector frame).
    frame_id : str
        Frame of the targets and the tracked objects.
    target_topic : str
        Where end-effector targets go (``geometry_msgs/PoseStamped``).
    gripper_controller : str
        Gripper commands go to ``/<gripper_controller>/commands``.
    goal_policy : str
        A new goal while one runs: ``preempt`` the old one or ``reject`` the new.
    task_directories : tuple of str
        Directories ``task_bag_path`` may point into (links and ``..`` resolved); the default is
        where ``learn_node`` saves.
    gripper_open_width : float
        [m] Opening commanded to release (default: the built-in robot's).
    gripper_closed_width : float
        [m] Opening commanded to grasp (default: the built-in robot's).
    reach_radius : float or None
        [m] Goals derived from objects farther than this from the arm's first joint are
        implausible: ``OBJECT_IMPLAUSIBLE``; None (parameter -1, the default) = the kinematic
        chain's bound, 0 = off.
    """

    joint_names: tuple = setting((), type=tuple[str, ...])
    frame_id: str = setting("world")
    target_topic: str = setting("/cartesian_controller/target")
    gripper_controller: str = setting("gripper_controller")
    goal_policy: str = setting("preempt", choices=("preempt", "reject"))
    task_directories: tuple = setting(("~/.ros/dmp_lfd/tasks",))
    gripper_open_width: float = setting(0.08, 0.0, 0.5)
    gripper_closed_width: float = setting(0.0, 0.0, 0.5)
    reach_radius: float | None = setting(None, 0.0, 100.0, none=-1.0, type=float)


def load_task(goal, task_directories=None) -> object:
    """The :class:`~dmp_lfd.learning.task_learning.Task` of an ExecuteTask goal.

    Parameters
    ----------
    goal : lfd_msgs.action.ExecuteTask.Goal
    task_directories : sequence of str, optional
        Task bags are read only from under these (after resolving links and ``..``); None
        allows any path.

    Raises
    ------
    ExecutionError
        ``INVALID_TASK`` (both or neither of task and bag, or an unparsable task message),
        ``TASK_BAG_NOT_FOUND`` (also for any path outside ``task_directories``, whether it
        exists or not), ``TASK_BAG_UNREADABLE``.
    """
    has_task = len(goal.task.segments) > 0
    has_bag = bool(goal.task_bag_path)
    if has_task == has_bag:
        raise ExecutionError(
            ExecuteErrorCode.INVALID_TASK,
            "give either task (with segments) or task_bag_path, not "
            + ("both" if has_task else "neither"),
        )
    if has_task:
        try:
            return task_from_msg(goal.task)
        except (ValueError, KeyError) as exc:
            raise ExecutionError(ExecuteErrorCode.INVALID_TASK, f"task: {exc}") from exc
    path = goal.task_bag_path
    if task_directories is not None:
        real = real_path_under(path, task_directories)
        if real is None:
            roots = real_directories(task_directories)
            raise ExecutionError(
                ExecuteErrorCode.TASK_BAG_NOT_FOUND,
                f"task_bag_path {path!r} is not under the task_directories {roots}",
            )
        path = real
    if not os.path.exists(path):
        raise ExecutionError(
            ExecuteErrorCode.TASK_BAG_NOT_FOUND, f"task_bag_path {path!r} does not exist"
        )
    try:
        from dmp_lfd.io.bags import read_task

        return read_task(path)
    except Exception as exc:  # rosbags raises many types on a damaged bag
        raise ExecutionError(
            ExecuteErrorCode.TASK_BAG_UNREADABLE, f"task_bag_path {path!r} cannot be read: {exc}"
        ) from exc


class _Run:
    """One goal being executed: its handle and the future its execute callback waits for."""

    def __init__(self, goal_handle, segment_count: int):
        self.goal_handle = goal_handle
        self.segment_count = segment_count
        self.finished = Future()  # done when the control loop has ended the run
        self.summary = None  # ExecutionResult, taken from the control loop when the run ends
        self.code = ExecuteErrorCode.INTERNAL_ERROR
        self.message = ""


def _robot_defaults(arm: ArmSettings) -> dict:
    """The defaults of :class:`ExecuteNodeSettings` a built-in robot gives: its arm joints and
    gripper openings."""
    info = builtin_robot(arm.robot_description)
    if info is None:
        return {}
    return dict(
        joint_names=tuple(info.arm_joint_names),
        gripper_open_width=info.gripper_open_width,
        gripper_closed_width=info.gripper_closed_width,
    )


class ExecuteNode(Node):
    """Action server executing learned tasks (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__("execute_dmp_lfd", **kwargs)
        arm, own = declare_arm_settings(self, ExecuteNodeSettings, _robot_defaults)
        self.node_settings = own
        execution = declare_settings(
            self, ExecutionSettings, exclude=UNDECLARED_EXECUTION_SETTINGS
        )
        loop_settings = declare_settings(self, LoopSettings)
        self.frame_id, self.goal_policy = own.frame_id, own.goal_policy
        self.task_directories = list(own.task_directories)
        self.gripper_open, self.gripper_closed = own.gripper_open_width, own.gripper_closed_width

        from dmp_lfd.kinematics.ik import CartesianIK

        self.kinematics = CartesianIK.from_description(
            arm.robot_description, arm.end_effector_frame, list(own.joint_names) or None
        )
        self.joint_names = self.kinematics.joint_names
        center, chain_radius = self.kinematics.reach()
        self.settings_template = replace(
            execution,
            reach_center=tuple(float(c) for c in center),
            reach_radius=chain_radius if own.reach_radius is None else own.reach_radius,
        )
        self.loop = ControlLoop(self.kinematics.forward_kinematics, loop_settings)
        self._types = RclpyTypes()
        self._lock = threading.Lock()
        self._run: _Run | None = None
        self._goal_handle = None
        self._joint_index = None
        self._joint_names_seen = None
        self._first_joint_state = Future()

        # Sensors and the control timer live on the loop node (see the module docstring). Only the
        # newest joint state matters: depth 1, so a busy process skips old ones instead of working
        # through a backlog.
        self._loop_node = loop_node(self)
        self._clock = self._loop_node.get_clock()
        lean_subscription(self._loop_node, JointState, "/joint_states", self._on_joint_state, 1)
        lean_subscription(self._loop_node, JointState, "/gripper_width", self._on_width, 1)
        lean_subscription(
            self._loop_node, TrackedObjects, "/tracked_objects", self._on_objects, 10
        )
        lean_subscription(
            self._loop_node, String, "/cartesian_controller/status", self._on_controller_status, 10
        )
        self.pub_target = lean_publisher(self, PoseStamped, own.target_topic, 10)
        self.pub_goal = lean_publisher(self, PoseStamped, "/execute_dmp_lfd/goal", 10)
        self.pub_gripper = lean_publisher(
            self, Float64MultiArray, f"/{own.gripper_controller}/commands", 10
        )
        self._action = ActionServer(
            self,
            ExecuteTask,
            "/execute_task",
            execute_callback=self._execute,
            goal_callback=self._on_goal,
            handle_accepted_callback=self._on_accepted,
            cancel_callback=lambda _goal: CancelResponse.ACCEPT,
            callback_group=ReentrantCallbackGroup(),
        )
        self._timer = self._loop_node.create_timer(1.0 / loop_settings.control_rate, self._tick)
        self._timer.cancel()  # runs only while a goal does
        self._steady = Clock(clock_type=ClockType.STEADY_TIME)
        # On the wall clock, so that it runs when /clock stops (a dead simulator).
        self._watchdog_timer = self._loop_node.create_timer(
            loop_settings.watchdog_period, self._watchdog, clock=self._steady
        )
        self._target_msg = PoseStamped()
        self._target_msg.header.frame_id = self.frame_id
        self._wait_loop = WaitLoop(self._loop_node).start()
        self.get_logger().info(
            f"/execute_task ready: {arm.robot_description}:{arm.end_effector_frame} at "
            f"{loop_settings.control_rate:g} Hz, goal policy {self.goal_policy}, targets on "
            f"{own.target_topic}"
        )

    # -- clocks and sensors -----------------------------------------------------------------------

    def _now(self) -> float:
        return self._clock.now().nanoseconds * 1e-9

    def _on_joint_state(self, msg: JointState) -> None:
        names = list(msg.name)
        if names != self._joint_names_seen:
            if not all(n in names for n in self.joint_names):
                return
            self._joint_names_seen = names
            self._joint_index = np.array([names.index(n) for n in self.joint_names])
        self.loop.on_joint_state(
            np.asarray(msg.position, dtype=float)[self._joint_index], self._now(), time.monotonic()
        )
        if not self._first_joint_state.done():
            self._resolve(self._first_joint_state, True)

    def _on_width(self, msg: JointState) -> None:
        if msg.position:
            self.loop.on_gripper_width(msg.position[0])

    def _on_objects(self, msg: TrackedObjects) -> None:
        if not msg.objects:
            return
        p, q = arrays_from_poses([o.pose for o in msg.objects])
        faults, react = self.loop.on_objects(
            [o.name for o in msg.objects], p, q, seconds_from_time(msg.header.stamp), self._now()
        )
        for name, fault in faults:
            self.get_logger().warn(f"pose of {name!r} dropped: {fault}", throttle_duration_sec=1.0)
        if react:
            # On simulated time the clock may not have moved since the last tick; then the tick
            # returns at once and the next one takes the new pose.
            self._tick()

    def _on_controller_status(self, msg: String) -> None:
        self.loop.on_controller_error(msg.data)

    # -- action callbacks -------------------------------------------------------------------------

    def _on_goal(self, goal_request) -> GoalResponse:
        with self._lock:
            busy = self._goal_handle is not None and self._goal_handle.is_active
        if busy and self.goal_policy == "reject":
            self.get_logger().info("goal rejected: another goal is running (goal_policy=reject)")
            return GoalResponse.REJECT
        return GoalResponse.ACCEPT

    def _on_accepted(self, goal_handle) -> None:
        with self._lock:
            old = self._goal_handle
            if old is not None and old.is_active:
                self.get_logger().info("preempting the running goal")
                old.abort()
            self._goal_handle = goal_handle
        goal_handle.execute()

    @staticmethod
    def _result(code: ExecuteErrorCode, message: str, summary=None):
        r = ExecuteTask.Result()
        r.success = code == ExecuteErrorCode.SUCCESS
        r.error_code = int(code)
        r.error_msg = message
        if summary is not None:
            r.final_position_error = summary.final_position_error
            r.final_orientation_error = summary.final_orientation_error
            r.segments_completed = summary.segments_completed
        return r

    async def _wait_for(self, future: Future, timeout: float) -> None:
        """Wait (without blocking the executor) until ``future`` is done or ``timeout`` [s]
        passes."""
        if future.done():
            return
        waker = Future()
        future.add_done_callback(lambda _f: waker.done() or waker.set_result(True))
        timer = self.create_timer(
            timeout, lambda: waker.done() or waker.set_result(False), clock=self._steady
        )
        try:
            await waker
        finally:
            self.destroy_timer(timer)

    async def _in_thread(self, function, *args):
        """Run ``function(*args)`` in a worker thread and wait for it without blocking the
        executor."""
        done = Future()

        def work():
            try:
                done.set_result((True, function(*args)))
            except BaseException as exc:  # re-raised in the waiting coroutine
                done.set_result((False, exc))
            if self.executor is not None:
                self.executor.wake()

        threading.Thread(target=work, daemon=True).start()
        ok, value = await done
        if not ok:
            raise value
        return value

    def _load_execution(self, goal) -> tuple[TaskExecution, int]:
        """The execution core for a goal, and its segment count (see :func:`load_task`)."""
        scale = 1.0 if goal.time_scale == 0.0 else float(goal.time_scale)
        settings = ExecutionSettings(**{**self.settings_template.__dict__, "time_scale": scale})
        segments = segments_from_task(load_task(goal, self.task_directories))
        return TaskExecution(segments, self.gripper_open, self.gripper_closed, settings), len(
            segments
        )

    async def _execute(self, goal_handle):
        """Validate the goal, hand it to the control timer, and wait until the timer ends it."""
        # Never two at once: wait until a preempted run has stopped (the timer ends it next tick).
        previous = self._run
        if previous is not None:
            await self._wait_for(previous.finished, PREEMPTED_STOP_TIMEOUT)
        goal = goal_handle.request
        # Right after start-up the first joint state may still be on its way.
        await self._wait_for(self._first_joint_state, FIRST_JOINT_STATE_TIMEOUT)
        try:
            # Reading a bag takes a second or more: in a worker thread, so that the executor keeps
            # taking /clock, joint states and object poses meanwhile.
            execution, segment_count = await self._in_thread(self._load_execution, goal)
            if not self.loop.joint_states_fresh(self._now()):
                raise ExecutionError(
                    ExecuteErrorCode.JOINT_STATES_STALE,
                    f"no recent /joint_states with the arm joints {self.joint_names}",
                )
        except ExecutionError as exc:
            self.get_logger().warn(f"goal refused: {exc}")
            goal_handle.abort()
            return self._result(exc.code, str(exc))
        if not goal_handle.is_active:
            return self._result(ExecuteErrorCode.PREEMPTED, "preempted before it started")
        try:
            self.loop.begin(execution, self._now())  # the first tick starts it
        except ExecutionError as exc:
            goal_handle.abort()
            return self._result(exc.code, str(exc))
        run = _Run(goal_handle, segment_count)
        self._run = run
        self._timer.reset()
        self._wait_loop.wake()  # it may be waiting with no timer running
        await run.finished
        if self._run is run:
            self._run = None
        code, message = run.code, run.message
        if code == ExecuteErrorCode.SUCCESS:
            goal_handle.succeed()
        elif code == ExecuteErrorCode.CANCELED:
            goal_handle.canceled()
        elif goal_handle.is_active:
            goal_handle.abort()
        self.get_logger().info(f"goal ended: {code.name} {message}")
        return self._result(code, message, run.summary)

    # -- control tick -----------------------------------------------------------------------------

    def _end(self, run: _Run, code: ExecuteErrorCode, message: str = "") -> None:
        run.code, run.message = code, message
        if self._run is run:
            self._run = None
            self._timer.cancel()  # before the waiting goal (or a preempting one) resumes
        run.summary = self.loop.summary()
        if not run.finished.done():
            self._resolve(run.finished, code)

    def _resolve(self, future: Future, value) -> None:
        """Complete a future the action coroutine waits for, from the control loop's thread."""
        future.set_result(value)
        if self.executor is not None:
            self.executor.wake()  # the executor polls the waiting coroutine only when it wakes

    def _tick(self) -> None:
        run = self._run
        if run is None or run.finished.done():
            return
        gh = run.goal_handle
        now = self._now()
        if not gh.is_active:
            self._end(
                run, *self.loop.stop(ExecuteErrorCode.PREEMPTED, "preempted by a newer goal", now)
            )
            return
        if gh.is_cancel_requested:
            self._end(run, *self.loop.stop(ExecuteErrorCode.CANCELED, "canceled", now))
            return
        out = self.loop.tick(now)
        if out is None:
            return
        if out.command is not None:
            self._publish_target(out.command, now)
        if out.goal is not None:
            self._publish_goal(*out.goal)
        if out.gripper_width is not None:
            self.pub_gripper.publish(Float64MultiArray(data=[float(out.gripper_width)]))
        if out.feedback:
            self._publish_feedback(run, out.command, now)
        if out.ended is not None:
            self._end(run, *out.ended)

    def _watchdog(self) -> None:
        """Wall-clock checks of the running goal (:meth:`ControlLoop.watchdog`)."""
        run = self._run
        if run is None or run.finished.done():
            return
        ended = self.loop.watchdog(time.monotonic(), self._now())
        if ended is not None:
            self._end(run, *ended)

    def _publish_target(self, cmd, now: float) -> None:
        msg = self._target_msg
        msg.header.stamp = self._clock.now().to_msg()
        msg.pose = pose_msg_from_pose(self._types, cmd.position, cmd.quaternion)
        self.pub_target.publish(msg)

    def _publish_goal(self, position, quaternion, stamp: float) -> None:
        msg = PoseStamped()
        msg.header.frame_id = self.frame_id
        if math.isfinite(stamp):
            ns = int(round(stamp * 1e9))
            msg.header.stamp.sec, msg.header.stamp.nanosec = (
                ns // 1_000_000_000,
                ns % 1_000_000_000,
            )
        else:
            msg.header.stamp = self._clock.now().to_msg()
        msg.pose = pose_msg_from_pose(self._types, position, quaternion)
        self.pub_goal.publish(msg)

    def _publish_feedback(self, run: _Run, cmd, now: float) -> None:
        fb = ExecuteTask.Feedback()
        fb.segment_index = int(cmd.segment_index)
        fb.segment_count = int(run.segment_count)
        fb.phase = float(cmd.phase)
        fb.target_pose = self._target_msg
        execution = self.loop.execution
        ref = execution.reference_pose()
        if ref is not None:
            fb.reference_object_pose.header.frame_id = self.frame_id
            fb.reference_object_pose.pose = pose_msg_from_pose(self._types, ref[0], ref[1])
        fb.goal_updates = int(execution.goal_updates)
        fb.object_poses_dropped = int(execution.poses_dropped)
        run.goal_handle.publish_feedback(fb)

    def destroy_node(self):
        self._wait_loop.stop()
        self._action.destroy()
        self._loop_node.destroy_node()
        super().destroy_node()


def main(args=None) -> None:
    """Console script ``execute_node``."""
    run_node(ExecuteNode, args)


if __name__ == "__main__":
    main()

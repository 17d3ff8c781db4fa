"""The control loop between sensor inputs and commands, without ROS.

One :class:`ControlLoop` serves every consumer of a learned task: ``execute_node`` forwards its
subscriptions and timers to it and publishes what it returns, and the in-process runner
(:func:`sim_bridge.in_process.run_in_simulation`, the trials and the fast tests) feeds it the
simulator's state. Both therefore run the same code for

* the step length: the time that passed since the previous tick, capped at ``max_tick_gap``
  (a late tick on a busy machine integrates its real duration, a stall does not make the
  target leap), and no step at all while the clock stands still;
* joint-state staleness: counted only over ticks of this loop, so a process that was itself held
  up does not abort on the joint states waiting in its queue; and a wall-clock check for a
  simulator or driver whose clock stopped with its joint states;
* tracked objects: faulty poses dropped and counted (:func:`observation_fault`), the newest pose
  of each object kept for the next goal, a moved reference object reacted to at once;
* the clock going back (``TIME_WENT_BACKWARDS``), a controller that cannot follow
  (``IK_FAILED``), unexpected errors (``INTERNAL_ERROR``);
* the commands: the target pose every tick, the gripper only when it changes, the segment's goal
  when it changes, feedback at ``feedback_rate``, and with an IK attached the joint command.

Times are seconds on the caller's clock (simulated time under ``use_sim_time``); wall times are
seconds of a steady clock. Poses are ``(position (3,) [m], quaternion (4,) wxyz)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np

from dmp_lfd.execution.codes import ExecuteErrorCode, ExecutionError, ExecutionState
from dmp_lfd.execution.guards import observation_fault
from dmp_lfd.execution.segments import ExecutionCommand, ExecutionResult
from dmp_lfd.execution.settings import ExecutionSettings
from dmp_lfd.execution.task_execution import TaskExecution
from dmp_lfd.settings import setting, shared_setting

__all__ = ["LoopSettings", "LoopOutput", "ControlLoop"]


@dataclass
class LoopSettings:
    """Timing of the loop. Every field is an ``execute_node`` parameter of the same name
    (:mod:`dmp_lfd.settings` specs; ``future_stamp_tolerance`` is the one of
    :class:`~dmp_lfd.execution.ExecutionSettings`).

    Attributes
    ----------
    control_rate : float
        [Hz] DMP steps (ticks) per second on the node's clock; the first tick's step is one
        period.
    feedback_rate : float
        [Hz] Feedback messages per second.
    joint_state_timeout : float
        [s] Joint states older than this, counted over this loop's ticks, abort the goal
        (``JOINT_STATES_STALE``).
    joint_state_wall_timeout : float
        [s] Joint states not received for this long in wall time abort the goal, whatever
        ``/clock`` does.
    max_tick_gap : float
        [s] Longest step the DMP integrates at once: a late tick integrates its real duration up
        to this, a stall does not make the target leap (keep it above one control period).
    watchdog_period : float
        [s] Wall time between two calls of :meth:`ControlLoop.watchdog` (the checks of
        ``joint_state_wall_timeout``); a check later than twice this counts as two periods (the
        process was held up).
    future_stamp_tolerance : float
        [s] The field of :class:`ExecutionSettings` (one spec, one parameter): pass the
        execution's value.
    """

    control_rate: float = setting(500.0, 10.0, 2000.0)
    feedback_rate: float = setting(20.0, 0.1, 500.0)
    joint_state_timeout: float = setting(0.25, 0.005, 10.0)
    joint_state_wall_timeout: float = setting(0.5, 0.1, 10.0)
    max_tick_gap: float = setting(0.1, 0.001, 1.0)
    watchdog_period: float = setting(0.05, 0.001, 1.0)
    future_stamp_tolerance: float = shared_setting(ExecutionSettings, "future_stamp_tolerance")


@dataclass
class LoopOutput:
    """What one tick asks the caller to send.

    Attributes
    ----------
    command : ExecutionCommand or None
        The target pose of this tick (None when the goal ended before stepping).
    joint_command : ndarray, shape (n,), or None
        [rad], with an IK attached.
    gripper_width : float or None
        [m], only when the commanded opening changed.
    goal : tuple or None
        ``(position, quaternion, stamp)`` of the running segment's goal when it changed; ``stamp``
        is that of the reference object's observation (NaN when there is none).
    feedback : bool
        A feedback message is due.
    ended : tuple or None
        ``(ExecuteErrorCode, message)`` when the goal ended in this tick.
    """

    command: ExecutionCommand | None = None
    joint_command: np.ndarray | None = None
    gripper_width: float | None = None
    goal: tuple | None = None
    feedback: bool = False
    ended: tuple | None = None


@dataclass
class _Run:
    execution: TaskExecution
    started: bool = False
    last_tick: float | None = None
    next_feedback: float = -math.inf
    q_stamp_seen: float | None = None
    stale_time: float = 0.0
    wall_stale_time: float = 0.0
    last_watchdog: float | None = None
    goal_key: tuple | None = None
    ended: tuple | None = None
    summary: ExecutionResult | None = None


@dataclass
class _Sensors:
    q: np.ndarray | None = None
    q_stamp: float | None = None  # loop clock [s] when the last joint state arrived
    q_wall: float | None = None  # wall clock [s] when it arrived
    width: float | None = None
    controller_error: str | None = None
    objects: dict = field(default_factory=dict)  # name -> (position, quaternion, stamp)


class ControlLoop:
    """Sensor inputs in, commands out, one goal at a time (see the module docstring).

    Parameters
    ----------
    forward_kinematics : callable
        ``q (n,) -> (position (3,), quaternion (4,) wxyz)`` of the end effector.
    settings : LoopSettings, optional
    ik : object, optional
        With ``reset(q)`` and ``step(position, quaternion, dt) -> q`` (a
        :class:`dmp_lfd.kinematics.ik.CartesianIK`): each tick then also gives the joint command.
        Without it the caller sends the target pose to a Cartesian controller.
    """

    def __init__(
        self, forward_kinematics: Callable, settings: LoopSettings | None = None, ik=None
    ):
        self.forward_kinematics = forward_kinematics
        self.settings = settings or LoopSettings()
        self.ik = ik
        self._sensors = _Sensors()
        self._run: _Run | None = None
        self._gripper_sent: float | None = None

    # -- inputs ----------------------------------------------------------------------------------

    def on_joint_state(self, q, now: float, wall: float) -> None:
        """Arm joint positions ``q`` [rad] received at ``now`` (loop clock) and ``wall`` [s]."""
        s = self._sensors
        s.q, s.q_stamp, s.q_wall = np.asarray(q, dtype=float), now, wall

    def on_gripper_width(self, width: float) -> None:
        """The measured gripper opening [m]."""
        self._sensors.width = float(width)

    def on_controller_error(self, message: str) -> None:
        """The Cartesian controller could not follow: the running goal ends ``IK_FAILED``."""
        if message:
            self._sensors.controller_error = message

    def on_objects(
        self,
        names: Sequence[str],
        positions: np.ndarray,
        quaternions: np.ndarray,
        stamp: float,
        now: float,
    ) -> tuple[list[tuple[str, str]], bool]:
        """Tracked object poses observed at ``stamp``, received at ``now`` [s].

        Returns
        -------
        faults : list of (name, reason)
            Poses dropped (the running execution counts them too).
        react : bool
            The running segment's reference object was among them: tick now rather than at the
            next period, so the moved goal reaches the target at once.
        """
        faults = []
        run = self._run
        for name, p, q in zip(names, positions, quaternions):
            fault = observation_fault(p, q, stamp, now, self.settings.future_stamp_tolerance)
            if fault:
                faults.append((name, fault))
            else:
                self._sensors.objects[name] = (p, q, stamp)
            if run is not None:
                run.execution.update_object(name, p, q, stamp, now)
        react = (
            run is not None
            and run.started
            and run.ended is None
            and run.execution.current_segment.reference_object in names
        )
        return faults, react

    # -- goals -----------------------------------------------------------------------------------

    @property
    def execution(self) -> TaskExecution | None:
        """The running goal's execution, or None."""
        return self._run.execution if self._run is not None else None

    def joint_states_fresh(self, now: float) -> bool:
        """A joint state came within ``joint_state_timeout`` before ``now``."""
        s = self._sensors
        return s.q is not None and now - s.q_stamp <= self.settings.joint_state_timeout

    def begin(self, execution: TaskExecution, now: float) -> None:
        """Run ``execution`` from the next tick (which starts it from the measured pose).

        The poses of the objects seen so far are handed to it first.

        Raises
        ------
        ExecutionError
            ``JOINT_STATES_STALE`` without a recent joint state.
        """
        if not self.joint_states_fresh(now):
            raise ExecutionError(
                ExecuteErrorCode.JOINT_STATES_STALE, "no recent joint states with the arm joints"
            )
        for name, (p, q, stamp) in list(self._sensors.objects.items()):
            execution.update_object(name, p, q, stamp, now)
        self._sensors.controller_error = None
        self._gripper_sent = None
        self._run = _Run(execution)

    def stop(self, code: ExecuteErrorCode, message: str = "", now: float | None = None) -> tuple:
        """End the running goal (cancel, preemption) as ``code``; returns ``(code, message)``."""
        run = self._run
        if run is not None and run.ended is None:
            self._end(run, code, message, now)
        return (code, message)

    def summary(self) -> ExecutionResult | None:
        """The ended goal's result figures (None when it never started)."""
        return self._run.summary if self._run is not None else None

    def _end(self, run: _Run, code: ExecuteErrorCode, message: str, now: float | None) -> tuple:
        run.ended = (code, message)
        if code != ExecuteErrorCode.SUCCESS:
            run.execution.abort(code, message)
        s = self._sensors
        if run.started and s.q is not None:
            p, q = self.forward_kinematics(s.q)
            run.summary = run.execution.result(run.last_tick if now is None else now, p, q)
        return run.ended

    # -- ticks -----------------------------------------------------------------------------------

    def tick(self, now: float) -> LoopOutput | None:
        """One control step at ``now`` [s]; None when no goal runs or the clock has not moved."""
        run = self._run
        if run is None or run.ended is not None:
            return None
        ended = self._check_faults(run, now)
        if ended is not None:
            return LoopOutput(ended=ended)
        if run.last_tick is not None and now == run.last_tick:
            return None  # the (simulated) clock has not moved
        nominal = 1.0 / self.settings.control_rate
        dt = (
            nominal
            if run.last_tick is None
            else min(now - run.last_tick, self.settings.max_tick_gap)
        )
        run.last_tick = now
        ended = self._check_stale(run, dt, nominal)
        if ended is not None:
            return LoopOutput(ended=ended)
        try:
            command = self._step(run, now, dt)
            joint_command = (
                self.ik.step(command.position, command.quaternion, dt)
                if self.ik is not None
                else None
            )
        except ExecutionError as exc:
            return LoopOutput(ended=self._end(run, exc.code, str(exc), now))
        except Exception as exc:  # a bug, or the IK's own errors: never leave the goal hanging
            code = (
                ExecuteErrorCode.IK_FAILED
                if self.ik is not None and _is_ik_error(exc)
                else ExecuteErrorCode.INTERNAL_ERROR
            )
            text = (
                str(exc) if code == ExecuteErrorCode.IK_FAILED else f"{type(exc).__name__}: {exc}"
            )
            return LoopOutput(ended=self._end(run, code, text, now))
        return self._outputs(run, now, command, joint_command)

    def _check_faults(self, run: _Run, now: float) -> tuple | None:
        execution = run.execution
        if execution.state == ExecutionState.FAILED:
            return self._end(run, execution.error.code, str(execution.error), now)
        if self._sensors.controller_error is not None:
            return self._end(run, ExecuteErrorCode.IK_FAILED, self._sensors.controller_error, now)
        if run.last_tick is not None and now < run.last_tick:
            return self._time_went_back(run, now)
        return None

    def _check_stale(self, run: _Run, dt: float, nominal: float) -> tuple | None:
        s = self._sensors
        if s.q_stamp != run.q_stamp_seen:
            run.q_stamp_seen = s.q_stamp
            run.stale_time = 0.0
        else:
            run.stale_time += min(dt, 2 * nominal)
        timeout = self.settings.joint_state_timeout
        if s.q is None or run.stale_time > timeout:
            return self._end(
                run,
                ExecuteErrorCode.JOINT_STATES_STALE,
                f"/joint_states not received for {run.stale_time:.3f} s of control "
                f"ticks (timeout {timeout:g} s)",
                None,
            )
        return None

    def _step(self, run: _Run, now: float, dt: float) -> ExecutionCommand:
        s = self._sensors
        p, q = self.forward_kinematics(s.q)
        if not run.started:
            # Started at the first tick, not when the goal arrived: the segment's clock and the
            # start pose are those of this tick however long the goal took to load.
            run.started = True
            if self.ik is not None:
                self.ik.reset(s.q)
            run.execution.start(now, p, q)
        return run.execution.step(now, dt, p, q, s.width)

    def _outputs(
        self, run: _Run, now: float, command: ExecutionCommand, joint_command
    ) -> LoopOutput:
        execution = run.execution
        out = LoopOutput(command=command, joint_command=joint_command)
        waiting = execution.state == ExecutionState.WAITING
        key = (execution.index, execution.goal_updates, waiting)
        if key != run.goal_key and not waiting:
            run.goal_key = key
            gp, gq = execution.goal
            ref = execution.reference_pose()
            out.goal = (gp, gq, ref[2] if ref is not None else math.nan)
        if command.gripper_width is not None and command.gripper_width != self._gripper_sent:
            out.gripper_width = self._gripper_sent = command.gripper_width
        if now >= run.next_feedback:
            run.next_feedback = now + 1.0 / self.settings.feedback_rate
            out.feedback = True
        if execution.state == ExecutionState.SUCCEEDED:
            out.ended = self._end(run, ExecuteErrorCode.SUCCESS, "", now)
        return out

    def _time_went_back(self, run: _Run, now: float) -> tuple:
        return self._end(
            run,
            ExecuteErrorCode.TIME_WENT_BACKWARDS,
            f"the clock went back from {run.last_tick:.3f} s to {now:.3f} s: the "
            "simulator or the robot restarted under the goal; it does not resume in "
            "the new world",
            None,
        )

    def watchdog(self, wall: float, now: float) -> tuple | None:
        """Wall-clock check of the running goal at ``wall`` [s]: joint states still coming, the
        clock not gone back. Returns ``(code, message)`` when it ended the goal.

        Like the tick's staleness count, only on-time checks count towards
        ``joint_state_wall_timeout``: after this process was held up, the joint states that came
        meanwhile are still in the queue.
        """
        run = self._run
        if run is None or run.ended is not None:
            return None
        if run.last_tick is not None and now < run.last_tick:
            return self._time_went_back(run, now)
        period = self.settings.watchdog_period
        if run.last_watchdog is not None:
            q_wall = self._sensors.q_wall
            if q_wall is not None and q_wall > run.last_watchdog:
                run.wall_stale_time = 0.0
            else:
                run.wall_stale_time += min(wall - run.last_watchdog, 2 * period)
        run.last_watchdog = wall
        timeout = self.settings.joint_state_wall_timeout
        if run.wall_stale_time > timeout:
            return self._end(
                run,
                ExecuteErrorCode.JOINT_STATES_STALE,
                f"/joint_states not received for {run.wall_stale_time:.2f} s of wall "
                f"time (joint_state_wall_timeout {timeout:g} s): is the simulator "
                "or the robot driver running?",
                None,
            )
        return None


def _is_ik_error(exc: Exception) -> bool:
    from dmp_lfd.kinematics.ik_exceptions import IKError

    return isinstance(exc, IKError)

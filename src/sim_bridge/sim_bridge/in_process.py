"""Tasks run on :class:`sim_bridge.simulation.Simulation` in this process, without ROS.

:func:`run_in_simulation` drives the same :class:`dmp_lfd.execution.control_loop.ControlLoop` as
``execute_node``: the simulator's joint positions, gripper opening and object observations go in
as the node's subscriptions would deliver them, and the loop's joint command (its IK stream) goes to
the arm's servos. The fast tests, the randomised trials (``scripts/run_trials.py``) and the
benchmarks run tasks this way, faster than real time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from dmp_lfd.execution.control_loop import ControlLoop, LoopSettings
from dmp_lfd.execution.task_execution import (ExecuteErrorCode, ExecutionResult, ExecutionSegment,
                                              ExecutionSettings, TaskExecution)
from dmp_lfd.kinematics.robots import ROBOTS

__all__ = ["SimulatedTracker", "SimulationRun", "run_in_simulation", "arm_ik"]


def arm_ik(robot: str):
    """The Cartesian IK the trials use for a built-in robot: its model file, end-effector frame,
    arm joints and home posture (the controller node's defaults for that robot name)."""
    import pinocchio as pin

    from dmp_lfd.kinematics.ik import CartesianIK
    from sim_bridge.robots import model_path

    info = ROBOTS[robot]
    return CartesianIK(pin.buildModelFromMJCF(model_path(robot)), info.end_effector_frame,
                       info.arm_joint_names, posture=info.home_configuration)


class SimulatedTracker:
    """Object observations from the simulator's ground truth, like ``track_object`` would give.

    Parameters
    ----------
    rate : float
        Observations per second [Hz].
    noise : float
        Standard deviation [m] of Gaussian position noise.
    latency : float
        [s] between the observation and its delivery.
    dropout : float
        Probability that an observation is lost.
    hidden : dict, optional
        name -> (t_from, t_to) [s]: the object is not seen in that interval (tracking loss).
    seed : int
    """

    def __init__(self, rate: float = 30.0, noise: float = 0.0, latency: float = 0.0,
                 dropout: float = 0.0, hidden: Mapping[str, tuple[float, float]] | None = None,
                 seed: int = 0):
        self.period = 1.0 / float(rate)
        self.noise = float(noise)
        self.latency = float(latency)
        self.dropout = float(dropout)
        self.hidden = dict(hidden or {})
        self.rng = np.random.default_rng(seed)
        self._next = 0.0
        self._queue: list[tuple[float, float, dict]] = []

    def poll(self, now: float, ground_truth: Callable[[], dict]) -> list[tuple[float, dict]]:
        """Deliveries due at ``now``: list of (stamp, {name: (position, quaternion)})."""
        if now + 1e-12 >= self._next:
            self._next = now + self.period
            if self.rng.random() >= self.dropout:
                seen = {}
                for name, (p, q) in ground_truth().items():
                    window = self.hidden.get(name)
                    if window is not None and window[0] <= now < window[1]:
                        continue
                    if self.noise > 0.0:
                        p = p + self.rng.normal(0.0, self.noise, 3)
                    seen[name] = (p, q)
                self._queue.append((now + self.latency, now, seen))
        due = [(stamp, poses) for t, stamp, poses in self._queue if t <= now + 1e-12]
        self._queue = [item for item in self._queue if item[0] > now + 1e-12]
        return due


@dataclass
class SimulationRun:
    """Outcome of :func:`run_in_simulation`: the result and what happened along the way."""

    result: ExecutionResult
    frames: list = field(default_factory=list)
    log: list = field(default_factory=list)
    tick_times: np.ndarray | None = None


def run_in_simulation(sim, segments: Sequence[ExecutionSegment], *, ik=None,
                      settings: ExecutionSettings | None = None, control_period: float = 0.002,
                      tracker: SimulatedTracker | None = None,
                      events: Iterable[tuple[float, Callable]] = (), max_time: float = 120.0,
                      settle_after: float = 0.5, frame_every: float = 0.0,
                      frame_size: tuple[int, int] = (320, 240), measure_ticks: bool = False,
                      on_tick: Callable | None = None) -> SimulationRun:
    """Run a task on a ``sim_bridge.simulation.Simulation`` in this process, faster than real time.

    Each control period: the simulator's state and the object observations due from ``tracker``
    go to the control loop, one loop tick gives the target pose and (through its IK) the joint
    command, then the physics advances.

    Parameters
    ----------
    sim : sim_bridge.simulation.Simulation
        The world, already reset to the start state.
    segments : sequence of ExecutionSegment
    ik : dmp_lfd.kinematics.ik.CartesianIK, optional
        Default: :func:`arm_ik` of ``sim.robot``.
    settings : ExecutionSettings, optional
    control_period : float
        [s], a multiple of the simulation timestep.
    tracker : SimulatedTracker, optional
        Default: perfect observations at 30 Hz.
    events : iterable of (time [s], callable(sim))
        Disturbances, e.g. pushing the cup aside, run once when the simulated time reaches them.
    max_time : float
        [s] of simulated time before giving up (``INTERNAL_ERROR``).
    settle_after : float
        [s] simulated after the end, so that a released object comes to rest before judging.
    frame_every : float
        [s] between rendered frames (0 = none).
    measure_ticks : bool
        Record the wall time of each loop tick (DMP + IK) (``tick_times`` [s]).
    on_tick : callable(sim, execution, command), optional
        Called after every control tick.

    Returns
    -------
    SimulationRun
    """
    ik = ik if ik is not None else arm_ik(sim.robot)
    tracker = tracker or SimulatedTracker()
    n_sub = max(1, int(round(control_period / sim.timestep)))
    dt = n_sub * sim.timestep
    execution = TaskExecution(segments, sim.gripper_open_width, sim.gripper_closed_width, settings)
    loop = ControlLoop(ik.forward_kinematics, LoopSettings(control_rate=1.0 / dt), ik=ik)
    pending = sorted(events, key=lambda e: e[0])
    run = SimulationRun(result=None)
    ticks = []
    frames = _Frames(sim, frame_every, frame_size, run.frames)

    def sense(now):
        loop.on_joint_state(sim.arm_joint_positions(), now, now)
        loop.on_gripper_width(sim.gripper_width())
        for stamp, poses in tracker.poll(now, sim.object_poses):
            names = list(poses)
            if names:
                loop.on_objects(names, np.array([poses[n][0] for n in names]),
                                np.array([poses[n][1] for n in names]), stamp, now)

    sense(sim.time)
    loop.begin(execution, sim.time)
    t0 = sim.time
    ended = None
    while ended is None:
        now = sim.time
        if now - t0 > max_time:
            ended = loop.stop(ExecuteErrorCode.INTERNAL_ERROR, f"not finished after {max_time:.0f} s",
                              now)
            break
        while pending and pending[0][0] <= now - t0:
            _, action = pending.pop(0)
            action(sim)
            run.log.append((now, "event"))
        sense(now)
        start = time.perf_counter()
        out = loop.tick(now)
        if measure_ticks:
            ticks.append(time.perf_counter() - start)
        ended = out.ended
        if out.joint_command is not None and ended in (None, (ExecuteErrorCode.SUCCESS, "")):
            sim.set_arm_command(out.joint_command)
        if out.gripper_width is not None:
            sim.set_gripper_command(out.gripper_width)
        if ended is not None and out.command is None:
            break
        if on_tick is not None:
            on_tick(sim, execution, out.command)
        frames.take(now)
        sim.step(n_sub)
    # Hold still and let things come to rest.
    end = sim.time + settle_after
    while sim.time < end:
        frames.take(sim.time)
        sim.step(n_sub)
    p, q = sim.end_effector_pose()
    run.result = execution.result(sim.time, p, q)
    run.tick_times = np.array(ticks) if measure_ticks else None
    return run


class _Frames:
    """Rendered frames every ``every`` [s] of simulated time (none when 0)."""

    def __init__(self, sim, every: float, size: tuple[int, int], out: list):
        self.sim, self.every, self.size, self.out = sim, every, size, out
        self.next = 0.0

    def take(self, now: float) -> None:
        if self.every > 0 and now >= self.next:
            self.out.append(self.sim.render(*self.size))
            self.next = now + self.every

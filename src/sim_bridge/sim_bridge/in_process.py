"""Tasks run on :class:`sim_bridge.simulation.Simulation` in this process, without ROS.

:func:`run_in_simulation` drives the same :class:`dmp_lfd.execution.control_loop.ControlLoop` as
``execute_node``: the simulator's joint positions, gripper opening and object observations go in
as the node's subscriptions would deliver them, and the loop's joint command (its IK stream) goes
to the arm's servos. The fast tests, the randomised trials (``scripts/run_trials.py``) and the
benchmarks run tasks this way, faster than real time.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Callable, Iterable, Mapping, Sequence

import numpy as np

from dmp_lfd.execution import (
    ExecuteErrorCode,
    ExecutionResult,
    ExecutionSegment,
    ExecutionSettings,
    TaskExecution,
)
from dmp_lfd.execution.control_loop import ControlLoop, LoopOutput, LoopSettings
from dmp_lfd.kinematics.robots import ROBOTS
from sim_bridge.tracking import HiddenWindow, ObjectTracker, TrackerConfig

__all__ = ["SimulatedTracker", "SimulationRun", "run_in_simulation", "arm_ik"]


def arm_ik(robot: str):
    """The Cartesian IK the trials use for a built-in robot, as ``cartesian_controller_node``
    builds it with its defaults for that robot name: the model file, end-effector frame, arm
    joints, home posture and joint speed limits of :data:`dmp_lfd.kinematics.robots.ROBOTS`."""
    import pinocchio as pin

    from dmp_lfd.kinematics.ik import CartesianIK
    from sim_bridge.robots import model_path

    info = ROBOTS[robot]
    return CartesianIK(
        pin.buildModelFromMJCF(model_path(robot)),
        info.end_effector_frame,
        info.arm_joint_names,
        posture=info.home_configuration,
        velocity_limits=info.velocity_limits,
    )


class SimulatedTracker:
    """``track_object``'s tracker (:class:`sim_bridge.tracking.ObjectTracker`) in this process.

    The ground truth is observed every poll, and what the recognition reports is sampled every
    ``1 / rate`` [s], as the node does with ``/sim/object_poses`` and its publishing timer: the
    same noise, latency and per-object drop-outs.

    Parameters
    ----------
    rate : float
        Observations per second [Hz].
    noise : float
        Standard deviation [m] of Gaussian position noise.
    latency : float
        [s] between the observation and its delivery.
    dropout : float
        Probability that an object is missing from one observation.
    hidden : dict, optional
        name -> (t_from, t_to) [s]: the object is not seen in that interval (tracking loss).
    seed : int
    """

    def __init__(
        self,
        rate: float = 30.0,
        noise: float = 0.0,
        latency: float = 0.0,
        dropout: float = 0.0,
        hidden: Mapping[str, tuple[float, float]] | None = None,
        seed: int = 0,
    ):
        windows = [
            HiddenWindow(name, float(a), float(b)) for name, (a, b) in (hidden or {}).items()
        ]
        self.tracker = ObjectTracker(
            TrackerConfig(
                noise_std=noise,
                latency=latency,
                dropout_probability=dropout,
                hidden=windows,
                seed=seed,
            )
        )
        self.period = 1.0 / float(rate)
        self._next = 0.0

    def poll(self, now: float, ground_truth: Callable[[], dict]) -> list[tuple[float, dict]]:
        """Deliveries due at ``now``: list of (stamp, {name: (position, quaternion wxyz)})."""
        self.tracker.observe(now, ground_truth())
        if now + 1e-12 < self._next:
            return []
        self._next = now + self.period
        sample = self.tracker.sample(now)
        return [sample] if sample is not None else []


@dataclass
class SimulationRun:
    """Outcome of :func:`run_in_simulation`: the result and what happened along the way."""

    result: ExecutionResult
    frames: list = field(default_factory=list)
    log: list = field(default_factory=list)
    tick_times: np.ndarray | None = None


def run_in_simulation(
    sim,
    segments: Sequence[ExecutionSegment],
    *,
    ik=None,
    settings: ExecutionSettings | None = None,
    control_period: float = 0.002,
    tracker: SimulatedTracker | None = None,
    events: Iterable[tuple[float, Callable]] = (),
    max_time: float = 120.0,
    settle_after: float = 0.5,
    frame_every: float = 0.0,
    frame_size: tuple[int, int] = (320, 240),
    measure_ticks: bool = False,
    on_tick: Callable | None = None,
) -> SimulationRun:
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
        [s] between rendered frames (0 = none), of ``frame_size`` (width, height) pixels.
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
    execution = TaskExecution(segments, sim.gripper_open_width, sim.gripper_closed_width, settings)
    loop = ControlLoop(
        ik.forward_kinematics,
        LoopSettings(
            control_rate=1.0 / (n_sub * sim.timestep),
            future_stamp_tolerance=execution.settings.future_stamp_tolerance,
        ),
        ik=ik,
    )
    pending = sorted(events, key=lambda e: e[0])
    run, ticks = SimulationRun(result=None), [] if measure_ticks else None
    frames = _Frames(sim, frame_every, frame_size, run.frames)
    _sense(loop, sim, tracker, sim.time)
    loop.begin(execution, sim.time)
    _drive(loop, sim, execution, tracker, pending, run, frames, ticks, n_sub, max_time, on_tick)
    return _settle_and_finish(sim, execution, run, frames, ticks, n_sub, settle_after)


def _drive(loop, sim, execution, tracker, pending, run, frames, ticks, n_sub, max_time, on_tick):
    """Control periods until the loop ends (or ``max_time`` [s] of simulated time passes): the
    due events, the state and observations into the loop, its command out, the physics on."""
    t0 = sim.time
    while True:
        now = sim.time
        if now - t0 > max_time:
            loop.stop(ExecuteErrorCode.INTERNAL_ERROR, f"not finished after {max_time:.0f} s", now)
            break
        while pending and pending[0][0] <= now - t0:
            pending.pop(0)[1](sim)
            run.log.append((now, "event"))
        _sense(loop, sim, tracker, now)
        out = _command(loop, sim, now, ticks)
        if out.ended is not None and out.command is None:
            break
        if on_tick is not None:
            on_tick(sim, execution, out.command)
        frames.take(now)
        sim.step(n_sub)
        if out.ended is not None:
            break


def _settle_and_finish(sim, execution, run, frames, ticks, n_sub, settle_after) -> SimulationRun:
    """``settle_after`` [s] more of simulated time (holding still, so that things come to
    rest), then the run's result and tick times (``ticks`` is None unless measured)."""
    end = sim.time + settle_after  # hold still and let things come to rest
    while sim.time < end:
        frames.take(sim.time)
        sim.step(n_sub)
    run.result = execution.result(sim.time, *sim.end_effector_pose())
    run.tick_times = np.array(ticks) if ticks is not None else None
    return run


def _sense(loop: ControlLoop, sim, tracker: SimulatedTracker, now: float) -> None:
    """The simulator's state and the observations due into the loop, as the node's
    subscriptions deliver them (wall time is simulated time here: nothing stalls)."""
    loop.on_joint_state(sim.arm_joint_positions(), now, now)
    loop.on_gripper_width(sim.gripper_width())
    for stamp, poses in tracker.poll(now, sim.object_poses):
        names = list(poses)
        if names:
            loop.on_objects(
                names,
                np.array([poses[n][0] for n in names]),
                np.array([poses[n][1] for n in names]),
                stamp,
                now,
            )


def _command(loop: ControlLoop, sim, now: float, ticks: list | None) -> LoopOutput:
    """One loop tick, its commands sent to the simulator's servos."""
    start = time.perf_counter()
    out = loop.tick(now) or LoopOutput()
    if ticks is not None:
        ticks.append(time.perf_counter() - start)
    if out.joint_command is not None and out.ended in (None, (ExecuteErrorCode.SUCCESS, "")):
        sim.set_arm_command(out.joint_command)
    if out.gripper_width is not None:
        sim.set_gripper_command(out.gripper_width)
    return out


class _Frames:
    """Rendered frames every ``every`` [s] of simulated time (none when 0)."""

    def __init__(self, sim, every: float, size: tuple[int, int], out: list):
        self.sim, self.every, self.size, self.out = sim, every, size, out
        self.next = 0.0

    def take(self, now: float) -> None:
        if self.every > 0 and now >= self.next:
            self.out.append(self.sim.render(*self.size))
            self.next = now + self.every

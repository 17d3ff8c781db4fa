"""Randomised trial scenarios of the thesis tasks, and one trial run in this process.

A :class:`Scenario` is drawn from a seed: the can and the cup placed up to +-10 cm from the
nominal scene, the arm's start configuration up to +-0.15 rad a joint from home, and a
:class:`PushPlan`: one object pushed 5-15 cm (over 1 s) at a random moment of a randomly chosen
segment, the way a person would move it (only while the tool is more than ``PUSH_CLEARANCE`` from
it, along a path that keeps 12 cm from the other object and from the place the can is put back
to). The same scenario runs in this process (:func:`run_in_process`, on
:func:`sim_bridge.in_process.run_in_simulation`) or through the ROS graph
(:mod:`sim_bridge.graph_trials`); both decide the push with :meth:`PushPlan.due` and judge with
:class:`sim_bridge.judge.TaskJudge`.

Positions are metres in the world frame (the arm's base), quaternions wxyz.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from dmp_lfd.kinematics.robots import ROBOTS
from dmp_lfd.learning.segmentation import GripperAction

__all__ = [
    "NOMINAL",
    "PUSH_CLEARANCE",
    "Scenario",
    "PushPlan",
    "sample_scenario",
    "tool_distance",
    "run_in_process",
    "trial_record",
]

#: Nominal (can, cup) positions (x, y) [m] of each task's scene.
NOMINAL = {"coke_in_cup": ((0.45, -0.15), (0.40, 0.15)), "pouring": ((0.45, -0.12), (0.42, 0.14))}
#: A person moves an object only while the tool is this far from it [m].
PUSH_CLEARANCE = 0.15
#: A pushed object's path keeps this far from other objects and reserved places [m].
PATH_CLEARANCE = 0.12
#: Largest placement offset per axis [m] and start-configuration offset per joint [rad].
PLACEMENT_RANGE, START_RANGE = 0.10, 0.15
UNIT = np.array([1.0, 0.0, 0.0, 0.0])


def tool_distance(tool, base, name: str):
    """Distance [m] from tool position(s) ``tool`` (..., 3) to object ``name`` standing at
    ``base``: to the nearest point of its axis, from the base to the rim (``sim_bridge.scene``
    sizes)."""
    from sim_bridge.scene import CAN, CUP

    height = {"can": CAN.height, "cup": CUP.height}[name]
    rel = np.asarray(tool, dtype=float) - np.asarray(base, dtype=float)
    along = np.clip(rel[..., 2], 0.0, height)
    return np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2 + (rel[..., 2] - along) ** 2)


def _push_possible(task, index: int, name: str) -> bool:
    """Whether the demonstrated hand path of segment ``index`` gets more than PUSH_CLEARANCE from
    where object ``name`` stood in the demonstration: a push needs that."""
    place = np.asarray(task.object_positions)[task.object_names.index(name)]
    positions = task.segments[index].dmp.rollout(0.02)[1]
    return bool(np.any(tool_distance(positions, place, name) > PUSH_CLEARANCE))


def _in_workspace(xy) -> bool:
    return 0.30 <= xy[0] <= 0.62 and abs(xy[1]) <= 0.32


def _clear_path(a, b, others) -> bool:
    """The straight path a -> b keeps PATH_CLEARANCE from every point of ``others``."""
    d = b - a
    for other in others:
        u = np.clip(np.dot(other - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0)
        if np.linalg.norm(a + u * d - other) <= PATH_CLEARANCE:
            return False
    return True


@dataclass
class PushPlan:
    """When and how far one object is pushed during a trial.

    The cup is pushed while a segment refers to it or holds the can, or the can while it is
    approached for its first grasp; only in segments whose demonstrated hand path gets more than
    PUSH_CLEARANCE from the cup somewhere (in the others, the pour or a carry that starts next to
    the cup, it never could). A cup push the hand is too close for all through its segment waits
    for the next segment it may happen in.
    """

    segment: int
    later: list
    moved: str
    distance: float
    at_phase: float
    reserved: list
    rng: np.random.Generator
    done: bool = False
    time: float | None = None
    direction: float | None = None
    retry_at: float = 0.0
    missed: str = ""

    def due(self, segment_index: int, phase: float, tool, poses: dict, now: float):
        """The push to start now, or None.

        Parameters
        ----------
        segment_index : int
            The running segment.
        phase : float
            Its phase (1 at the start, 0 at the end).
        tool : array_like, shape (3,)
            End-effector position [m].
        poses : dict
            name -> (position (3,), quaternion wxyz (4,)), the objects' true poses.
        now : float
            Simulated time [s].

        Returns
        -------
        tuple or None
            ``(name, target position (3,), quaternion wxyz (4,), duration [s])``.
        """
        if self.done or (segment_index != self.segment and segment_index not in self.later):
            return None
        p, q = poses[self.moved]
        reach = tool_distance(tool, p, self.moved)
        # Due at the drawn moment, or before it when the tool is about to come too close.
        due = (
            segment_index != self.segment or phase < self.at_phase or reach < PUSH_CLEARANCE + 0.03
        )
        if not (due and reach > PUSH_CLEARANCE and now >= self.retry_at):
            return None
        other = poses["cup" if self.moved == "can" else "can"][0][:2]
        for _ in range(50):
            angle = self.rng.uniform(0, 2 * math.pi)
            target = p[:2] + self.distance * np.array([math.cos(angle), math.sin(angle)])
            if _in_workspace(target) and _clear_path(p[:2], target, [other] + self.reserved):
                self.done, self.time, self.direction = True, now, float(angle)
                self.segment = segment_index
                return self.moved, np.r_[target, p[2]], q, 1.0
        # Try again in 0.1 s: the objects and the tool move meanwhile.
        self.retry_at, self.missed = now + 0.1, "no free path for the push"
        return None


@dataclass
class Scenario:
    """One randomised trial: placement, start configuration, push (see the module docstring)."""

    task_name: str
    robot: str
    seed: int
    can: np.ndarray
    cup: np.ndarray
    start_configuration: np.ndarray
    push: PushPlan
    home: np.ndarray = field(repr=False, default=None)

    def object_poses(self) -> dict:
        """name -> (position (3,), quaternion wxyz (4,)) of the start scene."""
        return {"can": (np.r_[self.can, 0.0], UNIT), "cup": (np.r_[self.cup, 0.0], UNIT)}


def _sample_scene(rng, task_name: str):
    can0, cup0 = (np.array(v) for v in NOMINAL[task_name])
    while True:
        can = can0 + rng.uniform(-PLACEMENT_RANGE, PLACEMENT_RANGE, 2)
        cup = cup0 + rng.uniform(-PLACEMENT_RANGE, PLACEMENT_RANGE, 2)
        if np.linalg.norm(can - cup) > 0.16:
            return can, cup


def sample_scenario(task, task_name: str, robot: str, seed: int) -> Scenario:
    """Draw the scenario of trial ``seed`` for a learned ``task`` executed by ``robot``."""
    rng = np.random.default_rng(seed)
    can, cup = _sample_scene(rng, task_name)
    home = np.array(ROBOTS[robot].home_configuration)
    start_q = home + rng.uniform(-START_RANGE, START_RANGE, home.size)
    first_grasp = next(
        (
            i
            for i, s in enumerate(task.segments)
            if s.reference_object == "can" and s.gripper_action == GripperAction.GRASP
        ),
        None,
    )
    candidates = [
        i
        for i, s in enumerate(task.segments)
        if (s.reference_object == "cup" or s.held_object == "can")
        and _push_possible(task, i, "cup")
    ]
    if first_grasp is not None:
        candidates.append(first_grasp)
    k = int(rng.choice(candidates))
    moved = "can" if k == first_grasp else "cup"
    later = [i for i in candidates if i > k and moved == "cup"]
    distance = float(rng.uniform(0.05, 0.15))
    at_phase = float(rng.uniform(0.2, 0.95))
    # A task that puts the can back where it was grasped (pouring) will occupy that spot again;
    # only one object is pushed per trial, so when it is the cup, that spot is the can's start.
    puts_back = any(
        s.reference_object and s.reference_object == s.held_object for s in task.segments
    )
    reserved = [can] if puts_back and moved == "cup" else []
    push = PushPlan(k, later, moved, distance, at_phase, reserved, rng)
    return Scenario(task_name, robot, seed, can, cup, start_q, push, home)


def trial_record(
    scenario: Scenario,
    success: bool,
    judged: dict,
    final_poses: dict,
    result,
    wall: float,
    index: int,
) -> dict:
    """The JSON record of one trial (the same fields for both ways of running it).

    ``result`` has ``success``, ``error_code`` (an IntEnum), ``error_msg``,
    ``segments_completed``, ``goal_updates`` and ``duration`` [s].
    """
    push = scenario.push
    return dict(
        task=scenario.task_name,
        robot=scenario.robot,
        trial=index,
        seed=scenario.seed,
        success=bool(success),
        execution_success=bool(result.success),
        error_code=result.error_code.name,
        error_msg=result.error_msg,
        segments_completed=int(result.segments_completed),
        goal_updates=int(result.goal_updates),
        sim_time=round(float(result.duration), 2),
        wall_time=round(wall, 2),
        can_start=scenario.can.round(3).tolist(),
        cup_start=scenario.cup.round(3).tolist(),
        can_end=np.asarray(final_poses["can"][0]).round(3).tolist(),
        start_offset_max=float(np.abs(scenario.start_configuration - scenario.home).max()),
        pushed=push.moved if push.time is not None else "",
        push_distance=round(push.distance, 3),
        push_missed=""
        if push.time is not None
        else (push.missed or f"the tool stayed within {PUSH_CLEARANCE * 100:.0f} cm"),
        push_segment=push.segment,
        push_time=round(push.time if push.time is not None else -1.0, 2),
        **judged,
    )


def run_in_process(
    task, scenario: Scenario, sim, tracking: dict, index: int = 0, frames: list | None = None
) -> dict:
    """Run ``scenario`` on ``sim`` (a :class:`sim_bridge.simulation.Simulation` of
    ``scenario.robot``) in this process; returns :func:`trial_record`.

    ``tracking`` holds :class:`sim_bridge.in_process.SimulatedTracker`'s ``noise``, ``latency``
    and ``dropout``; ``frames`` (a list) collects rendered frames every 0.25 s.
    """
    from dmp_lfd.execution import ExecutionSettings, segments_from_task
    from sim_bridge.in_process import SimulatedTracker, run_in_simulation
    from sim_bridge.judge import TaskJudge

    sim.reset(
        object_poses=scenario.object_poses(),
        arm_configuration=scenario.start_configuration,
        seed=scenario.seed,
    )
    judge = TaskJudge(scenario.task_name)

    def on_tick(s, execution, command):
        push = scenario.push.due(
            execution.index, command.phase, s.end_effector_pose()[0], s.object_poses(), s.time
        )
        if push is not None:
            name, position, quaternion, duration = push
            s.move_object(name, position, quaternion, duration=duration)
        judge.observe(s.object_poses())

    tracker = SimulatedTracker(rate=30.0, seed=scenario.seed, **tracking)
    t0 = time.perf_counter()
    run = run_in_simulation(
        sim,
        segments_from_task(task),
        tracker=tracker,
        on_tick=on_tick,
        max_time=90.0,
        settle_after=1.0,
        settings=ExecutionSettings(symmetric_objects=("can", "cup")),
        frame_every=0.25 if frames is not None else 0.0,
    )
    if frames is not None:
        frames.extend(run.frames)
    final = sim.object_poses()
    success, judged = judge.verdict(final)
    return trial_record(
        scenario, success, judged, final, run.result, time.perf_counter() - t0, index
    )

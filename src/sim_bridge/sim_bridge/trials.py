"""Randomised trial scenarios of the task kinds, and one trial run in this process.

A :class:`Scenario` is drawn from a seed: every object of the task kind
(:mod:`sim_bridge.tasks`) placed up to +-10 cm from the nominal scene and, for an object whose
orientation matters, turned within the kind's ``start_yaw``; the arm's start configuration up to
+-0.15 rad a joint from home; and a :class:`PushPlan`: one object pushed 5-15 cm (over 1 s), and
turned within the kind's ``turn``, at a random moment of a randomly chosen segment, the way a
person would move it (only while the tool is more than ``PUSH_CLEARANCE`` from it, along a path
that keeps 12 cm from the other objects and from the place an object is put back to). The same
scenario runs in this process (:func:`run_in_process`, on
:func:`sim_bridge.in_process.run_in_simulation`) or through the ROS graph
(:mod:`sim_bridge.graph_trials`); both decide the push with :meth:`PushPlan.due` and judge with
the kind's :class:`sim_bridge.tasks.TaskJudge`.

Positions are metres in the world frame (the arm's base), quaternions wxyz.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from dmp_lfd.kinematics.robots import ROBOTS
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.transforms import quaternion_multiply
from sim_bridge.scene import CUP, yaw_quaternion
from sim_bridge.tasks import TaskJudge, TaskKind, task_kind

__all__ = [
    "DEFAULT_TRACKING",
    "PUSH_CLEARANCE",
    "Scenario",
    "PushPlan",
    "sample_scenario",
    "tool_distance",
    "execution_settings",
    "run_in_process",
    "trial_record",
]

#: The trials' tracking: 1 mm noise [m], 30 ms latency [s], 5 % of observations lost.
DEFAULT_TRACKING = {"noise": 0.001, "latency": 0.03, "dropout": 0.05}
#: A person moves an object only while the tool is this far from it [m].
PUSH_CLEARANCE = 0.15
#: A pushed object's path keeps at least this far from other objects and reserved places [m]...
PATH_CLEARANCE = 0.12
#: ... and this far beyond both footprints (a tray is larger than a can) [m].
PATH_MARGIN = 0.02
#: Largest placement offset per axis [m] and start-configuration offset per joint [rad].
PLACEMENT_RANGE, START_RANGE = 0.10, 0.15


def tool_distance(tool, base, spec):
    """Distance [m] from tool position(s) ``tool`` (..., 3) to an object of size ``spec`` standing
    at ``base``: to the nearest point of its axis, from the base to the top, less how far its
    footprint reaches beyond the cup's (so the can and the cup count from their axis)."""
    rel = np.asarray(tool, dtype=float) - np.asarray(base, dtype=float)
    along = np.clip(rel[..., 2], 0.0, spec.height)
    axis = np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2 + (rel[..., 2] - along) ** 2)
    return axis - max(spec.footprint - CUP.radius, 0.0)


def _push_possible(task, index: int, name: str, spec) -> bool:
    """Whether the demonstrated hand path of segment ``index`` gets more than PUSH_CLEARANCE from
    where object ``name`` stood in the demonstration: a push needs that."""
    place = np.asarray(task.object_positions)[task.object_names.index(name)]
    positions = task.segments[index].dmp.rollout(0.02)[1]
    return bool(np.any(tool_distance(positions, place, spec) > PUSH_CLEARANCE))


def _in_workspace(xy) -> bool:
    return 0.30 <= xy[0] <= 0.62 and abs(xy[1]) <= 0.32


def path_clearance(moved, other) -> float:
    """How far [m] the centre of the pushed object (spec ``moved``) keeps from the centre of
    ``other`` (a spec): PATH_CLEARANCE, or both footprints and PATH_MARGIN if that is more."""
    return max(PATH_CLEARANCE, moved.footprint + other.footprint + PATH_MARGIN)


def _clear_path(a, b, obstacles) -> bool:
    """The straight path a -> b keeps each ``(point, clearance)`` of ``obstacles`` clear."""
    d = b - a
    for other, clearance in obstacles:
        u = np.clip(np.dot(other - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0)
        if np.linalg.norm(a + u * d - other) <= clearance:
            return False
    return True


@dataclass
class PushPlan:
    """When and how far one object is pushed (and turned) during a trial.

    An object may be moved during a segment that refers to it (not while it is held), during a
    segment that carries another object, and, for an object that is grasped, while it is
    approached for its first grasp; only in segments whose demonstrated hand path gets more than
    PUSH_CLEARANCE from it somewhere (in the others, a pour or a carry that starts next to it, it
    never could). A push the hand is too close for all through its segment waits for the next
    segment it may happen in.
    """

    segment: int
    later: list
    moved: str
    distance: float
    at_phase: float
    reserved: list
    rng: np.random.Generator
    objects: dict = None
    turn: float = 0.0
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
        spec = self.objects[self.moved]
        reach = tool_distance(tool, p, spec)
        # Due at the drawn moment, or before it when the tool is about to come too close.
        due = (
            segment_index != self.segment or phase < self.at_phase or reach < PUSH_CLEARANCE + 0.03
        )
        if not (due and reach > PUSH_CLEARANCE and now >= self.retry_at):
            return None
        others = [
            (pose[0][:2], path_clearance(spec, self.objects[name]))
            for name, pose in poses.items()
            if name != self.moved
        ]
        reserved = [(xy, path_clearance(spec, self.objects[n])) for n, xy in self.reserved]
        for _ in range(50):
            angle = self.rng.uniform(0, 2 * math.pi)
            target = p[:2] + self.distance * np.array([math.cos(angle), math.sin(angle)])
            if _in_workspace(target) and _clear_path(p[:2], target, others + reserved):
                self.done, self.time, self.direction = True, now, float(angle)
                self.segment = segment_index
                turned = quaternion_multiply(yaw_quaternion(self.turn), q)
                return self.moved, np.r_[target, p[2]], turned, 1.0
        # Try again in 0.1 s: the objects and the tool move meanwhile.
        self.retry_at, self.missed = now + 0.1, "no free path for the push"
        return None


@dataclass
class Scenario:
    """One randomised trial: placement, start configuration, push (see the module docstring).

    ``placements``: name -> (x [m], y [m], yaw [rad]) of the start scene.
    """

    task_name: str
    robot: str
    seed: int
    placements: dict
    start_configuration: np.ndarray
    push: PushPlan
    home: np.ndarray = field(repr=False, default=None)

    def object_poses(self) -> dict:
        """name -> (position (3,), quaternion wxyz (4,)) of the start scene."""
        return {
            name: (np.r_[xyyaw[:2], 0.0], yaw_quaternion(xyyaw[2]))
            for name, xyyaw in self.placements.items()
        }


def _sample_scene(rng, kind: TaskKind) -> dict:
    """Placements (x, y, yaw) within PLACEMENT_RANGE of the nominal ones, objects at least
    ``kind.separation`` apart; yaws within ``kind.start_yaw`` of the nominal ones."""
    names = list(kind.objects)
    while True:
        xy = {
            n: np.add(kind.placements[n][:2], rng.uniform(-PLACEMENT_RANGE, PLACEMENT_RANGE, 2))
            for n in names
        }
        if all(
            np.linalg.norm(xy[a] - xy[b]) > kind.separation
            for i, a in enumerate(names)
            for b in names[i + 1 :]
        ):
            break
    yaws = {n: kind.placements[n][2] for n in names}
    for n in names:
        if kind.start_yaw.get(n, 0.0) > 0.0:
            yaws[n] += rng.uniform(-kind.start_yaw[n], kind.start_yaw[n])
    return {n: np.r_[xy[n], yaws[n]] for n in names}


def _push_candidates(task, kind: TaskKind) -> list:
    """(segment index, object) pairs a push may happen in (see :class:`PushPlan`): an object that
    is never grasped during the segments that refer to it or carry another object, in segment
    order, then each grasped object during the approach of its first grasp."""
    first_grasps = {}
    for i, s in enumerate(task.segments):
        if s.gripper_action == GripperAction.GRASP and s.reference_object:
            first_grasps.setdefault(s.reference_object, i)
    out = []
    for i, s in enumerate(task.segments):
        for name, spec in kind.objects.items():
            if name == s.held_object or name in first_grasps:
                continue
            if (s.reference_object == name or s.held_object) and _push_possible(
                task, i, name, spec
            ):
                out.append((i, name))
    return out + sorted((i, n) for n, i in first_grasps.items())


def sample_scenario(task, task_name: str, robot: str, seed: int) -> Scenario:
    """Draw the scenario of trial ``seed`` for a learned ``task`` of kind ``task_name`` executed
    by ``robot``."""
    kind = task_kind(task_name)
    rng = np.random.default_rng(seed)
    placements = _sample_scene(rng, kind)
    home = np.array(ROBOTS[robot].home_configuration)
    start_q = home + rng.uniform(-START_RANGE, START_RANGE, home.size)
    candidates = _push_candidates(task, kind)
    k, moved = candidates[int(rng.choice(len(candidates)))]
    later = [i for i, n in candidates if i > k and n == moved]
    distance = float(rng.uniform(0.05, 0.15))
    at_phase = float(rng.uniform(0.2, 0.95))
    turn_range = kind.turn.get(moved, 0.0)
    turn = float(rng.uniform(-turn_range, turn_range)) if turn_range > 0.0 else 0.0
    # A task that puts an object back where it was grasped (pouring) will occupy that spot again:
    # another object pushed keeps clear of it.
    puts_back = {
        s.held_object
        for s in task.segments
        if s.reference_object and s.reference_object == s.held_object
    }
    reserved = [(n, placements[n][:2]) for n in sorted(puts_back) if n != moved]
    push = PushPlan(k, later, moved, distance, at_phase, reserved, rng, kind.objects, turn)
    return Scenario(task_name, robot, seed, placements, start_q, push, home)


def _failure(result, judged: dict) -> str:
    """Why a trial failed: the execution's error code, or the judged facts that are false."""
    if not result.success:
        return result.error_code.name
    return "judged: not " + ", ".join(f for f, ok in judged.items() if not ok)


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
        failure="" if success else _failure(result, judged),
        execution_success=bool(result.success),
        error_code=result.error_code.name,
        error_msg=result.error_msg,
        segments_completed=int(result.segments_completed),
        goal_updates=int(result.goal_updates),
        sim_time=round(float(result.duration), 2),
        wall_time=round(wall, 2),
        start={n: np.round(v, 3).tolist() for n, v in scenario.placements.items()},
        end={n: np.asarray(p).round(3).tolist() for n, (p, _) in final_poses.items()},
        start_offset_max=float(np.abs(scenario.start_configuration - scenario.home).max()),
        pushed=push.moved if push.time is not None else "",
        push_distance=round(push.distance, 3),
        push_turn_deg=round(math.degrees(push.turn), 1),
        push_missed=""
        if push.time is not None
        else (push.missed or f"the tool stayed within {PUSH_CLEARANCE * 100:.0f} cm"),
        push_segment=push.segment,
        push_time=round(push.time if push.time is not None else -1.0, 2),
        **judged,
    )


def execution_settings(task_name: str, overrides: dict | None = None):
    """The :class:`~dmp_lfd.execution.ExecutionSettings` a trial of ``task_name`` runs with:
    the defaults, with the kind's round objects symmetric and its boxes half-turn symmetric, then
    ``overrides`` (field name -> value, e.g. ``{"half_turn_objects": ()}`` to measure without)."""
    from dmp_lfd.execution import ExecutionSettings

    kind = task_kind(task_name)
    values = dict(
        symmetric_objects=kind.symmetric_objects, half_turn_objects=kind.half_turn_objects
    )
    return ExecutionSettings(**{**values, **(overrides or {})})


def run_in_process(
    task,
    scenario: Scenario,
    sim,
    tracking: dict,
    index: int = 0,
    frames: list | None = None,
    overrides: dict | None = None,
    observe=None,
) -> dict:
    """Run ``scenario`` on ``sim`` (a :class:`sim_bridge.simulation.Simulation` of
    ``scenario.robot`` holding the kind's objects) in this process; returns
    :func:`trial_record`.

    ``tracking`` holds :class:`sim_bridge.in_process.SimulatedTracker`'s ``noise``, ``latency``
    and ``dropout``; ``frames`` (a list) collects rendered frames every 0.25 s; ``overrides``
    change the execution settings (:func:`execution_settings`); ``observe(sim, execution)`` is
    called after every control tick.
    """
    from dmp_lfd.execution import segments_from_task
    from sim_bridge.in_process import SimulatedTracker, run_in_simulation

    sim.reset(
        object_poses=scenario.object_poses(),
        arm_configuration=scenario.start_configuration,
        seed=scenario.seed,
    )
    judge = TaskJudge(task_kind(scenario.task_name))

    def on_tick(s, execution, command):
        push = scenario.push.due(
            execution.index, command.phase, s.end_effector_pose()[0], s.object_poses(), s.time
        )
        if push is not None:
            name, position, quaternion, duration = push
            s.move_object(name, position, quaternion, duration=duration)
        judge.observe(s.object_poses())
        if observe is not None:
            observe(s, execution)

    tracker = SimulatedTracker(rate=30.0, seed=scenario.seed, **tracking)
    t0 = time.perf_counter()
    run = run_in_simulation(
        sim,
        segments_from_task(task),
        tracker=tracker,
        on_tick=on_tick,
        max_time=90.0,
        settle_after=1.0,
        settings=execution_settings(scenario.task_name, overrides),
        frame_every=0.25 if frames is not None else 0.0,
    )
    if frames is not None:
        frames.extend(run.frames)
    final = sim.object_poses()
    success, judged = judge.verdict(final)
    return trial_record(
        scenario, success, judged, final, run.result, time.perf_counter() - t0, index
    )

"""A scripted kinesthetic teacher: each task kind performed on the UR5e in simulation.

There is no person to move the arm, so this module plays one: minimum-jerk motions between
Cartesian via-points (IK on Pinocchio), pauses at grasp and release, a small hand tremor, a
speed that varies from run to run and object placements (and yaws of objects that are not round)
varied by the seed. What it records is what ``ros2 bag record`` of ``/joint_states``,
``/gripper_width`` and ``/tracked_objects`` would store (rosbag2, MCAP) -- or, with
``TeacherConfig(recording="cell")``, what a real cell's recorder stores
(:mod:`sim_bridge.cell_recording`) -- plus the true event times in ``ground_truth.json`` beside
the bag.

The tasks and their moves are the task kinds of :mod:`sim_bridge.tasks` (the thesis's
``coke_in_cup`` and ``pouring``, section 4.2, and ``stack``, ``box``, ``side_grasp``,
``sequence``); :class:`TeacherScript` is what their scripts move with. Grasps are from above
(tool z down); a pour rolls about the tool's x axis (horizontal, perpendicular to the fingers'
closing direction), so demonstrations are learned with ``roll_axis`` :data:`ROLL_AXIS`
(``learn_cli --roll-axis 0``, the learning node's ``roll_axis`` parameter), not the default z
(the approach axis of a side grasp).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys

import numpy as np

from dmp_lfd.io.bags import DemonstrationBagWriter
from dmp_lfd.kinematics.robots import TOOL_DOWN
from dmp_lfd.transforms import quaternion_from_matrix

from .cell_recording import write_cell_recording
from .motion import CartesianDriver
from .scene import SceneConfig
from .simulation import Simulation
from .tasks import TASK_KINDS, TASKS, TaskJudge, TaskKind, task_kind
from .tracking import ObjectTracker, TrackerConfig

__all__ = [
    "TASKS",
    "RECORDINGS",
    "ROLL_AXIS",
    "TeacherConfig",
    "TeacherScript",
    "demonstration_scene",
    "record_demonstration",
    "learned_task",
    "perform",
    "main",
]

#: Bag layouts of :attr:`TeacherConfig.recording`.
RECORDINGS = ("lfd", "cell", "both")

#: End-effector axis of the teacher's roll (0 = x, for ``SegmentationParameters.roll_axis``): the
#: teacher grasps from above, tool z pointing down, so a pour tilts the tool about its x axis.
ROLL_AXIS = 0


class TeacherConfig:
    """How the scripted teacher behaves (defaults: a calm person).

    Attributes
    ----------
    robot : str
        Demonstrator arm (``"ur5e"``).
    placement_std : float
        Standard deviation [m] of the random (x, y) offset of each object.
    yaw_std : float
        Standard deviation [rad] of the random yaw offset of each object that is not round.
    speed_range : tuple of float
        Range of the speed factor drawn per run (1 = nominal durations).
    tremor : float
        Hand tremor standard deviation [m].
    joint_state_rate : float
        Rate [Hz] of the recorded joint states.
    tracking_rate : float
        Rate [Hz] of the recorded tracked objects.
    tracking_noise : float
        Position noise [m] of the tracked objects.
    grasp_height : float
        Height [m] of the tool frame above the can's base when grasping.
    recording : {"lfd", "cell", "both"}
        What the bag holds: ``"lfd"`` the project's topics (``/joint_states`` with every joint,
        ``/gripper_width``, ``/tracked_objects``), ``"cell"`` what a real cell records
        (:mod:`sim_bridge.cell_recording`: two ``/joint_states`` publishers, camera tags on
        ``/tf``, ``/tf_static``, ``/rosout``, an image and a service-event topic); ``"both"``
        records one run into both, the cell bag beside the other with the suffix ``_cell``.
    """

    def __init__(self, **kwargs):
        self.robot = "ur5e"
        self.placement_std = 0.02
        self.yaw_std = 0.1
        self.speed_range = (0.85, 1.2)
        self.tremor = 0.0005
        self.joint_state_rate = 500.0
        self.tracking_rate = 30.0
        self.tracking_noise = 0.001
        self.grasp_height = 0.09
        self.recording = "lfd"
        for key, value in kwargs.items():
            if not hasattr(self, key):
                raise ValueError(f"unknown teacher setting {key!r}")
            setattr(self, key, value)


class _Recorder:
    """Collects samples during the run (written to the bag afterwards)."""

    def __init__(
        self, sim: Simulation, config: TeacherConfig, rng: np.random.Generator, judge: TaskJudge
    ):
        self.sim = sim
        self.judge = judge
        self.joint_period = 1.0 / config.joint_state_rate
        self.tracking_period = 1.0 / config.tracking_rate
        self.tracker = ObjectTracker(
            TrackerConfig(noise_std=config.tracking_noise, seed=int(rng.integers(2**31)))
        )
        self.joints, self.widths, self.objects = [], [], []
        self._next_joint = sim.time
        self._next_track = sim.time

    def __call__(self, sim: Simulation) -> None:
        t = sim.time
        if t + 1e-9 >= self._next_joint:
            self.joints.append(
                (t, sim.joint_positions(), sim.joint_velocities(), sim.joint_efforts())
            )
            self.widths.append((t, sim.gripper_width()))
            self.judge.observe(sim.object_poses())
            self._next_joint += self.joint_period
        self.tracker.observe(t, sim.object_poses())
        if t + 1e-9 >= self._next_track:
            sample = self.tracker.sample(t)
            if sample is not None:
                self.objects.append((t, sample[0], sample[1]))
            self._next_track += self.tracking_period


class TeacherScript:
    """What a task kind's script moves with: Cartesian moves, pauses, grasps and releases, with
    event bookkeeping (:attr:`events`)."""

    def __init__(self, sim, driver, config, speed, recorder):
        self.sim, self.drv, self.cfg, self.speed = sim, driver, config, speed
        self.rec = recorder
        self.events = []

    def t(self) -> float:
        return self.sim.time

    def event(self, kind: str, obj: str, t: float | None = None, **extra) -> None:
        self.events.append(
            dict(kind=kind, object=obj, t_sim=self.t() if t is None else t, **extra)
        )

    def move(self, position, duration, rotation=TOOL_DOWN):
        """Move the tool to ``position`` (3,) [m] with the orientation ``rotation`` (3, 3)."""
        self.drv.move_to(position, quaternion_from_matrix(rotation), duration * self.speed)

    def pause(self, duration):
        self.drv.wait(duration * self.speed)

    def grasp(self, obj: str):
        self.pause(0.6)
        t0 = self.t()
        self.drv.gripper_to(0.0, 0.8 * self.speed)
        self.event("grasp", obj, t=t0, t_end_sim=self.t())
        self.pause(0.5)

    def release(self, obj: str, width=0.1):
        self.pause(0.5)
        t0 = self.t()
        self.drv.gripper_to(width, 0.7 * self.speed)
        self.event("release", obj, t=t0, t_end_sim=self.t())
        self.pause(0.6)

    def above(self, xy, height):
        return np.array([xy[0], xy[1], height])


def demonstration_scene(kind: TaskKind, rng: np.random.Generator, config: TeacherConfig):
    """The scene of one demonstration: the kind's nominal placements jittered by
    ``config.placement_std`` (and the yaws of objects that are not round by ``config.yaw_std``),
    and the run's speed factor drawn from ``config.speed_range``."""
    names = list(kind.objects)
    jitter = rng.normal(0.0, config.placement_std, (len(names), 2))
    speed = float(rng.uniform(*config.speed_range))
    turned = [n for n in names if not kind.objects[n].symmetric]
    yaw_jitter = dict(zip(turned, rng.normal(0.0, config.yaw_std, len(turned))))
    placements = {
        n: (
            *np.add(kind.placements[n][:2], jitter[k]),
            kind.placements[n][2] + yaw_jitter.get(n, 0),
        )
        for k, n in enumerate(names)
    }
    return SceneConfig(objects=dict(kind.objects), placements=placements), speed


def perform(
    task: str,
    seed: int,
    config: TeacherConfig | None = None,
    sim: Simulation | None = None,
    frame_callback=None,
):
    """Run one demonstration in the simulator, recording it in memory.

    ``frame_callback(sim)``, if given, is called every control period too (e.g. a
    :class:`~sim_bridge.render.FrameRecorder`).

    Returns
    -------
    sim : Simulation
        The simulation at the end of the run.
    recorder : object
        Holds ``joints`` (t, q, dq, effort), ``widths`` (t, width), ``objects`` (t, stamp, poses)
        and ``judge`` (the kind's :class:`~sim_bridge.tasks.TaskJudge`, fed every joint sample).
    events : list of dict
        Events with ``t_sim``: simulated time [s].
    speed : float
        The speed factor of this run (durations multiplied by it).
    """
    kind = task_kind(task)
    config = config or TeacherConfig()
    rng = np.random.default_rng(seed)
    scene, speed = demonstration_scene(kind, rng, config)
    if sim is None:
        sim = Simulation(config.robot, scene=scene, seed=seed)
    elif sorted(sim.object_names) != sorted(scene.objects):
        raise ValueError(
            f"the simulation holds {sim.object_names}, {task} needs {list(scene.objects)}"
        )
    else:
        sim.reset(object_poses=scene.initial_poses(), seed=seed)
    recorder = _Recorder(sim, config, rng, TaskJudge(kind))
    if frame_callback is None:
        on_step = recorder
    else:

        def on_step(sim_):
            recorder(sim_)
            frame_callback(sim_)

    driver = CartesianDriver(sim, on_step=on_step, tremor=config.tremor, rng=rng)
    recorder(sim)
    home = driver.position.copy()
    script = TeacherScript(sim, driver, config, speed, recorder)
    script.pause(0.5)
    kind.script(script, home)
    return sim, recorder, script.events, speed


def record_demonstration(task: str, seed: int, out_dir: str, config: TeacherConfig | None = None):
    """Perform a demonstration and write it as a rosbag2 MCAP bag plus ground truth.

    The bag holds the project's topics, or a real cell's with ``config.recording = "cell"``
    (:attr:`TeacherConfig.recording`); the ground truth is the same either way.

    Parameters
    ----------
    task : str
        One of :data:`TASKS`.
    seed : int
        Seeds placements, speed, tremor and tracking noise.
    out_dir : str
        Output directory; the bag goes to ``out_dir/<task>_seed<seed>`` (replaced if present) and
        the ground truth to ``out_dir/<task>_seed<seed>.json``.
    config : TeacherConfig, optional

    Returns
    -------
    bag_path : str
        The bag directory.
    ground_truth : dict
        ``events``: list of {kind, object, t, t_end} with times [s] from the first joint-state
        sample; ``success`` and ``judged`` (the kind's judge on the run), ``task``, ``seed``,
        ``robot``, ``speed``, ``initial_objects``, ``final_objects``, ``duration``; ``cell_bag``
        (its directory name) with ``"both"``.
    """
    config = config or TeacherConfig()
    if config.recording not in RECORDINGS:
        raise ValueError(f"recording must be one of {RECORDINGS}, got {config.recording!r}")
    sim, rec, events, speed = perform(task, seed, config)
    name = f"{task}_seed{seed}"
    os.makedirs(out_dir, exist_ok=True)
    bag_path = os.path.abspath(os.path.join(out_dir, name))
    if os.path.exists(bag_path):
        shutil.rmtree(bag_path)
    t0 = rec.joints[0][0]
    cell_path = bag_path + "_cell" if config.recording == "both" else bag_path
    if config.recording in ("cell", "both"):
        if os.path.exists(cell_path):
            shutil.rmtree(cell_path)
        write_cell_recording(cell_path, sim, rec)
    if config.recording in ("lfd", "both"):
        _write_lfd_bag(bag_path, sim, rec)

    def rel(t):
        return round(float(t) - t0, 6)

    success, judged = rec.judge.verdict(sim.object_poses())

    ground_truth = dict(
        task=task,
        seed=int(seed),
        robot=sim.robot,
        end_effector_frame=sim.info.end_effector_frame,
        speed=speed,
        success=success,
        judged=judged,
        duration=rel(rec.joints[-1][0]),
        time_origin="first /joint_states sample",
        bag=os.path.basename(bag_path),
        events=[
            {
                "kind": e["kind"],
                "object": e["object"],
                "t": rel(e["t_sim"]),
                "t_end": rel(e.get("t_end_sim", e["t_sim"])),
                **({"angle": e["angle"]} if "angle" in e else {}),
            }
            for e in events
        ],
        initial_objects=_poses_json(rec.objects[0][2]) if rec.objects else {},
        final_objects=_poses_json(sim.object_poses()),
        quaternion_order="wxyz",
    )
    if config.recording == "both":
        ground_truth["cell_bag"] = os.path.basename(cell_path)
    with open(bag_path + ".json", "w") as handle:
        json.dump(ground_truth, handle, indent=2)
    return bag_path, ground_truth


def learned_task(task: str, out_dir: str, seed: int = 0, **segmentation):
    """The task learned from the teacher's demonstration ``seed`` of kind ``task``, recorded into
    ``out_dir`` afresh (:func:`record_demonstration`): learned with the default segmentation
    parameters but :data:`ROLL_AXIS` and ``segmentation`` (field name -> value).

    Returns
    -------
    dmp_lfd.learning.task_learning.Task
    """
    from dmp_lfd.io.demonstration_reader import read_demonstration
    from dmp_lfd.kinematics.robots import ROBOTS
    from dmp_lfd.learning.parameters import SegmentationParameters
    from dmp_lfd.learning.task_learning import learn_task

    bag, _ = record_demonstration(task, seed, out_dir)
    joints = ROBOTS["ur5e"].arm_joint_names
    demo = read_demonstration(bag, "ur5e", "tcp", joint_names=joints)
    params = SegmentationParameters(**{"roll_axis": ROLL_AXIS, **segmentation})
    return learn_task(demo, task, params).task


def _write_lfd_bag(bag_path: str, sim: Simulation, rec) -> None:
    """The project's three topics (every joint, the gripper width, the tracked objects), in the
    order a recorder receives them, so a cut bag holds every topic up to the cut."""
    with DemonstrationBagWriter(bag_path) as bag:
        names = sim.joint_names
        calls = [(t, 0, bag.joint_state, (t, names, q, dq, eff)) for t, q, dq, eff in rec.joints]
        calls += [(t, 1, bag.gripper_width, (t, w)) for t, w in rec.widths]
        calls += [(t, 2, bag.tracked_objects, (t, p, stamp)) for t, stamp, p in rec.objects]
        for _t, _order, write, args in sorted(calls, key=lambda c: c[:2]):
            write(*args)


def _poses_json(poses: dict) -> dict:
    return {
        name: {
            "position": [round(float(v), 6) for v in p],
            "quaternion_wxyz": [round(float(v), 6) for v in q],
        }
        for name, (p, q) in poses.items()
    }


def main(argv=None) -> int:
    """Console script ``record_demo``; its bags are learned with ``--roll-axis``
    :data:`ROLL_AXIS`."""
    parser = argparse.ArgumentParser(
        prog="record_demo",
        description=(
            "Perform a task with a scripted kinesthetic teacher on the "
            "simulated UR5e and record it: a rosbag2 MCAP bag of /joint_states (500 Hz), "
            "/gripper_width and /tracked_objects (30 Hz), as `ros2 bag record` would, plus "
            "OUT/<task>_seed<N>.json with the true event times [s] from the first joint-state "
            "sample. The teacher grasps "
            f"from above and pours by rolling about the tool's x axis: learn its bags with "
            f"--roll-axis {ROLL_AXIS} (learn_dmp_lfd parameter roll_axis:={ROLL_AXIS})."
        ),
        epilog=(
            "Example: record_demo --task pouring --seed 3 --out demos/ && "
            f"learn_cli demos/pouring_seed3 --robot ur5e --ee-frame tcp --roll-axis {ROLL_AXIS} "
            "--out tasks/"
        ),
    )
    parser.add_argument(
        "--task",
        choices=TASKS,
        required=True,
        help="; ".join(f"{k.name}: {k.summary}" for k in TASK_KINDS.values()),
    )
    parser.add_argument(
        "--seed", type=int, default=0, help="seeds placement, speed, tremor, noise (default 0)"
    )
    parser.add_argument("--out", required=True, help="output directory (bag: OUT/<task>_seed<N>/)")
    parser.add_argument(
        "--tremor", type=float, default=0.0005, help="hand tremor std [m] (default 0.0005)"
    )
    parser.add_argument(
        "--noise", type=float, default=0.001, help="tracked position noise std [m] (default 0.001)"
    )
    parser.add_argument(
        "--recording",
        choices=RECORDINGS,
        default="lfd",
        help=(
            "lfd: the project's /joint_states, /gripper_width, /tracked_objects (default); "
            "cell: what a real cell records (finger_joint on a second /joint_states publisher, "
            "camera tags on /tf, /tf_static, /rosout, an image and a service-event topic); "
            "both: one run into both bags (the cell bag with the suffix _cell)"
        ),
    )
    args = parser.parse_args(argv)
    bag_path, truth = record_demonstration(
        args.task,
        args.seed,
        args.out,
        TeacherConfig(tremor=args.tremor, tracking_noise=args.noise, recording=args.recording),
    )
    print(f"bag: {bag_path}")
    print(
        f"ground truth: {bag_path}.json ({len(truth['events'])} events, "
        f"success={truth['success']})"
    )
    for e in truth["events"]:
        print(f"  {e['t']:8.3f} s  {e['kind']:<15} {e['object']}")
    return 0 if truth["success"] else 1


if __name__ == "__main__":
    sys.exit(main())

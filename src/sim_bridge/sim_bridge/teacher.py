"""A scripted kinesthetic teacher: the thesis's two tasks performed on the UR5e in simulation.

There is no person to move the arm, so this module plays one: minimum-jerk motions between
Cartesian via-points (IK on Pinocchio), pauses at grasp and release, a small hand tremor, a
speed that varies from run to run and object placements varied by the seed. What it records is
what ``ros2 bag record`` of ``/joint_states``, ``/gripper_width`` and ``/tracked_objects`` would
store (rosbag2, MCAP) -- or, with ``TeacherConfig(recording="cell")``, what a real cell's
recorder stores (:mod:`sim_bridge.cell_recording`) -- plus the true event times in
``ground_truth.json`` beside the bag.

Tasks (thesis section 4.2):

``coke_in_cup``
    grasp the can, put it near the cup, release, grasp it again, release it over the cup, go home.
``pouring``
    grasp the can, move it over the cup, roll to pour, roll back, put the can back, release, go
    home.

Grasps are from above (tool z down, fingers closing along the world y axis); the pouring roll is
a rotation about the tool's x axis (horizontal, perpendicular to the fingers' closing direction).
So its demonstrations are learned with ``roll_axis`` :data:`ROLL_AXIS`
(``learn_cli --roll-axis 0``, the learning node's ``roll_axis`` parameter), not the default z (the
approach axis of a side grasp).
"""

from __future__ import annotations

import argparse
import json
import os
import shutil
import sys

import numpy as np
from scipy.spatial.transform import Rotation

from dmp_lfd.io.bags import DemonstrationBagWriter
from dmp_lfd.kinematics.robots import TOOL_DOWN
from dmp_lfd.transforms import quaternion_from_matrix

from . import judge
from .cell_recording import write_cell_recording
from .motion import CartesianDriver
from .scene import SceneConfig
from .simulation import Simulation
from .tracking import ObjectTracker, TrackerConfig

__all__ = [
    "TASKS",
    "RECORDINGS",
    "ROLL_AXIS",
    "TeacherConfig",
    "record_demonstration",
    "perform",
    "main",
]

TASKS = ("coke_in_cup", "pouring")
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
        Standard deviation [m] of the random (x, y) offset of the can and the cup.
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

    def __init__(self, sim: Simulation, config: TeacherConfig, rng: np.random.Generator):
        self.sim = sim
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
            self._next_joint += self.joint_period
        self.tracker.observe(t, sim.object_poses())
        if t + 1e-9 >= self._next_track:
            sample = self.tracker.sample(t)
            if sample is not None:
                self.objects.append((t, sample[0], sample[1]))
            self._next_track += self.tracking_period


class _Script:
    """The teacher's moves, with event bookkeeping."""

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

    def grasp(self, obj="can"):
        self.pause(0.6)
        t0 = self.t()
        self.drv.gripper_to(0.0, 0.8 * self.speed)
        self.event("grasp", obj, t=t0, t_end_sim=self.t())
        self.pause(0.5)

    def release(self, obj="can", width=0.1):
        self.pause(0.5)
        t0 = self.t()
        self.drv.gripper_to(width, 0.7 * self.speed)
        self.event("release", obj, t=t0, t_end_sim=self.t())
        self.pause(0.6)

    def above(self, xy, height):
        return np.array([xy[0], xy[1], height])


def _coke_in_cup(s: _Script, home: np.ndarray) -> None:
    poses = s.sim.object_poses()
    can, cup = poses["can"][0], poses["cup"][0]
    gh = s.cfg.grasp_height
    cup_spec = s.sim.scene.objects["cup"]
    # Put-down spot near the cup: 14 cm from it on the can's side.
    direction = (can[:2] - cup[:2]) / max(np.linalg.norm(can[:2] - cup[:2]), 1e-6)
    near = cup[:2] + 0.14 * direction
    s.move(s.above(can, gh + 0.12), 2.0)
    s.move(s.above(can, gh), 1.2)
    s.grasp()
    s.move(s.above(can, gh + 0.10), 1.0)
    s.move(s.above(near, gh + 0.10), 1.6)
    s.move(s.above(near, gh + 0.005), 1.0)
    s.release()
    s.move(s.above(near, gh + 0.06), 0.8)
    s.pause(0.4)
    s.move(s.above(near, gh), 0.8)
    s.grasp()
    drop = cup_spec.height + 0.03 + gh  # the can's bottom 3 cm above the rim
    s.move(s.above(near, drop + 0.03), 1.0)
    s.move(s.above(cup, drop), 1.6)
    s.release()
    s.move(s.above(cup, drop + 0.08), 0.8)
    s.move(home, 2.0)
    s.pause(0.8)


def _pouring(s: _Script, home: np.ndarray) -> None:
    poses = s.sim.object_poses()
    can, cup = poses["can"][0], poses["cup"][0]
    gh = s.cfg.grasp_height
    cup_spec = s.sim.scene.objects["cup"]
    # Hold the can beside the cup (on the can's side) and roll its top over the cup.
    side = np.sign(can[1] - cup[1]) or -1.0
    pour_xy = cup[:2] + np.array([0.0, 0.07 * side])
    pour_z = cup_spec.height + 0.14
    angle = np.deg2rad(100.0) * side  # rotation about +x moves the can's top towards -y*sign
    tilted = Rotation.from_euler("x", angle).as_matrix() @ TOOL_DOWN
    s.move(s.above(can, gh + 0.12), 2.0)
    s.move(s.above(can, gh), 1.2)
    s.grasp()
    s.move(s.above(can, gh + 0.12), 1.0)
    s.move(s.above(pour_xy, pour_z), 1.8)
    s.pause(0.5)
    t0 = s.t()
    s.move(s.above(pour_xy, pour_z), 1.5, rotation=tilted)
    s.event("rotation_start", "can", t=t0, t_end_sim=s.t(), angle=float(abs(angle)))
    s.pause(1.0)
    t0 = s.t()
    s.move(s.above(pour_xy, pour_z), 1.5)
    s.event("rotation_end", "can", t=t0, t_end_sim=s.t(), angle=float(abs(angle)))
    s.pause(0.3)
    s.move(s.above(can, gh + 0.12), 1.8)
    s.move(s.above(can, gh + 0.005), 1.2)
    s.release()
    s.move(s.above(can, gh + 0.12), 0.8)
    s.move(home, 1.8)
    s.pause(0.8)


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
        Holds ``joints`` (t, q, dq, effort), ``widths`` (t, width), ``objects`` (t, stamp, poses).
    events : list of dict
        Events with ``t_sim``: simulated time [s].
    speed : float
        The speed factor of this run (durations multiplied by it).
    """
    if task not in TASKS:
        raise ValueError(f"task must be one of {TASKS}, got {task!r}")
    config = config or TeacherConfig()
    rng = np.random.default_rng(seed)
    base = SceneConfig()
    if task == "pouring":
        base = SceneConfig(can_position=(0.45, -0.12), cup_position=(0.42, 0.14))
    jitter = rng.normal(0.0, config.placement_std, 4)
    scene = SceneConfig(
        can_position=tuple(np.add(base.can_position, jitter[:2])),
        cup_position=tuple(np.add(base.cup_position, jitter[2:])),
    )
    speed = float(rng.uniform(*config.speed_range))
    if sim is None:
        sim = Simulation(config.robot, scene=scene, seed=seed)
    else:
        sim.reset(object_poses=scene.initial_poses(), seed=seed)
    recorder = _Recorder(sim, config, rng)
    if frame_callback is None:
        on_step = recorder
    else:

        def on_step(sim_):
            recorder(sim_)
            frame_callback(sim_)

    driver = CartesianDriver(sim, on_step=on_step, tremor=config.tremor, rng=rng)
    recorder(sim)
    home = driver.position.copy()
    script = _Script(sim, driver, config, speed, recorder)
    script.pause(0.5)
    (_coke_in_cup if task == "coke_in_cup" else _pouring)(script, home)
    return sim, recorder, script.events, speed


def record_demonstration(task: str, seed: int, out_dir: str, config: TeacherConfig | None = None):
    """Perform a demonstration and write it as a rosbag2 MCAP bag plus ground truth.

    The bag holds the project's topics, or a real cell's with ``config.recording = "cell"``
    (:attr:`TeacherConfig.recording`); the ground truth is the same either way.

    Parameters
    ----------
    task : str
        ``"coke_in_cup"`` or ``"pouring"``.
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
        sample; ``success``, ``task``, ``seed``, ``robot``, ``speed``, ``initial_objects``,
        ``final_objects``, ``duration``; ``cell_bag`` (its directory name) with ``"both"``.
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

    ground_truth = dict(
        task=task,
        seed=int(seed),
        robot=sim.robot,
        end_effector_frame=sim.info.end_effector_frame,
        speed=speed,
        success=bool(sim.can_in_cup())
        if task == "coke_in_cup"
        else judge.can_upright_on_table(sim.object_poses()["can"]),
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
            "Perform one of the thesis's tasks with a scripted kinesthetic teacher on the "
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
        "--task", choices=TASKS, required=True, help="coke_in_cup or pouring (thesis 4.2)"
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

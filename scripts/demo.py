#!/usr/bin/env python3
"""One task end to end in simulation (``make demo``; ``DEMO_ARGS="--task pouring"`` for another
task kind: coke_in_cup, pouring, stack, box, side_grasp, sequence).

1. A scripted teacher demonstrates the task on the UR5e and records a rosbag2 bag: the project's
   three topics, or with ``--recording cell`` what a real cell records (the gripper's finger
   joint from a second /joint_states publisher, camera tags on /tf, ...).
2. ``/learn_dmp_lfd`` learns the task from the bag (``roll_axis`` of the teacher's grasp from
   above, :data:`sim_bridge.teacher.ROLL_AXIS`).
3. ``/execute_task`` runs it on the Panda in ``sim_node`` (the kind's scene); the object the arm
   is on its way to (the cup, the box, the lower block, the tray) is pushed 10 cm aside, and
   turned 20 deg if its orientation matters, and the task adapts.
4. The simulator judges the outcome; the run is replayed from the recorded states into a GIF, and
   the segmentation figures are written, all under ``output/``.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from dmp_lfd.ros.ros_isolation import isolate_ros_environment
from sim_bridge.teacher import RECORDINGS, TASKS

isolate_ros_environment()

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
#: The name of dmp_lfd.ros.execute_node's node, for its parameters in the pipeline's.
EXECUTE_NODE = "execute_dmp_lfd"
#: [rad] turn of a pushed object whose orientation matters.
PUSH_TURN = np.radians(20.0)


def parse_args(argv=None):
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--task", choices=TASKS, default="coke_in_cup")
    parser.add_argument(
        "--seed", type=int, default=0, help="teacher seed (placements, speed, tremor)"
    )
    parser.add_argument(
        "--push",
        type=float,
        default=0.10,
        help="how far the object the arm goes to is pushed [m] (0 = not)",
    )
    parser.add_argument(
        "--real-time-factor",
        type=float,
        default=1.5,
        help="simulated seconds per wall second of sim_node",
    )
    parser.add_argument(
        "--recording",
        choices=[r for r in RECORDINGS if r != "both"],
        default="lfd",
        help="the teacher's bag: the project's three topics, or what a real cell records",
    )
    parser.add_argument("--output", default=os.path.join(ROOT, "output"))
    parser.add_argument("--no-gif", action="store_true")
    return parser.parse_args(argv)


def say(text):
    print(f"[demo {time.strftime('%H:%M:%S')}] {text}", flush=True)


def main(argv=None) -> int:
    args = parse_args(argv)
    wall0 = time.monotonic()
    os.makedirs(args.output, exist_ok=True)
    logs = os.path.join(args.output, "logs")
    os.makedirs(logs, exist_ok=True)

    import rclpy

    from dmp_lfd.ros.client import LfdClient, TaskResult
    from dmp_lfd.ros.processes import stop_processes
    from sim_bridge.cell_recording import cell_sources
    from sim_bridge.scene import SceneConfig
    from sim_bridge.tasks import task_kind
    from sim_bridge.teacher import TeacherConfig, record_demonstration

    # 1. Demonstration on the UR5e.
    say(f"teacher demonstrates {args.task} on the UR5e (seed {args.seed}) ...")
    config = TeacherConfig(recording=args.recording)
    bag, truth = record_demonstration(
        args.task, args.seed, os.path.join(args.output, "demos"), config
    )
    sources = cell_sources("ur5e", truth["initial_objects"]) if args.recording == "cell" else None
    say(f"recorded {bag} ({truth['duration']:.1f} s, teacher succeeded: {truth['success']})")

    kind = task_kind(args.task)
    scene = SceneConfig(objects=dict(kind.objects), placements=dict(kind.placements))
    procs = _start_graph(kind, args.real_time_factor, logs, os.path.dirname(bag))
    rclpy.init()
    client = None
    states = []
    try:
        client = LfdClient()
        watch = _Watch(client, kind)
        if not client.wait_for_servers(60.0):
            say("the nodes did not come up; see output/logs")
            return 1
        task_msg, task_bag, task = _learn(client, bag, args.task, sources)
        pushed = _execute(client, watch, task_msg, task_bag, task, args.push, states)
        # let the released can settle and collect the final state
        end = time.monotonic() + 1.0
        while time.monotonic() < end:
            client.executor.spin_once(timeout_sec=0.05)
        states.append((watch.latest["q"], watch.latest["objects"]))
        stop_processes(procs)  # free the cores for judging and rendering

        # 4. Judge from the simulator state, replay into a GIF.
        success, facts = watch.judge.verdict(_object_poses(states[-1][1]))
        detail = ", ".join(f"{name.replace('_', ' ')}: {value}" for name, value in facts.items())
        say(f"simulator says: {detail} -> {'SUCCESS' if success else 'FAILURE'}")
        if not args.no_gif:
            gif = _replay_gif(states, scene, os.path.join(args.output, f"{args.task}_panda.gif"))
            say(f"wrote {gif}")
        _figures(bag, args.task, args.output, sources)
        _summary(args, success, detail, client.result.name, pushed, wall0)
        return 0 if success and client.result == TaskResult.SUCCEEDED else 1
    finally:
        if client is not None:
            client.close()
        rclpy.try_shutdown()
        stop_processes(procs)


def _start_graph(kind, real_time_factor: float, logs: str, demos: str) -> list:
    """sim_node (Panda, the scene of task kind ``kind``), track_object and the pipeline as
    processes, logging under ``logs``; the learning node reads demonstration bags from
    ``demos``."""
    from dmp_lfd.ros.learn_node import NODE_NAME as LEARN_NODE
    from dmp_lfd.ros.pipeline import ros_args, start_pipeline
    from dmp_lfd.ros.processes import start_process
    from sim_bridge.teacher import ROLL_AXIS

    return [
        start_process(
            [
                sys.executable,
                "-m",
                "sim_bridge.sim_node",
                *ros_args(
                    {"robot": "panda", "real_time_factor": real_time_factor, "scene": kind.name}
                ),
            ],
            os.path.join(logs, "sim_node.log"),
        ),
        start_process(
            [
                sys.executable,
                "-m",
                "sim_bridge.track_object_node",
                *ros_args({"use_sim_time": True, "noise_std": 0.001}),
            ],
            os.path.join(logs, "track_object.log"),
        ),
        *start_pipeline(
            {  # every node process gets these: a parameter of one node is named with its node
                "use_sim_time": True,
                f"{EXECUTE_NODE}:symmetric_objects": list(kind.symmetric_objects) or [""],
                f"{EXECUTE_NODE}:half_turn_objects": list(kind.half_turn_objects) or [""],
                f"{LEARN_NODE}:roll_axis": ROLL_AXIS,
                f"{LEARN_NODE}:demonstration_directories": [demos],
            },
            log_path=os.path.join(logs, "pipeline.log"),
        ),
    ]


class _Watch:
    """What the demo observes on the client's node, and the pusher.

    ``latest`` holds the newest ``"q"`` (joint states) and ``"objects"`` (simulator object
    poses), ``judge`` sees every object message (100 Hz, the simulator's ground truth), and
    ``mover`` is the ``/move_object`` client.
    """

    def __init__(self, client, kind):
        from sensor_msgs.msg import JointState

        from lfd_msgs.msg import TrackedObjects
        from lfd_msgs.srv import MoveObject
        from sim_bridge.tasks import TaskJudge

        self.latest = {}
        self.kind = kind
        self.judge = TaskJudge(kind)
        node = client.node
        node.create_subscription(
            JointState, "/joint_states", lambda m: self.latest.__setitem__("q", m), 10
        )
        node.create_subscription(TrackedObjects, "/sim/object_poses", self._on_objects, 10)
        self.mover = node.create_client(MoveObject, "/move_object")

    def _on_objects(self, msg) -> None:
        self.latest["objects"] = msg
        self.judge.observe(_object_poses(msg))

    def push(self, name: str, distance: float) -> None:
        """Ask sim_node to move ``name`` ``distance`` [m] along +y within 1 s, turned by
        :data:`PUSH_TURN` if its orientation matters."""
        from dmp_lfd.io.conversions import RclpyTypes, arrays_from_poses, pose_msg_from_pose
        from dmp_lfd.transforms import quaternion_multiply
        from lfd_msgs.srv import MoveObject
        from sim_bridge.scene import yaw_quaternion

        pushed = next(o for o in self.latest["objects"].objects if o.name == name)
        p, q = arrays_from_poses([pushed.pose])
        turn = 0.0 if self.kind.objects[name].symmetric else PUSH_TURN
        request = MoveObject.Request()
        request.name = name
        request.pose = pose_msg_from_pose(
            RclpyTypes(),
            p[0] + [0.0, distance, 0.0],
            quaternion_multiply(yaw_quaternion(turn), q[0]),
        )
        request.duration = 1.0
        self.mover.call_async(request)


def _learn(client, bag: str, task_name: str, sources=None):
    """2. Learning through ``/learn_dmp_lfd``: ``(task message, task bag path, task)``."""
    from dmp_lfd.io.conversions import task_from_msg
    from sim_bridge.teacher import ROLL_AXIS

    say(f"learning through /learn_dmp_lfd (roll_axis {ROLL_AXIS}) ...")
    task_msg, task_bag = client.learn(
        bag, task_name, save=True, robot_description="ur5e", overwrite=True, sources=sources
    )  # the previous run's task bag
    task = task_from_msg(task_msg)
    say(f"learned {len(task.segments)} segments:")
    for i, s in enumerate(task.segments):
        say(
            f"  {i}: {s.dmp.tau:4.1f} s  reference {s.reference_object or '-':4s} "
            f"gripper {s.gripper_action.name:7s} held {s.held_object or '-'}"
        )
    return task_msg, task_bag, task


def push_target(task) -> tuple:
    """``(segment index, object)``: the last segment that carries an object, and the object it
    goes to (a put-back goes to the grasp place: then the first object never grasped), or
    ``(None, None)``."""
    grasped = {s.reference_object for s in task.segments if s.gripper_action.name == "GRASP"}
    free = [n for n in task.object_names if n not in grasped]
    carrying = [i for i, s in enumerate(task.segments) if s.held_object]
    if not carrying or not free:
        return None, None
    i = carrying[-1]
    target = task.segments[i].reference_object
    return i, target if target in free else free[0]


def _execute(client, watch: _Watch, task_msg, task_bag, task, push: float, states: list) -> bool:
    """3. Execution on the Panda through ``/execute_task``, the object the arm carries something
    to pushed ``push`` [m] on the way (:func:`push_target`).

    Appends ``(joint states, object poses)`` to ``states`` while it runs; returns whether the
    object was pushed.
    """
    latest = watch.latest
    push_segment, pushed_object = push_target(task)
    say("executing on the Panda through /execute_task ...")
    client.execute(task=task_msg) if not task_bag else client.execute(task_bag_path=task_bag)
    pushed = False
    t_start = time.monotonic()
    last_seg = -1
    while not client.is_task_complete(spin_time=0.1):
        fb = client.feedback
        if "q" in latest and "objects" in latest:
            states.append((latest["q"], latest["objects"]))
        if fb is not None and fb.segment_index != last_seg:
            last_seg = fb.segment_index
            say(
                f"segment {fb.segment_index + 1}/{fb.segment_count}, goal updates so far "
                f"{fb.goal_updates}"
            )
        if (
            push > 0
            and not pushed
            and fb is not None
            and push_segment is not None
            and fb.segment_index == push_segment
            and fb.phase < 0.8
        ):
            watch.push(pushed_object, push)
            pushed = True
            say(f"pushing the {pushed_object} {push * 100:.0f} cm aside (+y) on the arm's way")
        if time.monotonic() - t_start > 300:
            client.cancel()
            say("took too long: canceled")
    r = client.result_msg
    say(f"execution: {client.result.name}, code {client.result_code.name} {client.result_message}")
    if r is not None:
        say(
            f"  segments completed {r.segments_completed}, final error "
            f"{r.final_position_error * 1e3:.1f} mm / "
            f"{np.degrees(r.final_orientation_error):.2f} deg"
        )
    return pushed


def _summary(
    args, success: bool, detail: str, action_result: str, pushed: bool, wall0: float
) -> None:
    """Write ``output/demo_<task>.json`` (what ``bench_execution.py`` reads) and the wall time."""
    summary = dict(
        task=args.task,
        seed=args.seed,
        recording=args.recording,
        success=bool(success),
        detail=detail,
        action_result=action_result,
        pushed_cm=args.push * 100 if pushed else 0.0,
        wall_time_s=round(time.monotonic() - wall0, 1),
    )
    with open(os.path.join(args.output, f"demo_{args.task}.json"), "w") as handle:
        json.dump(summary, handle, indent=2)
    say(f"done in {summary['wall_time_s']:.0f} s wall time")


def _figures(bag, task_name, output, sources=None):
    try:
        from dmp_lfd.learning import figures
    except ImportError:
        say("dmp_lfd.learning.figures is not installed: no segmentation figure")
        return
    from dmp_lfd.io.demonstration_reader import read_demonstration
    from dmp_lfd.kinematics.robots import ROBOTS
    from dmp_lfd.learning.parameters import SegmentationParameters
    from dmp_lfd.learning.task_learning import learn_task
    from sim_bridge.teacher import ROLL_AXIS

    demo = read_demonstration(
        bag, "ur5e", "tcp", sources, joint_names=ROBOTS["ur5e"].arm_joint_names
    )
    learned = learn_task(demo, task_name, SegmentationParameters(roll_axis=ROLL_AXIS))
    try:
        paths = figures.render_segmentation_figures(learned, output, prefix=f"{task_name}_")
        say(f"segmentation figures: {', '.join(os.path.relpath(p, ROOT) for p in paths)}")
    except Exception as exc:  # a figure must not stop the demo
        say(f"segmentation figure failed: {exc}")


def _object_poses(msg):
    from dmp_lfd.io.conversions import arrays_from_poses

    p, q = arrays_from_poses([o.pose for o in msg.objects])
    return {o.name: (p[i], q[i]) for i, o in enumerate(msg.objects)}


def _replay_gif(states, scene, path, every=3):
    """Render the recorded joint and object states (a kinematic replay of the run)."""
    from sim_bridge.render import save_gif
    from sim_bridge.simulation import Simulation

    sim = Simulation("panda", scene=scene)
    names = sim.joint_names
    frames = []
    for msg, objects in states[::every]:
        index = {n: i for i, n in enumerate(msg.name)}
        if not all(n in index for n in names):
            continue
        sim.show_state([msg.position[index[n]] for n in names], _object_poses(objects))
        frames.append(sim.render(400, 300))
    return save_gif(frames, path, fps=5.0)


if __name__ == "__main__":
    sys.exit(main())

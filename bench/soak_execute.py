"""Soak of the execution through the ROS graph: many goals in a row, the scene reset between them.

Run by hand (``python bench/soak_execute.py``, about 10 minutes for 50 goals on two cores). The
scripted teacher demonstrates *coke in cup* on the UR5e, the task is learned in this process and
saved as a task bag, and the real processes run it on the Panda: ``sim_node``, ``track_object``,
the Cartesian controller and ``execute_node``, each goal sent as ``task_bag_path`` through
``/execute_task``. Before each goal ``/reset_scene`` puts the arm home and the can and the cup up
to ``--displacement`` from the demonstrated scene (the clock restarts at 0 each time, which the
nodes must survive). The simulator's ground truth judges each run \
(:class:`sim_bridge.tasks.TaskJudge`).

Prints the success count, the result codes, and each node's resident memory (``VmRSS``) after
and after the first goal and after the last, and writes them to ``output/soak/summary.json``.
"""

import argparse
import collections
import json
import os
import sys
import tempfile
import time

import numpy as np

from dmp_lfd.ros.ros_isolation import isolate_ros_environment

isolate_ros_environment()
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def rss_mib(pid: int) -> float:
    """Resident memory of a process [MiB] (``VmRSS`` of ``/proc/<pid>/status``)."""
    with open(f"/proc/{pid}/status") as status:
        for line in status:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    return float("nan")


def learn_task_bag(task_dir: str) -> str:
    """The teacher's demonstration learned into a task bag under ``task_dir``; its path."""
    from dmp_lfd.io.bags import write_task
    from sim_bridge.teacher import learned_task

    task = learned_task("coke_in_cup", os.path.join(task_dir, "demos"))
    return write_task(task, os.path.join(task_dir, "coke_in_cup"))


def parse_args(argv=None):
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--goals", type=int, default=50)
    parser.add_argument(
        "--displacement",
        type=float,
        default=0.03,
        help="largest object displacement per axis at each reset [m]",
    )
    parser.add_argument("--real-time-factor", type=float, default=2.0)
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--output", default=os.path.join(ROOT, "output", "soak"))
    parser.add_argument(
        "--execute-parameter",
        nargs=2,
        action="append",
        default=[],
        metavar=("NAME", "VALUE"),
        help="an execute_node parameter (a float)",
    )
    return parser.parse_args(argv)


def main(argv=None) -> int:
    args = parse_args(argv)

    import rclpy

    from dmp_lfd.ros.client import LfdClient
    from dmp_lfd.ros.processes import stop_processes
    from lfd_msgs.msg import TrackedObjects
    from lfd_msgs.srv import ResetScene
    from sim_bridge.scene import SceneConfig

    os.makedirs(args.output, exist_ok=True)
    task_dir = tempfile.mkdtemp(prefix="soak_tasks_")
    print(f"learning coke_in_cup from the teacher's demonstration into {task_dir} ...", flush=True)
    bag = learn_task_bag(task_dir)
    scene = SceneConfig()
    procs = start_graph(args, task_dir)

    rclpy.init()
    client = LfdClient()
    latest = {}
    client.node.create_subscription(
        TrackedObjects, "/sim/object_poses", lambda m: latest.__setitem__("objects", m), 10
    )
    reset = client.node.create_client(ResetScene, "/reset_scene")
    rng = np.random.default_rng(args.seed)
    runs, rss = [], {}
    wall0 = time.monotonic()
    try:
        assert client.wait_for_servers(60.0, learn=False), "the nodes did not come up"
        assert reset.wait_for_service(timeout_sec=30.0)
        rss["before_first"] = {n: rss_mib(p.pid) for n, p in procs.items()}
        for k in range(args.goals):
            reset_scene(client, reset, scene, rng, args.displacement)
            runs.append(run_goal(client, latest, bag, k))
            print(
                f"goal {k + 1:3d}/{args.goals}: {'ok  ' if runs[-1]['success'] else 'FAIL'} "
                f"{client.result_code.name} {client.result_message[:80]}",
                flush=True,
            )
            if k == 0:
                rss["after_first"] = {n: rss_mib(p.pid) for n, p in procs.items()}
        rss["after_last"] = {n: rss_mib(p.pid) for n, p in procs.items()}
    finally:
        client.close()
        rclpy.try_shutdown()
        stop_processes(procs.values())
    return report(runs, rss, list(procs), args.output, wall0)


def start_graph(args, task_dir: str) -> dict:
    """sim_node, track_object, the controller and execute_node as processes, by name."""
    from dmp_lfd.ros.pipeline import ros_args, start_pipeline
    from dmp_lfd.ros.processes import start_process

    procs = {
        "sim_node": start_process(
            [
                sys.executable,
                "-m",
                "sim_bridge.sim_node",
                *ros_args({"robot": "panda", "real_time_factor": args.real_time_factor}),
            ],
            os.path.join(args.output, "sim.log"),
        ),
        "track_object": start_process(
            [
                sys.executable,
                "-m",
                "sim_bridge.track_object_node",
                *ros_args({"use_sim_time": True}),
            ],
            os.path.join(args.output, "track.log"),
        ),
    }
    controller, execute = start_pipeline(
        {
            "use_sim_time": True,
            "execute_dmp_lfd:symmetric_objects": ["can", "cup"],
            "execute_dmp_lfd:task_directories": [task_dir],
            **{f"execute_dmp_lfd:{name}": float(value) for name, value in args.execute_parameter},
        },
        flags=["--no-learn"],
        log_path=os.path.join(args.output, "pipeline.log"),
    )
    procs.update(cartesian_controller=controller, execute_node=execute)
    return procs


def reset_scene(client, reset, scene, rng, displacement: float) -> None:
    """``/reset_scene`` with the can and the cup up to ``displacement`` [m] off their places."""
    from dmp_lfd.io.conversions import RclpyTypes, pose_msg_from_pose
    from lfd_msgs.msg import SceneObject
    from lfd_msgs.srv import ResetScene

    types = RclpyTypes()
    request = ResetScene.Request()
    for name, (x, y, _) in ((n, scene.placements[n]) for n in ("can", "cup")):
        dx, dy = rng.uniform(-displacement, displacement, 2)
        request.objects.append(
            SceneObject(
                name=name, pose=pose_msg_from_pose(types, [x + dx, y + dy, 0.0], [1.0, 0, 0, 0])
            )
        )
    future = reset.call_async(request)
    client.executor.spin_until_future_complete(future, timeout_sec=10.0)
    assert future.done() and future.result().success, "reset_scene failed"
    end = time.monotonic() + 0.5
    while time.monotonic() < end:  # the tracker and the nodes see the new scene
        client.executor.spin_once(timeout_sec=0.05)


def run_goal(client, latest: dict, bag: str, k: int) -> dict:
    """Goal ``k``: execute the task bag (canceled after 120 s), judged by the simulator."""
    from dmp_lfd.io.conversions import arrays_from_poses
    from dmp_lfd.ros.client import TaskResult
    from sim_bridge.tasks import TaskJudge, task_kind

    judge = TaskJudge(task_kind("coke_in_cup"))
    t0 = time.monotonic()
    assert client.execute(task_bag_path=bag)
    while not client.is_task_complete(spin_time=0.1):
        if "objects" in latest:
            judge.observe(_poses(latest["objects"], arrays_from_poses))
        if time.monotonic() - t0 > 120.0:
            client.cancel()
    end = time.monotonic() + 1.0  # the released can settles
    while time.monotonic() < end:
        client.executor.spin_once(timeout_sec=0.05)
    judged, _ = judge.verdict(_poses(latest["objects"], arrays_from_poses))
    ok = client.result == TaskResult.SUCCEEDED and judged
    return dict(
        goal=k,
        success=bool(ok),
        code=client.result_code.name,
        judged=bool(judged),
        wall_s=round(time.monotonic() - t0, 2),
        message=client.result_message,
    )


def report(runs: list, rss: dict, names: list, output: str, wall0: float) -> int:
    """Print the successes, codes and resident memory, write ``summary.json``; the exit code."""
    successes = sum(r["success"] for r in runs)
    codes = collections.Counter(r["code"] for r in runs)
    print(
        f"\n{successes}/{len(runs)} goals succeeded (judged by the simulator); codes: "
        f"{dict(codes)}; {time.monotonic() - wall0:.0f} s wall time"
    )
    print(
        "resident memory [MiB]   before goal 1  after goal 1  after the last  change from goal 1"
    )
    for name in names:
        s, a, b = (rss[k][name] for k in ("before_first", "after_first", "after_last"))
        print(f"  {name:22s} {s:10.1f}  {a:12.1f}  {b:14.1f}  {b - a:+12.1f}")
    with open(os.path.join(output, "summary.json"), "w") as handle:
        json.dump(
            dict(goals=len(runs), successes=successes, codes=dict(codes), rss_mib=rss, runs=runs),
            handle,
            indent=2,
        )
    return 0 if successes == len(runs) else 1


def _poses(msg, arrays_from_poses):
    p, q = arrays_from_poses([o.pose for o in msg.objects])
    return {o.name: (p[i], q[i]) for i, o in enumerate(msg.objects)}


if __name__ == "__main__":
    sys.exit(main())

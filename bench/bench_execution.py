#!/usr/bin/env python3
"""Execution costs: one control tick (DMP step + IK) and object-pose-to-target latency.

    python bench/bench_execution.py

1. Control tick on the Panda: ``CartesianDMP.step`` + ``CartesianIK.step`` at 500 Hz along a
   0.3 m, 3 s movement, 20 repetitions; median and p99 of the wall time of a tick.
2. Latency from a new object pose to a new target: in-process, the object pose enters
   :class:`~dmp_lfd.execution.task_execution.TaskExecution` (what the node's /tracked_objects
   callback does) and the next control tick's target already moves towards the new goal.
   Through ROS: sim_node and the pipeline run as processes, this script publishes
   ``/tracked_objects`` with the cup moved and times ``/execute_dmp_lfd/goal`` (published in
   the tick whose target first uses the new goal) against a relay peer
   (``bench/latency_echo.py``) that answers the same message from its callback: the difference
   is what the node adds (``--no-ros`` skips it).
3. ``make demo`` wall time: read from output/demo_<task>.json when a demo has been run.
"""

import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402

from dmp_core import CartesianDMP  # noqa: E402
from dmp_lfd.execution import ExecutionSegment, TaskExecution  # noqa: E402
from dmp_lfd.kinematics.ik import CartesianIK  # noqa: E402
from dmp_lfd.kinematics.robots import ROBOTS  # noqa: E402
from sim_bridge.line_task import DOWN, line_task  # noqa: E402
from sim_bridge.robots import model_path  # noqa: E402

DT = 0.002


def main():
    info = ROBOTS["panda"]
    ik = CartesianIK(
        pin.buildModelFromMJCF(model_path("panda")),
        "tcp",
        info.arm_joint_names,
        posture=info.home_configuration,
    )
    home = np.array(info.home_configuration)
    p0, q0 = ik.forward_kinematics(home)
    t = np.linspace(0, 3, 301)
    u = t / 3
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    path = p0 + np.outer(s, [0.1, 0.25, -0.15])
    dmp = CartesianDMP(n_basis=30).fit(t, path, np.tile(DOWN, (t.size, 1)))
    ticks = []
    for rep in range(20):
        ik.reset(home)
        dmp.reset(p0, q0, np.zeros(3), np.zeros(3))
        for _ in range(1500):
            a = time.perf_counter()
            pos, vel, acc, quat, omega = dmp.step(DT)
            ik.step(pos, quat, DT)
            ticks.append(time.perf_counter() - a)
    ticks = np.array(ticks[1500:]) * 1e6  # first repetition warms up
    print(
        f"control tick (DMP step + IK, Panda, {ticks.size} ticks): "
        f"median {np.median(ticks):.1f} us, "
        f"p99 {np.percentile(ticks, 99):.1f} us, max {ticks.max():.1f} us"
    )

    # Latency: object update -> next tick's target moves towards the new goal.
    seg = ExecutionSegment(
        CartesianDMP(n_basis=30).fit(t, path, np.tile(DOWN, (t.size, 1))),
        reference_object="cup",
        goal_offset_position=np.array([0, 0, 0.2]),
        goal_offset_quaternion=DOWN,
    )
    ex = TaskExecution([seg], 0.08)
    cup = path[-1] - [0, 0, 0.2]
    ex.update_object("cup", cup, np.array([1.0, 0, 0, 0]), 0.0)
    ex.start(0.0, p0, q0)
    now = 0.0
    for _ in range(400):
        now += DT
        ex.step(now, DT, p0, q0)
    lat = []
    for k in range(200):
        ref = ex.step(now + DT, DT, p0, q0)  # what the target would be without the move
        # roll back is not possible, so compare goals: the goal must change in the very next tick.
        # The cup moves 3 cm: beyond tracking_gate (2 cm), within which a still object's poses are
        # averaged instead of followed one by one.
        cup = cup + [0.0, 0.03 * (1 if k % 2 else -1), 0.0]
        a = time.perf_counter()
        ex.update_object("cup", cup, np.array([1.0, 0, 0, 0]), now + DT)
        now += 2 * DT
        cmd = ex.step(now, DT, p0, q0)
        lat.append(time.perf_counter() - a)
        assert np.allclose(ex.goal[0], cup + [0, 0, 0.2]), "goal not updated in the next tick"
        del ref, cmd
    lat = np.array(lat) * 1e6
    print(
        f"moved object's pose -> new goal in the next tick: always (200/200); compute "
        f"median {np.median(lat):.1f} us, p99 {np.percentile(lat, 99):.1f} us; "
        f"worst-case latency = one control period ({DT * 1e3:.0f} ms at 500 Hz) + compute"
    )
    if "--no-ros" not in sys.argv:
        ros_latency(sim_time=False)
        ros_latency(sim_time=True)
    for task in ("coke_in_cup", "pouring"):
        path = os.path.join(ROOT, "output", f"demo_{task}.json")
        if os.path.exists(path):
            with open(path) as handle:
                d = json.load(handle)
            print(
                f"make demo ({task}): {d['wall_time_s']:.0f} s wall time, success {d['success']}"
            )


def ros_latency(sim_time: bool, samples: int = 100):
    """Object pose -> target through ROS, against a relay peer measured in the same run.

    ``sim_time`` False runs the nodes on the system clock, as on a real arm (sim_node plays the
    arm at real time); True runs them on sim_node's /clock, where a tick waits for the next
    clock message, so the /clock hop adds to the latency.

    The bench publishes ``/tracked_objects`` with the cup moved and records its system-clock
    publish time. The execution node answers with ``/execute_dmp_lfd/goal`` from the tick whose
    target first uses the new goal; ``bench/latency_echo.py`` (a process that republishes each
    message from its callback) answers on ``/bench/echo``. The answers' DDS source timestamps
    (rmw message info, same system clock) give: bench publish -> node publishes the new target,
    bench publish -> echo publishes, and their difference, the time the node itself adds from
    the pose arriving to the new target leaving.
    """
    from dmp_lfd.ros.processes import stop_processes
    from dmp_lfd.ros.ros_isolation import isolate_ros_environment

    isolate_ros_environment()
    import rclpy

    procs = _start_latency_graph(sim_time)
    rclpy.init()
    probe = _LatencyProbe(sim_time)
    client = probe.client
    try:
        assert client.wait_for_servers(30.0, learn=False), "pipeline did not start"
        assert client.execute(task=_latency_task(probe.cup, probe.types))
        probe.spin_for(3.0)
        cpu0, wall0 = [_cpu_seconds(p.pid) for p in procs], time.monotonic()
        delays = [probe.measure(k) for k in range(samples)]
        cpu = [(_cpu_seconds(p.pid) - c) / (time.monotonic() - wall0) for p, c in zip(procs, cpu0)]
        if not client.is_task_complete(0.01):
            client.cancel()
        names = ["sim_node", "relay", *(p.args[2].rsplit(".", 1)[-1] for p in procs[2:])]
        _print_latency(sim_time, samples, [d for d in delays if d is not None], names, cpu)
    finally:
        client.close()
        probe.node.destroy_node()
        rclpy.try_shutdown()
        stop_processes(procs)


def _start_latency_graph(sim_time: bool) -> list:
    """sim_node, the relay peer and the pipeline without the learning node, as processes."""
    from dmp_lfd.ros.pipeline import ros_args, start_pipeline
    from dmp_lfd.ros.processes import start_process

    return [
        start_process(
            [
                sys.executable,
                "-m",
                "sim_bridge.sim_node",
                *ros_args({"robot": "panda", "real_time_factor": 1.0}),
            ],
            os.devnull,
        ),
        start_process([sys.executable, os.path.join(HERE, "latency_echo.py")]),
        *start_pipeline({"use_sim_time": sim_time}, flags=["--no-learn"]),
    ]


def _latency_task(cup, types):
    """A 60 s minimum-jerk line from home to 25 cm above ``cup`` [m], relative to the cup (a task
    message)."""
    from dmp_lfd.io.conversions import task_msg_from_task

    home = np.array([0.39983, 0.0, 0.34873])
    above_cup = np.array([0.0, 0.0, 0.25])
    task = line_task(
        home,
        cup + above_cup,
        60.0,
        "cup",
        above_cup,
        objects={"cup": cup},
        name="bench",
        n_basis=10,
        rate=5.0,
    )
    return task_msg_from_task(task, types)


class _LatencyProbe:
    """The bench's node: publishes the cup's pose, records the node's targets and the echoes.

    ``state["goal"]`` collects ``(source stamp [ns], receive time [ns], position)`` of each
    ``/execute_dmp_lfd/goal``, ``state["echo"]`` ``(source stamp [ns], position)`` of each
    ``/bench/echo``; the cup's pose (``state["cup"]``) is also published every 20 ms.
    """

    def __init__(self, sim_time: bool):
        import rclpy
        from geometry_msgs.msg import PoseStamped
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.parameter import Parameter

        from dmp_lfd.io.conversions import RclpyTypes, pose_msg_from_pose
        from dmp_lfd.ros.client import LfdClient
        from lfd_msgs.msg import SceneObject, TrackedObjects

        node = rclpy.create_node(
            "bench_latency",
            parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, sim_time)],
        )
        self.node = node
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(node)
        self.client = LfdClient(node=node, executor=self.executor)
        self.types = RclpyTypes()
        self.cup = np.array([0.40, 0.15, 0.0])
        self.state = {"cup": self.cup.copy(), "goal": [], "echo": []}
        pub = node.create_publisher(TrackedObjects, "/tracked_objects", 10)

        def publish():
            msg = TrackedObjects()
            msg.header.stamp = node.get_clock().now().to_msg()
            msg.header.frame_id = "world"
            msg.objects = [
                SceneObject(
                    name="cup",
                    pose=pose_msg_from_pose(self.types, self.state["cup"], [1.0, 0, 0, 0]),
                )
            ]
            t_pub = time.time_ns()
            pub.publish(msg)
            return t_pub

        self.publish = publish
        node.create_timer(0.02, publish)
        node.create_subscription(
            PoseStamped,
            "/execute_dmp_lfd/goal",
            lambda m, info: self.state["goal"].append(
                (info["source_timestamp"], time.time_ns(), _position(m))
            ),
            10,
        )
        node.create_subscription(
            PoseStamped,
            "/bench/echo",
            lambda m, info: self.state["echo"].append((info["source_timestamp"], _position(m))),
            10,
        )

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def measure(self, k: int):
        """Move the cup 3 cm (beyond tracking_gate), publish it once and wait up to 1 s.

        Returns
        -------
        tuple of float or None
            Bench publish -> node's target, -> relay's echo, -> the target back at the bench
            [ms]; None when an answer did not come.
        """
        state = self.state
        state["cup"] = self.cup + [0.0, 0.03 * (1 + k % 2), 0.0]
        expect = state["cup"] + [0.0, 0.0, 0.25]
        state["goal"].clear()
        state["echo"].clear()
        t_pub = self.publish()
        deadline = time.monotonic() + 1.0
        answer = echo = None
        while (answer is None or echo is None) and time.monotonic() < deadline:
            self.executor.spin_once(timeout_sec=0.001)
            answer = answer or next(
                (g for g in state["goal"] if np.allclose(g[2], expect, atol=1e-6)), None
            )
            echo = echo or next(
                (e for e in state["echo"] if np.allclose(e[1], state["cup"], atol=1e-9)), None
            )
        self.spin_for(0.1)
        if answer is None or echo is None:
            return None
        return ((answer[0] - t_pub) * 1e-6, (echo[0] - t_pub) * 1e-6, (answer[1] - t_pub) * 1e-6)


def _position(msg):
    p = msg.pose.position
    return np.array([p.x, p.y, p.z])


def _print_latency(sim_time: bool, samples: int, delays: list, names: list, cpu: list) -> None:
    """The latency table of :func:`ros_latency` from the answered ``delays`` [ms]."""
    node_ms, echo_ms, trip_ms = np.array(delays, dtype=float).reshape(-1, 3).T
    own = node_ms - echo_ms

    def stats(v):
        return (
            f"median {np.median(v):6.2f} ms, p90 {np.percentile(v, 90):6.2f} ms, "
            f"max {v.max():6.2f} ms"
        )

    clock = "simulated time (/clock)" if sim_time else "the system clock"
    print(
        f"through ROS at 500 Hz on {clock} ({node_ms.size}/{samples} answered; load "
        f"{os.getloadavg()[0]:.1f}):"
    )
    if node_ms.size == 0:
        print("  no pose was answered (the graph did not come up in time): nothing to measure")
        return
    print(f"  bench publishes pose -> node publishes target {stats(node_ms)}")
    print(f"  bench publishes pose -> relay peer publishes  {stats(echo_ms)}")
    print(
        f"  added by the node (target - relay, per pose)  {stats(own)}  "
        f"(target: one control period, 2 ms; {np.mean(own <= 2.0) * 100:.0f} % within)"
    )
    print(f"  round trip back to the bench                  {stats(trip_ms)}")
    print("  CPU (fraction of a core): " + ", ".join(f"{n} {c:.2f}" for n, c in zip(names, cpu)))


def _cpu_seconds(pid: int) -> float:
    """User + system CPU time [s] a process has used so far (Linux /proc)."""
    with open(f"/proc/{pid}/stat") as handle:
        fields = handle.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


if __name__ == "__main__":
    main()

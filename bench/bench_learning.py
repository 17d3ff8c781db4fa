"""Benchmark of the learning pipeline (run by hand: `make bench`, or python \
bench/bench_learning.py).

A pick-and-pour demonstration of a 7-joint Panda at 1 kHz with 2 objects, 10 s, 60 s and 120 s
long:

- in-process: the whole pipeline (validation, forward kinematics, segmentation, every DMP fit);
  target for 60 s (60,000 samples): median <= 100 ms;
- the service round trip: an rclpy client calls /learn_dmp_lfd of a learn_node subprocess
  (the request prebuilt, the call timed until the response is back); target for 60 s: <= 300 ms.

Prints medians (and min/max) over the repetitions. Needs the workspace environment
(`source scripts/env.sh`); the ROS domain is private to this run.
"""

import argparse
import os
import statistics
import subprocess
import sys
import time

import numpy as np


def _stats(ts):
    ts = np.asarray(ts) * 1e3
    return (
        f"median {np.median(ts):7.1f} ms  (min {ts.min():6.1f}, max {ts.max():6.1f}, n={ts.size})"
    )


def bench_in_process(durations, repeats):
    from dmp_lfd.kinematics.robot_model import RobotModel
    from dmp_lfd.learning import synthetic_demos as sd
    from dmp_lfd.learning.task_learning import learn_task

    robot = RobotModel.from_description("panda", "right_hand")
    cache = {}
    results = {}
    for duration in durations:
        demo = sd.joint_space_demo(robot, duration=duration, rate=1000.0, seed=0).demonstration
        demo.robot_description = "panda"
        learn_task(demo, "bench", robot_models=cache)  # warm-up: kernels and model cache
        ts = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            result = learn_task(demo, "bench", robot_models=cache)
            ts.append(time.perf_counter() - t0)
        results[duration] = ts
        print(
            f"in-process {duration:5.0f} s, {demo.n_samples:6d} samples x "
            f"{len(demo.joint_names)} joints, {len(result.task.segments)} segments: {_stats(ts)}"
        )
    return results


def bench_service(durations, repeats):
    import rclpy

    from dmp_lfd.io.conversions import RclpyTypes, demonstration_msg_from_demonstration
    from dmp_lfd.kinematics.robot_model import RobotModel
    from dmp_lfd.learning import synthetic_demos as sd
    from dmp_lfd.ros.ros_isolation import isolate_ros_environment
    from lfd_msgs.srv import LearnDMPLfD

    isolate_ros_environment()
    node_process = subprocess.Popen(
        [sys.executable, "-m", "dmp_lfd.ros.learn_node"],
        env=dict(os.environ),
        stdout=subprocess.DEVNULL,
        stderr=subprocess.STDOUT,
    )
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("bench_learning_client", context=context)
    from rclpy.executors import SingleThreadedExecutor

    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    results = {}
    try:
        client = node.create_client(LearnDMPLfD, "/learn_dmp_lfd")
        if not client.wait_for_service(timeout_sec=60.0):
            raise RuntimeError("learn_node did not come up")
        robot = RobotModel.from_description("panda", "right_hand")
        types = RclpyTypes()
        for duration in durations:
            demo = sd.joint_space_demo(robot, duration=duration, rate=1000.0, seed=0).demonstration
            demo.robot_description = "panda"
            t0 = time.perf_counter()
            request = LearnDMPLfD.Request(
                demonstration=demonstration_msg_from_demonstration(demo, types),
                task_name="bench",
                save=False,
            )
            build = time.perf_counter() - t0
            ts = []
            for k in range(repeats + 1):
                t0 = time.perf_counter()
                future = client.call_async(request)
                executor.spin_until_future_complete(future, timeout_sec=60.0)
                elapsed = time.perf_counter() - t0
                response = future.result()
                if response is None or not response.success:
                    raise RuntimeError(f"service failed: {response and response.error_msg}")
                if k:  # the first call warms up the node's robot model cache
                    ts.append(elapsed)
            results[duration] = ts
            print(
                f"service    {duration:5.0f} s, {demo.n_samples:6d} samples: {_stats(ts)}  "
                f"[building the request: {1e3 * build:.0f} ms, not timed]"
            )
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)
        node_process.terminate()
        node_process.wait(timeout=10)
    return results


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--durations", type=float, nargs="+", default=[10.0, 60.0, 120.0])
    parser.add_argument("--no-service", action="store_true")
    args = parser.parse_args()
    inproc = bench_in_process(args.durations, args.repeats)
    verdict = []
    if 60.0 in inproc:
        m = statistics.median(inproc[60.0]) * 1e3
        verdict.append(
            f"in-process 60 s: {m:.1f} ms (target 100 ms) {'met' if m <= 100 else 'MISSED'}"
        )
    if not args.no_service:
        service = bench_service(args.durations, args.repeats)
        if 60.0 in service:
            m = statistics.median(service[60.0]) * 1e3
            verdict.append(
                f"service 60 s: {m:.1f} ms (target 300 ms) {'met' if m <= 300 else 'MISSED'}"
            )
    for line in verdict:
        print(line)


if __name__ == "__main__":
    main()

"""Real-time factor of the headless simulation, per arm, with and without the node publishing.

Run: ``source scripts/env.sh && python bench/bench_sim.py [--trials 3] [--seconds 2]``.
Prints medians over the trials, with the 1-minute load average (the machine may be shared).
"node" runs ``sim_node`` in this process as fast as possible (real_time_factor 0) publishing
/joint_states, /gripper_width and /clock at 500 Hz of simulated time and the object poses at
100 Hz, with nobody subscribed.
"""

import argparse
import os
import statistics
import time


def _isolate_dds():
    """Loopback discovery, no static peers, a domain of our own (before rclpy starts)."""
    from dmp_lfd.ros.ros_isolation import isolate_ros_environment

    isolate_ros_environment()


def bench_headless(robot: str, seconds: float) -> float:
    from sim_bridge.simulation import Simulation

    sim = Simulation(robot)
    n = int(round(seconds / sim.timestep))
    sim.step(10)
    start = time.perf_counter()
    sim.step(n)
    return seconds / (time.perf_counter() - start)


def bench_node(robot: str, seconds: float) -> float:
    import rclpy
    from rclpy.parameter import Parameter

    from sim_bridge.sim_node import SimNode

    context = rclpy.Context()
    rclpy.init(context=context)
    node = SimNode(
        context=context,
        parameter_overrides=[
            Parameter("robot", value=robot),
            Parameter("real_time_factor", value=0.0),
            Parameter("joint_state_rate", value=500.0),
        ],
    )
    try:  # the node steps itself in its wait-loop thread
        time.sleep(0.1)
        t_sim0, t0 = node.sim.time, time.perf_counter()
        while node.sim.time - t_sim0 < seconds:
            time.sleep(0.01)
        return (node.sim.time - t_sim0) / (time.perf_counter() - t0)
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--seconds", type=float, default=2.0, help="simulated seconds per trial")
    args = parser.parse_args()
    _isolate_dds()
    print(
        f"{'robot':<6} {'mode':<9} {'median RTF':>10}  "
        f"(trials: {args.trials} x {args.seconds:g} s simulated)"
    )
    for robot in ("ur5e", "panda"):
        for mode, fn in (("headless", bench_headless), ("node", bench_node)):
            values = [fn(robot, args.seconds) for _ in range(args.trials)]
            print(
                f"{robot:<6} {mode:<9} {statistics.median(values):10.1f}  "
                + " ".join(f"{v:.1f}" for v in values)
                + f"  (load average {os.getloadavg()[0]:.2f})"
            )


if __name__ == "__main__":
    main()

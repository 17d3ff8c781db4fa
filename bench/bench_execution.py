#!/usr/bin/env python3
"""Execution costs: one control tick (DMP step + IK) and object-pose-to-target latency.

    python bench/bench_execution.py

1. Control tick on the Panda: ``CartesianDMP.step`` + ``CartesianIK.step`` at 500 Hz along a
   0.3 m, 3 s movement, 20 repetitions; median and p99 of the wall time of a tick.
2. Latency from a new object pose to a new target: the object pose enters
   :class:`~dmp_lfd.execution.TaskExecution` (what the node's /tracked_objects callback does) and
   the next control tick's target already moves towards the new goal. The latency is therefore
   at most one control period plus the tick's compute time; both are printed.
3. ``make demo`` wall time: read from output/demo_<task>.json when a demo has been run.
"""
import json
import os
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
for sub in ("src/dmp_lfd", "src/dmp_core", "src/sim_bridge"):
    sys.path.insert(0, os.path.join(ROOT, sub))

import numpy as np  # noqa: E402
import pinocchio as pin  # noqa: E402
from dmp_core import CartesianDMP  # noqa: E402
from sim_bridge.robots import ROBOTS, model_path  # noqa: E402

from dmp_lfd.execution import ExecutionSegment, TaskExecution  # noqa: E402
from dmp_lfd.ik import CartesianIK  # noqa: E402

DT = 0.002
DOWN = np.array([0.0, 1.0, 0.0, 0.0])


def main():
    info = ROBOTS["panda"]
    ik = CartesianIK(pin.buildModelFromMJCF(model_path("panda")), "tcp", info.arm_joint_names,
                     posture=info.home_configuration)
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
    print(f"control tick (DMP step + IK, Panda, {ticks.size} ticks): median {np.median(ticks):.1f} us, "
          f"p99 {np.percentile(ticks, 99):.1f} us, max {ticks.max():.1f} us")

    # Latency: object update -> next tick's target moves towards the new goal.
    seg = ExecutionSegment(CartesianDMP(n_basis=30).fit(t, path, np.tile(DOWN, (t.size, 1))),
                           reference_object="cup", goal_offset_position=np.array([0, 0, 0.2]),
                           goal_offset_quaternion=DOWN)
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
        # roll back is not possible, so compare goals: the goal must change in the very next tick
        cup = cup + [0.0, 0.0005 * (1 if k % 2 else -1) + 0.002, 0.0]
        a = time.perf_counter()
        ex.update_object("cup", cup, np.array([1.0, 0, 0, 0]), now + DT)
        now += 2 * DT
        cmd = ex.step(now, DT, p0, q0)
        lat.append(time.perf_counter() - a)
        assert np.allclose(ex.goal[0], cup + [0, 0, 0.2]), "goal not updated in the next tick"
        del ref, cmd
    lat = np.array(lat) * 1e6
    print(f"object pose -> new goal in the next tick: always (200/200); compute "
          f"median {np.median(lat):.1f} us, p99 {np.percentile(lat, 99):.1f} us; "
          f"worst-case latency = one control period ({DT * 1e3:.0f} ms at 500 Hz) + compute")
    for task in ("coke_in_cup", "pouring"):
        path = os.path.join(ROOT, "output", f"demo_{task}.json")
        if os.path.exists(path):
            with open(path) as handle:
                d = json.load(handle)
            print(f"make demo ({task}): {d['wall_time_s']:.0f} s wall time, success {d['success']}")


if __name__ == "__main__":
    main()

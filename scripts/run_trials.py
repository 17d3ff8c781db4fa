#!/usr/bin/env python3
"""Randomised trials of the adaptive reproduction, judged by the simulator.

One demonstration per task by the scripted teacher on the UR5e, learned once (the thesis learns
from a single demonstration); then N trials per (task, executing arm), each with

* the can and the cup placed up to +-10 cm (x and y) from the nominal scene,
* the arm's start configuration varied by up to +-0.15 rad a joint around home,
* one object pushed 5-15 cm (over 1 s) in a random horizontal direction at a random moment of a
  randomly chosen segment (for the cup, one whose demonstrated hand path gets more than 15 cm
  from it somewhere; a cup push the hand is too close for all through that segment waits for the
  next segment it may happen in): the cup during a segment that refers to it or holds the can (a
  pouring put-back refers to the can's place, and the cup may still be moved meanwhile), or the
  can while it is approached for its first grasp; only while the tool is more than 15 cm from the
  object's axis, base to rim (a person does not reach into the gripper), at the latest when the
  tool comes within 18 cm of it, and along a path that keeps 12 cm from the other object and,
  for the cup in pouring, from the place the can is put back to (a person moves the cup to a
  free spot, not onto the spot the robot is about to set the can down on; that collision would
  not test the method; while no such path exists the push is tried again every 0.1 s),
* tracking with 1 mm noise, 30 ms latency and 5 % dropouts at 30 Hz (``--noise``, ``--latency``,
  ``--dropout``: a camera gives 5 mm, 100 ms and 20 %).

Success (from the simulator state, ``sim_bridge.judge``): coke_in_cup - the can ends inside the
cup; pouring - the can poured into the cup (tilted past 60 deg with its mouth above the rim, within
3 cm of the opening) and ends upright on the table. The execution runs in this process
(the ROS-free core :func:`sim_bridge.in_process.run_in_simulation` on sim_bridge's Simulation, driving the
:class:`~dmp_lfd.execution.control_loop.ControlLoop` the ``/execute_task`` node drives), so hundreds of trials are feasible on two cores.

    python scripts/run_trials.py --trials 100            # writes output/trials/summary.json + plot
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

NOMINAL = {"coke_in_cup": ((0.45, -0.15), (0.40, 0.15)), "pouring": ((0.45, -0.12), (0.42, 0.14))}
_worker = {}


def learn(task: str, out_dir: str, seed: int = 0):
    from dmp_lfd.kinematics.robots import ROBOTS
    from sim_bridge.teacher import ROLL_AXIS, record_demonstration

    from dmp_lfd.io.bags import read_demonstration
    from dmp_lfd.learning.parameters import SegmentationParameters
    from dmp_lfd.learning.task_learning import learn_task

    bag = os.path.join(out_dir, f"{task}_seed{seed}")
    if not os.path.exists(bag):
        bag, _ = record_demonstration(task, seed, out_dir)
    demo = read_demonstration(bag, "ur5e", "tcp", joint_names=ROBOTS["ur5e"].arm_joint_names)
    return learn_task(demo, task, SegmentationParameters(roll_axis=ROLL_AXIS)).task


def _sample_scene(rng, task):
    can0, cup0 = (np.array(v) for v in NOMINAL[task])
    while True:
        can = can0 + rng.uniform(-0.10, 0.10, 2)
        cup = cup0 + rng.uniform(-0.10, 0.10, 2)
        if np.linalg.norm(can - cup) > 0.16:
            return can, cup


PUSH_CLEARANCE = 0.15  # a person moves an object only while the tool is this far from it [m]


def tool_distance(tool, base, name: str):
    """Distance [m] from tool position(s) ``tool`` (..., 3) to object ``name`` standing at ``base``:
    to the nearest point of its axis, from the base to the rim (``sim_bridge.scene`` sizes)."""
    from sim_bridge.scene import CAN, CUP

    height = {"can": CAN.height, "cup": CUP.height}[name]
    rel = np.asarray(tool, dtype=float) - np.asarray(base, dtype=float)
    along = np.clip(rel[..., 2], 0.0, height)
    return np.sqrt(rel[..., 0] ** 2 + rel[..., 1] ** 2 + (rel[..., 2] - along) ** 2)


def _push_possible(task, index: int, name: str) -> bool:
    """Whether the demonstrated hand path of segment ``index`` gets more than PUSH_CLEARANCE from
    where object ``name`` stood in the demonstration: a push needs that (``on_tick``)."""
    place = np.asarray(task.object_positions)[task.object_names.index(name)]
    positions = task.segments[index].dmp.rollout(0.02)[1]
    return bool(np.any(tool_distance(positions, place, name) > PUSH_CLEARANCE))


def _in_workspace(xy):
    return 0.30 <= xy[0] <= 0.62 and abs(xy[1]) <= 0.32


def run_trial(args):
    """One trial: (task, robot, index, seed, task dict) -> result dict."""
    task_name, robot, index, seed = args
    from dmp_lfd.kinematics.robots import ROBOTS
    from sim_bridge.simulation import Simulation
    from sim_bridge.judge import TaskJudge

    from dmp_lfd.learning.segmentation import GripperAction
    from dmp_lfd.execution.task_execution import ExecutionSettings, segments_from_task
    from sim_bridge.in_process import SimulatedTracker, run_in_simulation

    key = (robot,)
    if key not in _worker:
        _worker[key] = Simulation(robot)
    sim = _worker[key]
    task = _worker["tasks"][task_name]
    rng = np.random.default_rng(seed)
    can, cup = _sample_scene(rng, task_name)
    home = np.array(ROBOTS[robot].home_configuration)
    start_q = home + rng.uniform(-0.15, 0.15, home.size)
    unit = np.array([1.0, 0.0, 0.0, 0.0])
    sim.reset(object_poses={"can": (np.r_[can, 0.0], unit), "cup": (np.r_[cup, 0.0], unit)},
              arm_configuration=start_q, seed=seed)
    segments = segments_from_task(task)
    # The cup while a segment refers to it or holds the can, or the can while it is approached for
    # its first grasp.
    first_grasp = next((i for i, s in enumerate(task.segments)
                        if s.reference_object == "can" and s.gripper_action == GripperAction.GRASP),
                       None)
    # Cup pushes only in segments whose demonstrated hand path gets more than PUSH_CLEARANCE from
    # the cup somewhere: in the others (the pour, a carry that starts next to the cup) it never
    # could. The can's approach starts high above it.
    candidates = [i for i, s in enumerate(task.segments)
                  if (s.reference_object == "cup" or s.held_object == "can")
                  and _push_possible(task, i, "cup")]
    if first_grasp is not None:
        candidates.append(first_grasp)
    k = int(rng.choice(candidates))
    moved = "can" if k == first_grasp else "cup"
    # A cup push that finds the hand too close all through segment k (the pour keeps the can over
    # the cup) waits for the next segment the cup may be moved in.
    later = [i for i in candidates if i > k and moved == "cup"]
    distance = float(rng.uniform(0.05, 0.15))
    at_phase = float(rng.uniform(0.2, 0.95))
    push = {"done": False, "segment": k, "object": moved, "distance": distance}
    judge = TaskJudge(task_name)
    # A task that puts the can back where it was grasped (pouring) will occupy that spot again;
    # only one object is pushed per trial, so when it is the cup, that spot is the can's start.
    puts_back = any(s.reference_object and s.reference_object == s.held_object
                    for s in task.segments)
    reserved = [can] if puts_back and moved == "cup" else []

    def clear_path(a, b, others):
        """The pushed object's straight path keeps 12 cm from the centre of every other object
        and reserved place."""
        d = b - a
        for other in others:
            u = np.clip(np.dot(other - a, d) / max(np.dot(d, d), 1e-12), 0.0, 1.0)
            if np.linalg.norm(a + u * d - other) <= 0.12:
                return False
        return True

    def on_tick(s, execution, cmd):
        # A person moves the object while the arm is on its way, never out of the gripper's hands:
        # only while the tool is more than PUSH_CLEARANCE from it.
        if not push["done"] and (execution.index == k or execution.index in later):
            poses = s.object_poses()
            p, q = poses[moved]
            reach = tool_distance(s.end_effector_pose()[0], p, moved)
            # Due at the drawn moment, or before it when the tool is about to come too close.
            due = execution.index != k or cmd.phase < at_phase or reach < PUSH_CLEARANCE + 0.03
            if due and reach > PUSH_CLEARANCE and s.time >= push.get("retry_at", 0.0):
                other = poses["cup" if moved == "can" else "can"][0][:2]
                for _ in range(50):
                    angle = rng.uniform(0, 2 * math.pi)
                    target = p[:2] + distance * np.array([math.cos(angle), math.sin(angle)])
                    if _in_workspace(target) and clear_path(p[:2], target, [other] + reserved):
                        s.move_object(moved, np.r_[target, p[2]], q, duration=1.0)
                        push.update(done=True, time=s.time, direction=float(angle),
                                    segment=execution.index)
                        break
                else:  # try again in 0.1 s: the objects and the tool move meanwhile
                    push.update(retry_at=s.time + 0.1, missed="no free path for the push")
        judge.observe(s.object_poses())

    tracker = SimulatedTracker(rate=30.0, seed=seed, **_worker["tracking"])
    t0 = time.perf_counter()
    settings = ExecutionSettings(symmetric_objects=("can", "cup"))
    frames = _worker.get("frames")
    run = run_in_simulation(sim, segments, tracker=tracker, on_tick=on_tick, max_time=90.0,
                            settle_after=1.0, settings=settings,
                            frame_every=0.25 if frames is not None else 0.0)
    if frames is not None:
        frames.extend(run.frames)
    wall = time.perf_counter() - t0
    final = sim.object_poses()
    success, judged = judge.verdict(final)
    judged["can_end"] = final["can"][0].round(3).tolist()
    r = run.result
    return dict(task=task_name, robot=robot, trial=index, seed=seed, success=success,
                execution_success=bool(r.success), error_code=r.error_code.name,
                error_msg=r.error_msg, segments_completed=r.segments_completed,
                goal_updates=r.goal_updates, sim_time=round(r.duration, 2), wall_time=round(wall, 2),
                can_start=can.round(3).tolist(), cup_start=cup.round(3).tolist(),
                start_offset_max=float(np.abs(start_q - home).max()),
                pushed=push["object"] if push.get("time") else "", push_distance=round(distance, 3),
                push_missed="" if push.get("time") else push.get(
                    "missed", f"the tool stayed within {PUSH_CLEARANCE * 100:.0f} cm"),
                push_segment=push["segment"], push_time=round(push.get("time", -1.0), 2), **judged)


def _init_worker(tasks, tracking):
    _worker["tasks"] = tasks
    _worker["tracking"] = tracking


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--trials", type=int, default=100, help="trials per task on the Panda")
    parser.add_argument("--ur5e-trials", type=int, default=20,
                        help="trials per task on the UR5e (same-arm reproduction)")
    parser.add_argument("--tasks", nargs="+", default=["coke_in_cup", "pouring"])
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--output", default=os.path.join(ROOT, "output", "trials"))
    parser.add_argument("--noise", type=float, default=0.001,
                        help="standard deviation of the tracked positions' noise [m]")
    parser.add_argument("--latency", type=float, default=0.03, help="tracking latency [s]")
    parser.add_argument("--dropout", type=float, default=0.05,
                        help="probability that a tracked observation is lost")
    parser.add_argument("--replay", nargs=3, metavar=("TASK", "ROBOT", "SEED"),
                        help="run one trial again and write a GIF of it")
    args = parser.parse_args(argv)
    tracking = dict(noise=args.noise, latency=args.latency, dropout=args.dropout)
    if args.replay:
        name, robot, seed = args.replay[0], args.replay[1], int(args.replay[2])
        _init_worker({name: learn(name, os.path.join(args.output, "demos"))}, tracking)
        _worker["frames"] = []
        res = run_trial((name, robot, 0, seed))
        print(json.dumps(res, indent=1))
        from sim_bridge.render import save_gif
        print(save_gif(_worker["frames"], os.path.join(args.output, f"replay_{name}_{robot}_{seed}.gif"), fps=8))
        return 0
    os.makedirs(args.output, exist_ok=True)
    t0 = time.perf_counter()
    tasks = {name: learn(name, os.path.join(args.output, "demos")) for name in args.tasks}
    print(f"learned {', '.join(f'{n}: {len(t.segments)} segments' for n, t in tasks.items())} "
          f"in {time.perf_counter() - t0:.0f} s", flush=True)
    jobs = []
    for name in args.tasks:
        for robot, n in (("panda", args.trials), ("ur5e", args.ur5e_trials)):
            jobs += [(name, robot, i, args.seed + 7919 * i + (0 if robot == "panda" else 1))
                     for i in range(n)]
    results = []
    if args.workers > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(args.workers, initializer=_init_worker,
                                                 initargs=(tasks, tracking)) as pool:
            for i, res in enumerate(pool.imap_unordered(run_trial, jobs)):
                results.append(res)
                if (i + 1) % 20 == 0:
                    print(f"{i + 1}/{len(jobs)} trials", flush=True)
    else:
        _init_worker(tasks, tracking)
        for job in jobs:
            results.append(run_trial(job))
    summary = {}
    for name in args.tasks:
        for robot in ("panda", "ur5e"):
            rs = [r for r in results if r["task"] == name and r["robot"] == robot]
            if not rs:
                continue
            ok = sum(r["success"] for r in rs)
            failures = {}
            for r in rs:
                if not r["success"]:
                    failures[r["error_code"]] = failures.get(r["error_code"], 0) + 1
            summary[f"{name}/ur5e_demo->{robot}"] = dict(
                trials=len(rs), successes=ok, success_rate=round(ok / len(rs), 4),
                failures_by_code=failures,
                mean_goal_updates=round(float(np.mean([r["goal_updates"] for r in rs])), 1))
    out = dict(summary=summary, wall_time_s=round(time.perf_counter() - t0, 1),
               settings=vars(args), trials=sorted(results, key=lambda r: (r["task"], r["robot"], r["trial"])))
    path = os.path.join(args.output, "summary.json")
    with open(path, "w") as handle:
        json.dump(out, handle, indent=1)
    for k, v in summary.items():
        print(f"{k:32s} {v['successes']:4d}/{v['trials']:<4d} = {100 * v['success_rate']:5.1f} %  "
              f"failures {v['failures_by_code']}")
    print(f"wrote {path} ({out['wall_time_s']:.0f} s)")
    _plot(summary, os.path.join(args.output, "success_rates.png"))
    return 0


def _plot(summary, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(summary)
    rates = [100 * summary[n]["success_rate"] for n in names]
    fig, ax = plt.subplots(figsize=(7, 3.2))
    bars = ax.barh(names, rates, color="tab:green")
    for bar, n in zip(bars, names):
        ax.text(bar.get_width() + 0.5, bar.get_y() + bar.get_height() / 2,
                f"{summary[n]['successes']}/{summary[n]['trials']}", va="center", fontsize=8)
    ax.axvline(95, color="k", lw=0.8, ls="--")
    ax.set_xlim(0, 110)
    ax.set_xlabel("success [%] (simulator judged)")
    ax.set_title("Adaptive reproduction with a moved object")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())

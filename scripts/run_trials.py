#!/usr/bin/env python3
"""Randomised trials of the adaptive reproduction, judged by the simulator.

One demonstration per task kind (:mod:`sim_bridge.tasks`) by the scripted teacher on the UR5e,
learned once (the thesis learns from a single demonstration); then N trials per (task, executing
arm), each with
* every object placed up to +-10 cm (x and y) from the nominal scene, at least the kind's
  separation apart, and an object whose orientation matters turned within its start range
  (the box +-45 deg, the blocks, the bar and the tray any way),
* the arm's start configuration varied by up to +-0.15 rad a joint around home,
* one object pushed 5-15 cm (over 1 s) in a random horizontal direction, and turned up to
  +-30 deg if its orientation matters, at a random moment of a randomly chosen segment (one whose
  demonstrated hand path gets more than 15 cm from it somewhere; a push the hand is too close for
  all through that segment waits for the next segment it may happen in): an object that is never
  grasped during a segment that refers to it or carries another object, or a grasped object
  while it is approached for its first grasp; only while the tool is more than 15 cm from it
  (a person does not reach into the gripper), at the latest when the tool comes within 18 cm of
  it, and along a path that keeps 12 cm from the other objects and from the place an object is
  put back to (a person moves the cup to a free spot, not onto the spot the robot is about to set
  the can down on; that collision would not test the method; while no such path exists the push
  is tried again every 0.1 s),
* tracking with 1 mm noise, 30 ms latency and 5 % dropouts at 30 Hz (``--noise``, ``--latency``,
  ``--dropout``: a camera gives 5 mm, 100 ms and 20 %).
Success is judged from the simulator state (``sim_bridge.judge``, the facts each kind names):
coke_in_cup - the can ends inside the cup; pouring - the can poured into the cup (tilted past
60 deg with its mouth above the rim, within 3 cm of the opening) and ends upright on the table;
stack - the block rests on the other block; box - the can stands inside the box; side_grasp - the
bar lies inside the tray; sequence - the can poured into the cup and ends upright on the tray.
A failure is reported by its execution error code, or by the judged facts that are false.
The scenarios are :mod:`sim_bridge.trials`. By default a trial runs in this process
(:func:`sim_bridge.in_process.run_in_simulation`, which drives the
:class:`~dmp_lfd.execution.control_loop.ControlLoop` that ``execute_node`` drives), so hundreds of
trials are feasible on two cores; ``--through-ros`` runs the same scenarios through the real
processes and the ``/execute_task`` action (:mod:`sim_bridge.graph_trials`), about one trial per
30 s of wall time.

    python scripts/run_trials.py --trials 100            # writes output/trials/summary.json + plot
    python scripts/run_trials.py --trials 20 --ur5e-trials 20 --through-ros   # summary_ros.json
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time

import numpy as np

from sim_bridge.tasks import TASKS
from sim_bridge.teacher import learned_task
from sim_bridge.trials import DEFAULT_TRACKING

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

_worker = {}


def run_trial(args):
    """One in-process trial: (task, robot, index, seed) -> result dict."""
    from sim_bridge.scene import SceneConfig
    from sim_bridge.simulation import Simulation
    from sim_bridge.tasks import task_kind
    from sim_bridge.trials import run_in_process, sample_scenario

    task_name, robot, index, seed = args
    if (robot, task_name) not in _worker:
        kind = task_kind(task_name)
        scene = SceneConfig(objects=dict(kind.objects), placements=dict(kind.placements))
        _worker[(robot, task_name)] = Simulation(robot, scene=scene)
    task = _worker["tasks"][task_name]
    scenario = sample_scenario(task, task_name, robot, seed)
    sim = _worker[(robot, task_name)]
    return run_in_process(
        task,
        scenario,
        sim,
        _worker["tracking"],
        index,
        frames=_worker.get("frames"),
        overrides=_worker.get("overrides"),
    )


def run_graph_trials(jobs, tasks, tracking, output):
    """The jobs through the ROS graph, one arm's processes at a time (see
    sim_bridge.graph_trials)."""
    import tempfile

    from dmp_lfd.io.bags import write_task
    from sim_bridge.graph_trials import GraphTrials
    from sim_bridge.trials import sample_scenario

    task_dir = tempfile.mkdtemp(prefix="trial_tasks_")
    bags = {name: write_task(task, os.path.join(task_dir, name)) for name, task in tasks.items()}
    results = []
    for robot, task_name in ((r, t) for r in ("panda", "ur5e") for t in tasks):
        mine = [job for job in jobs if job[1] == robot and job[0] == task_name]
        if not mine:
            continue
        logs = os.path.join(output, "graph_logs", task_name)
        graph = GraphTrials(robot, task_name, task_dir, tracking, logs)
        try:
            for k, (name, _, index, seed) in enumerate(mine):
                scenario = sample_scenario(tasks[name], name, robot, seed)
                results.append(graph.run(scenario, bags[name], index))
                r = results[-1]
                print(
                    f"{robot} {name} {k + 1}/{len(mine)}: {'ok  ' if r['success'] else 'FAIL'} "
                    f"{r['error_code']} {r['error_msg'][:70]}",
                    flush=True,
                )
        finally:
            graph.close()
    return results


def _init_worker(tasks, tracking, overrides=None):
    _worker["tasks"] = tasks
    _worker["tracking"] = tracking
    _worker["overrides"] = overrides or {}


def execution_overrides(assignments) -> dict:
    """``--set NAME=VALUE`` as ExecutionSettings field values (a list field comma-separated,
    empty for none; a boolean true or false); ``SystemExit`` naming the problem for an unknown
    field or a value outside the field's spec."""
    from dmp_lfd.execution import ExecutionSettings
    from dmp_lfd.settings import specs

    known = {s.name: s for s in specs(ExecutionSettings)}
    out = {}
    for assignment in assignments or ():
        name, _, text = assignment.partition("=")
        if name not in known:
            raise SystemExit(f"--set: no execution setting {name!r}; known: {sorted(known)}")
        s = known[name]
        try:
            value = s.value_from_text(text)
            s.check(value)
        except ValueError as err:
            raise SystemExit(f"--set {assignment}: {err}") from None
        out[name] = value
    return out


#: Options of the tracking imperfections (defaults: sim_bridge.trials.DEFAULT_TRACKING).
TRACKING_OPTIONS = (
    ("noise", "standard deviation of the tracked positions' noise [m]"),
    ("latency", "tracking latency [s]"),
    ("dropout", "probability that a tracked observation is lost"),
)


def _parse_args(argv):
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--trials", type=int, default=100, help="trials per task on the Panda")
    parser.add_argument(
        "--ur5e-trials",
        type=int,
        default=20,
        help="trials per task on the UR5e (same-arm reproduction)",
    )
    parser.add_argument("--tasks", nargs="+", choices=TASKS, default=list(TASKS))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=1000)
    parser.add_argument("--output", default=os.path.join(ROOT, "output", "trials"))
    for name, meaning in TRACKING_OPTIONS:
        parser.add_argument(f"--{name}", type=float, default=DEFAULT_TRACKING[name], help=meaning)
    parser.add_argument(
        "--set",
        action="append",
        metavar="NAME=VALUE",
        help="an execution setting for every in-process trial (repeatable), e.g. "
        "half_turn_objects= (none) to measure without it",
    )
    parser.add_argument(
        "--through-ros",
        action="store_true",
        help="run the trials through the ROS graph (sim_node, track_object, the "
        "controller and execute_node, via the action) instead of in-process",
    )
    parser.add_argument(
        "--replay",
        nargs=3,
        metavar=("TASK", "ROBOT", "SEED"),
        help="run one trial again and write a GIF of it",
    )
    return parser.parse_args(argv)


def _replay(args, tracking, overrides) -> int:
    """Run one trial again (``--replay TASK ROBOT SEED``) and write a GIF of it."""
    name, robot, seed = args.replay[0], args.replay[1], int(args.replay[2])
    task = learned_task(name, os.path.join(args.output, "demos"))
    _init_worker({name: task}, tracking, overrides)
    _worker["frames"] = []
    res = run_trial((name, robot, 0, seed))
    print(json.dumps(res, indent=1))
    from sim_bridge.render import save_gif

    print(
        save_gif(
            _worker["frames"],
            os.path.join(args.output, f"replay_{name}_{robot}_{seed}.gif"),
            fps=8,
        )
    )
    return 0


def main(argv=None) -> int:
    args = _parse_args(argv)
    tracking = dict(noise=args.noise, latency=args.latency, dropout=args.dropout)
    overrides = execution_overrides(args.set)
    if args.through_ros and overrides:
        raise SystemExit("--set applies to in-process trials; set the node's parameters instead")
    if args.replay:
        return _replay(args, tracking, overrides)
    os.makedirs(args.output, exist_ok=True)
    t0 = time.perf_counter()
    tasks = {name: learned_task(name, os.path.join(args.output, "demos")) for name in args.tasks}
    print(
        f"learned {', '.join(f'{n}: {len(t.segments)} segments' for n, t in tasks.items())} "
        f"in {time.perf_counter() - t0:.0f} s",
        flush=True,
    )
    jobs = []
    for name in args.tasks:
        for robot, n in (("panda", args.trials), ("ur5e", args.ur5e_trials)):
            jobs += [
                (name, robot, i, args.seed + 7919 * i + (0 if robot == "panda" else 1))
                for i in range(n)
            ]
    results = []
    if args.through_ros:
        results = run_graph_trials(jobs, tasks, tracking, args.output)
    elif args.workers > 1:
        import multiprocessing as mp

        with mp.get_context("fork").Pool(
            args.workers, initializer=_init_worker, initargs=(tasks, tracking, overrides)
        ) as pool:
            for i, res in enumerate(pool.imap_unordered(run_trial, jobs)):
                results.append(res)
                if (i + 1) % 20 == 0:
                    print(f"{i + 1}/{len(jobs)} trials", flush=True)
    else:
        _init_worker(tasks, tracking, overrides)
        for job in jobs:
            results.append(run_trial(job))
    summary = _summarise(results, args.tasks)
    out = dict(
        summary=summary,
        wall_time_s=round(time.perf_counter() - t0, 1),
        settings=vars(args),
        trials=sorted(results, key=lambda r: (r["task"], r["robot"], r["trial"])),
    )
    path = os.path.join(args.output, "summary_ros.json" if args.through_ros else "summary.json")
    with open(path, "w") as handle:
        json.dump(out, handle, indent=1)
    for k, v in summary.items():
        print(
            f"{k:32s} {v['successes']:4d}/{v['trials']:<4d} = {100 * v['success_rate']:5.1f} %  "
            f"failures {v['failures']}"
        )
    print(f"wrote {path} ({out['wall_time_s']:.0f} s)")
    if not args.through_ros:
        _plot(summary, os.path.join(args.output, "success_rates.png"))
    return 0


def _summarise(results, task_names) -> dict:
    """Success rate, failure reasons and goal updates per (task, executing arm)."""
    summary = {}
    for name in task_names:
        for robot in ("panda", "ur5e"):
            rs = [r for r in results if r["task"] == name and r["robot"] == robot]
            if not rs:
                continue
            ok = sum(r["success"] for r in rs)
            failures = {}
            for r in rs:
                if not r["success"]:
                    failures[r["failure"]] = failures.get(r["failure"], 0) + 1
            summary[f"{name}/ur5e_demo->{robot}"] = dict(
                trials=len(rs),
                successes=ok,
                success_rate=round(ok / len(rs), 4),
                failures=failures,
                mean_goal_updates=round(float(np.mean([r["goal_updates"] for r in rs])), 1),
            )
    return summary


def _plot(summary, path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(summary)
    rates = [100 * summary[n]["success_rate"] for n in names]
    fig, ax = plt.subplots(figsize=(7, 1.2 + 0.3 * len(names)))
    bars = ax.barh(names, rates, color="tab:green")
    for bar, n in zip(bars, names):
        ax.text(
            bar.get_width() + 0.5,
            bar.get_y() + bar.get_height() / 2,
            f"{summary[n]['successes']}/{summary[n]['trials']}",
            va="center",
            fontsize=8,
        )
    ax.axvline(95, color="k", lw=0.8, ls="--")
    ax.set_xlim(0, 110)
    ax.set_xlabel("success [%] (simulator judged)")
    ax.set_title("Adaptive reproduction with a moved object")
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    print(f"wrote {path}")


if __name__ == "__main__":
    sys.exit(main())

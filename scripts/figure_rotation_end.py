#!/usr/bin/env python3
"""``docs/rotation_end_events.png``: one demonstration of the ``sequence`` kind (pour from the can
into the cup, then set the can down on the tray) learned with and without ``rotation_end_events``
(:class:`dmp_lfd.learning.parameters.SegmentationParameters`), and one randomised trial of each
on the same scenario (the tray turned): the tool's roll since the grasp (the pour is a roll about
the tool's x axis), and how far the can has moved in the grasp since it was picked up.

Without the rule the roll back and the carry to the turned tray are one segment, and the tool
rolls on past upright on the way; the can slides in the grasp.

    python scripts/figure_rotation_end.py                # UR5e, trial seed 64353
    python scripts/figure_rotation_end.py --robot panda --seed 1001
"""

from __future__ import annotations

import argparse
import os

import numpy as np
from scipy.spatial.transform import Rotation

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)
TASK = "sequence"


def _run(task, robot: str, seed: int) -> tuple[dict, np.ndarray]:
    """One in-process trial of ``task``; returns its record and rows (time [s], roll about the
    tool's x axis since the grasp [deg], can moved in the grasp [mm]; nan when not held)."""
    from sim_bridge.scene import SceneConfig
    from sim_bridge.simulation import Simulation
    from sim_bridge.tasks import task_kind
    from sim_bridge.trials import DEFAULT_TRACKING, run_in_process, sample_scenario

    kind = task_kind(TASK)
    sim = Simulation(robot, scene=SceneConfig(dict(kind.objects), dict(kind.placements)))
    scenario = sample_scenario(task, TASK, robot, seed)
    rows, grasp = [], {}

    def observe(s, execution):
        p, q = s.end_effector_pose()
        hand = Rotation.from_quat(q, scalar_first=True)
        in_hand = hand.inv().apply(s.object_poses()["can"][0] - p)
        held = task.segments[execution.index].held_object == "can"
        if held and "at" not in grasp:
            grasp["at"], grasp["hand"] = in_hand, hand
        if not held:
            rows.append((s.time, np.nan, np.nan))
            return
        roll = np.degrees((grasp["hand"].inv() * hand).as_rotvec()[0])
        rows.append((s.time, roll, np.linalg.norm(in_hand - grasp["at"]) * 1e3))

    record = run_in_process(task, scenario, sim, DEFAULT_TRACKING, observe=observe)
    return record, np.array(rows)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    parser.add_argument("--robot", default="ur5e", choices=("ur5e", "panda"))
    parser.add_argument("--seed", type=int, default=64353, help="the trial's scenario seed")
    parser.add_argument("--demos", default=os.path.join(ROOT, "output", "trials", "demos"))
    parser.add_argument("--output", default=os.path.join(ROOT, "docs", "rotation_end_events.png"))
    args = parser.parse_args(argv)
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from sim_bridge.teacher import learned_task

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    for rule, colour in ((False, "tab:red"), (True, "tab:blue")):
        task = learned_task(TASK, args.demos, rotation_end_events=rule)
        record, rows = _run(task, args.robot, args.seed)
        outcome = "success" if record["success"] else record["failure"]
        label = f"rotation_end_events={rule}: {len(task.segments)} segments, {outcome}"
        roll = rows[:, 1]
        print(
            label,
            f"roll {np.nanmin(roll):.0f} to {np.nanmax(roll):.0f} deg,",
            f"can moved up to {np.nanmax(rows[:, 2]):.0f} mm in the grasp",
            flush=True,
        )
        top.plot(rows[:, 0], rows[:, 1], color=colour, label=label)
        bottom.plot(rows[:, 0], rows[:, 2], color=colour)
    top.set_ylabel("roll since the grasp [deg]")
    bottom.set_ylabel("can moved in the grasp [mm]")
    bottom.set_ylim(0.0, 60.0)  # a dropped can leaves the plot
    bottom.set_xlabel("time [s]")
    top.legend(loc="upper left", fontsize=8)
    top.set_title(f"{TASK} on the {args.robot}, trial seed {args.seed}: the pour, then the tray")
    fig.tight_layout()
    os.makedirs(os.path.dirname(os.path.abspath(args.output)), exist_ok=True)
    fig.savefig(args.output, dpi=90)
    print(args.output)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())

"""``learn_cli``: demonstration bag -> task bag (and figures), without a running ROS graph.

    learn_cli DEMO_BAG --robot ur5e --ee-frame tcp --out DIR --name NAME [--figures DIR]
    plot_segmentation DEMO_BAG --robot ur5e --ee-frame tcp --figures DIR

The demonstration bag is what ``ros2 bag record`` writes (MCAP or sqlite3, any compression);
where each signal is in it is said by the demonstration source options (``--joint-states-topic``,
``--arm-joints``, ``--gripper-topic`` or ``--gripper-joint`` with ``--gripper-mapping``,
``--objects-source`` with ``--objects-topic``, ``--object-frames`` or ``--object-topics``,
``--base-frame``; :class:`~dmp_lfd.io.sources.DemonstrationSources`), whose default is the
project's three topics ``/joint_states``, ``/gripper_width`` and ``/tracked_objects``. List
options take comma-separated values (``--object-frames can=can_tag,cup=cup_tag``). The task bag
is an MCAP rosbag2 bag with one ``lfd_msgs/DMPLfDTask``.
Segmentation parameters (thesis Table 4.1, ``--roll-axis``, ``--no-put-back-reference``,
``--no-rotation-end-events``), the
DMP settings (``--n-basis``, ``--formulation``) and the demonstration limits (``--max-samples``,
``--min-sample-spacing``, ``--max-duration``, ``--max-joints``, ``--max-objects``,
``--max-gripper-width``) are options named like the node's parameters, made from the same
schema (:mod:`dmp_lfd.settings`); ``--robot`` may be any readable file. An existing task bag
is replaced only with ``--overwrite``.
Exit status: 0 on success, 2 on bad input (a bag that cannot be read, missing topics, a learning
error; one line naming the problem), 1 otherwise.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

from dmp_lfd.errors import LearningError
from dmp_lfd.io import bags
from dmp_lfd.io.demonstration_reader import read_demonstration
from dmp_lfd.io.sources import DemonstrationSources
from dmp_lfd.kinematics.robots import builtin_robot
from dmp_lfd.learning.parameters import (
    DEMONSTRATION_LIMIT_NAMES,
    DmpSettings,
    LearningLimits,
    SegmentationParameters,
)
from dmp_lfd.learning.segmentation import EventKind, GripperAction
from dmp_lfd.learning.task_learning import (
    chain_joint_names,
    check_task_bag_free,
    learn_task,
    robot_model,
)
from dmp_lfd.settings import Spec, specs

_SEGMENTATION = specs(SegmentationParameters)
_DMP = specs(DmpSettings)
_SOURCES = specs(DemonstrationSources)
_DEMONSTRATION_LIMITS = [s for s in specs(LearningLimits) if s.name in DEMONSTRATION_LIMIT_NAMES]


def _add_option(p: argparse.ArgumentParser, s: Spec) -> None:
    """The option of one spec: ``--name-with-dashes`` (``--no-...`` for a true boolean)."""
    flag = "--" + s.name.replace("_", "-")
    description = s.description.replace("%", "%%")  # argparse %-formats help texts
    if s.type in (tuple[str, ...], tuple[float, ...]):
        p.add_argument(
            flag,
            type=s.value_from_text,
            default=s.default,
            help=f"{description} (comma-separated).",
        )
        return
    if s.type is bool:
        p.add_argument(
            ("--no-" + flag[2:]) if s.default else flag,
            dest=s.name,
            action="store_false" if s.default else "store_true",
            help=f"{s.name} {str(not s.default).lower()}: {description}",
        )
        return
    unit = "" if s.unit in ("", "1") else s.unit
    text = description if description.endswith(".") else description + "."
    p.add_argument(
        flag,
        type=s.type,
        default=s.default,
        choices=s.choices,
        metavar=unit.upper().replace("/", "_") or None,
        help=f"{text} Default {s.default}{' ' + unit if unit else ''}.",
    )


def _parser(figures_only: bool) -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="plot_segmentation" if figures_only else "learn_cli",
        description="Render the segmentation figures of a demonstration bag."
        if figures_only
        else "Learn a DMP task from a recorded demonstration bag and save it as a task bag.",
    )
    p.add_argument("bag", help="demonstration bag directory (MCAP or sqlite3)")
    p.add_argument("--robot", default="", help="URDF/MJCF path or robot name (e.g. ur5e, panda)")
    p.add_argument("--ee-frame", default="", help="end-effector frame of the robot description")
    if not figures_only:
        p.add_argument("--out", required=True, help="directory for the task bag")
        p.add_argument("--name", default="", help="task name (default: the bag's name)")
        p.add_argument(
            "--overwrite",
            action="store_true",
            help="replace an existing task bag of that name in --out",
        )
    p.add_argument(
        "--figures",
        default="",
        required=figures_only,
        help="directory for the segmentation figures (PNG)",
    )
    for s in (*_SOURCES, *_SEGMENTATION, *_DMP, *_DEMONSTRATION_LIMITS):
        _add_option(p, s)
    return p


def _bag_name(path: str) -> str:
    """A bag's name: its directory's, also when given one of its storage files."""
    path = os.path.normpath(path)
    return os.path.basename(os.path.dirname(path) if os.path.isfile(path) else path)


def run(argv=None, figures_only: bool = False) -> int:
    args = _parser(figures_only).parse_args(argv)
    name = "" if figures_only else (args.name or _bag_name(args.bag))
    params = SegmentationParameters(**{s.name: getattr(args, s.name) for s in _SEGMENTATION})
    dmp = DmpSettings(**{s.name: getattr(args, s.name) for s in _DMP})
    limits = LearningLimits(**{s.name: getattr(args, s.name) for s in _DEMONSTRATION_LIMITS})
    sources = DemonstrationSources(**{s.name: getattr(args, s.name) for s in _SOURCES})
    out_path = "" if figures_only else os.path.join(args.out, name)
    try:
        if out_path:
            check_task_bag_free(out_path, args.overwrite)  # before the work
        t0 = time.perf_counter()
        models, chain = {}, None
        if args.robot:
            chain = chain_joint_names(robot_model(args.robot, args.ee_frame, models, limits))
        demo = read_demonstration(
            args.bag,
            args.robot,
            args.ee_frame,
            sources,
            joint_names=chain,
            robot=builtin_robot(args.robot),
            log=lambda line: print(f"warning: {line}", file=sys.stderr),
        )
        t1 = time.perf_counter()
        result = learn_task(
            demo, name or "segmentation", params, dmp, robot_models=models, limits=limits
        )
        t2 = time.perf_counter()
    except LearningError as exc:
        print(f"error {exc.code.name} ({int(exc.code)}): {exc}", file=sys.stderr)
        return 2
    print(
        f"{demo.n_samples} samples, {demo.t[-1]:.2f} s, objects {demo.object_names}; "
        f"read {t1 - t0:.2f} s, learned {1e3 * (t2 - t1):.0f} ms"
    )
    for k, s in enumerate(result.task.segments):
        action = {GripperAction.GRASP: "grasp", GripperAction.RELEASE: "release"}.get(
            s.gripper_action, "-"
        )
        print(
            f"  segment {k + 1}: {s.start_time:7.3f} -> {s.end_time:7.3f} s  "
            f"{EventKind(s.event_kind).name.lower():9s} gripper {action:7s} "
            f"reference {s.reference_object or '-':8s} held {s.held_object or '-'}"
        )
    if out_path:
        os.makedirs(args.out, exist_ok=True)
        path = bags.write_task(result.task, out_path, overwrite=args.overwrite)
        print(f"task bag: {path}")
    if args.figures:
        from dmp_lfd.learning.figures import render_segmentation_figures

        for path in render_segmentation_figures(result, args.figures, name or _bag_name(args.bag)):
            print(f"figure: {path}")
    return 0


def main(argv=None) -> None:
    sys.exit(run(argv))


def plot_main(argv=None) -> None:
    sys.exit(run(argv, figures_only=True))


if __name__ == "__main__":
    main()

"""Benchmark of reading a demonstration bag (run by hand: python bench/bench_bag_reading.py).

A 60 s, 1 kHz demonstration of a 7-joint Panda (about 120,000 messages: ``/joint_states`` and
``/gripper_width`` at 1 kHz, ``/tracked_objects`` at 30 Hz), written as Jazzy's recorder writes it
(MCAP; also zstd chunks and sqlite3), then:

- ``read_demonstration`` (what ``learn_cli`` and ``learn_node`` run); target: median <= 0.3 s
  from MCAP;
- the peer, measured in the same run: rosbags' ``AnyReader`` with a per-message
  ``deserialize`` of the same topics (how bags were read before); target: ours >= 10x faster;
- bag -> saved task bag end to end (``learn_cli``: robot model, read, learn, write); target:
  median <= 0.5 s.

Prints medians (and min/max) over the repetitions. Needs the workspace environment
(``source scripts/env.sh``).
"""

import argparse
import statistics
import tempfile
from pathlib import Path

import numpy as np
from timing import wall_times


def _stats(ts):
    ts = np.asarray(ts) * 1e3
    return (
        f"median {np.median(ts):7.1f} ms  (min {ts.min():6.1f}, max {ts.max():6.1f}, n={ts.size})"
    )


def _write_bags(directory: Path, duration: float):
    """The demonstration and its bags: name -> path."""
    from dmp_lfd.io.bags import write_demonstration
    from dmp_lfd.kinematics.robot_model import RobotModel
    from dmp_lfd.learning import synthetic_demos as sd

    robot = RobotModel.from_description("panda", "right_hand")
    demo = sd.joint_space_demo(robot, duration=duration, rate=1000.0, seed=0).demonstration
    paths = {
        "mcap": write_demonstration(demo, directory / "mcap"),
        "sqlite3": write_demonstration(demo, directory / "sqlite3", storage="sqlite3"),
    }
    return robot, paths


def _rosbags_per_message(path: str) -> int:
    """Every message of the three topics deserialised one by one (the peer)."""
    from rosbags.highlevel import AnyReader

    from dmp_lfd.io.bags import lfd_typestore

    topics = {"/joint_states", "/gripper_width", "/tracked_objects"}
    n = 0
    with AnyReader([Path(path)], default_typestore=lfd_typestore()) as reader:
        conns = [c for c in reader.connections if c.topic in topics]
        for conn, _, raw in reader.messages(connections=conns):
            reader.deserialize(raw, conn.msgtype)
            n += 1
    return n


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument("--duration", type=float, default=60.0)
    args = parser.parse_args()

    from dmp_lfd.io.demonstration_reader import read_demonstration
    from dmp_lfd.learn_cli import run as learn_cli
    from dmp_lfd.learning.task_learning import chain_joint_names

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        robot, paths = _write_bags(tmp, args.duration)
        chain = chain_joint_names(robot)
        path = robot.description_path
        n_messages = _rosbags_per_message(paths["mcap"])
        ours = {}
        for name, bag in paths.items():
            demo = read_demonstration(bag, path, "right_hand", joint_names=chain)  # warm-up
            ours[name] = wall_times(
                lambda bag=bag: read_demonstration(bag, path, "right_hand", joint_names=chain),
                args.repeats,
            )
            print(f"read_demonstration {name:8s} {demo.n_samples} samples: {_stats(ours[name])}")
        peer = wall_times(lambda: _rosbags_per_message(paths["mcap"]), max(3, args.repeats // 2))
        print(f"rosbags per message  mcap, {n_messages} messages: {_stats(peer)}")
        cli = [paths["mcap"], "--robot", path, "--ee-frame", "right_hand", "--out", str(tmp)]
        cli += ["--name", "task", "--overwrite"]
        learn_cli(cli)  # warm-up: kernels
        end_to_end = wall_times(lambda: learn_cli(cli), args.repeats)
        print(f"learn_cli bag -> task bag: {_stats(end_to_end)}")

    m_ours = statistics.median(ours["mcap"])
    m_peer = statistics.median(peer)
    m_cli = statistics.median(end_to_end)
    print(f"read from MCAP: {1e3 * m_ours:.0f} ms (target 300 ms) {_met(m_ours <= 0.3)}")
    ratio = m_peer / m_ours
    print(f"ratio to rosbags per message: {ratio:.1f}x (target 10x) {_met(ratio >= 10)}")
    print(f"bag -> saved task bag: {1e3 * m_cli:.0f} ms (target 500 ms) {_met(m_cli <= 0.5)}")


def _met(ok: bool) -> str:
    return "met" if ok else "MISSED"


if __name__ == "__main__":
    main()

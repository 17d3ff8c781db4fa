"""Benchmark of the batch CDR decoders (run by hand: python bench/bench_cdr_batch.py).

120,000 ``sensor_msgs/JointState`` payloads (60,000 of a 6-joint arm with position, velocity and
effort, interleaved with 60,000 of a one-joint finger, as two drivers publish on one topic) and
60,000 ``tf2_msgs/TFMessage`` payloads of 8 transforms, decoded by
``dmp_lfd.io.cdr_batch`` and, the peer in the same run, by rosbags' per-message
``deserialize_cdr``. Targets: ``joint_states_from_cdr`` <= 0.1 s and >= 10x the peer.

Prints medians of 5 (wall and process CPU time). Needs the workspace environment
(``source scripts/env.sh``).
"""

import statistics
import time

import numpy as np

from dmp_lfd.io import cdr_batch
from dmp_lfd.io.bags import lfd_typestore

STORE = lfd_typestore()
T = STORE.types
JOINT_STATE = "sensor_msgs/msg/JointState"
TF_MESSAGE = "tf2_msgs/msg/TFMessage"
EPOCH_SEC = 1_700_000_123


def _median_seconds(function, repeats: int = 5) -> tuple[float, float]:
    """Median wall-clock and process CPU time of ``repeats`` calls [s]."""
    wall, cpu = [], []
    for _ in range(repeats):
        start_wall, start_cpu = time.perf_counter(), time.process_time()
        function()
        wall.append(time.perf_counter() - start_wall)
        cpu.append(time.process_time() - start_cpu)
    return statistics.median(wall), statistics.median(cpu)


def _header(sec: int, nanosec: int, frame_id: str):
    stamp = T["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)
    return T["std_msgs/msg/Header"](stamp=stamp, frame_id=frame_id)


def _joint_state(names, stamp, position, velocity=(), effort=()) -> bytes:
    msg = T[JOINT_STATE](
        header=_header(*stamp, ""),
        name=list(names),
        position=np.asarray(position, dtype=np.float64),
        velocity=np.asarray(velocity, dtype=np.float64),
        effort=np.asarray(effort, dtype=np.float64),
    )
    return bytes(STORE.serialize_cdr(msg, JOINT_STATE))


def _transform(stamp, frame, rng):
    v3, quat = T["geometry_msgs/msg/Vector3"], T["geometry_msgs/msg/Quaternion"]
    return T["geometry_msgs/msg/TransformStamped"](
        header=_header(*stamp, "world"),
        child_frame_id=frame,
        transform=T["geometry_msgs/msg/Transform"](
            translation=v3(*rng.normal(size=3)), rotation=quat(*rng.normal(size=4))
        ),
    )


def payloads() -> tuple[list[bytes], list[bytes]]:
    """The JointState and TFMessage payloads described in the module docstring."""
    rng = np.random.default_rng(5)
    arm = tuple(f"arm_joint_{i + 1}" for i in range(6))
    joints, tfs = [], []
    for i in range(60_000):
        stamp = (EPOCH_SEC + i // 1000, i % 1000 * 1_000_003)
        joints.append(_joint_state(arm, stamp, *rng.normal(size=(3, 6))))
        joints.append(_joint_state(["finger"], stamp, rng.normal(size=1)))
    frames = [f"object_{j}" for j in range(8)]
    for i in range(60_000):
        stamp = (EPOCH_SEC + i // 1000, i % 1000 * 1_000_003)
        msg = T[TF_MESSAGE](transforms=[_transform(stamp, f, rng) for f in frames])
        tfs.append(bytes(STORE.serialize_cdr(msg, TF_MESSAGE)))
    return joints, tfs


def main() -> None:
    joints, tfs = payloads()
    for what, data, ours, typename in (
        ("joint_states_from_cdr", joints, cdr_batch.joint_states_from_cdr, JOINT_STATE),
        ("transforms_from_cdr", tfs, cdr_batch.transforms_from_cdr, TF_MESSAGE),
    ):
        ours_wall, ours_cpu = _median_seconds(lambda: ours(data))
        theirs_wall, theirs_cpu = _median_seconds(
            lambda: [STORE.deserialize_cdr(d, typename) for d in data]
        )
        print(
            f"{what}: {len(data)} payloads: {ours_wall:.3f} s (CPU {ours_cpu:.3f} s); rosbags "
            f"deserialize_cdr: {theirs_wall:.2f} s (CPU {theirs_cpu:.2f} s); "
            f"{theirs_wall / ours_wall:.0f}x; medians of 5"
        )


if __name__ == "__main__":
    main()

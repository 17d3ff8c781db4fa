"""rosbag2 bags without ROS: demonstration bags and task bags (CDR, MCAP or sqlite3).

- :func:`write_task` writes a ``lfd_msgs/DMPLfDTask`` bag (MCAP storage, metadata version 9,
  like Jazzy's ``ros2 bag record -s mcap``) that rosbag2 and :func:`read_task` read back.
- :class:`DemonstrationBagWriter` writes ``/joint_states``, ``/gripper_width`` and
  ``/tracked_objects`` message by message, the way ``ros2 bag record`` would (the scripted
  teacher records its simulated runs with it); :func:`write_demonstration` writes a whole
  :class:`Demonstration` through it (tests, tools). They are read by
  :func:`dmp_lfd.io.demonstration_reader.read_demonstration`.

Both write through :class:`dmp_lfd.io.bag_writer.Rosbag2Writer`, so the bags carry what Jazzy's
recorder writes (QoS profiles, type hashes, message definitions, ``ros_distro``). The lfd_msgs
types are registered in a rosbags typestore from their ``.msg`` files, found through
ament_index (an installed workspace) or the source tree next to this package.
"""

from __future__ import annotations

import os
import shutil
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from dmp_lfd.io.bag_writer import Rosbag2Writer
from dmp_lfd.io.conversions import (
    RclpyTypes,
    RosbagsTypes,
    header_from_seconds,
    joint_state_msg,
    pose_msg_from_pose,
    task_from_msg,
    task_msg_from_task,
)
from dmp_lfd.learning.demonstration import Demonstration
from dmp_lfd.learning.task_learning import Task

__all__ = [
    "TASK_TOPIC",
    "TASK_TYPE",
    "DemonstrationTopics",
    "lfd_typestore",
    "lfd_msgs_directory",
    "DemonstrationBagWriter",
    "write_demonstration",
    "write_task",
    "read_task",
    "read_task_msg",
]

TASK_TOPIC = "/dmp_lfd_task"
TASK_TYPE = "lfd_msgs/msg/DMPLfDTask"
GRIPPER_JOINT = "gripper_width"


@dataclass
class DemonstrationTopics:
    """Topic names of a recorded demonstration."""

    joint_states: str = "/joint_states"
    gripper: str = "/gripper_width"
    objects: str = "/tracked_objects"


def lfd_msgs_directory() -> Path:
    """Directory holding the lfd_msgs ``msg/`` files (installed share first, then the source
    tree)."""
    candidates = []
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory("lfd_msgs")))
    except Exception:  # not installed / no ament index: use the source tree
        pass
    here = Path(__file__).resolve()
    candidates += [parent / "lfd_msgs" for parent in here.parents[:4]]
    for c in candidates:
        if (c / "msg" / "DMPLfDTask.msg").is_file():
            return c
    raise FileNotFoundError("lfd_msgs message definitions not found (ament index or source tree)")


_TYPESTORE = None


def lfd_typestore():
    """A ROS 2 Jazzy rosbags typestore with every lfd_msgs message type registered."""
    global _TYPESTORE  # a cache of immutable type definitions, not state
    if _TYPESTORE is None:
        from rosbags.typesys import Stores, get_types_from_msg, get_typestore

        store = get_typestore(Stores.ROS2_JAZZY)
        types = {}
        for path in sorted((lfd_msgs_directory() / "msg").glob("*.msg")):
            types.update(get_types_from_msg(path.read_text(), f"lfd_msgs/msg/{path.stem}"))
        store.register(types)
        _TYPESTORE = store
    return _TYPESTORE


# -- tasks ----------------------------------------------------------------------------------------


def _stamp_ns(stamp) -> int:
    return int(stamp[0]) * 1_000_000_000 + int(stamp[1])


def write_task(task: Task, path: str | os.PathLike, overwrite: bool = True) -> str:
    """Write ``task`` as a rosbag2 bag (MCAP) with one ``DMPLfDTask`` message on
    :data:`TASK_TOPIC`.

    Parameters
    ----------
    task : Task
    path : path-like
        The bag directory to create (``metadata.yaml`` and ``<name>_0.mcap`` inside).
    overwrite : bool
        Replace an existing bag there (only a directory with a ``metadata.yaml``).

    Returns
    -------
    str
        The absolute bag path.
    """
    store = lfd_typestore()
    path = Path(path).absolute()
    if path.exists():
        if not (overwrite and (path / "metadata.yaml").is_file()):
            raise FileExistsError(f"{path} exists and is not a bag to replace")
        shutil.rmtree(path)
    msg = task_msg_from_task(task, RosbagsTypes(store))
    with Rosbag2Writer(path, "mcap", typestore=store) as writer:
        writer.add_topic(TASK_TOPIC, TASK_TYPE)
        writer.write(TASK_TOPIC, max(_stamp_ns(task.stamp), 1), msg)
    return str(path)


def read_task(path: str | os.PathLike) -> Task:
    """The task of a bag written by :func:`write_task` (or recorded by rosbag2), as a
    :class:`Task`.

    The message is decoded with the definitions the bag carries, so bags written before a field
    was added to the task messages still read (the new fields take their defaults).
    """
    from rosbags.highlevel import AnyReader

    with AnyReader([Path(path)], default_typestore=lfd_typestore()) as reader:
        conns = [c for c in reader.connections if c.msgtype == TASK_TYPE]
        if not conns:
            raise ValueError(f"{path}: no {TASK_TYPE} message in the bag")
        for conn, _, raw in reader.messages(connections=conns[:1]):
            return task_from_msg(reader.deserialize(raw, conn.msgtype))
    raise ValueError(f"{path}: the {TASK_TYPE} topic has no message")


def read_task_msg(path: str | os.PathLike):
    """The task of a bag as an rclpy ``lfd_msgs.msg.DMPLfDTask`` (needs the built interfaces)."""
    return task_msg_from_task(read_task(path), RclpyTypes())


# -- demonstrations -------------------------------------------------------------------------------


class DemonstrationBagWriter:
    """Write a demonstration bag message by message, as ``ros2 bag record`` records it.

    The topics are those :func:`read_demonstration` reads: ``/joint_states`` and
    ``/gripper_width`` (``sensor_msgs/msg/JointState``, the latter with the single name
    ``gripper_width``) and ``/tracked_objects`` (``lfd_msgs/msg/TrackedObjects``), CDR-serialized,
    in a rosbag2 bag (metadata version 9). Every message is logged at the time it is given, e.g.
    the simulated time (``ros2 bag record --use-sim-time``). Use it as a context manager, or call
    :meth:`close`.

    Parameters
    ----------
    path : path-like
        The bag directory to create (it must not exist).
    storage : {"mcap", "sqlite3"}
        Storage plugin.
    topics : DemonstrationTopics, optional
        Topic names (default: the three above).
    frame_id : str
        ``header.frame_id`` of the object poses (the joint states have none).
    """

    def __init__(
        self,
        path: str | os.PathLike,
        storage: str = "mcap",
        topics: DemonstrationTopics | None = None,
        frame_id: str = "world",
    ):
        topics = topics or DemonstrationTopics()
        self.frame_id = frame_id
        self._store = lfd_typestore()
        self._types = RosbagsTypes(self._store)
        self._writer = Rosbag2Writer(path, storage, typestore=self._store)
        self.path = self._writer.path
        self._topics = {
            "joints": topics.joint_states,
            "gripper": topics.gripper,
            "objects": topics.objects,
        }
        self._writer.add_topic(topics.joint_states, "sensor_msgs/msg/JointState")
        self._writer.add_topic(topics.gripper, "sensor_msgs/msg/JointState")
        self._writer.add_topic(topics.objects, "lfd_msgs/msg/TrackedObjects")

    def __enter__(self) -> "DemonstrationBagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _write(self, kind: str, t: float, msg) -> None:
        self._writer.write(self._topics[kind], int(round(t * 1e9)), msg)

    def joint_state(self, t: float, names, position, velocity=(), effort=()) -> None:
        """Write one joint state, stamped and logged at ``t`` >= 0 [s].

        ``names`` (n,), ``position`` (n,) [rad or m], ``velocity`` and ``effort`` (n,) or empty
        [rad/s or m/s, N m or N], as :func:`~dmp_lfd.io.conversions.joint_state_msg` takes them.
        """
        self._write(
            "joints", t, joint_state_msg(self._types, t, names, position, velocity, effort)
        )

    def gripper_width(self, t: float, width: float) -> None:
        """Write one gripper opening ``width`` [m], stamped and logged at ``t`` [s]."""
        self._write("gripper", t, joint_state_msg(self._types, t, [GRIPPER_JOINT], [width]))

    def tracked_objects(self, t: float, poses, stamp: float | None = None) -> None:
        """Write one ``TrackedObjects`` message, logged at ``t`` and stamped ``stamp``.

        Parameters
        ----------
        t : float
            Time [s] the message is logged at (its publication).
        poses : mapping
            Object name -> (position (3,) [m], quaternion (4,) **wxyz**) in :attr:`frame_id`;
            the message stores the quaternions xyzw.
        stamp : float, optional
            Time [s] the poses were observed (default ``t``).
        """
        types = self._types
        objects = [
            types("lfd_msgs/msg/SceneObject", name=name, pose=pose_msg_from_pose(types, p, q))
            for name, (p, q) in poses.items()
        ]
        self._write(
            "objects",
            t,
            types(
                "lfd_msgs/msg/TrackedObjects",
                header=header_from_seconds(types, t if stamp is None else stamp, self.frame_id),
                objects=objects,
            ),
        )

    def close(self) -> None:
        """Finish the bag (writes ``metadata.yaml``)."""
        self._writer.close()


def write_demonstration(
    demo: Demonstration,
    path: str | os.PathLike,
    storage: str = "mcap",
    topics: DemonstrationTopics | None = None,
    gripper_rate: float | None = None,
    objects_rate: float = 30.0,
    start_time: float = 1_700_000_000.0,
) -> str:
    """Write a joint-space demonstration as ``ros2 bag record`` records it.

    Joint states at every sample, the gripper width at ``gripper_rate`` [Hz] (default every
    sample), the objects (static, at their initial poses) at ``objects_rate`` [Hz], in time order
    through a :class:`DemonstrationBagWriter`. Stamps are ``start_time`` [s, epoch] plus the
    sample time; log times equal the stamps.

    Returns
    -------
    str
        The absolute bag path.
    """
    end = float(demo.t[-1])
    g_idx = range(demo.n_samples)
    if gripper_rate:
        g_idx = np.searchsorted(demo.t, np.arange(0.0, end, 1.0 / gripper_rate))
    # (sample time [s], topic, sample index) in the order a recorder receives them.
    samples = sorted(
        [(float(demo.t[i]), 0, i) for i in range(demo.n_samples)]
        + [(float(demo.t[i]), 1, int(i)) for i in g_idx]
        + [(float(t), 2, 0) for t in np.arange(0.0, end, 1.0 / objects_rate)]
    )
    objects = {
        n: (p, q)
        for n, p, q in zip(demo.object_names, demo.object_positions, demo.object_quaternions)
    }
    with DemonstrationBagWriter(path, storage, topics, demo.frame_id) as writer:
        for t, topic, i in samples:
            ts = start_time + t
            if topic == 0:
                writer.joint_state(ts, demo.joint_names, demo.joint_positions[i])
            elif topic == 1:
                writer.gripper_width(ts, demo.gripper_width[i])
            else:
                writer.tracked_objects(ts, objects)
    return str(writer.path)

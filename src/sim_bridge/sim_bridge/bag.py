"""rosbag2 (MCAP) files written with the pure-Python ``rosbags`` library.

The bags hold what ``ros2 bag record -s mcap --use-sim-time /joint_states /gripper_width
/tracked_objects`` stores while the simulation runs: CDR messages, ``ros2msg`` schemas, log
times equal to the simulated time. The lfd_msgs types are registered from their ``.msg`` files.
"""

from __future__ import annotations

import functools
import glob
import os

import numpy as np

from .conversions import quaternion_xyzw_from_wxyz, stamp_fields_from_seconds
from .serialized import STAMP_MARKER, SerializedMessage, marker_doubles

__all__ = [
    "lfd_msgs_dir",
    "typestore",
    "BagRecorder",
    "JOINT_STATES",
    "GRIPPER_WIDTH",
    "TRACKED_OBJECTS",
]

JOINT_STATES = "/joint_states"
GRIPPER_WIDTH = "/gripper_width"
TRACKED_OBJECTS = "/tracked_objects"


def lfd_msgs_dir() -> str:
    """Directory of the lfd_msgs ``.msg`` files: an installed share/ or the source tree.

    Raises
    ------
    FileNotFoundError
        If neither is found.
    """
    candidates = []
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidates.append(os.path.join(prefix, "share", "lfd_msgs", "msg"))
    here = os.path.dirname(os.path.realpath(__file__))
    candidates.append(os.path.join(here, "..", "..", "lfd_msgs", "msg"))
    for path in candidates:
        if os.path.isfile(os.path.join(path, "SceneObject.msg")):
            return os.path.normpath(path)
    raise FileNotFoundError(f"lfd_msgs .msg files not found in {candidates}")


@functools.lru_cache(maxsize=1)
def typestore():
    """The ROS 2 Jazzy typestore of ``rosbags`` with the lfd_msgs message types registered."""
    from rosbags.typesys import Stores, get_types_from_msg, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    types = {}
    for path in sorted(glob.glob(os.path.join(lfd_msgs_dir(), "*.msg"))):
        name = f"lfd_msgs/msg/{os.path.splitext(os.path.basename(path))[0]}"
        with open(path) as handle:
            types.update(get_types_from_msg(handle.read(), name))
    store.register(types)
    return store


def _stamp(store, t: float):
    sec, nanosec = stamp_fields_from_seconds(t)
    return store.types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec)


class BagRecorder:
    """Write the demonstration topics into a rosbag2 MCAP bag.

    Parameters
    ----------
    path : str
        Bag directory to create (must not exist).
    frame_id : str
        Frame of the object poses.
    """

    def __init__(self, path: str, frame_id: str = "world"):
        from rosbags.rosbag2 import StoragePlugin, Writer

        self.store = typestore()
        self.frame_id = frame_id
        self.writer = Writer(path, version=9, storage_plugin=StoragePlugin.MCAP)
        self.writer.open()
        self._conn = {
            JOINT_STATES: self.writer.add_connection(JOINT_STATES, "sensor_msgs/msg/JointState", typestore=self.store),
            GRIPPER_WIDTH: self.writer.add_connection(GRIPPER_WIDTH, "sensor_msgs/msg/JointState", typestore=self.store),
            TRACKED_OBJECTS: self.writer.add_connection(
                TRACKED_OBJECTS, "lfd_msgs/msg/TrackedObjects", typestore=self.store
            ),
        }
        T = self.store.types
        self._Header, self._JointState = T["std_msgs/msg/Header"], T["sensor_msgs/msg/JointState"]
        self._Time = T["builtin_interfaces/msg/Time"]
        self._Tracked, self._Scene = T["lfd_msgs/msg/TrackedObjects"], T["lfd_msgs/msg/SceneObject"]
        self._Pose, self._Point = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/Point"]
        self._Quat = T["geometry_msgs/msg/Quaternion"]
        self._joint_state_templates = {}

    def _write(self, topic: str, t: float, msg, typename: str):
        self.writer.write(self._conn[topic], int(round(t * 1e9)), self.store.serialize_cdr(msg, typename))

    def joint_state(self, t: float, names, position, velocity, effort) -> None:
        """Record one ``/joint_states`` sample at simulated time ``t`` [s]."""
        self._write_joint_state(JOINT_STATES, t, names, (position, velocity, effort))

    def gripper_width(self, t: float, width: float) -> None:
        """Record one ``/gripper_width`` sample (JointState named ``gripper_width``) [m]."""
        self._write_joint_state(GRIPPER_WIDTH, t, ["gripper_width"], ([width], (), ()))

    def _write_joint_state(self, topic: str, t: float, names, arrays) -> None:
        # Thousands of samples with the same names and sizes: serialize once, patch the values.
        arrays = [np.asarray(a, dtype=np.float64) for a in arrays]
        key = (topic, tuple(names), tuple(a.size for a in arrays))
        if key not in self._joint_state_templates:
            markers = [marker_doubles(a.size) for a in arrays]
            msg = self._JointState(
                header=self._Header(stamp=self._Time(sec=STAMP_MARKER[0], nanosec=STAMP_MARKER[1]), frame_id=""),
                name=list(names),
                position=np.array(markers[0]),
                velocity=np.array(markers[1]),
                effort=np.array(markers[2]),
            )
            template = SerializedMessage(self.store.serialize_cdr(msg, "sensor_msgs/msg/JointState"))
            self._joint_state_templates[key] = template, [template.view(m) for m in markers]
        template, views = self._joint_state_templates[key]
        template.set_stamp(*stamp_fields_from_seconds(t))
        for view, values in zip(views, arrays):
            view[:] = values
        self.writer.write(self._conn[topic], int(round(t * 1e9)), template.data())

    def tracked_objects(self, t: float, stamp: float, poses: dict) -> None:
        """Record one ``/tracked_objects`` message published at ``t``, observed at ``stamp`` [s].

        ``poses``: name -> (position (3,), quaternion wxyz (4,)).
        """
        objects = []
        for name, (p, q_wxyz) in poses.items():
            x, y, z, w = quaternion_xyzw_from_wxyz(q_wxyz)
            pose = self._Pose(
                position=self._Point(x=float(p[0]), y=float(p[1]), z=float(p[2])),
                orientation=self._Quat(x=float(x), y=float(y), z=float(z), w=float(w)),
            )
            objects.append(self._Scene(name=name, pose=pose))
        msg = self._Tracked(header=self._Header(stamp=_stamp(self.store, stamp), frame_id=self.frame_id), objects=objects)
        self._write(TRACKED_OBJECTS, t, msg, "lfd_msgs/msg/TrackedObjects")

    def close(self) -> None:
        """Finish the bag (writes metadata.yaml)."""
        self.writer.close()

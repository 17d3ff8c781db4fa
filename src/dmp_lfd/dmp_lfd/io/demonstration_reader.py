"""Demonstration bag -> :class:`~dmp_lfd.learning.demonstration.Demonstration`.

:func:`read_demonstration` reads a bag as a user records it with ``ros2 bag record`` (MCAP or
sqlite3), with the signals where :class:`~dmp_lfd.io.sources.DemonstrationSources` says they are.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.bags import GRIPPER_JOINT, DemonstrationTopics, lfd_typestore
from dmp_lfd.learning.demonstration import Demonstration
from dmp_lfd.transforms import make_quaternions_continuous

__all__ = ["read_demonstration"]


def _stamp_seconds(header, log_ns: int) -> float:
    s = header.stamp.sec + 1e-9 * header.stamp.nanosec
    return s if s > 0.0 else log_ns * 1e-9


def _interp_rows(t_new, t, values):
    """Linear interpolation of rows ``values`` (k, d) at ``t_new``; held constant outside."""
    return np.stack([np.interp(t_new, t, values[:, j]) for j in range(values.shape[1])], axis=1)


class _RecordedSamples:
    """The joint states, gripper widths and object poses of a bag as read, before resampling.

    ``joint_names`` None keeps the joints of the first joint-state message (those in
    ``known_joints`` when given).
    """

    def __init__(self, topics: DemonstrationTopics, joint_names: list | None, known_joints):
        self.topics = topics
        self.joint_names = joint_names
        self.known_joints = known_joints
        self.js_t, self.js_q, self.gr_t, self.gr_w = [], [], [], []
        self.objects: dict[str, list] = {}
        self.frame_id = ""
        self._index = None  # (positions of joint_names in a message, that message's names)

    def add(self, topic: str, msg, log_ns: int) -> None:
        """One message of ``topic`` (one of the three demonstration topics)."""
        if topic == self.topics.joint_states:
            self._add_joint_state(msg, log_ns)
        elif topic == self.topics.gripper:
            names = list(msg.name)
            k = names.index(GRIPPER_JOINT) if GRIPPER_JOINT in names else 0
            if len(msg.position) > k:
                self.gr_t.append(_stamp_seconds(msg.header, log_ns))
                self.gr_w.append(float(msg.position[k]))
        else:
            stamp = _stamp_seconds(msg.header, log_ns)
            self.frame_id = msg.header.frame_id or self.frame_id
            for o in msg.objects:
                p, q = o.pose.position, o.pose.orientation
                self.objects.setdefault(o.name, []).append(
                    (stamp, p.x, p.y, p.z, q.w, q.x, q.y, q.z)
                )

    def _add_joint_state(self, msg, log_ns: int) -> None:
        names = list(msg.name)
        if self.joint_names is None:
            self.joint_names = [
                j for j in names if self.known_joints is None or j in self.known_joints
            ]
        index = self._index
        if index is None or len(names) != len(index[1]) or names != index[1]:
            missing = [j for j in self.joint_names if j not in names]
            if missing:
                raise LearningError(
                    ErrorCode.UNKNOWN_JOINT,
                    f"{self.topics.joint_states}: joint(s) {missing} not in the joint states "
                    f"(they have {names})",
                )
            index = self._index = (np.array([names.index(j) for j in self.joint_names]), names)
        self.js_t.append(_stamp_seconds(msg.header, log_ns))
        self.js_q.append(np.asarray(msg.position, dtype=float)[index[0]])
        self.frame_id = self.frame_id or msg.header.frame_id


def _read_samples(path, topics: DemonstrationTopics, joint_names, known_joints):
    """Every message of the three demonstration topics of the bag at ``path``, in log order."""
    from rosbags.highlevel import AnyReader

    samples = _RecordedSamples(topics, joint_names, known_joints)
    with AnyReader([Path(path)], default_typestore=lfd_typestore()) as reader:
        wanted = {topics.joint_states, topics.gripper, topics.objects}
        conns = [c for c in reader.connections if c.topic in wanted]
        found = {c.topic for c in conns}
        for topic in (topics.joint_states, topics.gripper, topics.objects):
            if topic not in found:
                raise LearningError(
                    ErrorCode.EMPTY_DEMONSTRATION,
                    f"{path}: topic {topic} not in the bag (topics: "
                    f"{sorted({c.topic for c in reader.connections})})",
                )
        for conn, log_ns, raw in reader.messages(connections=conns):
            samples.add(conn.topic, reader.deserialize(raw, conn.msgtype), log_ns)
    return samples


def _object_tracks(objects: dict, t_abs: np.ndarray):
    """Names, first positions and quaternions, and the tracks resampled onto ``t_abs``."""
    names, first_p, first_q, trajectories = [], [], [], {}
    for name, rows in objects.items():
        rows = np.asarray(sorted(rows))
        names.append(name)
        first_p.append(rows[0, 1:4])
        first_q.append(rows[0, 4:8])
        quats = make_quaternions_continuous(rows[:, 4:8])
        qi = _interp_rows(t_abs, rows[:, 0], quats)
        trajectories[name] = (
            _interp_rows(t_abs, rows[:, 0], rows[:, 1:4]),
            qi / np.linalg.norm(qi, axis=1, keepdims=True),
        )
    return names, first_p, first_q, trajectories


def read_demonstration(
    path: str | os.PathLike,
    robot_description: str = "",
    end_effector_frame: str = "",
    topics: DemonstrationTopics | None = None,
    joint_names: list | None = None,
    known_joints=None,
) -> Demonstration:
    """A :class:`Demonstration` from a recorded rosbag2 bag (MCAP or sqlite3).

    Parameters
    ----------
    path : path-like
        Bag directory (or a single ``.mcap``/``.db3`` file).
    robot_description, end_effector_frame : str
        Stored in the demonstration for forward kinematics.
    topics : DemonstrationTopics, optional
    joint_names : list of str, optional
        Joints to keep, in this order (e.g. the arm joints of the robot model, leaving out finger
        joints). Default: the names of the first joint-state message (those in ``known_joints``
        when given, e.g. ``RobotModel.joint_names``).
    known_joints : collection of str, optional

    Returns
    -------
    Demonstration
        Samples at the joint-state stamps (time from the first one), gripper width and object poses
        interpolated onto them, object poses of the first sighting.

    Raises
    ------
    LearningError
        ``EMPTY_DEMONSTRATION`` when a topic is missing or empty, ``UNKNOWN_JOINT`` when a joint
        is missing from the joint states, ``NO_OBJECTS`` when no object was ever seen.
    """
    samples = _read_samples(path, topics or DemonstrationTopics(), joint_names, known_joints)
    js_t, gr_t = samples.js_t, samples.gr_t
    if len(js_t) < 2 or not gr_t:
        raise LearningError(
            ErrorCode.EMPTY_DEMONSTRATION,
            f"{path}: {len(js_t)} joint states and {len(gr_t)} gripper states, "
            "at least 2 and 1 are needed",
        )
    t_abs = np.asarray(js_t)
    order = np.argsort(t_abs, kind="stable")
    t_abs = t_abs[order]
    q = np.asarray(samples.js_q)[order]
    gt = np.asarray(gr_t)
    go = np.argsort(gt, kind="stable")
    width = np.interp(t_abs, gt[go], np.asarray(samples.gr_w)[go])
    names, first_p, first_q, trajectories = _object_tracks(samples.objects, t_abs)
    sec = int(np.floor(t_abs[0]))
    demo = Demonstration(
        t=t_abs - t_abs[0],
        joint_names=list(samples.joint_names),
        joint_positions=q,
        gripper_width=width,
        object_names=names,
        object_positions=np.asarray(first_p, dtype=float).reshape(-1, 3),
        object_quaternions=np.asarray(first_q, dtype=float).reshape(-1, 4),
        robot_description=robot_description,
        end_effector_frame=end_effector_frame,
        frame_id=samples.frame_id or "world",
        stamp=(sec, int(round((t_abs[0] - sec) * 1e9)) % 1_000_000_000),
        source=str(Path(path).absolute()),
        object_trajectories=trajectories,
    )
    return demo

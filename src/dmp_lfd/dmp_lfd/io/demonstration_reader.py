"""Demonstration bag -> :class:`~dmp_lfd.learning.demonstration.Demonstration`.

:func:`read_demonstration` reads a bag as a user records it with ``ros2 bag record`` (MCAP or
sqlite3, any compression, split, truncated, with topics it does not need such as service events),
taking each signal where :class:`~dmp_lfd.io.sources.DemonstrationSources` says it is:

1. the storage layer (:mod:`dmp_lfd.io.bag_storage`) returns the raw payloads of only the
   topics the sources name, so nothing else in the bag is ever parsed;
2. the batch decoders (:mod:`dmp_lfd.io.cdr_batch`) turn them into numpy arrays;
3. :mod:`dmp_lfd.io.signals` merges the joint states by name (several publishers on one topic),
   converts a gripper joint into an opening, and :mod:`dmp_lfd.io.tf_tree` resolves object
   frames into the base frame.

Time: stamps stay integer nanoseconds until the first arm sample's stamp is subtracted, so epoch
stamps keep their nanoseconds; a stamp of 0 is a stamp (simulated time starts there). A topic
whose messages are all unstamped (every header stamp 0) is timed by its log times instead.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Callable

import numpy as np

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io import cdr_batch, signals
from dmp_lfd.io.bag_storage import RecordedBag, open_bag
from dmp_lfd.io.bags import GRIPPER_JOINT
from dmp_lfd.io.sources import DemonstrationSources, check_sources, named_pairs
from dmp_lfd.io.tf_tree import TfTree
from dmp_lfd.learning.demonstration import Demonstration
from dmp_lfd.transforms import pose_compose

__all__ = ["read_demonstration", "needed_topics"]

_JOINT_STATE = "sensor_msgs/msg/JointState"
_TF = "tf2_msgs/msg/TFMessage"
_POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
_TRACKED = "lfd_msgs/msg/TrackedObjects"


def needed_topics(sources: DemonstrationSources) -> dict[str, str]:
    """The topics ``sources`` reads, with the message type each must have."""
    topics = {sources.joint_states_topic: _JOINT_STATE}
    if not sources.gripper_joint:
        topics[sources.gripper_topic] = _JOINT_STATE
    if sources.objects_source == "tracked_objects":
        topics[sources.objects_topic] = _TRACKED
    else:
        if sources.objects_source == "pose_stamped":
            for topic in _object_topics(sources).values():
                topics[topic] = _POSE_STAMPED
        topics[sources.tf_topic] = _TF
        topics[sources.tf_static_topic] = _TF
    return topics


def _object_topics(sources: DemonstrationSources) -> dict[str, str]:
    return named_pairs(
        sources.object_topics, "object_topics", lambda t: t.rstrip("/").split("/")[-1]
    )


def _object_frames(sources: DemonstrationSources) -> dict[str, str]:
    return named_pairs(sources.object_frames, "object_frames", lambda f: f)


def _check_topics(bag: RecordedBag, wanted: dict[str, str], sources) -> None:
    """``MISSING_TOPICS`` naming every missing topic (tf topics are optional for pose_stamped)."""
    optional = set()
    if sources.objects_source == "pose_stamped":
        optional = {sources.tf_topic, sources.tf_static_topic}
    if sources.objects_source == "tf":
        optional = {sources.tf_static_topic}
    missing = [t for t in wanted if t not in bag.topics and t not in optional]
    wrong = [
        f"{t} is {bag.topics[t].type}, not {wanted[t]}"
        for t in wanted
        if t in bag.topics and bag.topics[t].type != wanted[t]
    ]
    if missing or wrong:
        has = ", ".join(f"{t.name} ({t.type})" for t in sorted(bag.topics.values(), key=_name))
        parts = ([f"topic(s) {', '.join(missing)} not in the bag"] if missing else []) + wrong
        raise LearningError(
            ErrorCode.MISSING_TOPICS, f"{bag.path}: {'; '.join(parts)}; it has: {has}"
        )


def _name(topic) -> str:
    return topic.name


def _stamps(stamp_ns: np.ndarray, log_ns: np.ndarray, topic: str, log) -> np.ndarray:
    """Header stamps, or the log times when every stamp of the topic is 0 (unstamped)."""
    if len(stamp_ns) > 1 and not np.any(stamp_ns):
        log(f"{topic}: every header stamp is 0, timing it by the bag's log times")
        return np.asarray(log_ns, dtype=np.int64)
    return np.asarray(stamp_ns, dtype=np.int64)


def _restamp_batches(batches, log_ns, topic, log):
    stamps = np.concatenate([b.stamp_ns for b in batches]) if batches else np.zeros(0, np.int64)
    if len(stamps) > 1 and not np.any(stamps):
        log(f"{topic}: every header stamp is 0, timing it by the bag's log times")
        for b in batches:
            b.stamp_ns = np.asarray(log_ns, dtype=np.int64)[b.index]
    return batches


def _joint_state_batches(raw, sources, path, log):
    """The decoded joint-state messages (at least two), restamped when unstamped."""
    joints = raw[sources.joint_states_topic]
    if len(joints.log_ns) < 2:
        raise LearningError(
            ErrorCode.EMPTY_DEMONSTRATION,
            f"{path}: {len(joints.log_ns)} joint states on {sources.joint_states_topic}, "
            "at least 2 are needed",
        )
    batches = cdr_batch.joint_states_from_cdr(joints.data)
    return _restamp_batches(batches, joints.log_ns, sources.joint_states_topic, log)


def _arm(batches, arm_joints, sources, log):
    """(stamps [ns], positions (n, nj), joint names) of the arm."""
    if not arm_joints:
        skip = {sources.gripper_joint, GRIPPER_JOINT}
        first = min(batches, key=lambda b: int(b.index[0]))
        arm_joints = [j for j in first.names if j not in skip]
    stamp_ns, q, report = signals.merge_joint_states(
        batches, list(arm_joints), sources.joint_states_topic
    )
    _log_report(report, log)
    return stamp_ns, q, list(arm_joints)


def _log_report(report, log) -> None:
    """One line when the merge dropped, merged or sorted anything."""
    if report.dropped_incomplete or report.duplicate_stamps or report.out_of_order:
        log(f"{report.topic}: {report}")


def _gripper(raw, batches, sources, robot, log):
    """(stamps [ns], opening widths [m]) of the gripper."""
    if sources.gripper_joint:
        stamp_ns, q, report = signals.merge_joint_states(
            batches, [sources.gripper_joint], sources.joint_states_topic
        )
        _log_report(report, log)
        width = signals.gripper_width_from_joint(
            q[:, 0],
            sources.gripper_mapping,
            sources.gripper_joint,
            sources.gripper_scale,
            sources.gripper_offset,
            robot=robot,
        )
        return stamp_ns, width
    topic = sources.gripper_topic
    messages = raw[topic]
    if not len(messages.log_ns):
        raise LearningError(ErrorCode.EMPTY_DEMONSTRATION, f"{topic}: no gripper messages")
    grip = _restamp_batches(
        cdr_batch.joint_states_from_cdr(messages.data), messages.log_ns, topic, log
    )
    stamps, widths = [], []
    for b in grip:
        k = b.names.index(GRIPPER_JOINT) if GRIPPER_JOINT in b.names else 0
        name = b.names[k] if b.names else ""
        signals.check_width_topic(name, b.position[:, k] if b.names else b.position[:, 0], topic)
        stamps.append(b.stamp_ns)
        widths.append(b.position[:, k])
    stamp_ns = np.concatenate(stamps)
    order = np.argsort(stamp_ns, kind="stable")
    return stamp_ns[order], np.concatenate(widths)[order]


def _tf_tree(raw, sources, log) -> TfTree | None:
    rows = {}
    for topic in (sources.tf_static_topic, sources.tf_topic):
        messages = raw.get(topic)
        rows[topic] = cdr_batch.transforms_from_cdr(messages.data if messages else [])
    return TfTree(static=rows[sources.tf_static_topic], dynamic=rows[sources.tf_topic])


def _tracked_objects(raw, sources, log):
    """name -> (stamps [ns], positions (k, 3), quaternions wxyz (k, 4)), and the frame."""
    topic = sources.objects_topic
    messages = raw[topic]
    rows = cdr_batch.tracked_objects_from_cdr(messages.data)
    log_ns = np.asarray(messages.log_ns, dtype=np.int64)[rows.message_index]
    stamps = _stamps(rows.stamp_ns, log_ns, topic, log)
    tracks = {}
    for name in dict.fromkeys(rows.name):
        m = rows.name == name
        tracks[name] = (stamps[m], rows.position[m], rows.quaternion_wxyz[m])
    frame = next((f for f in rows.frame_id if f), "")
    if sources.base_frame and frame and sources.base_frame != frame:
        tree = _tf_tree(raw, sources, log)
        tracks = {n: _in_base(tree, frame, sources.base_frame, *tr) for n, tr in tracks.items()}
        frame = sources.base_frame
    return tracks, frame


def _in_base(tree: TfTree, frame: str, base: str, stamps, p, q):
    """Poses ``(p, q)`` given in ``frame`` at ``stamps``, expressed in ``base``."""
    p_bf, q_bf = tree.pose_of(frame, base, stamps)
    p_b, q_b = pose_compose(p_bf, q_bf, p, q)
    return stamps, p_b, q_b


def _tf_objects(raw, sources, log):
    tree = _tf_tree(raw, sources, log)
    frames = _object_frames(sources)
    base = sources.base_frame or tree.root_of(next(iter(frames.values())))
    dynamic = cdr_batch.transforms_from_cdr(raw[sources.tf_topic].data)
    tracks = {}
    for name, frame in frames.items():
        stamps = np.unique(dynamic.stamp_ns[dynamic.child == frame])
        if not len(stamps):  # a static object frame: one pose, at the first transform
            stamps = dynamic.stamp_ns[:1] if len(dynamic.stamp_ns) else np.zeros(1, np.int64)
        p, q = tree.pose_of(frame, base, stamps)
        tracks[name] = (stamps, p, q)
    return tracks, base


def _pose_stamped_objects(raw, sources, log):
    tree = None
    tracks, base = {}, sources.base_frame
    for name, topic in _object_topics(sources).items():
        messages = raw[topic]
        if not len(messages.log_ns):
            raise LearningError(ErrorCode.NO_OBJECTS, f"{topic}: no poses of object {name!r}")
        rows = cdr_batch.pose_stamped_from_cdr(messages.data)
        stamps = _stamps(rows.stamp_ns, messages.log_ns, topic, log)
        frame = next((f for f in rows.frame_id if f), "")
        base = base or frame
        track = (stamps, rows.position, rows.quaternion_wxyz)
        if frame and frame != base:
            tree = tree or _tf_tree(raw, sources, log)
            track = _in_base(tree, frame, base, *track)
        tracks[name] = track
    return tracks, base


_OBJECT_READERS = {
    "tracked_objects": _tracked_objects,
    "tf": _tf_objects,
    "pose_stamped": _pose_stamped_objects,
}


def _object_fields(tracks: dict, t_ns: np.ndarray, origin_ns: int, path):
    """Names, first poses and the tracks resampled onto the arm samples."""
    if not tracks:
        raise LearningError(ErrorCode.NO_OBJECTS, f"{path}: no object was ever seen")
    t = signals.seconds_from_stamps(t_ns, origin_ns)
    names, first_p, first_q, trajectories = [], [], [], {}
    for name, (stamps, p, q) in tracks.items():
        order = np.argsort(stamps, kind="stable")
        ts = signals.seconds_from_stamps(np.asarray(stamps)[order], origin_ns)
        p, q = np.asarray(p)[order], np.asarray(q)[order]
        names.append(name)
        first_p.append(p[0])
        first_q.append(q[0])
        trajectories[name] = (
            signals.resample_rows(t, ts, p),
            signals.resample_quaternions(t, ts, q),
        )
    return (
        names,
        np.asarray(first_p).reshape(-1, 3),
        np.asarray(first_q).reshape(-1, 4),
        trajectories,
    )


def read_demonstration(
    path: str | os.PathLike,
    robot_description: str = "",
    end_effector_frame: str = "",
    sources: DemonstrationSources | None = None,
    joint_names: list | None = None,
    robot=None,
    log: Callable[[str], None] | None = None,
) -> Demonstration:
    """A :class:`Demonstration` from a recorded rosbag2 bag.

    Parameters
    ----------
    path : path-like
        Bag directory, or a single ``.mcap``/``.db3`` file.
    robot_description, end_effector_frame : str
        Stored in the demonstration for forward kinematics.
    sources : DemonstrationSources, optional
        Where the signals are (default: the project's three-topic format).
    joint_names : list of str, optional
        The arm joints, in order, when ``sources.arm_joints`` is empty (e.g. the chain of the
        robot model to the end-effector frame). Default: the joints of the first joint-state
        message, the gripper joint left out.
    robot : RobotInfo, optional
        The catalog entry of a built-in robot (gripper tables and ranges).
    log : callable, optional
        Called with one line per warning (a truncated file, merged duplicate stamps, unstamped
        topics).

    Returns
    -------
    Demonstration
        One sample per arm joint-state message (time from the first), gripper opening and object
        poses interpolated onto those instants, object poses of the first sighting.

    Raises
    ------
    LearningError
        ``BAG_NOT_FOUND``, ``BAG_UNREADABLE``, ``MISSING_TOPICS`` (every missing topic named, the
        bag's topics listed), ``INVALID_SOURCES``, ``MISSING_JOINT``, ``DUPLICATE_JOINT_NAME``,
        ``INVALID_GRIPPER_WIDTH``, ``UNKNOWN_FRAME``, ``EMPTY_DEMONSTRATION``, ``NO_OBJECTS``.
    """
    sources = sources or DemonstrationSources()
    log = log or (lambda _line: None)
    check_sources(sources)
    bag = open_bag(path, log)
    wanted = needed_topics(sources)
    _check_topics(bag, wanted, sources)
    raw = bag.read([t for t in wanted if t in bag.topics])
    batches = _joint_state_batches(raw, sources, path, log)
    stamp_ns, q, arm_joints = _arm(batches, sources.arm_joints or joint_names, sources, log)
    g_ns, width = _gripper(raw, batches, sources, robot, log)
    tracks, frame = _OBJECT_READERS[sources.objects_source](raw, sources, log)
    origin = int(stamp_ns[0])
    t = signals.seconds_from_stamps(stamp_ns, origin)
    names, first_p, first_q, trajectories = _object_fields(tracks, stamp_ns, origin, path)
    frame = frame or next((b.frame_id for b in batches if b.frame_id), "")
    gripper_t = signals.seconds_from_stamps(g_ns, origin)
    return Demonstration(
        t=t,
        joint_names=arm_joints,
        joint_positions=q,
        gripper_width=signals.resample_rows(t, gripper_t, width),
        object_names=names,
        object_positions=first_p,
        object_quaternions=first_q,
        robot_description=robot_description,
        end_effector_frame=end_effector_frame,
        frame_id=frame or "world",
        stamp=divmod(origin, 1_000_000_000),
        source=str(Path(path).absolute()),
        object_trajectories=trajectories,
    )

"""Demonstration bag -> :class:`~dmp_lfd.learning.demonstration.Demonstration`.

:func:`read_demonstration` reads a bag as a user records it with ``ros2 bag record`` (MCAP or
sqlite3, any compression, split, truncated, with topics it does not need such as service events),
taking each signal where :class:`~dmp_lfd.io.sources.DemonstrationSources` says it is:

1. the storage layer (:mod:`dmp_lfd.io.bag_storage`) returns the raw payloads of only the
   topics the sources name, so nothing else in the bag is ever parsed;
2. the batch decoders (:mod:`dmp_lfd.io.cdr_batch`) turn them into numpy arrays;
3. :mod:`dmp_lfd.io.signals` merges the joint states by name (several publishers on one topic;
   messages without positions, such as a velocity-only driver's, are left out) and converts a
   gripper joint into an opening; :mod:`dmp_lfd.io.object_tracks` gives the objects' poses in one
   frame.

Time: stamps stay integer nanoseconds until the first arm sample's stamp is subtracted, so epoch
stamps keep their nanoseconds; a stamp of 0 is a stamp (simulated time starts there). A publisher
whose messages are all unstamped (every header stamp 0) is timed by the bag's log times instead.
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
from dmp_lfd.io.object_tracks import object_topics, object_tracks
from dmp_lfd.io.sources import DemonstrationSources, check_sources
from dmp_lfd.learning.demonstration import Demonstration

__all__ = ["read_demonstration", "needed_topics"]

_JOINT_STATE = "sensor_msgs/msg/JointState"
_TF = "tf2_msgs/msg/TFMessage"
_POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
_TRACKED = "lfd_msgs/msg/TrackedObjects"


def needed_topics(sources: DemonstrationSources) -> tuple[dict[str, str], set]:
    """The topics ``sources`` reads, with the message type each must have, and those of them
    that may be missing (tf when only some poses may need it; a gripper topic that may carry the
    gripper joint)."""
    topics = {sources.joint_states_topic: _JOINT_STATE}
    optional = set()
    if sources.gripper_topic and sources.gripper_topic != sources.joint_states_topic:
        topics[sources.gripper_topic] = _JOINT_STATE
        if sources.gripper_joint:
            optional.add(sources.gripper_topic)
    if sources.objects_source == "tracked_objects":
        topics[sources.objects_topic] = _TRACKED
    elif sources.objects_source == "pose_stamped":
        topics.update(dict.fromkeys(object_topics(sources).values(), _POSE_STAMPED))
    if sources.objects_source != "tracked_objects" or sources.base_frame:
        topics[sources.tf_topic] = _TF
        topics[sources.tf_static_topic] = _TF
        optional.add(sources.tf_static_topic)
        if sources.objects_source != "tf":
            optional.add(sources.tf_topic)
    return topics, optional


def _check_topics(bag: RecordedBag, wanted: dict[str, str], optional: set) -> None:
    """``MISSING_TOPICS`` naming every missing topic and every topic of another type."""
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


def _joint_state_batches(messages, topic: str, log) -> list:
    """The decoded messages of a JointState topic that carry positions; each publisher (name
    list) whose stamps are all 0 is timed by the bag's log times."""
    batches = [
        b
        for b in cdr_batch.joint_states_from_cdr(messages.data)
        if b.names and b.position.shape[1] == len(b.names)
    ]
    log_ns = np.asarray(messages.log_ns, dtype=np.int64)
    for names in dict.fromkeys(b.names for b in batches):
        own = [b for b in batches if b.names == names]
        if sum(len(b.index) for b in own) > 1 and not any(np.any(b.stamp_ns) for b in own):
            log(f"{topic}: every header stamp of {list(names)} is 0, timing it by log times")
            for b in own:
                b.stamp_ns = log_ns[b.index]
    return batches


def _arm(batches, arm_joints, sources, path, log):
    """(stamps [ns], positions (n, nj), joint names) of the arm, at least two samples."""
    topic = sources.joint_states_topic
    if not arm_joints and batches:
        skip = {sources.gripper_joint, GRIPPER_JOINT}
        first = min(batches, key=lambda b: int(b.index[0]))
        arm_joints = [j for j in first.names if j not in skip]
    if not arm_joints:
        raise LearningError(
            ErrorCode.MISSING_JOINT,
            f"{path}: no arm joint on {topic}: name the robot (its chain to the end-effector "
            "frame) or arm_joints",
        )
    stamp_ns, q, report = signals.merge_joint_states(batches, list(arm_joints), topic)
    _log_report(report, log)
    if len(stamp_ns) < 2:
        raise LearningError(
            ErrorCode.EMPTY_DEMONSTRATION,
            f"{path}: {len(stamp_ns)} arm sample(s) on {topic}, at least 2 are needed",
        )
    return stamp_ns, q, list(arm_joints)


def _log_report(report, log) -> None:
    """One line when the merge dropped, merged or sorted anything."""
    if report.dropped_incomplete or report.duplicate_stamps or report.out_of_order:
        log(f"{report.topic}: {report}")


def _gripper_joint(raw, joint_batches, sources, robot, log):
    """(stamps [ns], openings [m]) of ``sources.gripper_joint``, from ``gripper_topic`` when that
    topic carries it, else from the joint states."""
    batches, topic = joint_batches, sources.joint_states_topic
    own = raw.get(sources.gripper_topic)
    if own is not None and len(own.log_ns) and sources.gripper_topic != topic:
        candidates = _joint_state_batches(own, sources.gripper_topic, log)
        if any(sources.gripper_joint in b.names for b in candidates):
            batches, topic = candidates, sources.gripper_topic
    stamp_ns, q, report = signals.merge_joint_states(batches, [sources.gripper_joint], topic)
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


def _gripper(raw, joint_batches, sources, robot, log):
    """(stamps [ns], opening widths [m]) of the gripper."""
    if sources.gripper_joint:
        return _gripper_joint(raw, joint_batches, sources, robot, log)
    topic = sources.gripper_topic
    grip = _joint_state_batches(raw[topic], topic, log)
    if not grip:
        raise LearningError(ErrorCode.EMPTY_DEMONSTRATION, f"{topic}: no gripper messages")
    stamps, widths = [], []
    for b in grip:
        k = b.names.index(GRIPPER_JOINT) if GRIPPER_JOINT in b.names else 0
        signals.check_width_topic(b.names[k], b.position[:, k], topic)
        stamps.append(b.stamp_ns)
        widths.append(b.position[:, k])
    stamp_ns = np.concatenate(stamps)
    order = np.argsort(stamp_ns, kind="stable")
    return stamp_ns[order], np.concatenate(widths)[order]


def _object_fields(tracks: dict, t_ns: np.ndarray, origin_ns: int, path):
    """Names, first poses (unit quaternions) and the tracks resampled onto the arm samples."""
    if not tracks:
        raise LearningError(ErrorCode.NO_OBJECTS, f"{path}: no object was ever seen")
    t = signals.seconds_from_stamps(t_ns, origin_ns)
    names, first_p, first_q, trajectories = [], [], [], {}
    for name, (stamps, p, q) in tracks.items():
        order = np.argsort(stamps, kind="stable")
        ts = signals.seconds_from_stamps(np.asarray(stamps)[order], origin_ns)
        p, q = np.asarray(p)[order], np.asarray(q)[order]
        q_track = signals.resample_quaternions(t, ts, q)  # INVALID_QUATERNION for a zero one
        names.append(name)
        first_p.append(p[0])
        first_q.append(q[0] / np.linalg.norm(q[0]))
        trajectories[name] = (signals.resample_rows(t, ts, p), q_track)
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
    wanted, optional = needed_topics(sources)
    _check_topics(bag, wanted, optional)
    raw = bag.read([t for t in wanted if t in bag.topics])
    topic = sources.joint_states_topic
    batches = _joint_state_batches(raw[topic], topic, log)
    stamp_ns, q, arm_joints = _arm(batches, sources.arm_joints or joint_names, sources, path, log)
    g_ns, width = _gripper(raw, batches, sources, robot, log)
    tracks, frame = object_tracks(raw, sources, log)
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

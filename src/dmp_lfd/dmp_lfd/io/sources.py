"""Where each signal of a recorded demonstration comes from: the demonstration sources schema.

One dataclass, :class:`DemonstrationSources`, describes the topics and conversions of a bag:

- **arm joints**: ``sensor_msgs/JointState`` on ``joint_states_topic``, which may have several
  publishers (each message updates the joints it names); the joints are ``arm_joints``, or the
  robot description's chain to the end-effector frame;
- **gripper opening** [m]: a width topic (``gripper_topic``, a one-joint ``JointState`` as the
  project's teacher records it), or a joint inside the joint states (``gripper_joint``) converted
  to an opening by ``gripper_mapping``: a built-in gripper (``robotiq_2f140``, ``panda_hand``,
  tables of the catalog in :mod:`dmp_lfd.kinematics.robots`), ``auto`` (the built-in gripper whose
  joint that is), or ``linear`` (``gripper_scale * q + gripper_offset``);
- **objects**: ``lfd_msgs/TrackedObjects`` on ``objects_topic``; or named frames on ``/tf`` and
  ``/tf_static`` (``tf2_msgs/TFMessage``) resolved through the tree into ``base_frame``; or one
  ``geometry_msgs/PoseStamped`` topic per object, whose ``header.frame_id`` is resolved through
  the tf tree when it is not ``base_frame``.

The same fields are ``learn_cli``'s options, ``learn_node``'s parameters and (when set) the
``sources`` of a ``LearnDMPLfD`` request, all made from these specs (:mod:`dmp_lfd.settings`).
This module is ROS-free.
"""

from __future__ import annotations

from dataclasses import dataclass

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.settings import live_setting

__all__ = [
    "OBJECT_SOURCES",
    "GRIPPER_MAPPINGS",
    "DemonstrationSources",
    "named_pairs",
    "check_sources",
]

#: How the objects were recorded.
OBJECT_SOURCES = ("tracked_objects", "tf", "pose_stamped")
#: How a gripper joint becomes an opening width.
GRIPPER_MAPPINGS = ("auto", "robotiq_2f140", "panda_hand", "linear")


@dataclass
class DemonstrationSources:
    """The topics of a demonstration bag and how they become a demonstration.

    Attributes
    ----------
    joint_states_topic : str
        The ``sensor_msgs/JointState`` topic of the arm (any number of publishers).
    arm_joints : tuple of str
        Arm joints to learn, in order; empty: the robot description's chain to the end-effector
        frame.
    gripper_topic : str
        Gripper opening topic (a one-joint ``sensor_msgs/JointState``, position in m); unused
        when ``gripper_joint`` is set.
    gripper_joint : str
        A joint in the joint states that measures the gripper (e.g. ``finger_joint``); empty:
        use ``gripper_topic``.
    gripper_mapping : str
        How ``gripper_joint`` becomes an opening: a built-in gripper, ``auto`` (the built-in
        gripper of that joint), or ``linear`` (``gripper_scale * q + gripper_offset``).
    gripper_scale : float
        [1] Factor a of the linear gripper mapping (opening per joint unit).
    gripper_offset : float
        [m] Offset b of the linear gripper mapping.
    objects_source : str
        How the objects were recorded.
    objects_topic : str
        The ``lfd_msgs/TrackedObjects`` topic (``objects_source`` ``tracked_objects``).
    object_frames : tuple of str
        For ``objects_source`` ``tf``: the objects as ``name=frame`` (or a frame, named by
        itself).
    object_topics : tuple of str
        For ``objects_source`` ``pose_stamped``: the objects as ``name=topic`` (or a topic,
        named by its last part).
    base_frame : str
        Frame the object poses are expressed in; empty: the frame of the recorded poses
        (``tracked_objects``, ``pose_stamped``) or the root of the tf tree (``tf``).
    tf_topic : str
        The ``tf2_msgs/TFMessage`` topic.
    tf_static_topic : str
        The ``tf2_msgs/TFMessage`` topic of the static transforms.
    """

    joint_states_topic: str = live_setting("/joint_states")
    arm_joints: tuple = live_setting((), type=tuple[str, ...])
    gripper_topic: str = live_setting("/gripper_width")
    gripper_joint: str = live_setting("")
    gripper_mapping: str = live_setting("auto", choices=GRIPPER_MAPPINGS)
    gripper_scale: float = live_setting(1.0, -100, 100)
    gripper_offset: float = live_setting(0.0, -10.0, 10.0)
    objects_source: str = live_setting("tracked_objects", choices=OBJECT_SOURCES)
    objects_topic: str = live_setting("/tracked_objects")
    object_frames: tuple = live_setting((), type=tuple[str, ...])
    object_topics: tuple = live_setting((), type=tuple[str, ...])
    base_frame: str = live_setting("")
    tf_topic: str = live_setting("/tf")
    tf_static_topic: str = live_setting("/tf_static")


def named_pairs(entries, what: str, default_name) -> dict[str, str]:
    """``("name=value", "value", ...)`` as ``{name: value}``; a bare value is named by
    ``default_name(value)``.

    Raises
    ------
    LearningError
        ``INVALID_SOURCES`` for an empty entry or a name given twice.
    """
    out: dict[str, str] = {}
    for entry in entries:
        name, sep, value = entry.partition("=")
        if not sep:
            name, value = default_name(entry), entry
        name, value = name.strip(), value.strip()
        if not name or not value:
            raise LearningError(ErrorCode.INVALID_SOURCES, f"{what}: entry {entry!r} is empty")
        if name in out:
            raise LearningError(ErrorCode.INVALID_SOURCES, f"{what}: object {name!r} given twice")
        out[name] = value
    return out


def check_sources(sources: DemonstrationSources) -> None:
    """Refuse contradictory sources (``INVALID_SOURCES``), naming the field."""
    if sources.objects_source not in OBJECT_SOURCES:
        raise LearningError(
            ErrorCode.INVALID_SOURCES,
            f"objects_source {sources.objects_source!r} is not one of {OBJECT_SOURCES}",
        )
    if sources.gripper_mapping not in GRIPPER_MAPPINGS:
        raise LearningError(
            ErrorCode.INVALID_SOURCES,
            f"gripper_mapping {sources.gripper_mapping!r} is not one of {GRIPPER_MAPPINGS}",
        )
    if sources.objects_source == "tf" and not sources.object_frames:
        raise LearningError(
            ErrorCode.INVALID_SOURCES, "objects_source tf needs object_frames (name=frame)"
        )
    if sources.objects_source == "pose_stamped" and not sources.object_topics:
        raise LearningError(
            ErrorCode.INVALID_SOURCES, "objects_source pose_stamped needs object_topics"
        )
    if sources.gripper_mapping == "linear" and not sources.gripper_joint:
        raise LearningError(
            ErrorCode.INVALID_SOURCES, "gripper_mapping linear needs gripper_joint"
        )
    if not sources.gripper_joint and not sources.gripper_topic:
        raise LearningError(
            ErrorCode.INVALID_SOURCES, "neither gripper_joint nor gripper_topic is set"
        )

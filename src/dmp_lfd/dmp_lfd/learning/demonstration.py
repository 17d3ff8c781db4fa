"""A demonstration as numpy arrays (the ROS-free twin of ``lfd_msgs/msg/LfDDemonstration``).

:func:`validate_demonstration` checks everything the service must reject before any math runs, and
raises :class:`~dmp_lfd.errors.LearningError` with the error code and the offending field. The
limits of a request (:class:`~dmp_lfd.learning.parameters.LearningLimits`) come first, so a request
too large for the node is refused in milliseconds; :func:`check_sizes` is the part a node can run
on a message's array lengths before converting it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from dmp_lfd.errors import DescriptionTooLarge, ErrorCode, LearningError
from dmp_lfd.learning.parameters import LearningLimits

__all__ = [
    "Demonstration",
    "validate_demonstration",
    "check_sizes",
    "QUATERNION_TOLERANCE",
    "DEFAULT_MAX_SAMPLES",
    "MIN_SEGMENT_SAMPLES",
]

#: A quaternion counts as unit when ``abs(norm - 1)`` is at most this (it is then normalised).
QUATERNION_TOLERANCE = 1e-3

#: Default limit on the number of samples (10 min at 1 kHz); the node's ``max_samples`` parameter.
DEFAULT_MAX_SAMPLES = LearningLimits.max_samples

#: A segment needs at least this many samples for its DMP (positions, velocities, accelerations).
MIN_SEGMENT_SAMPLES = 3


@dataclass
class Demonstration:
    """One kinesthetic demonstration (thesis section 3.2.2).

    Attributes
    ----------
    t : ndarray, shape (n,)
        Time from the first sample [s], strictly increasing.
    joint_names : list of str, length nj
        May be empty when ``positions``/``quaternions`` are given.
    joint_positions : ndarray, shape (n, nj)
        Joint positions [rad or m]; shape (n, 0) when no joints are given.
    gripper_width : ndarray, shape (n,)
        Gripper opening [m].
    object_names : list of str, length m
    object_positions : ndarray, shape (m, 3)
        Object positions at the start [m], in ``frame_id``.
    object_quaternions : ndarray, shape (m, 4)
        Object orientations at the start, unit quaternions **wxyz**.
    positions, quaternions : ndarray, shape (n, 3) and (n, 4), or None
        End-effector poses (wxyz). None: computed by forward kinematics.
    robot_description : str
        Built-in robot name, URDF/MJCF text, or a URDF/MJCF file path (needed when poses are
        absent).
    end_effector_frame : str
    frame_id : str
        Frame of the poses and objects.
    stamp : tuple of int
        ``(sec, nanosec)`` of the first sample, kept for the task's header.
    source : str
        Where it came from (a bag path, "service request").
    object_trajectories : dict, optional
        Tracked object poses resampled onto ``t``: name -> (positions (n, 3), quaternions (n, 4)
        wxyz), when read from a bag. The segmentation uses the initial poses only (thesis 3.3.2).
    """

    t: np.ndarray
    joint_names: list
    joint_positions: np.ndarray
    gripper_width: np.ndarray
    object_names: list
    object_positions: np.ndarray
    object_quaternions: np.ndarray
    positions: np.ndarray | None = None
    quaternions: np.ndarray | None = None
    robot_description: str = ""
    end_effector_frame: str = ""
    frame_id: str = "world"
    stamp: tuple = (0, 0)
    source: str = field(default="")
    object_trajectories: dict | None = None

    @property
    def n_samples(self) -> int:
        return int(np.asarray(self.t).shape[0])

    @property
    def has_poses(self) -> bool:
        return self.positions is not None and self.quaternions is not None


def _finite(name: str, x: np.ndarray) -> None:
    x = np.asarray(x, dtype=float)
    if x.size and not np.all(np.isfinite(x)):
        bad = np.argwhere(~np.isfinite(x))[0]
        raise LearningError(
            ErrorCode.NON_FINITE_VALUES,
            f"{name}: non-finite value at index {tuple(int(b) for b in bad)}",
        )


def _unit(name: str, q: np.ndarray) -> np.ndarray:
    norms = np.linalg.norm(q, axis=-1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_TOLERANCE)
    if bad.size:
        raise LearningError(
            ErrorCode.INVALID_QUATERNION,
            f"{name}[{int(bad[0])}]: quaternion norm {norms[bad[0]]:.6g} is not 1 "
            f"(tolerance {QUATERNION_TOLERANCE}); {bad.size} such entries",
        )
    return q / norms[..., None]


def check_sizes(
    n_samples: int,
    n_joints: int,
    n_objects: int,
    limits: LearningLimits,
    n_message_samples: int = 0,
) -> None:
    """Refuse a demonstration with more samples, joints or objects than ``limits`` allow.

    Parameters
    ----------
    n_samples : int
        The longest per-sample array of the demonstration.
    n_joints : int
        Joint names.
    n_objects : int
    limits : LearningLimits
    n_message_samples : int
        The longest array of the message-per-sample forms (``joint_trajectory.points``,
        ``end_effector_poses``), bounded by ``limits.max_message_samples``.

    Raises
    ------
    LearningError
        ``DEMONSTRATION_TOO_LARGE``.
    """
    for count, limit, field_name, what in (
        (n_samples, limits.max_samples, "max_samples", "joint_trajectory.points: {} samples"),
        (
            n_message_samples,
            limits.max_message_samples,
            "max_message_samples",
            "joint_trajectory.points / end_effector_poses: {} messages (use the compact form, "
            "sample_times and joint_positions)",
        ),
        (n_joints, limits.max_joints, "max_joints", "joint_trajectory.joint_names: {} joints"),
        (n_objects, limits.max_objects, "max_objects", "objects: {} objects"),
    ):
        if count > limit:
            raise LearningError(
                ErrorCode.DEMONSTRATION_TOO_LARGE,
                f"{what.format(count)}, more than {field_name} = {limit}",
            )


def _check_description_length(description: str, limits: LearningLimits) -> None:
    # len() counts characters, at most the UTF-8 byte count: encode only near the limit.
    size, unit = len(description), "bytes or more"
    if size <= limits.max_description_size // 4:
        return
    if size <= limits.max_description_size:
        size, unit = len(description.encode("utf-8")), "bytes"
    if size > limits.max_description_size:
        raise DescriptionTooLarge(
            "the text", size, "max_description_size", limits.max_description_size, unit
        )


def _check_duration(t: np.ndarray, limits: LearningLimits) -> None:
    duration = float(t[-1] - t[0])
    if not duration <= limits.max_duration:  # also an overflow to inf
        raise LearningError(
            ErrorCode.DEMONSTRATION_TOO_LONG,
            f"joint_trajectory.points[].time_from_start: {duration:.6g} s from the first to the "
            f"last sample, more than max_duration = {limits.max_duration} s",
        )


def _check_spacing(dts: np.ndarray, limits: LearningLimits) -> None:
    i = int(np.argmin(dts))
    if dts[i] < limits.min_sample_spacing:
        raise LearningError(
            ErrorCode.SAMPLE_SPACING_TOO_SMALL,
            f"joint_trajectory.points[{i + 1}].time_from_start is {dts[i]:.3g} s after "
            f"points[{i}], less than min_sample_spacing = {limits.min_sample_spacing} s",
        )


def _check_joint_names(names) -> None:
    seen = set()
    for k, name in enumerate(names):
        if name in seen:
            raise LearningError(
                ErrorCode.DUPLICATE_JOINT_NAME,
                f"joint_trajectory.joint_names[{k}] {name!r} appears more than once",
            )
        seen.add(name)


def _check_gripper_width(width: np.ndarray, limits: LearningLimits) -> None:
    bad = np.flatnonzero((width < 0.0) | (width > limits.max_gripper_width))
    if bad.size:
        raise LearningError(
            ErrorCode.INVALID_GRIPPER_WIDTH,
            f"gripper_width[{int(bad[0])}] = {width[bad[0]]:.6g} m is outside 0 .. "
            f"max_gripper_width = {limits.max_gripper_width} m; {bad.size} such samples",
        )


def _check_sample_count(n: int) -> None:
    if n < 2:
        raise LearningError(
            ErrorCode.EMPTY_DEMONSTRATION,
            f"joint_trajectory.points: {max(n, 0)} sample(s), at least 2 are needed",
        )
    if n < MIN_SEGMENT_SAMPLES:
        raise LearningError(
            ErrorCode.NO_SEGMENTS,
            f"joint_trajectory.points: {n} samples, a segment needs at least "
            f"{MIN_SEGMENT_SAMPLES}",
        )


def _check_shapes(demo: Demonstration, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``INCONSISTENT_LENGTHS`` checks; the joint positions and gripper widths as arrays."""
    jp = np.asarray(demo.joint_positions, dtype=float)
    if jp.ndim != 2 or jp.shape != (n, len(demo.joint_names)):
        raise LearningError(
            ErrorCode.INCONSISTENT_LENGTHS,
            f"joint_trajectory: positions have shape {jp.shape}, expected ({n}, "
            f"{len(demo.joint_names)}) (samples x joint_names)",
        )
    width = np.asarray(demo.gripper_width, dtype=float)
    if width.shape != (n,):
        raise LearningError(
            ErrorCode.INCONSISTENT_LENGTHS, f"gripper_width: {width.size} values for {n} samples"
        )
    if demo.has_poses:
        if np.shape(demo.positions) != (n, 3) or np.shape(demo.quaternions) != (n, 4):
            raise LearningError(
                ErrorCode.INCONSISTENT_LENGTHS,
                f"end_effector_poses: {np.shape(demo.positions)[0]} poses for {n} samples",
            )
    elif not demo.joint_names:
        raise LearningError(
            ErrorCode.INCONSISTENT_LENGTHS,
            "joint_trajectory.joint_names is empty and end_effector_poses is empty: "
            "nothing to learn the end-effector path from",
        )
    m = len(demo.object_names)
    if np.shape(demo.object_positions) != (m, 3) or np.shape(demo.object_quaternions) != (m, 4):
        raise LearningError(
            ErrorCode.INCONSISTENT_LENGTHS, "objects: pose arrays do not match names"
        )
    return jp, width


def _check_all_finite(
    demo: Demonstration, t: np.ndarray, jp: np.ndarray, width: np.ndarray
) -> None:
    _finite("joint_trajectory.points[].time_from_start", t)
    _finite("joint_trajectory.points[].positions", jp)
    _finite("gripper_width", width)
    if demo.has_poses:
        _finite("end_effector_poses.position", demo.positions)
        _finite("end_effector_poses.orientation", demo.quaternions)
    _finite("objects[].pose.position", demo.object_positions)
    _finite("objects[].pose.orientation", demo.object_quaternions)


def _check_times(t: np.ndarray, limits: LearningLimits) -> None:
    _check_duration(t, limits)
    dts = np.diff(t)
    if np.any(dts <= 0.0):
        i = int(np.flatnonzero(dts <= 0.0)[0])
        raise LearningError(
            ErrorCode.TIME_NOT_INCREASING,
            f"joint_trajectory.points[{i + 1}].time_from_start = {t[i + 1]:.9g} s is not after "
            f"points[{i}] ({t[i]:.9g} s)",
        )
    _check_spacing(dts, limits)


def _check_object_names(names) -> None:
    seen = set()
    for k, name in enumerate(names):
        if not name:
            raise LearningError(ErrorCode.DUPLICATE_OBJECT_NAME, f"objects[{k}].name is empty")
        if name in seen:
            raise LearningError(
                ErrorCode.DUPLICATE_OBJECT_NAME,
                f"objects[{k}].name {name!r} appears more than once",
            )
        seen.add(name)


def _check_pose_source(demo: Demonstration) -> None:
    """Without poses, forward kinematics needs a robot description and a frame."""
    if not demo.has_poses and not demo.robot_description:
        raise LearningError(
            ErrorCode.INVALID_ROBOT_DESCRIPTION,
            "robot_description is empty and end_effector_poses is empty: forward kinematics "
            "needs a robot name, URDF/MJCF text or a file",
        )
    if not demo.has_poses and not demo.end_effector_frame:
        raise LearningError(ErrorCode.UNKNOWN_FRAME, "end_effector_frame is empty")


def validate_demonstration(
    demo: Demonstration, max_samples: int | None = None, limits: LearningLimits | None = None
) -> Demonstration:
    """Check a demonstration; normalise its quaternions in place and return it.

    Parameters
    ----------
    demo : Demonstration
    max_samples : int, optional
        Overrides ``limits.max_samples``.
    limits : LearningLimits, optional
        Bounds on the request; default :class:`~dmp_lfd.learning.parameters.LearningLimits` ().

    Raises
    ------
    LearningError
        In the order checked: ``DEMONSTRATION_TOO_LARGE`` (more than ``max_samples`` samples,
        ``max_joints`` joints or ``max_objects`` objects), ``ROBOT_DESCRIPTION_TOO_LARGE`` (text
        longer than ``max_description_size`` bytes), ``EMPTY_DEMONSTRATION`` (fewer than 2
        samples), ``NO_SEGMENTS`` (fewer than :data:`MIN_SEGMENT_SAMPLES`),
        ``INCONSISTENT_LENGTHS``, ``NON_FINITE_VALUES``, ``DEMONSTRATION_TOO_LONG`` (more than
        ``max_duration`` [s]), ``TIME_NOT_INCREASING``, ``SAMPLE_SPACING_TOO_SMALL`` (two samples
        closer than ``min_sample_spacing`` [s]), ``INVALID_GRIPPER_WIDTH`` (outside 0 ..
        ``max_gripper_width`` [m]), ``DUPLICATE_JOINT_NAME``, ``INVALID_QUATERNION``,
        ``NO_OBJECTS``, ``DUPLICATE_OBJECT_NAME``, ``INVALID_ROBOT_DESCRIPTION`` when neither poses
        nor a robot description are given, or ``UNKNOWN_FRAME``.
    """
    limits = limits or LearningLimits()
    if max_samples is not None:
        limits = replace(limits, max_samples=int(max_samples))
    t = np.asarray(demo.t, dtype=float)
    n = t.shape[0] if t.ndim == 1 else -1
    check_sizes(n, len(demo.joint_names), len(demo.object_names), limits)
    _check_description_length(demo.robot_description, limits)
    _check_sample_count(n)
    jp, width = _check_shapes(demo, n)
    _check_all_finite(demo, t, jp, width)
    _check_times(t, limits)
    _check_gripper_width(width, limits)
    _check_joint_names(demo.joint_names)
    if demo.has_poses:
        demo.quaternions = _unit(
            "end_effector_poses.orientation", np.asarray(demo.quaternions, float)
        )
    if not demo.object_names:
        raise LearningError(ErrorCode.NO_OBJECTS, "objects: empty, at least one object is needed")
    demo.object_quaternions = _unit(
        "objects[].pose.orientation", np.asarray(demo.object_quaternions, float)
    )
    _check_object_names(demo.object_names)
    _check_pose_source(demo)
    demo.t = t
    demo.joint_positions = jp
    demo.gripper_width = width
    return demo

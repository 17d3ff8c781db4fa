"""A demonstration as numpy arrays (the ROS-free twin of ``lfd_msgs/msg/LfDDemonstration``).

:func:`validate_demonstration` checks everything the service must reject before any math runs, and
raises :class:`~dmp_lfd.errors.LearningError` with the error code and the offending field.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import ErrorCode, LearningError

__all__ = ["Demonstration", "validate_demonstration", "QUATERNION_TOLERANCE", "DEFAULT_MAX_SAMPLES"]

#: A quaternion counts as unit when ``abs(norm - 1)`` is at most this (it is then normalised).
QUATERNION_TOLERANCE = 1e-3

#: Default limit on the number of samples (10 min at 1 kHz); the node's ``max_samples`` parameter.
DEFAULT_MAX_SAMPLES = 600_000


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
        URDF/MJCF path or built-in robot name (needed when poses are absent).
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
            ErrorCode.NON_FINITE_VALUES, f"{name}: non-finite value at index {tuple(int(b) for b in bad)}"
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


def validate_demonstration(demo: Demonstration, max_samples: int = DEFAULT_MAX_SAMPLES) -> Demonstration:
    """Check a demonstration; normalise its quaternions in place and return it.

    Raises
    ------
    LearningError
        ``DEMONSTRATION_TOO_LARGE`` (more than ``max_samples`` samples), ``EMPTY_DEMONSTRATION``
        (fewer than 2), ``INCONSISTENT_LENGTHS``, ``NON_FINITE_VALUES``, ``TIME_NOT_INCREASING``,
        ``INVALID_QUATERNION``, ``NO_OBJECTS``, ``DUPLICATE_OBJECT_NAME``, or
        ``INVALID_ROBOT_DESCRIPTION`` when neither poses nor a robot description are given.
    """
    t = np.asarray(demo.t, dtype=float)
    n = t.shape[0] if t.ndim == 1 else -1
    if n > max_samples:
        raise LearningError(
            ErrorCode.DEMONSTRATION_TOO_LARGE,
            f"joint_trajectory.points: {n} samples, more than max_samples = {max_samples}",
        )
    if n < 2:
        raise LearningError(
            ErrorCode.EMPTY_DEMONSTRATION,
            f"joint_trajectory.points: {max(n, 0)} sample(s), at least 2 are needed",
        )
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
            ErrorCode.INCONSISTENT_LENGTHS,
            f"gripper_width: {width.size} values for {n} samples",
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
        raise LearningError(ErrorCode.INCONSISTENT_LENGTHS, "objects: pose arrays do not match names")
    _finite("joint_trajectory.points[].time_from_start", t)
    _finite("joint_trajectory.points[].positions", jp)
    _finite("gripper_width", width)
    if demo.has_poses:
        _finite("end_effector_poses.position", demo.positions)
        _finite("end_effector_poses.orientation", demo.quaternions)
    _finite("objects[].pose.position", demo.object_positions)
    _finite("objects[].pose.orientation", demo.object_quaternions)
    dts = np.diff(t)
    if np.any(dts <= 0.0):
        i = int(np.flatnonzero(dts <= 0.0)[0])
        raise LearningError(
            ErrorCode.TIME_NOT_INCREASING,
            f"joint_trajectory.points[{i + 1}].time_from_start = {t[i + 1]:.9g} s is not after "
            f"points[{i}] ({t[i]:.9g} s)",
        )
    if demo.has_poses:
        demo.quaternions = _unit("end_effector_poses.orientation", np.asarray(demo.quaternions, float))
    if m == 0:
        raise LearningError(ErrorCode.NO_OBJECTS, "objects: empty, at least one object is needed")
    demo.object_quaternions = _unit("objects[].pose.orientation",
                                    np.asarray(demo.object_quaternions, float))
    seen = set()
    for k, name in enumerate(demo.object_names):
        if not name:
            raise LearningError(ErrorCode.DUPLICATE_OBJECT_NAME, f"objects[{k}].name is empty")
        if name in seen:
            raise LearningError(ErrorCode.DUPLICATE_OBJECT_NAME,
                                f"objects[{k}].name {name!r} appears more than once")
        seen.add(name)
    if not demo.has_poses and not demo.robot_description:
        raise LearningError(
            ErrorCode.INVALID_ROBOT_DESCRIPTION,
            "robot_description is empty and end_effector_poses is empty: forward kinematics "
            "needs a URDF/MJCF path or a robot name",
        )
    if not demo.has_poses and not demo.end_effector_frame:
        raise LearningError(ErrorCode.UNKNOWN_FRAME, "end_effector_frame is empty")
    demo.t = t
    demo.joint_positions = jp
    demo.gripper_width = width
    return demo

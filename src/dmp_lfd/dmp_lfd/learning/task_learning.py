"""Learning a task from one demonstration: the whole pipeline (thesis sections 3.2.2 and 3.3).

:func:`learn_task` validates the demonstration (within the request limits), computes the
end-effector path by forward kinematics when only joints are given, segments it at task-critical
events (:func:`~dmp_lfd.learning.segmentation.segment_demonstration`) and learns one Cartesian DMP
per segment (dmp_core ``CartesianDMP``). The result is a :class:`Task` (ROS-free);
:mod:`dmp_lfd.io.conversions` turns it into ``lfd_msgs/msg/DMPLfDTask``.

Segment ``k`` runs from event ``k - 1`` (or the first sample) to event ``k`` (the last one to the
end of the demonstration), both samples included, so consecutive DMPs share their boundary pose.
Its goal is stored relative to the event's reference object:
``goal_in_task = object_pose * offset``.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass, field, replace

import numpy as np

from dmp_lfd.errors import ErrorCode, LearningError, MissingJoint
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.learning.demonstration import (
    MIN_SEGMENT_SAMPLES,
    Demonstration,
    validate_demonstration,
)
from dmp_lfd.learning.parameters import DmpSettings, LearningLimits, SegmentationParameters
from dmp_lfd.learning.segmentation import (
    EventKind,
    GripperAction,
    Segmentation,
    segment_demonstration,
)
from dmp_lfd.transforms import make_quaternions_continuous

__all__ = [
    "TaskSegment",
    "Task",
    "LearningResult",
    "learn_task",
    "validate_task_name",
    "check_task_bag_free",
    "chain_joint_names",
    "robot_model",
    "end_effector_path",
    "MIN_SEGMENT_SAMPLES",
]

#: Task names become file names: letters, digits, ``_``, ``-`` and ``.``, not starting with ``.``.
TASK_NAME_PATTERN = re.compile(r"^[A-Za-z0-9_][A-Za-z0-9_.\-]{0,127}$")


@dataclass
class TaskSegment:
    """One learned segment (``lfd_msgs/msg/DMPLfDTaskSegment``).

    Attributes
    ----------
    dmp : dmp_core.CartesianDMP
        Fitted on the segment, time from its start [s], poses in the task frame (wxyz).
    reference_object : str
        Empty: the goal stays in the task frame.
    offset_position : ndarray, shape (3,)
        Goal position in the reference object's frame [m]; zero when there is no reference.
    offset_quaternion : ndarray, shape (4,)
        Goal orientation in the reference object's frame, wxyz; identity when there is no
        reference.
    gripper_action : GripperAction
        What the gripper does when the segment ends.
    event_kind : EventKind
    held_object : str
    start_time, end_time : float
        [s] from the demonstration's first sample.
    """

    dmp: object
    reference_object: str
    offset_position: np.ndarray
    offset_quaternion: np.ndarray
    gripper_action: GripperAction
    event_kind: EventKind
    held_object: str
    start_time: float
    end_time: float


@dataclass
class Task:
    """A learned task (``lfd_msgs/msg/DMPLfDTask``); object poses at the demonstration's start."""

    name: str
    source: str
    robot_description: str
    end_effector_frame: str
    frame_id: str
    stamp: tuple
    object_names: list
    object_positions: np.ndarray
    object_quaternions: np.ndarray
    segments: list
    parameters: SegmentationParameters = field(default_factory=SegmentationParameters)


@dataclass
class LearningResult:
    """The task and how it was found (for figures and tests)."""

    task: Task
    segmentation: Segmentation
    positions: np.ndarray  # (n, 3) end-effector path used [m]
    quaternions: np.ndarray  # (n, 4) wxyz
    demonstration: Demonstration


def validate_task_name(name: str) -> str:
    """Return ``name`` if it is safe as a bag file name inside the output directory.

    Raises
    ------
    LearningError
        ``INVALID_TASK_NAME``: empty, a path (``/``, ``..``), a leading dot, or characters other
        than letters, digits, ``_``, ``-``, ``.`` (at most 128).
    """
    if not name or not TASK_NAME_PATTERN.match(name) or ".." in name:
        raise LearningError(
            ErrorCode.INVALID_TASK_NAME,
            f"task_name {name!r}: use 1 to 128 letters, digits, '_', '-' or '.', not starting "
            "with '.', no path separators or '..'",
        )
    return name


def check_task_bag_free(path: str | os.PathLike, overwrite: bool) -> None:
    """Refuse to write a task bag over anything at ``path`` unless ``overwrite``.

    Raises
    ------
    LearningError
        ``TASK_EXISTS``.
    """
    if not overwrite and os.path.lexists(path):
        raise LearningError(
            ErrorCode.TASK_EXISTS, f"{path} exists; it is replaced only with overwrite"
        )


def chain_joint_names(robot: RobotModel) -> list:
    """The joints from the model's root to the end-effector frame, root first.

    These set the end-effector pose, so a demonstration must give all of them; joints of other
    branches (gripper fingers) may be left out. Joints with more than one configuration value
    (continuous, spherical, free, or an MJCF body's several joints) are listed too: ``joint_names``
    cannot set them.
    """
    model = robot.model
    names = []
    j = model.frames[robot.frame_id].parentJoint
    while j > 0:
        if model.joints[j].nq > 0:
            names.append(model.names[j])
        j = model.parents[j]
    return names[::-1]


#: Robot models a cache passed to :func:`end_effector_path` keeps (the oldest goes first): keys may
#: be whole URDF/MJCF texts sent by clients.
ROBOT_MODEL_CACHE_SIZE = 8

#: Forward kinematics runs on at most this many configuration values at once (32 MB of float64):
#: the robot model's configuration has every joint, whichever the demonstration gives.
FK_CHUNK_VALUES = 1 << 22


def robot_model(
    description: str,
    end_effector_frame: str,
    robot_models: dict | None = None,
    limits: LearningLimits | None = None,
) -> RobotModel:
    """The robot model of ``description``, loaded within ``limits`` (``model_directories``,
    ``max_description_size``, ``max_description_joints``) and cached in ``robot_models`` by
    ``(description, frame)``, at most :data:`ROBOT_MODEL_CACHE_SIZE`.

    Raises
    ------
    RobotModelError
        The description cannot be loaded, is not allowed, or is too large.
    """
    limits = limits or LearningLimits()
    key = (description, end_effector_frame)
    model = robot_models.get(key) if robot_models is not None else None
    if model is None:
        model = RobotModel.from_description(
            description,
            end_effector_frame,
            limits.model_directories,
            limits.max_description_size,
            limits.max_description_joints,
        )
        if robot_models is not None:
            while len(robot_models) >= ROBOT_MODEL_CACHE_SIZE:
                del robot_models[next(iter(robot_models))]
            robot_models[key] = model
    return model


def end_effector_path(
    demo: Demonstration, robot_models: dict | None = None, limits: LearningLimits | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """End-effector positions (n, 3) [m] and quaternions (n, 4) wxyz of a validated demonstration.

    Given poses are used as they are; otherwise forward kinematics of the joint trajectory with
    the demonstration's robot description (thesis section 3.2.2, first step), loaded within
    ``limits`` (``model_directories``, ``max_description_size``, ``max_description_joints``).
    ``robot_models`` caches loaded models by ``(description, frame)``, at most
    :data:`ROBOT_MODEL_CACHE_SIZE`.

    Raises
    ------
    RobotModelError
        The description cannot be loaded (or is not allowed, or too large), ``UNKNOWN_JOINT``,
        or ``MISSING_JOINT`` when a joint of the chain to the end-effector frame is not given.
    """
    if demo.has_poses:
        return np.asarray(demo.positions, float), np.asarray(demo.quaternions, float)
    model = robot_model(demo.robot_description, demo.end_effector_frame, robot_models, limits)
    model.configuration_indices(demo.joint_names)  # UNKNOWN_JOINT before MISSING_JOINT
    given = set(demo.joint_names)
    missing = [j for j in chain_joint_names(model) if j not in given]
    if missing:
        raise MissingJoint(
            missing, demo.end_effector_frame, demo.joint_names, settable=model.joint_names
        )
    n = demo.n_samples
    step = max(1, FK_CHUNK_VALUES // max(model.model.nq, 1))
    if n <= step:
        return model.forward_kinematics(demo.joint_names, demo.joint_positions)
    parts = [
        model.forward_kinematics(demo.joint_names, demo.joint_positions[i : i + step])
        for i in range(0, n, step)
    ]
    return (np.concatenate([p for p, _ in parts]), np.concatenate([q for _, q in parts]))


def _build_task(demo: Demonstration, name: str, segments: list, parameters) -> Task:
    """The :class:`Task` of ``demo`` with the learned ``segments``."""
    return Task(
        name=name,
        source=demo.source,
        robot_description=demo.robot_description,
        end_effector_frame=demo.end_effector_frame,
        frame_id=demo.frame_id,
        stamp=demo.stamp,
        object_names=list(demo.object_names),
        object_positions=np.asarray(demo.object_positions, float).copy(),
        object_quaternions=np.asarray(demo.object_quaternions, float).copy(),
        segments=segments,
        parameters=parameters,
    )


def learn_task(
    demo: Demonstration,
    name: str = "task",
    parameters: SegmentationParameters | None = None,
    dmp_settings: DmpSettings | None = None,
    max_samples: int | None = None,
    robot_models: dict | None = None,
    limits: LearningLimits | None = None,
) -> LearningResult:
    """Learn a task from one demonstration (the learning pipeline, every step).

    Parameters
    ----------
    demo : Demonstration
    name : str
        Task name (checked by :func:`validate_task_name`).
    parameters : SegmentationParameters, optional
        Thesis Table 4.1 parameters; defaults as documented in :mod:`dmp_lfd.learning.parameters`.
    dmp_settings : DmpSettings, optional
    max_samples : int, optional
        Overrides ``limits.max_samples``: larger demonstrations are rejected
        (``DEMONSTRATION_TOO_LARGE``).
    robot_models : dict, optional
        Cache of :class:`RobotModel` by ``(description, frame)``, kept by the caller.
    limits : LearningLimits, optional
        Bounds on the request, checked before any work; default ``LearningLimits()`` (any
        description file path, as for a local user).

    Returns
    -------
    LearningResult

    Raises
    ------
    LearningError
        With the error code of ``LearnDMPLfD`` and a message naming the field; ``NO_SEGMENTS``
        when no segment has :data:`MIN_SEGMENT_SAMPLES` samples.
    """
    parameters = parameters or SegmentationParameters()
    dmp_settings = dmp_settings or DmpSettings()
    limits = limits or LearningLimits()
    if max_samples is not None:
        limits = replace(limits, max_samples=int(max_samples))
    try:
        parameters.validate()
    except ValueError as exc:
        raise LearningError(ErrorCode.INVALID_PARAMETERS, str(exc)) from exc
    validate_task_name(name)
    validate_demonstration(demo, limits=limits)
    positions, quaternions = end_effector_path(demo, robot_models, limits)
    quaternions = make_quaternions_continuous(quaternions)
    seg = segment_demonstration(
        demo.t,
        positions,
        quaternions,
        demo.gripper_width,
        demo.object_names,
        demo.object_positions,
        demo.object_quaternions,
        parameters,
    )
    segments = _learn_segments(demo.t, positions, quaternions, seg, dmp_settings)
    if not segments:
        raise LearningError(
            ErrorCode.NO_SEGMENTS,
            f"no segment of at least {MIN_SEGMENT_SAMPLES} samples between the "
            f"{len(seg.events)} event(s) in {demo.n_samples} samples",
        )
    task = _build_task(demo, name, segments, parameters)
    return LearningResult(task, seg, positions, quaternions, demo)


def _learn_segments(t, positions, quaternions, seg: Segmentation, settings: DmpSettings) -> list:
    from dmp_core import CartesianDMP  # the movement primitives (ROS-free)

    n = t.shape[0]
    boundaries = []  # (end index, event or None for the end)
    start = 0
    for ev in seg.events:
        if ev.index - start + 1 >= MIN_SEGMENT_SAMPLES:
            boundaries.append((ev.index, ev))
            start = ev.index
    if n - 1 - start + 1 >= MIN_SEGMENT_SAMPLES:
        boundaries.append((n - 1, None))
    segments = []
    start = 0
    for end, ev in boundaries:
        sl = slice(start, end + 1)
        dmp = CartesianDMP(n_basis=settings.n_basis, formulation=settings.formulation)
        dmp.fit(t[sl] - t[start], positions[sl], quaternions[sl])
        if ev is None:
            held = seg.manipulations and next(
                (m.object for m in seg.manipulations if m.start_index < end <= m.end_index), ""
            )
            segments.append(
                TaskSegment(
                    dmp=dmp,
                    reference_object="",
                    offset_position=np.zeros(3),
                    offset_quaternion=np.array([1.0, 0.0, 0.0, 0.0]),
                    gripper_action=GripperAction.NONE,
                    event_kind=EventKind.END,
                    held_object=held or "",
                    start_time=float(t[start]),
                    end_time=float(t[end]),
                )
            )
        else:
            segments.append(
                TaskSegment(
                    dmp=dmp,
                    reference_object=ev.reference_object,
                    offset_position=ev.offset_position.copy(),
                    offset_quaternion=ev.offset_quaternion.copy(),
                    gripper_action=ev.gripper_action,
                    event_kind=ev.kind,
                    held_object=ev.held_object,
                    start_time=float(t[start]),
                    end_time=float(t[end]),
                )
            )
        start = end
    return segments

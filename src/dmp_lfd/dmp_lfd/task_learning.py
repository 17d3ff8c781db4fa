"""Learning a task from one demonstration: the whole pipeline (thesis sections 3.2.2 and 3.3).

:func:`learn_task` validates the demonstration, computes the end-effector path by forward kinematics
when only joints are given, segments it at task-critical events
(:func:`~dmp_lfd.segmentation.segment_demonstration`) and learns one Cartesian DMP per segment
(dmp_core ``CartesianDMP``). The result is a :class:`Task` (ROS-free); :mod:`dmp_lfd.conversions`
turns it into ``lfd_msgs/msg/DMPLfDTask``.

Segment ``k`` runs from event ``k - 1`` (or the first sample) to event ``k`` (the last one to the
end of the demonstration), both samples included, so consecutive DMPs share their boundary pose. Its
goal is stored relative to the event's reference object: ``goal_in_task = object_pose * offset``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field

import numpy as np

from .demonstration import DEFAULT_MAX_SAMPLES, Demonstration, validate_demonstration
from .errors import ErrorCode, LearningError
from .parameters import DmpSettings, SegmentationParameters
from .robot_model import RobotModel
from .segmentation import EventKind, GripperAction, Segmentation, segment_demonstration
from .transforms import make_quaternions_continuous

__all__ = ["TaskSegment", "Task", "LearningResult", "learn_task", "validate_task_name",
           "end_effector_path"]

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
        Goal orientation in the reference object's frame, wxyz; identity when there is no reference.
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
    positions: np.ndarray      # (n, 3) end-effector path used [m]
    quaternions: np.ndarray    # (n, 4) wxyz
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


def end_effector_path(
    demo: Demonstration, robot_models: dict | None = None
) -> tuple[np.ndarray, np.ndarray]:
    """End-effector positions (n, 3) [m] and quaternions (n, 4) wxyz of a validated demonstration.

    Given poses are used as they are; otherwise forward kinematics of the joint trajectory with
    the demonstration's robot description (thesis section 3.2.2, first step). ``robot_models``
    caches loaded models by ``(description, frame)``.
    """
    if demo.has_poses:
        return np.asarray(demo.positions, float), np.asarray(demo.quaternions, float)
    key = (demo.robot_description, demo.end_effector_frame)
    model = robot_models.get(key) if robot_models is not None else None
    if model is None:
        model = RobotModel.from_description(demo.robot_description, demo.end_effector_frame)
        if robot_models is not None:
            robot_models[key] = model
    return model.forward_kinematics(demo.joint_names, demo.joint_positions)


def learn_task(
    demo: Demonstration,
    name: str = "task",
    parameters: SegmentationParameters | None = None,
    dmp_settings: DmpSettings | None = None,
    max_samples: int = DEFAULT_MAX_SAMPLES,
    robot_models: dict | None = None,
) -> LearningResult:
    """Learn a task from one demonstration (the learning pipeline, every step).

    Parameters
    ----------
    demo : Demonstration
    name : str
        Task name (checked by :func:`validate_task_name`).
    parameters : SegmentationParameters, optional
        Thesis Table 4.1 parameters; defaults as documented in :mod:`dmp_lfd.parameters`.
    dmp_settings : DmpSettings, optional
    max_samples : int
        Larger demonstrations are rejected (``DEMONSTRATION_TOO_LARGE``).
    robot_models : dict, optional
        Cache of :class:`RobotModel` by ``(description, frame)``, kept by the caller.

    Returns
    -------
    LearningResult

    Raises
    ------
    LearningError
        With the error code of ``LearnDMPLfD`` and a message naming the field.
    """
    parameters = parameters or SegmentationParameters()
    dmp_settings = dmp_settings or DmpSettings()
    try:
        parameters.validate()
    except ValueError as exc:
        raise LearningError(ErrorCode.INVALID_PARAMETERS, str(exc)) from exc
    validate_task_name(name)
    validate_demonstration(demo, max_samples)
    positions, quaternions = end_effector_path(demo, robot_models)
    quaternions = make_quaternions_continuous(quaternions)
    seg = segment_demonstration(
        demo.t, positions, quaternions, demo.gripper_width, demo.object_names,
        demo.object_positions, demo.object_quaternions, parameters,
    )
    segments = _learn_segments(demo.t, positions, quaternions, seg, dmp_settings)
    task = Task(
        name=name, source=demo.source, robot_description=demo.robot_description,
        end_effector_frame=demo.end_effector_frame, frame_id=demo.frame_id, stamp=demo.stamp,
        object_names=list(demo.object_names),
        object_positions=np.asarray(demo.object_positions, float).copy(),
        object_quaternions=np.asarray(demo.object_quaternions, float).copy(),
        segments=segments, parameters=parameters,
    )
    return LearningResult(task, seg, positions, quaternions, demo)


#: A segment needs at least this many samples for its DMP (positions, velocities, accelerations).
MIN_SEGMENT_SAMPLES = 3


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
                (m.object for m in seg.manipulations if m.start_index < end <= m.end_index), "")
            segments.append(TaskSegment(
                dmp=dmp, reference_object="", offset_position=np.zeros(3),
                offset_quaternion=np.array([1.0, 0.0, 0.0, 0.0]), gripper_action=GripperAction.NONE,
                event_kind=EventKind.END, held_object=held or "",
                start_time=float(t[start]), end_time=float(t[end]),
            ))
        else:
            segments.append(TaskSegment(
                dmp=dmp, reference_object=ev.reference_object,
                offset_position=ev.offset_position.copy(),
                offset_quaternion=ev.offset_quaternion.copy(),
                gripper_action=ev.gripper_action, event_kind=ev.kind,
                held_object=ev.held_object, start_time=float(t[start]), end_time=float(t[end]),
            ))
        start = end
    return segments

"""A learned task as the execution runs it: segments in, commands and a result out."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dmp_lfd.execution.codes import ExecuteErrorCode, ExecutionError, ExecutionState
from dmp_lfd.learning.segmentation import GripperAction

__all__ = ["ExecutionSegment", "segments_from_task", "ExecutionCommand", "ExecutionResult"]


@dataclass
class ExecutionSegment:
    """One segment ready to run.

    Attributes
    ----------
    dmp : dmp_core.CartesianDMP
        The learned DMP (its learned goal is used when there is no reference object).
    reference_object : str
        Object whose pose moves the goal; empty = none. The held object means the place it was
        grasped from (a put-back).
    goal_offset_position : ndarray, shape (3,)
        Goal position [m] in the reference object's frame.
    goal_offset_quaternion : ndarray, shape (4,)
        Goal orientation relative to the object, wxyz.
    gripper_action : GripperAction
        Gripper command when the segment ends.
    held_object : str
        Object in the gripper during the segment (empty = none).
    reference_demo_quaternion : ndarray, shape (4,), optional
        Orientation (wxyz) of the reference object in the demonstration (used for symmetric
        objects, see :attr:`ExecutionSettings.symmetric_objects`).
    """

    dmp: object
    reference_object: str = ""
    goal_offset_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    goal_offset_quaternion: np.ndarray = field(default_factory=lambda: np.array([1.0, 0, 0, 0]))
    gripper_action: GripperAction = GripperAction.NONE
    held_object: str = ""
    reference_demo_quaternion: np.ndarray | None = None


def segments_from_task(task) -> list[ExecutionSegment]:
    """Execution segments of a learned :class:`dmp_lfd.learning.task_learning.Task` (DMPs are
    copied).

    Raises
    ------
    ExecutionError
        ``INVALID_TASK`` when the task has no segments, or a goal offset that is not finite or
        not a unit quaternion.
    """
    from dmp_core import CartesianDMP

    if not task.segments:
        raise ExecutionError(ExecuteErrorCode.INVALID_TASK, "the task has no segments")
    out = []
    demo_orientation = {
        name: np.asarray(q, dtype=float)
        for name, q in zip(task.object_names, task.object_quaternions)
    }
    for i, s in enumerate(task.segments):
        offset = np.r_[
            np.asarray(s.offset_position, float), np.asarray(s.offset_quaternion, float)
        ]
        if (
            offset.shape != (7,)
            or not np.all(np.isfinite(offset))
            or abs(np.linalg.norm(offset[3:]) - 1.0) > 1e-3
        ):
            raise ExecutionError(
                ExecuteErrorCode.INVALID_TASK,
                f"segments[{i}].goal_offset must be a finite position and a unit "
                f"quaternion, got {offset.tolist()}",
            )
        out.append(
            ExecutionSegment(
                dmp=CartesianDMP.from_dict(s.dmp.to_dict()),
                reference_object=s.reference_object,
                goal_offset_position=np.asarray(s.offset_position, dtype=float).copy(),
                goal_offset_quaternion=np.asarray(s.offset_quaternion, dtype=float).copy(),
                gripper_action=GripperAction(int(s.gripper_action)),
                held_object=s.held_object,
                reference_demo_quaternion=demo_orientation.get(s.reference_object),
            )
        )
    return out


@dataclass
class ExecutionCommand:
    """What to command this tick (arrays are copies).

    ``gripper_width`` is the opening [m] to command, or None to leave the gripper as it is.
    """

    position: np.ndarray
    quaternion: np.ndarray
    velocity: np.ndarray
    angular_velocity: np.ndarray
    gripper_width: float | None
    state: ExecutionState
    segment_index: int
    phase: float


@dataclass
class ExecutionResult:
    """How an execution ended."""

    success: bool
    error_code: ExecuteErrorCode
    error_msg: str
    segments_completed: int
    final_position_error: float
    final_orientation_error: float
    goal_updates: int
    duration: float

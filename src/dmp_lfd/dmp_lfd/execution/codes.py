"""Result codes and states of an execution (``lfd_msgs/action/ExecuteTask`` constants)."""

from __future__ import annotations

from enum import IntEnum

from dmp_lfd.errors import CodedError

__all__ = ["ExecuteErrorCode", "ExecutionError", "ExecutionState"]


class ExecuteErrorCode(IntEnum):
    """Result codes of an execution, the same numbers as ``lfd_msgs/action/ExecuteTask`` Result."""

    SUCCESS = 0
    INVALID_TASK = 1
    TASK_BAG_NOT_FOUND = 2
    TASK_BAG_UNREADABLE = 3
    OBJECT_LOST = 4
    IK_FAILED = 5
    JOINT_STATES_STALE = 6
    GRIPPER_FAILED = 7
    CANCELED = 8
    PREEMPTED = 9
    INVALID_TIME_SCALE = 10
    REFERENCE_CARRIED = 11
    TIME_WENT_BACKWARDS = 12
    OBJECT_IMPLAUSIBLE = 13
    INTERNAL_ERROR = 99


class ExecutionError(CodedError, RuntimeError):
    """An execution fault; ``code`` is an :class:`ExecuteErrorCode`, the message says what
    happened."""

    codes = ExecuteErrorCode


class ExecutionState(IntEnum):
    """Where a :class:`TaskExecution` is."""

    IDLE = 0
    WAITING = 1  # holding the pose until the segment's reference object is first seen
    MOVING = 2  # stepping the segment's DMP towards its goal
    SETTLING = 3  # DMP converged; waiting for the arm to arrive
    GRIPPER = 4  # waiting for the gripper action to finish
    SUCCEEDED = 5
    FAILED = 6

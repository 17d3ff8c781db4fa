"""Error codes and exceptions of the learning pipeline.

The codes equal the constants of ``lfd_msgs/srv/LearnDMPLfD`` (a test checks that), so the node
only copies ``error.code`` and ``str(error)`` into the response. Every exception names the
offending field.
"""

from __future__ import annotations

from enum import IntEnum
from typing import Sequence

__all__ = [
    "ErrorCode",
    "CodedError",
    "LearningError",
    "RobotModelError",
    "InvalidRobotDescription",
    "DescriptionNotAllowed",
    "DescriptionTooLarge",
    "UnknownJoint",
    "MissingJoint",
    "FrameNotFound",
]


class ErrorCode(IntEnum):
    """Result codes of learning, the same numbers as ``LearnDMPLfD.Response`` constants."""

    SUCCESS = 0
    EMPTY_DEMONSTRATION = 1
    INCONSISTENT_LENGTHS = 2
    NON_FINITE_VALUES = 3
    TIME_NOT_INCREASING = 4
    UNKNOWN_JOINT = 5
    UNKNOWN_FRAME = 6
    INVALID_ROBOT_DESCRIPTION = 7
    INVALID_QUATERNION = 8
    NO_OBJECTS = 9
    DUPLICATE_OBJECT_NAME = 10
    NO_GRIPPER_EVENT = 11
    INVALID_TASK_NAME = 12
    DEMONSTRATION_TOO_LARGE = 13
    SAVE_FAILED = 14
    INVALID_PARAMETERS = 15
    SAMPLE_SPACING_TOO_SMALL = 16
    DEMONSTRATION_TOO_LONG = 17
    ROBOT_DESCRIPTION_TOO_LARGE = 18
    TASK_EXISTS = 19
    NO_SEGMENTS = 20
    DUPLICATE_JOINT_NAME = 21
    MISSING_JOINT = 22
    INVALID_GRIPPER_WIDTH = 23
    BAG_NOT_FOUND = 24
    BAG_UNREADABLE = 25
    MISSING_TOPICS = 26
    INVALID_SOURCES = 27
    INTERNAL_ERROR = 99


class CodedError(Exception):
    """An error with a result code and a message; subclasses set ``codes``, their code enum.

    The base of :class:`LearningError` and of
    :class:`dmp_lfd.execution.ExecutionError`.

    Attributes
    ----------
    code : IntEnum
        A member of ``codes``; a number that is not one raises ValueError.
    """

    codes: type[IntEnum] = IntEnum

    def __init__(self, code: int, message: str):
        super().__init__(message)
        self.code = self.codes(code)


class LearningError(CodedError, ValueError):
    """Bad input to the learning pipeline; ``code`` says which kind (an :class:`ErrorCode`)."""

    codes = ErrorCode


class RobotModelError(LearningError):
    """A robot description problem (base class of the ones below)."""


class InvalidRobotDescription(RobotModelError):
    """The description is neither a loadable URDF/MJCF file or text nor a known robot name.

    The message quotes a long description (URDF/MJCF text) by its first characters only.
    """

    def __init__(self, description: str, reason: str):
        quoted = description if len(description) <= 80 else description[:60] + " ..."
        super().__init__(
            ErrorCode.INVALID_ROBOT_DESCRIPTION, f"robot_description {quoted!r}: {reason}"
        )
        self.description = description


class DescriptionNotAllowed(RobotModelError):
    """A description path outside the allowed directories.

    The message is the same whether the path exists or not, and names only the directories, so
    the service cannot be used to probe for files.
    """

    def __init__(self, directories: Sequence[str]):
        super().__init__(
            ErrorCode.INVALID_ROBOT_DESCRIPTION,
            "robot_description is neither a known robot name, URDF/MJCF text, nor a file under "
            f"model_directories {list(directories)}",
        )
        self.directories = list(directories)


class DescriptionTooLarge(RobotModelError):
    """A description above a size limit (``limit`` named by ``parameter``, in ``unit``)."""

    def __init__(self, what: str, size: int, parameter: str, limit: int, unit: str):
        super().__init__(
            ErrorCode.ROBOT_DESCRIPTION_TOO_LARGE,
            f"robot_description: {what} has {size} {unit}, more than {parameter} = {limit}",
        )
        self.size = size
        self.limit = limit


class UnknownJoint(RobotModelError):
    """Joint names that the robot model does not have. ``valid`` lists the model's joints."""

    def __init__(self, joints: Sequence[str], valid: Sequence[str]):
        super().__init__(
            ErrorCode.UNKNOWN_JOINT,
            f"joint_trajectory.joint_names: unknown joint(s) {list(joints)}; "
            f"the robot has {list(valid)}",
        )
        self.joints = list(joints)
        self.valid = list(valid)


class MissingJoint(RobotModelError):
    """Joints of the chain to the end-effector frame that the demonstration does not give.

    Those not in ``settable`` (the model's 1-DoF joints) cannot be given at all.
    """

    def __init__(
        self,
        joints: Sequence[str],
        frame: str,
        given: Sequence[str],
        settable: Sequence[str] | None = None,
    ):
        unsettable = [j for j in joints if settable is not None and j not in settable]
        note = (
            f"; {unsettable} have more than one configuration value, which joint_names cannot set"
            if unsettable
            else ""
        )
        super().__init__(
            ErrorCode.MISSING_JOINT,
            f"joint_trajectory.joint_names: joint(s) {list(joints)} of the chain to "
            f"end_effector_frame {frame!r} are missing (given: {list(given)}){note}",
        )
        self.joints = list(joints)


class FrameNotFound(RobotModelError):
    """An end-effector frame that the robot model does not have. ``valid`` lists its frames."""

    def __init__(self, frame: str, valid: Sequence[str]):
        super().__init__(
            ErrorCode.UNKNOWN_FRAME,
            f"end_effector_frame {frame!r} is not in the robot description; frames: {list(valid)}",
        )
        self.frame = frame
        self.valid = list(valid)

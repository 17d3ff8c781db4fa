"""Exceptions of the Cartesian inverse kinematics (:mod:`dmp_lfd.kinematics.ik`).

Every error keeps the context needed to act on it: the valid names for a wrong frame or joint, the
target, the remaining error and the last configuration for a target the arm cannot reach. Nodes
catch :class:`IKError` at the edge and turn it into an error code.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

__all__ = [
    "IKError",
    "FrameNotFound",
    "JointNotFound",
    "InvalidTarget",
    "InvalidConfiguration",
    "TargetUnreachable",
]


class IKError(Exception):
    """Base class of all inverse-kinematics errors."""


class FrameNotFound(IKError):
    """The end-effector frame is not a frame of the model.

    Attributes
    ----------
    frame : str
        The requested frame.
    valid : list of str
        Frames the model has.
    """

    def __init__(self, frame: str, valid: Sequence[str]):
        super().__init__(f"frame {frame!r} is not in the robot model; frames: {list(valid)}")
        self.frame = frame
        self.valid = list(valid)


class JointNotFound(IKError):
    """Joint names the model does not have (``valid`` lists its 1-DoF joints)."""

    def __init__(self, joints: Sequence[str], valid: Sequence[str]):
        super().__init__(
            f"joint(s) {list(joints)} are not in the robot model; joints: {list(valid)}"
        )
        self.joints = list(joints)
        self.valid = list(valid)


class InvalidTarget(IKError):
    """A target pose that is not finite or whose quaternion is not of unit norm."""

    def __init__(self, reason: str, position=None, quaternion=None):
        super().__init__(f"invalid IK target: {reason}")
        self.position = None if position is None else np.array(position, dtype=float)
        self.quaternion = None if quaternion is None else np.array(quaternion, dtype=float)


class InvalidConfiguration(IKError):
    """A joint configuration of the wrong size or with non-finite values."""

    def __init__(self, reason: str, q=None):
        super().__init__(f"invalid joint configuration: {reason}")
        self.q = None if q is None else np.array(q, dtype=float)


class TargetUnreachable(IKError):
    """The frame did not reach the target within the tolerances.

    Raised by :meth:`dmp_lfd.kinematics.ik.CartesianIK.solve` after its iteration limit, and by
    :meth:`dmp_lfd.kinematics.ik.CartesianIK.step` when the tracking error stayed above the
    tolerances for longer than the solver's ``unreachable_timeout``.

    Attributes
    ----------
    position, quaternion : ndarray, shapes (3,) and (4,)
        The target pose as given to ``solve`` or ``step``: position [m] in the model's world
        frame, orientation as a unit quaternion **wxyz**.
    position_error : float
        Remaining distance [m].
    orientation_error : float
        Remaining rotation angle [rad].
    q : ndarray
        The last configuration [rad].
    """

    def __init__(
        self,
        position,
        quaternion,
        position_error: float,
        orientation_error: float,
        q,
        detail: str = "",
    ):
        msg = (
            f"target position {np.round(np.asarray(position, dtype=float), 4).tolist()} m "
            "not reached: "
            f"remaining error {position_error * 1e3:.1f} mm, "
            f"{np.degrees(orientation_error):.1f} deg"
        )
        if detail:
            msg += f" ({detail})"
        super().__init__(msg)
        self.position = np.array(position, dtype=float)
        self.quaternion = np.array(quaternion, dtype=float)
        self.position_error = float(position_error)
        self.orientation_error = float(orientation_error)
        self.q = np.array(q, dtype=float)

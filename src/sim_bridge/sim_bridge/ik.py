"""Closed-loop inverse kinematics on Pinocchio (damped least squares), for the scripted teacher.

After Pinocchio's ``examples/inverse-kinematics.py``: the error is the SE(3) log of the frame's
pose expressed in the frame itself, and the solver reports failure instead of looping forever.
"""

from __future__ import annotations

import numpy as np

__all__ = ["IkSolver", "IkNoSolution", "pose_matrix"]


class IkNoSolution(RuntimeError):
    """The solver did not reach the target pose.

    Attributes
    ----------
    target : numpy.ndarray
        The (4, 4) target pose of the frame in the model's root frame.
    error : float
        Norm of the remaining SE(3) error (metres and radians mixed).
    q : numpy.ndarray
        The last iterate.
    """

    def __init__(self, target: np.ndarray, error: float, q: np.ndarray):
        super().__init__(f"IK did not converge: remaining error {error:.3g}")
        self.target = target
        self.error = error
        self.q = q


def pose_matrix(position, rotation) -> np.ndarray:
    """(4, 4) homogeneous transform from a position (3,) [m] and a rotation matrix (3, 3)."""
    out = np.eye(4)
    out[:3, :3] = np.asarray(rotation, dtype=float).reshape(3, 3)
    out[:3, 3] = np.asarray(position, dtype=float).reshape(3)
    return out


class IkSolver:
    """Damped-least-squares IK of one frame of the arm of a robot.

    Parameters
    ----------
    robot : str
        ``"ur5e"`` or ``"panda"`` (see :mod:`sim_bridge.robots`).
    damping : float
        Levenberg-Marquardt damping of the normal equations.
    """

    def __init__(self, robot: str, damping: float = 1e-4):
        import pinocchio as pin

        from .robots import pinocchio_arm_model

        self._pin = pin
        self.model, self.frame_id = pinocchio_arm_model(robot)
        self.data = self.model.createData()
        self.damping = float(damping)
        self.lower = self.model.lowerPositionLimit.copy()
        self.upper = self.model.upperPositionLimit.copy()

    def forward(self, q: np.ndarray) -> np.ndarray:
        """(4, 4) pose of the frame in the root frame at configuration ``q`` (n,)."""
        pin = self._pin
        pin.framesForwardKinematics(self.model, self.data, np.asarray(q, dtype=float))
        return self.data.oMf[self.frame_id].homogeneous.copy()

    def solve(
        self,
        target: np.ndarray,
        q0: np.ndarray,
        max_iterations: int = 200,
        tolerance: float = 1e-6,
        step: float = 1.0,
    ) -> np.ndarray:
        """Joint positions [rad] that put the frame at ``target``.

        Parameters
        ----------
        target : numpy.ndarray
            (4, 4) target pose in the root frame.
        q0 : numpy.ndarray
            (n,) start configuration (warm start).
        max_iterations : int
            Iteration limit.
        tolerance : float
            Convergence threshold on the norm of the SE(3) error.
        step : float
            Step size on the Gauss-Newton update, in (0, 1].

        Raises
        ------
        IkNoSolution
            If the error is above ``tolerance`` after ``max_iterations``.
        """
        pin = self._pin
        target = np.asarray(target, dtype=float)
        if target.shape != (4, 4):
            raise ValueError(f"target must have shape (4, 4), got {target.shape}")
        goal = pin.SE3(target[:3, :3], target[:3, 3])
        q = np.array(q0, dtype=float)
        damping = self.damping * np.eye(6)
        err = np.inf
        for _ in range(max_iterations):
            pin.framesForwardKinematics(self.model, self.data, q)
            current = self.data.oMf[self.frame_id]
            e = pin.log6(current.actInv(goal)).vector
            err = float(np.linalg.norm(e))
            if err < tolerance:
                return q
            J = pin.computeFrameJacobian(self.model, self.data, q, self.frame_id, pin.LOCAL)
            dq = J.T @ np.linalg.solve(J @ J.T + damping, e)
            q = np.clip(q + step * dq, self.lower, self.upper)
        raise IkNoSolution(target, err, q)

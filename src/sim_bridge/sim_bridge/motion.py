"""Minimum-jerk Cartesian motions executed on the simulation through IK.

Poses of the end-effector frame in the world frame are pairs (position (3,) [m], quaternion (4,)
**wxyz**), as in :mod:`dmp_lfd.transforms`. The IK is the controller's
(:class:`dmp_lfd.kinematics.ik.CartesianIK` built by :func:`sim_bridge.in_process.arm_ik`).
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from sim_bridge.in_process import arm_ik

__all__ = ["minimum_jerk", "pose_path", "CartesianDriver"]


def minimum_jerk(s):
    """Minimum-jerk time scaling 10 s^3 - 15 s^4 + 6 s^5 of the normalised time s in [0, 1]
    (Flash and Hogan 1985)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def pose_path(start, goal) -> Callable[[float], tuple[np.ndarray, np.ndarray]]:
    """The straight line and slerp from ``start`` to ``goal``, a function of s in [0, 1].

    Parameters
    ----------
    start, goal : tuple of numpy.ndarray
        Poses (position (3,) [m], quaternion (4,) wxyz).

    Returns
    -------
    callable
        ``pose(s)`` -> (position (3,) [m], quaternion (4,) wxyz) at the fraction ``s``.
    """
    p0, p1 = (np.array(pose[0], dtype=float) for pose in (start, goal))
    rotations = Rotation.from_quat(np.stack([start[1], goal[1]]), scalar_first=True)
    slerp = Slerp([0.0, 1.0], rotations)

    def pose(s: float) -> tuple[np.ndarray, np.ndarray]:
        return (1 - s) * p0 + s * p1, slerp([s]).as_quat(scalar_first=True)[0]

    return pose


class CartesianDriver:
    """Drive a :class:`~sim_bridge.simulation.Simulation` arm along Cartesian motions.

    IK is solved to convergence every ``ik_period`` (:meth:`CartesianIK.solve
    <dmp_lfd.kinematics.ik.CartesianIK.solve>` without the posture term, warm-started from the
    last solution); the joint command in between is interpolated linearly and sent every
    ``control_period``. The commanded pose is :attr:`position` [m] and :attr:`quaternion` (wxyz).

    Parameters
    ----------
    sim : Simulation
        The simulation (its ``robot`` selects the IK model).
    control_period : float
        Time [s] between two arm commands (a multiple of the timestep).
    ik_period : float
        Time [s] between two IK solutions (a multiple of ``control_period``).
    on_step : callable, optional
        Called as ``on_step(sim)`` after every control period (e.g. a recorder).
    tremor : float
        Standard deviation [m] of a smooth random position offset added to every IK target
        (a person's hand tremor); 0 disables it.
    rng : numpy.random.Generator, optional
        Source of the tremor.
    """

    def __init__(
        self,
        sim,
        control_period: float = 0.002,
        ik_period: float = 0.01,
        on_step: Callable | None = None,
        tremor: float = 0.0,
        rng: np.random.Generator | None = None,
    ):
        self.sim = sim
        self.ik = arm_ik(sim.robot)
        self.steps_per_control = max(1, int(round(control_period / sim.timestep)))
        self.control_period = self.steps_per_control * sim.timestep
        self.controls_per_ik = max(1, int(round(ik_period / self.control_period)))
        self.ik_period = self.controls_per_ik * self.control_period
        self.on_step = on_step
        self.tremor = float(tremor)
        self.rng = rng or np.random.default_rng(0)
        self._tremor_state = np.zeros(3)
        self.q = sim.arm_command()
        self.position, self.quaternion = self.ik.forward_kinematics(self.q)

    def _tremor(self) -> np.ndarray:
        if self.tremor <= 0:
            return np.zeros(3)
        # First-order low-pass filtered noise (about 5 Hz bandwidth), stationary std = tremor.
        a = np.exp(-2 * np.pi * 5.0 * self.ik_period)
        self._tremor_state = a * self._tremor_state + np.sqrt(1 - a * a) * self.rng.normal(
            0, self.tremor, 3
        )
        return self._tremor_state

    def _go(
        self, position: np.ndarray, quaternion: np.ndarray, gripper_width: float | None = None
    ) -> None:
        """Solve IK for the pose (position [m], quaternion wxyz) and ramp the command there over
        one IK period."""
        q_new = self.ik.solve(
            position,
            quaternion,
            self.q,
            max_iterations=100,
            position_tolerance=1e-8,
            orientation_tolerance=1e-8,
            posture_gain=0.0,
        )
        q_old = self.q
        for k in range(1, self.controls_per_ik + 1):
            self.sim.set_arm_command(q_old + (k / self.controls_per_ik) * (q_new - q_old))
            if gripper_width is not None:
                self.sim.set_gripper_command(gripper_width)
            self.sim.step(self.steps_per_control)
            if self.on_step is not None:
                self.on_step(self.sim)
        self.q = q_new

    def move_to(self, position, quaternion, duration: float) -> None:
        """Minimum-jerk motion from the commanded pose to ``position`` (3,) [m] and ``quaternion``
        (4,) wxyz in ``duration`` [s]."""
        goal = np.array(position, dtype=float), np.array(quaternion, dtype=float)
        path = pose_path((self.position, self.quaternion), goal)
        n = max(1, int(round(duration / self.ik_period)))
        for i in range(1, n + 1):
            p, q = path(float(minimum_jerk(i / n)))
            self._go(p + self._tremor(), q)
        self.position, self.quaternion = goal

    def wait(self, duration: float) -> None:
        """Hold the current pose for ``duration`` [s] (with tremor, if enabled)."""
        n = max(0, int(round(duration / self.ik_period)))
        for _ in range(n):
            self._go(self.position + self._tremor(), self.quaternion)

    def gripper_to(self, width: float, duration: float) -> None:
        """Move the gripper target to ``width`` [m] with a minimum-jerk profile, holding the
        pose."""
        w0 = self.sim.gripper_command()
        n = max(1, int(round(duration / self.ik_period)))
        for i in range(1, n + 1):
            s = float(minimum_jerk(i / n))
            self._go(self.position + self._tremor(), self.quaternion, w0 + s * (width - w0))

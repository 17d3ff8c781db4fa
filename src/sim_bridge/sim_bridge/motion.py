"""Minimum-jerk Cartesian motions executed on the simulation through IK.

Poses are (4, 4) homogeneous transforms of the end-effector frame in the world frame.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from .ik import IkSolver

__all__ = ["minimum_jerk", "pose_path", "CartesianDriver"]


def minimum_jerk(s):
    """Minimum-jerk time scaling 10 s^3 - 15 s^4 + 6 s^5 of the normalised time s in [0, 1]
    (Flash and Hogan 1985)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def pose_path(start: np.ndarray, goal: np.ndarray) -> Callable[[float], np.ndarray]:
    """The straight line / slerp from ``start`` to ``goal``: a function of the fraction s in [0, 1]."""
    start, goal = np.array(start, dtype=float), np.array(goal, dtype=float)
    slerp = Slerp([0.0, 1.0], Rotation.from_matrix(np.stack([start[:3, :3], goal[:3, :3]])))

    def pose(s: float) -> np.ndarray:
        out = np.eye(4)
        out[:3, 3] = (1 - s) * start[:3, 3] + s * goal[:3, 3]
        out[:3, :3] = slerp([s]).as_matrix()[0]
        return out

    return pose


class CartesianDriver:
    """Drive a :class:`~sim_bridge.simulation.Simulation` arm along Cartesian motions.

    IK is solved every ``ik_period``; the joint command in between is interpolated linearly and
    sent every ``control_period``.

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
        self.ik = IkSolver(sim.robot)
        self.steps_per_control = max(1, int(round(control_period / sim.timestep)))
        self.control_period = self.steps_per_control * sim.timestep
        self.controls_per_ik = max(1, int(round(ik_period / self.control_period)))
        self.ik_period = self.controls_per_ik * self.control_period
        self.on_step = on_step
        self.tremor = float(tremor)
        self.rng = rng or np.random.default_rng(0)
        self._tremor_state = np.zeros(3)
        self.q = sim.arm_command()
        self.pose = self.ik.forward(self.q)

    def _tremor(self) -> np.ndarray:
        if self.tremor <= 0:
            return np.zeros(3)
        # First-order low-pass filtered noise (about 5 Hz bandwidth), stationary std = tremor.
        a = np.exp(-2 * np.pi * 5.0 * self.ik_period)
        self._tremor_state = a * self._tremor_state + np.sqrt(1 - a * a) * self.rng.normal(0, self.tremor, 3)
        return self._tremor_state

    def _go(self, target: np.ndarray, gripper_width: float | None = None) -> None:
        """Solve IK for ``target`` and ramp the command there over one IK period."""
        q_new = self.ik.solve(target, self.q, max_iterations=100, tolerance=1e-8)
        q_old = self.q
        for k in range(1, self.controls_per_ik + 1):
            self.sim.set_arm_command(q_old + (k / self.controls_per_ik) * (q_new - q_old))
            if gripper_width is not None:
                self.sim.set_gripper_command(gripper_width)
            self.sim.step(self.steps_per_control)
            if self.on_step is not None:
                self.on_step(self.sim)
        self.q = q_new

    def move_to(self, goal: np.ndarray, duration: float) -> None:
        """Minimum-jerk motion from the current commanded pose to ``goal`` in ``duration`` [s]."""
        path = pose_path(self.pose, goal)
        n = max(1, int(round(duration / self.ik_period)))
        for i in range(1, n + 1):
            target = path(float(minimum_jerk(i / n)))
            target[:3, 3] += self._tremor()
            self._go(target)
        self.pose = np.array(goal, dtype=float)

    def wait(self, duration: float) -> None:
        """Hold the current pose for ``duration`` [s] (with tremor, if enabled)."""
        n = max(0, int(round(duration / self.ik_period)))
        for _ in range(n):
            target = self.pose.copy()
            target[:3, 3] += self._tremor()
            self._go(target)

    def gripper_to(self, width: float, duration: float) -> None:
        """Move the gripper target to ``width`` [m] with a minimum-jerk profile, holding the pose."""
        w0 = self.sim.gripper_command()
        n = max(1, int(round(duration / self.ik_period)))
        for i in range(1, n + 1):
            s = float(minimum_jerk(i / n))
            target = self.pose.copy()
            target[:3, 3] += self._tremor()
            self._go(target, w0 + s * (width - w0))

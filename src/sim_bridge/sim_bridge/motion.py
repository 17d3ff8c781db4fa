"""Minimum-jerk Cartesian motions executed on the simulation through IK.

Poses are (4, 4) homogeneous transforms of the end-effector frame in the world frame.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from .ik import IkSolver

__all__ = ["minimum_jerk", "interpolate_pose", "CartesianDriver"]


def minimum_jerk(s):
    """Minimum-jerk time scaling 10 s^3 - 15 s^4 + 6 s^5 of the normalised time s in [0, 1]
    (Flash and Hogan 1985)."""
    s = np.clip(s, 0.0, 1.0)
    return s**3 * (10.0 - 15.0 * s + 6.0 * s**2)


def interpolate_pose(start: np.ndarray, goal: np.ndarray, s: float) -> np.ndarray:
    """Pose at fraction s in [0, 1] of the straight line / slerp from ``start`` to ``goal``."""
    out = np.eye(4)
    out[:3, 3] = (1 - s) * start[:3, 3] + s * goal[:3, 3]
    rots = Rotation.from_matrix(np.stack([start[:3, :3], goal[:3, :3]]))
    out[:3, :3] = Slerp([0.0, 1.0], rots)([s]).as_matrix()[0]
    return out


class CartesianDriver:
    """Drive a :class:`~sim_bridge.simulation.Simulation` arm along Cartesian motions.

    Parameters
    ----------
    sim : Simulation
        The simulation (its ``robot`` selects the IK model).
    control_period : float
        Time [s] between two arm commands (a multiple of the timestep).
    on_step : callable, optional
        Called as ``on_step(sim)`` after every control period (e.g. a recorder).
    tremor : float
        Standard deviation [m] of a smooth random position offset added to every command
        (a person's hand tremor); 0 disables it.
    rng : numpy.random.Generator, optional
        Source of the tremor.
    """

    def __init__(
        self,
        sim,
        control_period: float = 0.002,
        on_step: Callable | None = None,
        tremor: float = 0.0,
        rng: np.random.Generator | None = None,
    ):
        self.sim = sim
        self.ik = IkSolver(sim.robot)
        self.steps_per_control = max(1, int(round(control_period / sim.timestep)))
        self.control_period = self.steps_per_control * sim.timestep
        self.on_step = on_step
        self.tremor = float(tremor)
        self.rng = rng or np.random.default_rng(0)
        self._tremor_state = np.zeros(3)
        self.q = sim.arm_command()
        self.pose = self.ik.forward(self.q)

    def _tick(self):
        self.sim.step(self.steps_per_control)
        if self.on_step is not None:
            self.on_step(self.sim)

    def _tremor(self) -> np.ndarray:
        if self.tremor <= 0:
            return np.zeros(3)
        # First-order low-pass filtered noise (about 8 Hz bandwidth), stationary std = tremor.
        a = np.exp(-2 * np.pi * 8.0 * self.control_period)
        self._tremor_state = a * self._tremor_state + np.sqrt(1 - a * a) * self.rng.normal(0, self.tremor, 3)
        return self._tremor_state

    def move_to(self, goal: np.ndarray, duration: float, gripper: Callable | None = None) -> None:
        """Minimum-jerk motion from the current commanded pose to ``goal`` in ``duration`` [s].

        ``gripper``, if given, is called with the normalised time s in [0, 1] each period and
        returns a gripper width target [m].
        """
        start = self.pose.copy()
        n = max(1, int(round(duration / self.control_period)))
        for i in range(1, n + 1):
            s = i / n
            target = interpolate_pose(start, goal, float(minimum_jerk(s)))
            target[:3, 3] += self._tremor()
            self.q = self.ik.solve(target, self.q, max_iterations=50, tolerance=1e-7)
            self.sim.set_arm_command(self.q)
            if gripper is not None:
                self.sim.set_gripper_command(gripper(s))
            self._tick()
        self.pose = goal.copy()

    def wait(self, duration: float) -> None:
        """Hold the current command for ``duration`` [s] (with tremor, if enabled)."""
        n = max(0, int(round(duration / self.control_period)))
        for _ in range(n):
            if self.tremor > 0:
                target = self.pose.copy()
                target[:3, 3] += self._tremor()
                self.q = self.ik.solve(target, self.q, max_iterations=50, tolerance=1e-7)
                self.sim.set_arm_command(self.q)
            self._tick()

    def gripper_to(self, width: float, duration: float) -> None:
        """Move the gripper target to ``width`` [m] with a minimum-jerk profile, holding the arm."""
        w0 = self.sim.gripper_command()
        n = max(1, int(round(duration / self.control_period)))
        for i in range(1, n + 1):
            s = float(minimum_jerk(i / n))
            self.sim.set_gripper_command(w0 + s * (width - w0))
            self._tick()

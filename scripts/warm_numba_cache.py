"""Compile the workspace's numba kernels once, so nodes and tests start without compiling.

numba compiles a kernel on its first call and caches the machine code beside the source
(``__pycache__``); a node that compiled inside its first control tick would miss its deadlines,
and a test waiting for a node would time out. `make build` runs this after colcon.
"""

import time

import numpy as np

from dmp_core import DMP, CartesianDMP
from dmp_lfd.kinematics.ik import CartesianIK
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.kinematics.robots import ROBOTS


def exercise_dmps() -> None:
    t = np.linspace(0.0, 1.0, 101)
    u = 10 * t**3 - 15 * t**4 + 6 * t**5
    positions = np.outer(u, [0.2, 0.1, -0.1]) + [0.4, 0.0, 0.3]
    angle = 0.5 * u
    quaternions = np.stack([np.cos(angle / 2), 0 * angle, 0 * angle, np.sin(angle / 2)], axis=1)
    for formulation in ("modified", "original"):
        for regression in ("ridge", "lwr"):
            dmp = CartesianDMP(
                n_basis=10,
                formulation=formulation,
                regression=regression,
                goal_filter_gain=25.0,
                phase_stop_gain=1.0,
            ).fit(t, positions, quaternions)
            dmp.rollout(dt=0.01)
            dmp.reset()
            dmp.set_goal(position=positions[-1] + 0.01)
            dmp.step(0.002, current_position=positions[0], current_quaternion=quaternions[0])
            point = DMP(n_basis=10, formulation=formulation, regression=regression).fit(
                t, positions
            )
            point.rollout(dt=0.01)
            point.reset()
            point.step(0.002, current_position=positions[0])


def exercise_kinematics() -> None:
    for name, info in ROBOTS.items():
        robot = RobotModel.from_description(name, info.end_effector_frame)
        home = np.asarray(info.home_configuration, dtype=float)
        robot.forward_kinematics(info.arm_joint_names, np.tile(home, (2, 1)))
        ik = CartesianIK.from_description(name, info.end_effector_frame, info.arm_joint_names)
        ik.reset(home)
        position, quaternion = ik.forward_kinematics(home)
        ik.step(position, quaternion, 0.002)


if __name__ == "__main__":
    start = time.monotonic()
    exercise_dmps()
    exercise_kinematics()
    print(f"[build] numba kernels compiled and cached in {time.monotonic() - start:.1f} s")

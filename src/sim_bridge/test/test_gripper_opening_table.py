"""The catalog's gripper opening tables match the simulated grippers between their rows."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from dmp_lfd.io.signals import gripper_width_from_joint
from dmp_lfd.kinematics.robots import ROBOTS
from sim_bridge.simulation import ROBOT_PREFIX, Simulation


def _settle_at(sim: Simulation, coordinate: float) -> tuple[float, float]:
    """Servo the gripper to ``coordinate`` with nothing in the hand and step until every gripper
    joint moves slower than 1e-4 per second (at most 5 s); (first gripper joint, opening [m])."""
    info, model = sim.info, sim.model
    actuators = [
        model.actuator(ROBOT_PREFIX + f"{n}_position").id for n in info.gripper_actuated_joints
    ]
    sim.data.ctrl[actuators] = np.asarray(info.gripper_actuator_sign) * coordinate
    n_arm = len(info.arm_joint_names)
    end = sim.time + 5.0
    while sim.time < end:
        sim.step(50)
        if np.abs(sim.joint_velocities()[n_arm:]).max() < 1e-4:
            break
    return float(sim.joint_positions()[n_arm]), sim.gripper_width()


@pytest.mark.parametrize("robot", ["ur5e", "panda"])
def test_the_opening_table_matches_the_simulator_within_2_mm(robot):
    info = ROBOTS[robot]
    table = np.asarray(info.gripper_opening_table)
    open_end, closed_end = info.gripper_coordinate_range
    assert table[0, 0] == pytest.approx(open_end, abs=1e-3)
    assert table[-1, 0] == pytest.approx(closed_end, abs=1e-3)
    assert np.all(np.diff(table[:, 1]) < 0), "the opening shrinks from the open to the closed end"
    sim = Simulation(robot)
    # Points between the rows, open to closed (the servo moves a little each time).
    for fraction in (0.13, 0.52, 0.86):
        coordinate, measured = _settle_at(sim, open_end + fraction * (closed_end - open_end))
        joint = info.gripper_joint_names[0]
        from_table = gripper_width_from_joint([coordinate], info.gripper_model, joint)[0]
        assert from_table == pytest.approx(measured, abs=2e-3), (robot, coordinate)
    sim.close()

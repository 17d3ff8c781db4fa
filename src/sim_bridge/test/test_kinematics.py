"""MuJoCo and Pinocchio agree on the end-effector pose of both arms (same robot file)."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from sim_bridge import robots
from sim_bridge.in_process import arm_ik
from sim_bridge.simulation import ROBOT_PREFIX, Simulation


@pytest.mark.parametrize("robot", ["ur5e", "panda"])
def test_model_file_kinematics_match_pinocchio(robot):
    info = robots.ROBOTS[robot]
    path = robots.model_path(robot)
    mj_model = mujoco.MjModel.from_xml_path(path)
    mj_data = mujoco.MjData(mj_model)
    pin_model = pin.buildModelFromMJCF(path)
    pin_data = pin_model.createData()
    assert pin_model.existFrame(info.end_effector_frame)
    frame = pin_model.getFrameId(info.end_effector_frame)
    assert [
        pin_model.names[i] for i in range(1, 1 + len(info.arm_joint_names))
    ] == info.arm_joint_names

    rng = np.random.default_rng(0)
    lower, upper = pin_model.lowerPositionLimit, pin_model.upperPositionLimit
    for _ in range(50):
        q = rng.uniform(np.maximum(lower, -3.0), np.minimum(upper, 3.0))
        for j in range(1, pin_model.njoints):
            mj_data.joint(pin_model.names[j]).qpos[0] = q[pin_model.joints[j].idx_q]
        mujoco.mj_kinematics(mj_model, mj_data)
        pin.framesForwardKinematics(pin_model, pin_data, q)
        body = mj_data.body(info.end_effector_frame)
        np.testing.assert_allclose(pin_data.oMf[frame].translation, body.xpos, atol=1e-9)
        np.testing.assert_allclose(
            pin_data.oMf[frame].rotation, body.xmat.reshape(3, 3), atol=1e-9
        )


@pytest.mark.parametrize("robot", ["ur5e", "panda"])
def test_simulation_end_effector_matches_the_controller_ik(robot):
    """The scene's robot (attached at the world origin) has the kinematics of the IK the teacher
    and the trials use (the robot file, gripper joints locked)."""
    sim = Simulation(robot)
    ik = arm_ik(robot)
    assert ik.joint_names == robots.ROBOTS[robot].arm_joint_names
    rng = np.random.default_rng(1)
    for _ in range(10):
        q = rng.uniform(-1.5, 1.5, ik.nq)
        q = np.clip(q, ik.lower_limits, ik.upper_limits)
        sim.data.qpos[sim._arm_qadr] = q
        mujoco.mj_kinematics(sim.model, sim.data)
        p_ik, quat_ik = ik.forward_kinematics(q)  # wxyz, w >= 0
        position, quat_wxyz = sim.end_effector_pose()
        np.testing.assert_allclose(p_ik, position, atol=1e-9)
        assert abs(abs(np.dot(quat_ik, quat_wxyz)) - 1.0) < 1e-12  # q and -q: one rotation
    assert sim.model.body(ROBOT_PREFIX + "tcp").id >= 0


def test_home_configuration_holds_against_gravity():
    for robot in ("ur5e", "panda"):
        sim = Simulation(robot)
        q0 = sim.arm_joint_positions()
        sim.step(1000)
        assert np.abs(sim.arm_joint_positions() - q0).max() < 2e-3, robot

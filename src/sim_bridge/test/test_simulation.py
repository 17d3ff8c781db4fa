"""Physics a user relies on: grasps hold by friction, objects go where asked, runs repeat
exactly."""

import numpy as np
import pytest

from dmp_lfd.kinematics.robots import TOOL_DOWN
from dmp_lfd.transforms import quaternion_from_matrix
from sim_bridge.in_process import arm_ik
from sim_bridge.motion import CartesianDriver
from sim_bridge.simulation import Simulation

GRASP_HEIGHT = 0.09  # tool frame above the can's base [m]
DOWN = quaternion_from_matrix(TOOL_DOWN)  # wxyz


def _grasp_and_lift(robot: str, offset_x: float) -> tuple:
    """Start above the can, descend (offset along x), close, lift 15 cm; return (can z, width)."""
    sim = Simulation(robot)
    can = sim.object_poses()["can"][0]
    grasp = can + np.array([offset_x, 0.0, GRASP_HEIGHT])
    q = arm_ik(robot).solve(grasp + [0, 0, 0.06], DOWN, sim.arm_joint_positions())
    sim.reset(arm_configuration=q)
    drv = CartesianDriver(sim, control_period=0.004, ik_period=0.02)
    drv.move_to(grasp, DOWN, 0.5)
    drv.gripper_to(0.0, 0.5)
    drv.wait(0.2)
    drv.move_to(grasp + [0, 0, 0.15], DOWN, 0.6)
    drv.wait(0.3)
    return sim.object_poses()["can"][0][2], sim.gripper_width()


@pytest.mark.parametrize("robot", ["ur5e", "panda"])
def test_grasp_lifts_can_when_fingers_around_it_and_fails_3cm_off(robot):
    z_centred, width = _grasp_and_lift(robot, 0.0)
    assert z_centred > 0.13, "a centred grasp must lift the can with the gripper"
    assert 0.05 < width < 0.075, "the fingers must rest on the can (6 cm), not close through it"
    z_off, width_off = _grasp_and_lift(robot, 0.03)
    assert z_off < 0.04, (
        "a grasp 3 cm off must not lift the can (it stays on the table, maybe tipped)"
    )
    assert width_off < 0.02, "3 cm off, the fingers close past the can"


def test_gripper_opens_and_closes_to_the_commanded_width():
    sim = Simulation("ur5e")
    for width in (0.10, 0.04):
        sim.set_gripper_command(width)
        sim.step(800)
        assert abs(sim.gripper_width() - width) < 2e-3
    assert sim.gripper_open_width > 0.12  # the 2F-140 opens wide
    panda = Simulation("panda")
    assert 0.078 < panda.gripper_open_width < 0.081  # the Panda hand opens to 8 cm


def test_move_object_teleports_and_pushes_to_the_target():
    sim = Simulation("panda")
    sim.move_object("cup", [0.55, 0.25, 0.0])
    sim.step(300)
    np.testing.assert_allclose(sim.object_poses()["cup"][0], [0.55, 0.25, 0.0], atol=2e-3)
    yaw = 0.5
    quat = [np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
    sim.move_object("can", [0.35, -0.05, 0.0], quat, duration=0.5)
    sim.step(250)
    mid = sim.object_poses()["can"][0]
    assert 0.36 < mid[0] < 0.44, "halfway through the push the can is halfway"
    sim.step(550)
    p, q = sim.object_poses()["can"]
    np.testing.assert_allclose(p, [0.35, -0.05, 0.0], atol=2e-3)
    assert abs(abs(np.dot(q, quat)) - 1) < 1e-4
    assert not sim.moving_objects()
    with pytest.raises(ValueError):
        sim.move_object("table", [0, 0, 0])


def test_simulation_is_deterministic_for_a_fixed_seed():
    def run(seed):
        sim = Simulation("panda", seed=seed, position_jitter=0.01)
        q = sim.arm_joint_positions() + 0.2
        sim.set_arm_command(q)
        sim.set_gripper_command(0.02)
        sim.move_object("cup", [0.5, 0.2, 0.0], duration=0.2)
        sim.step(500)
        return np.concatenate(
            [sim.joint_positions(), *sim.object_poses()["can"], *sim.object_poses()["cup"]]
        )

    a, b, c = run(3), run(3), run(4)
    np.testing.assert_array_equal(a, b)
    assert np.abs(a - c).max() > 1e-4, "another seed places the objects elsewhere"


def test_reset_restores_the_initial_state():
    sim = Simulation("panda")
    start = sim.joint_positions()
    sim.set_arm_command(start[:7] + 0.3)
    sim.step(200)
    sim.reset()
    assert sim.time == 0.0
    np.testing.assert_allclose(sim.joint_positions(), start)


def test_show_state_poses_the_scene_for_a_replay_without_simulating():
    sim = Simulation("panda")
    q = sim.joint_positions() + 0.1
    can = (np.array([0.5, -0.1, 0.0]), np.array([1.0, 0.0, 0.0, 0.0]))
    tool_before = sim.end_effector_pose()[0]
    sim.show_state(q, {"can": can})
    assert sim.time == 0.0
    np.testing.assert_allclose(sim.joint_positions(), q)
    np.testing.assert_allclose(sim.object_poses()["can"][0], can[0], atol=1e-12)
    assert np.linalg.norm(sim.end_effector_pose()[0] - tool_before) > 0.01  # kinematics updated
    with pytest.raises(ValueError, match="joint_positions needs"):
        sim.show_state(q[:3], {})

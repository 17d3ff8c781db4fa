"""The robot catalog: the built-in arms with their grippers, one entry each.

One source for learning (joint names, end-effector frame), execution (gripper openings, home
posture, joint speed limits) and the simulator (robosuite asset files, servo gains, finger pads):

``ur5e``
    Universal Robots UR5e (6-DOF) with the Robotiq 2F-140 gripper, the thesis's demonstrator.
``panda``
    Franka Emika Panda (7-DOF) with the Franka hand, the reproducer.

The entries are data only. The model file of a built-in name is made by a robot-model provider:
a function ``name -> path`` registered under the entry-point group ``dmp_lfd.robot_models``
(``sim_bridge`` registers the MJCF composer that MuJoCo and Pinocchio both load), so this package
never imports the simulator.

Frames: the arm's base is the model's root. The end-effector frame ``tcp`` lies between the
finger pads: its z axis is the approach direction and its y axis the direction in which the
fingers close; it moves with the wrist only, not with the fingers.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from importlib.metadata import entry_points

import numpy as np

__all__ = [
    "RobotInfo",
    "ROBOTS",
    "TOOL_DOWN",
    "MODEL_PROVIDER_GROUP",
    "builtin_robot",
    "builtin_model_path",
]

#: Entry-point group of the functions ``robot name -> model file path``.
MODEL_PROVIDER_GROUP = "dmp_lfd.robot_models"


@dataclass(frozen=True)
class RobotInfo:
    """Static description of one arm + gripper.

    Attributes
    ----------
    name : str
        Robot name (``"ur5e"`` or ``"panda"``).
    arm_file, gripper_file : str
        robosuite asset files, relative to :func:`assets_dir`.
    arm_joint_names : list of str
        Arm joints in kinematic order (the order of commands and of ``/joint_states``).
    gripper_joint_names : list of str
        Gripper joints as named in the composed model.
    gripper_actuated_joints : list of str
        Gripper joints that carry a position servo.
    gripper_actuator_sign : list of float
        Sign of the servo target of each actuated gripper joint (the joint value is
        ``sign * gripper_coordinate``).
    end_effector_frame : str
        Frame between the fingertips (a body of the model, also a Pinocchio frame).
    tcp_offset : tuple of float
        Position [m] of ``end_effector_frame`` in the arm's flange body ``right_hand``.
    finger_pads : tuple of str
        The two finger-pad collision geoms (used to measure the opening).
    pad_half_thickness : float
        Half thickness [m] of a pad along the closing direction.
    gripper_coordinate_range : tuple of float
        Range of the gripper coordinate (open, closed): joint angle [rad] or slide [m].
    gripper_open_width, gripper_closed_width : float
        Opening [m] between the pads when fully open / fully closed.
    home_configuration : list of float
        Arm start configuration [rad]: the tool points down above (0.4, 0, 0.35) m with its x axis
        along +x (see :data:`TOOL_DOWN`).
    kp, kv : list of float
        Arm position-servo stiffness [N m/rad] and damping [N m s/rad].
    torque_limits : list of float
        Arm actuator torque limits [N m] (the arm's shipped motor limits).
    gripper_kp : float
        Gripper servo stiffness [N m/rad or N/m].
    gripper_kv : float
        Gripper servo damping.
    gripper_force_limit : float
        Gripper servo force limit [N m or N]; bounds the grasp force.
    velocity_limits : tuple of float
        Arm joint speed limits [rad/s] from the makers' data sheets (Franka: 2.175 rad/s for
        joints 1-4, 2.61 for 5-7; UR5e: 180 deg/s each), the IK's default bounds.
    gripper_model : str
        Name of the gripper model (``"robotiq_2f140"``, ``"panda_hand"``), a ``gripper_mapping``
        of :class:`dmp_lfd.io.sources.DemonstrationSources`.
    gripper_driver_joint : str
        The joint a real gripper driver publishes for the gripper coordinate (the first of
        ``gripper_joint_names`` in this model): Robotiq's ``finger_joint`` [rad], the Franka
        hand's ``panda_finger_joint1`` [m].
    gripper_opening_table : tuple of (float, float)
        ``((coordinate, opening [m]), ...)`` from the open to the closed end of
        ``gripper_coordinate_range``: the pad opening for the first gripper joint's value, for
        interpolation (:func:`dmp_lfd.io.signals.gripper_width_from_joint`).
    """

    name: str
    arm_file: str
    gripper_file: str
    arm_joint_names: list
    gripper_joint_names: list
    gripper_actuated_joints: list
    gripper_actuator_sign: list
    end_effector_frame: str
    tcp_offset: tuple
    finger_pads: tuple
    pad_half_thickness: float
    gripper_coordinate_range: tuple
    gripper_open_width: float
    gripper_closed_width: float
    home_configuration: list
    kp: list
    kv: list
    torque_limits: list
    gripper_kp: float
    gripper_kv: float
    gripper_force_limit: float
    velocity_limits: tuple = ()
    gripper_model: str = ""
    gripper_driver_joint: str = ""
    gripper_opening_table: tuple = ()
    extra: dict = field(default_factory=dict)

    @property
    def joint_names(self) -> list:
        """Arm then gripper joint names, the order of ``/joint_states``."""
        return list(self.arm_joint_names) + list(self.gripper_joint_names)


#: Tool orientation (rotation matrix, columns = tool axes in the world) pointing straight down with
#: the fingers closing along the world y axis; the teacher grasps from above with it.
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])

# The opening tables were measured in the MuJoCo scene (sim_bridge.simulation.Simulation, arm at
# home, nothing in the hand): for 21 coordinates evenly spaced from the open to the closed end,
# the gripper servos were set to that coordinate and stepped until every gripper joint moved
# slower than 1e-4 per second; a row is the settled first gripper joint and gripper_width(), the
# opening between the finger pads along the closing axis. Rows are (coordinate, opening [m]),
# rounded to 1e-5. Linear interpolation between rows is within 0.015 mm (2F-140) and 0.39 mm
# (Panda hand, at the closed stop where the opening reaches 0) of the simulator at the midpoints.
# src/sim_bridge/test/test_gripper_opening_table.py re-measures points between the rows.

ROBOTS: dict[str, RobotInfo] = {
    "ur5e": RobotInfo(
        name="ur5e",
        arm_file="robots/ur5e/robot.xml",
        gripper_file="grippers/robotiq_gripper_140.xml",
        arm_joint_names=[
            "shoulder_pan_joint",
            "shoulder_lift_joint",
            "elbow_joint",
            "wrist_1_joint",
            "wrist_2_joint",
            "wrist_3_joint",
        ],
        gripper_joint_names=[
            "gripper_finger_joint",
            "gripper_left_inner_finger_joint",
            "gripper_left_inner_knuckle_joint",
            "gripper_right_outer_knuckle_joint",
            "gripper_right_inner_finger_joint",
            "gripper_right_inner_knuckle_joint",
        ],
        gripper_actuated_joints=["gripper_finger_joint", "gripper_right_outer_knuckle_joint"],
        gripper_actuator_sign=[1.0, -1.0],
        end_effector_frame="tcp",
        tcp_offset=(0.0, 0.0, 0.175),
        finger_pads=("gripper_left_fingerpad_collision", "gripper_right_fingerpad_collision"),
        pad_half_thickness=0.001,
        gripper_coordinate_range=(0.0, 0.45),
        gripper_open_width=0.1265,
        gripper_closed_width=0.0,
        home_configuration=[-0.3398, -1.8425, 1.7089, -1.4372, -1.5708, -1.9106],
        kp=[3000.0, 3000.0, 2000.0, 500.0, 500.0, 300.0],
        kv=[200.0, 200.0, 120.0, 20.0, 20.0, 10.0],
        torque_limits=[150.0, 150.0, 150.0, 28.0, 28.0, 28.0],
        gripper_kp=20.0,
        gripper_kv=0.5,
        gripper_force_limit=6.0,
        velocity_limits=(3.14,) * 6,
        gripper_model="robotiq_2f140",
        gripper_driver_joint="finger_joint",
        # gripper_finger_joint [rad] -> opening [m]
        gripper_opening_table=(
            (0.0, 0.12648),
            (0.0225, 0.11968),
            (0.045, 0.11291),
            (0.0675, 0.10618),
            (0.09, 0.09948),
            (0.1125, 0.09284),
            (0.135, 0.08624),
            (0.1575, 0.07971),
            (0.18, 0.07324),
            (0.2025, 0.06684),
            (0.225, 0.06051),
            (0.2475, 0.05427),
            (0.27, 0.04811),
            (0.2925, 0.04205),
            (0.315, 0.03608),
            (0.3375, 0.03021),
            (0.36, 0.02444),
            (0.3825, 0.01879),
            (0.405, 0.01324),
            (0.4275, 0.00782),
            (0.45, 0.00252),
        ),
    ),
    "panda": RobotInfo(
        name="panda",
        arm_file="robots/panda/robot.xml",
        gripper_file="grippers/panda_gripper.xml",
        arm_joint_names=[f"joint{i}" for i in range(1, 8)],
        gripper_joint_names=["gripper_finger_joint1", "gripper_finger_joint2"],
        gripper_actuated_joints=["gripper_finger_joint1", "gripper_finger_joint2"],
        gripper_actuator_sign=[1.0, -1.0],
        end_effector_frame="tcp",
        tcp_offset=(0.0, 0.0, 0.0934),
        finger_pads=("gripper_finger1_pad_collision", "gripper_finger2_pad_collision"),
        pad_half_thickness=0.004,
        gripper_coordinate_range=(0.04, 0.0),
        gripper_open_width=0.079,
        gripper_closed_width=0.0,
        home_configuration=[0.0, -0.4617, 0.0, -2.5122, 0.0, 2.0505, 0.7854],
        kp=[2000.0, 2000.0, 1500.0, 1500.0, 500.0, 300.0, 200.0],
        kv=[150.0, 150.0, 100.0, 100.0, 30.0, 20.0, 10.0],
        torque_limits=[80.0, 80.0, 80.0, 80.0, 80.0, 12.0, 12.0],
        gripper_kp=1000.0,
        gripper_kv=0.0,
        gripper_force_limit=40.0,
        velocity_limits=(2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61),
        gripper_model="panda_hand",
        gripper_driver_joint="panda_finger_joint1",
        # gripper_finger_joint1 [m] -> opening [m]; the servo settles 0.11 mm short of a target
        gripper_opening_table=(
            (0.04, 0.079),
            (0.03811, 0.07523),
            (0.03611, 0.07122),
            (0.03411, 0.06722),
            (0.03211, 0.06322),
            (0.03011, 0.05922),
            (0.02811, 0.05522),
            (0.02611, 0.05122),
            (0.02411, 0.04722),
            (0.02211, 0.04322),
            (0.02011, 0.03922),
            (0.01811, 0.03522),
            (0.01611, 0.03122),
            (0.01411, 0.02722),
            (0.01211, 0.02322),
            (0.01011, 0.01922),
            (0.00811, 0.01522),
            (0.00611, 0.01122),
            (0.00411, 0.00722),
            (0.00211, 0.00322),
            (0.00011, 0.0),
        ),
    ),
}


def builtin_robot(name: str) -> RobotInfo | None:
    """The catalog entry of a built-in robot name, or None (a real arm has no entry)."""
    return ROBOTS.get(name)


def builtin_model_path(name: str) -> str | None:
    """Model file of a built-in robot name from the registered providers, or None.

    Raises
    ------
    KeyError, ValueError, FileNotFoundError
        From the provider, for a name it does not know or a model it cannot make.
    """
    for provider in entry_points(group=MODEL_PROVIDER_GROUP):
        return str(provider.load()(name))
    return None

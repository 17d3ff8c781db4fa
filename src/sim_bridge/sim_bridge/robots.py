"""Robot models: an arm with its gripper, composed from robosuite's MJCF assets.

Two robots are known, after the thesis's demonstrator and reproducer:

``ur5e``
    Universal Robots UR5e (6-DOF) with the Robotiq 2F-140 gripper, the demonstrator.
``panda``
    Franka Emika Panda (7-DOF) with the Franka hand, the reproducer.

:func:`model_path` writes one MJCF file per robot (arm + gripper, position servos, gravity
compensation) into a cache directory. The same file is loaded by MuJoCo (inside the scene, see
:mod:`sim_bridge.scene`) and by ``pinocchio.buildModelFromMJCF``, so controller and simulator
share their kinematics.

Frames: the arm's base is the model's root (world frame of the simulation). The end-effector frame
``tcp`` is a body between the finger pads: its z axis is the approach direction and its y axis is
the direction in which the fingers close; it moves with the wrist only, not with the fingers.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import tempfile
from dataclasses import dataclass, field

import numpy as np

__all__ = ["RobotInfo", "ROBOTS", "TOOL_DOWN", "assets_dir", "model_path", "build_robot_spec", "cache_dir"]

#: Bump when the generated model changes, so cached files are rebuilt.
_MODEL_VERSION = "7"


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
    extra: dict = field(default_factory=dict)

    @property
    def joint_names(self) -> list:
        """Arm then gripper joint names, the order of ``/joint_states``."""
        return list(self.arm_joint_names) + list(self.gripper_joint_names)


#: Tool orientation (rotation matrix, columns = tool axes in the world) pointing straight down with
#: the fingers closing along the world y axis; the teacher grasps from above with it.
TOOL_DOWN = np.diag([1.0, -1.0, -1.0])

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
    ),
}


def _robot(robot: str) -> RobotInfo:
    try:
        return ROBOTS[robot]
    except KeyError:
        raise ValueError(f"robot must be one of {sorted(ROBOTS)}, got {robot!r}") from None


def assets_dir() -> str:
    """Directory of robosuite's shipped MJCF assets (found without importing robosuite).

    Raises
    ------
    RuntimeError
        If robosuite is not installed.
    """
    spec = importlib.util.find_spec("robosuite")
    if spec is None or not spec.submodule_search_locations:
        raise RuntimeError("robosuite is not installed (pip install robosuite==1.5.2 --no-deps)")
    return os.path.join(list(spec.submodule_search_locations)[0], "models", "assets")


def cache_dir() -> str:
    """Directory the generated model files go to (``$SIM_BRIDGE_CACHE`` or ~/.cache/sim_bridge)."""
    path = os.environ.get("SIM_BRIDGE_CACHE") or os.path.join(
        os.path.expanduser("~"), ".cache", "sim_bridge"
    )
    os.makedirs(path, exist_ok=True)
    return path


def _absolute_meshes(spec, directory: str) -> None:
    for mesh in spec.meshes:
        if mesh.file and not os.path.isabs(mesh.file):
            mesh.file = os.path.join(directory, mesh.file)


def build_robot_spec(robot: str):
    """Compose arm + gripper as a ``mujoco.MjSpec`` (position servos, gravity compensation).

    Parameters
    ----------
    robot : str
        ``"ur5e"`` or ``"panda"``.

    Returns
    -------
    mujoco.MjSpec
        The robot, rooted at its base body ``base``; mesh paths are absolute.
    """
    import mujoco

    info = _robot(robot)
    root = assets_dir()
    arm = mujoco.MjSpec.from_file(os.path.join(root, info.arm_file))
    _absolute_meshes(arm, os.path.dirname(os.path.join(root, info.arm_file)))
    gripper = mujoco.MjSpec.from_file(os.path.join(root, info.gripper_file))
    # robosuite's gripper files give angles in radians but do not say so (MuJoCo's default is
    # degrees); robosuite itself merges them under a radian compiler tag.
    gripper.compiler.degree = False
    _absolute_meshes(gripper, os.path.dirname(os.path.join(root, info.gripper_file)))
    # The F/T sensors of the gripper file are not needed.
    for sensor in list(gripper.sensors):
        gripper.delete(sensor)

    hand = arm.body("right_hand")
    tcp = hand.add_body(name=info.end_effector_frame, pos=list(info.tcp_offset))
    tcp.add_site(name="tcp_site", size=[0.005, 0.005, 0.005], group=3, rgba=[1, 0, 0, 0.5])
    arm.attach(gripper, prefix="gripper_", frame=hand.add_frame())

    # Torque motors -> joint position servos with the same torque limits.
    for act in list(arm.actuators):
        arm.delete(act)
    for joint, kp, kv, tau in zip(info.arm_joint_names, info.kp, info.kv, info.torque_limits):
        act = arm.add_actuator(name=f"{joint}_position", target=joint)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_position(kp=kp, kv=kv)
        act.forcelimited = 1
        act.forcerange = [-tau, tau]
        act.ctrllimited = 0
        arm.joint(joint).armature = 0.05
    lo, hi = sorted(info.gripper_coordinate_range)
    for joint, sign in zip(info.gripper_actuated_joints, info.gripper_actuator_sign):
        act = arm.add_actuator(name=f"{joint}_position", target=joint)
        act.trntype = mujoco.mjtTrn.mjTRN_JOINT
        act.set_to_position(kp=info.gripper_kp, kv=info.gripper_kv)
        act.forcelimited = 1
        act.forcerange = [-info.gripper_force_limit, info.gripper_force_limit]
        act.ctrllimited = 1
        act.ctrlrange = sorted([sign * lo, sign * hi])
    # Marker sites of the gripper file stay out of the pictures (group 4 is hidden by default).
    for site in arm.sites:
        site.group = 4
    # Gravity compensation of every moving body (the servos only fight the payload).
    for body in arm.bodies:
        body.gravcomp = 1.0
    # Robot geoms collide with the scene but not with each other (contype 2 vs conaffinity 1).
    for geom in arm.geoms:
        if geom.contype or geom.conaffinity:
            geom.contype = 2
            geom.conaffinity = 1
    # Pads: rubber-on-aluminium friction, with torsional friction so a held can does not pivot.
    for pad in info.finger_pads:
        geom = arm.geom(pad)
        geom.friction = [0.5, 0.01, 0.0001]
        geom.condim = 4
    return arm


def model_path(robot: str) -> str:
    """Path of the MJCF file of arm + gripper, generated into :func:`cache_dir` if needed.

    The file loads in MuJoCo and in ``pinocchio.buildModelFromMJCF`` (arm joints first, then the
    gripper joints; the end-effector frame is :attr:`RobotInfo.end_effector_frame`).

    Parameters
    ----------
    robot : str
        ``"ur5e"`` or ``"panda"``.

    Returns
    -------
    str
        Absolute path of the MJCF file.
    """
    info = _robot(robot)
    key = hashlib.sha1(f"{_MODEL_VERSION}:{assets_dir()}:{info!r}".encode()).hexdigest()[:10]
    path = os.path.join(cache_dir(), f"{robot}_{key}.xml")
    if not os.path.exists(path):
        xml = build_robot_spec(robot).to_xml()
        fd, tmp = tempfile.mkstemp(dir=os.path.dirname(path), suffix=".xml")
        with os.fdopen(fd, "w") as handle:
            handle.write(xml)
        os.replace(tmp, path)
    return path


def pinocchio_arm_model(robot: str):
    """Pinocchio model of the arm alone (gripper joints locked open) and its end-effector frame id.

    Returns
    -------
    model : pinocchio.Model
        ``nq == len(arm_joint_names)``, joints in ``arm_joint_names`` order.
    frame_id : int
        Id of :attr:`RobotInfo.end_effector_frame` in ``model``.
    """
    import pinocchio as pin

    info = _robot(robot)
    full = pin.buildModelFromMJCF(model_path(robot))
    lock = [full.getJointId(name) for name in info.gripper_joint_names if full.existJointName(name)]
    model = pin.buildReducedModel(full, lock, pin.neutral(full))
    return model, model.getFrameId(info.end_effector_frame)


__all__.append("pinocchio_arm_model")

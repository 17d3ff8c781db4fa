"""Robot model files: an arm with its gripper, composed from robosuite's MJCF assets.

The robots and their data are :data:`dmp_lfd.kinematics.robots.ROBOTS`. :func:`model_path`
writes one MJCF file per robot (arm + gripper, position servos, gravity
compensation) into a cache directory. The same file is loaded by MuJoCo (inside the scene, see
:mod:`sim_bridge.scene`) and by ``pinocchio.buildModelFromMJCF``, so controller and simulator
share their kinematics.

It is registered as dmp_lfd's robot-model provider (entry point ``dmp_lfd.robot_models``), so
``robot_description: panda`` in a dmp_lfd node loads this file. The arm's base is the model's
root (world frame of the simulation).
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import tempfile

from dmp_lfd.kinematics.robots import ROBOTS, RobotInfo

__all__ = ["assets_dir", "model_path", "build_robot_spec", "cache_dir"]

#: Bump when the generated model changes, so cached files are rebuilt.
_MODEL_VERSION = "7"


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


def _position_servo(spec, mujoco, joint: str, kp: float, kv: float, force_limit: float):
    """A position actuator ``<joint>_position`` on ``joint``, its force within ``force_limit``."""
    act = spec.add_actuator(name=f"{joint}_position", target=joint)
    act.trntype = mujoco.mjtTrn.mjTRN_JOINT
    act.set_to_position(kp=kp, kv=kv)
    act.forcelimited = 1
    act.forcerange = [-force_limit, force_limit]
    return act


def build_robot_spec(robot: str):
    """Compose arm + gripper as a ``mujoco.MjSpec`` (position servos, gravity compensation).

    Parameters
    ----------
    robot : str
        A robot of :data:`dmp_lfd.kinematics.robots.ROBOTS` (``"ur5e"``, ``"panda"``).

    Returns
    -------
    mujoco.MjSpec
        The robot, rooted at its base body ``base``; mesh paths are absolute.

    Raises
    ------
    ValueError
        An unknown robot.
    RuntimeError
        robosuite is not installed.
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
        act = _position_servo(arm, mujoco, joint, kp, kv, tau)
        act.ctrllimited = 0
        arm.joint(joint).armature = 0.05
    lo, hi = sorted(info.gripper_coordinate_range)
    for joint, sign in zip(info.gripper_actuated_joints, info.gripper_actuator_sign):
        act = _position_servo(
            arm, mujoco, joint, info.gripper_kp, info.gripper_kv, info.gripper_force_limit
        )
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
        As in :func:`build_robot_spec`, which raises the same errors.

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

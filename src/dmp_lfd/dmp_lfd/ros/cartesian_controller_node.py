"""ROS 2 node ``cartesian_controller``: end-effector pose targets -> joint position commands.

Subscribes
    ``target_topic`` (geometry_msgs/PoseStamped, default ``/cartesian_controller/target``): the
    end-effector pose to reach, in the robot's base frame; ``/joint_states``
    (sensor_msgs/JointState).
Publishes
    ``/<controller_name>/commands`` (std_msgs/Float64MultiArray): arm joint positions [rad] in
    ``joint_names`` order; ``/cartesian_controller/status`` (std_msgs/String): a message each time
    a target cannot be followed (unreachable, invalid), empty strings are never sent.

One IK step (:class:`dmp_lfd.kinematics.ik.CartesianIK`) runs per target message, warm-started from
the last solution; after a pause of ``reseed_after`` without targets, or when the targets' stamps
go back, the solver restarts from the measured joint positions. Without targets the last command
stays, so the arm holds still.

A world that restarts under the controller (a simulator reset, a restarted driver) shows as joint
states whose stamps go back. Then the controller commands the measured joints at once (overriding
commands still in flight from before the reset) and reseeds; for ``reseed_after`` of wall time it
ignores targets not stamped before the last one it had (computed in the old world, still in
flight), so the first target it follows is one of the new world's (its clock restarted too). Every
command is within the joint velocity limits times the time since the last target
(:class:`~dmp_lfd.kinematics.ik.CartesianIK` scales the whole step down).

The step's time comes from the targets' header stamps (the execution node stamps each with its
own, possibly simulated, clock), or from the node's clock for unstamped targets. So the node needs
no simulated time: :func:`dmp_lfd.ros.pipeline.start_pipeline` runs it without ``use_sim_time``,
which spares it a /clock callback every 2 ms.

Parameters: :class:`~dmp_lfd.ros.parameters.ArmSettings`, :class:`ControllerSettings` and
:class:`~dmp_lfd.kinematics.ik.IKSettings` (``posture_gain`` -1: automatic), each declared
read-only from its spec (:func:`dmp_lfd.ros.parameters.declare_settings`).

The two subscriptions belong to a companion node ``<name>_loop`` served by a
:class:`~dmp_lfd.ros.wait_loop.WaitLoop` in a thread of its own (a fifth of rclpy's executor cost a
message); the parameters stay on this node.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import PoseStamped
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String

from dmp_lfd.io.conversions import wxyz_from_xyzw
from dmp_lfd.kinematics.ik import CartesianIK, IKSettings
from dmp_lfd.kinematics.ik_exceptions import IKError
from dmp_lfd.kinematics.robots import builtin_robot
from dmp_lfd.ros.lean_topics import lean_publisher, lean_subscription
from dmp_lfd.ros.parameters import ArmSettings, declare_arm_settings, declare_settings
from dmp_lfd.ros.run import run_node
from dmp_lfd.ros.wait_loop import WaitLoop, loop_node
from dmp_lfd.settings import setting

__all__ = ["CartesianControllerNode", "ControllerSettings", "main", "default_joint_names"]

UNMEASURED_GRACE = 1.0  # [s] of targets without joint states before that is reported
SHORT_GAP = 2.0  # [s] a restart after a shorter gap keeps the time the target was not followed
RESTART_STEP = 0.002  # [s] the IK step of the first target after a restart
STEP_BOUNDS = (1e-4, 0.05)  # [s] shortest and longest IK step between two targets


def default_joint_names(description: str) -> list[str]:
    """Arm joint names of a built-in robot, or [] (= the solver's frame chain)."""
    info = builtin_robot(description)
    return list(info.arm_joint_names) if info else []


def default_posture(description: str) -> list[float]:
    """Home configuration of a built-in robot, or [] (= the middle of each joint's range). The
    trials' in-process IK uses the same posture, so node and trials agree."""
    info = builtin_robot(description)
    return list(info.home_configuration) if info else []


def default_velocity_limits(description: str, n: int) -> list[float]:
    """Joint speed limits [rad/s] of a built-in robot with ``n`` joints, or [] (no bound)."""
    info = builtin_robot(description)
    return list(info.velocity_limits) if info and len(info.velocity_limits) == n else []


@dataclass
class ControllerSettings:
    """The node's own parameters (besides :class:`~dmp_lfd.ros.parameters.ArmSettings` and
    :class:`~dmp_lfd.kinematics.ik.IKSettings`).

    Attributes
    ----------
    joint_names : tuple of str
        Arm joints in command order (empty: the chain to the end-effector frame).
    controller_name : str
        Commands go to ``/<controller_name>/commands``.
    target_topic : str
        Topic of the ``geometry_msgs/PoseStamped`` targets.
    reseed_after : float
        [s] Pause between targets after which IK restarts from the measured joints.
    velocity_scale : float
        [1] Fraction of the joint velocity limits to use.
    posture : tuple of float
        [rad] Null-space posture of a redundant arm, in ``joint_names`` order (default: the
        built-in robot's home; [0.0]: the middle of each joint's range).
    """

    joint_names: tuple = setting((), type=tuple[str, ...])
    controller_name: str = setting("arm_controller")
    target_topic: str = setting("/cartesian_controller/target")
    reseed_after: float = setting(0.5, 0.001, 10.0)
    velocity_scale: float = setting(1.0, 0.01, 1.0)
    posture: tuple = setting((0.0,))


def _robot_defaults(arm: ArmSettings) -> dict:
    """The defaults of :class:`ControllerSettings` a built-in robot gives: its arm joints and
    home posture."""
    joints = default_joint_names(arm.robot_description)
    posture = default_posture(arm.robot_description)
    return {
        **({"joint_names": tuple(joints)} if joints else {}),
        **({"posture": tuple(posture)} if posture else {}),
    }


class CartesianControllerNode(Node):
    """Differential IK from PoseStamped targets to a position controller's command topic."""

    def __init__(self, **kwargs):
        super().__init__("cartesian_controller", **kwargs)
        arm, own = declare_arm_settings(self, ControllerSettings, _robot_defaults)
        self.node_settings = own
        settings = declare_settings(self, IKSettings)
        self.reseed_after = own.reseed_after
        posture = own.posture if len(own.posture) > 1 else None
        self.ik = CartesianIK.from_description(
            arm.robot_description,
            arm.end_effector_frame,
            list(own.joint_names) or None,
            settings=settings,
            posture=posture,
        )
        self.ik.velocity_limits = self.ik.velocity_limits * own.velocity_scale
        limits = default_velocity_limits(arm.robot_description, self.ik.nq)
        if limits:
            self.ik.velocity_limits = np.asarray(limits) * own.velocity_scale
        self.joint_names = self.ik.joint_names
        self._index = None
        self._measured = None
        self._last_target_time = None
        self._failed = False
        self._reseed = False  # the world restarted: the next target starts from measured
        self._joint_stamp = None  # [ns] header stamp of the newest joint state
        self._old_world = None  # (wall deadline [s], last target stamp [s]) after a restart
        self._unmeasured_since = None
        self.pub_command = lean_publisher(
            self, Float64MultiArray, f"/{own.controller_name}/commands", 10
        )
        self.pub_status = lean_publisher(self, String, "/cartesian_controller/status", 10)
        # Newest only (depth 1): a busy process skips stale messages instead of queueing them.
        self._loop_node = loop_node(self)
        self._clock = self._loop_node.get_clock()
        lean_subscription(self._loop_node, JointState, "/joint_states", self._on_joint_state, 1)
        lean_subscription(self._loop_node, PoseStamped, own.target_topic, self._on_target, 1)
        self._command = Float64MultiArray()
        self._wait_loop = WaitLoop(self._loop_node).start()
        self.get_logger().info(
            f"cartesian controller for {arm.robot_description}:{arm.end_effector_frame}, joints "
            f"{self.joint_names}, targets on {own.target_topic}, commands on "
            f"/{own.controller_name}/commands"
        )

    def _on_joint_state(self, msg: JointState) -> None:
        if self._index is None or len(msg.name) != len(self._index_names):
            names = list(msg.name)
            if not all(n in names for n in self.joint_names):
                return
            self._index_names = names
            self._index = np.array([names.index(n) for n in self.joint_names])
        self._measured = np.asarray(msg.position, dtype=float)[self._index]
        stamp = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        if self._joint_stamp is not None and stamp < self._joint_stamp:
            # The world restarted: hold where the arm is now, then start over from there.
            self._reseed = True
            if self._last_target_time is not None:
                self._command.data = self._measured.tolist()
                self.pub_command.publish(self._command)
                self._old_world = (time.monotonic() + self.reseed_after, self._last_target_time)
            self.get_logger().warn(
                "joint state stamps went back (a reset or restarted driver): "
                "holding the measured joints, reseeding the IK"
            )
        self._joint_stamp = stamp

    def _on_target(self, msg: PoseStamped) -> None:
        stamp = msg.header.stamp
        if stamp.sec or stamp.nanosec:
            now = stamp.sec + stamp.nanosec * 1e-9
        else:
            now = self._clock.now().nanoseconds * 1e-9
        if self._measured is None:
            # Right after start-up the joint states may still be on their way: a fault only when
            # targets have come for a second without any.
            self._unmeasured_since = self._unmeasured_since or now
            if now - self._unmeasured_since > UNMEASURED_GRACE:
                self._report("no /joint_states with the arm joints: targets ignored")
            return
        if self._old_world is not None:
            deadline, old_stamp = self._old_world
            if time.monotonic() > deadline or now < old_stamp:
                self._old_world = None
            else:
                return  # computed before the world restarted (see the module docstring)
        last = self._last_target_time
        self._last_target_time = now
        gap = None if last is None else now - last
        if gap is None or not 0.0 <= gap <= self.reseed_after or self._failed or self._reseed:
            # A new stream of targets, one after a failure, or time gone back (a reset world):
            # start from the measured joints. A short gap (a busy machine) keeps the time the
            # target has not been followed.
            carried = (
                self.ik.status.not_followed_time
                if (
                    gap is not None
                    and 0.0 <= gap < SHORT_GAP
                    and not self._failed
                    and not self._reseed
                )
                else 0.0
            )
            self.ik.reset(self._measured)
            self.ik.status.not_followed_time = carried
            self._failed = self._reseed = False
            dt = RESTART_STEP
        else:
            dt = min(max(now - last, STEP_BOUNDS[0]), STEP_BOUNDS[1])
        p = msg.pose.position
        o = msg.pose.orientation
        try:
            q = self.ik.step(
                np.array((p.x, p.y, p.z)), wxyz_from_xyzw(np.array((o.x, o.y, o.z, o.w))), dt
            )
        except IKError as exc:
            self._failed = True
            self._report(str(exc))
            return
        self._command.data = q.tolist()
        self.pub_command.publish(self._command)

    def destroy_node(self):
        self._wait_loop.stop()
        self._loop_node.destroy_node()
        super().destroy_node()

    def _report(self, text: str) -> None:
        self.get_logger().warn(text, throttle_duration_sec=1.0)
        self.pub_status.publish(String(data=text))


def main(args=None) -> None:
    """Console script ``cartesian_controller_node``."""
    run_node(CartesianControllerNode, args)


if __name__ == "__main__":
    main()

"""ROS 2 node ``sim_node``: the MuJoCo simulation behind ros2_control-like topics.

Publishes (stamped with the simulated time)
    ``/joint_states`` (sensor_msgs/JointState, arm then gripper joints), ``/clock``,
    ``/gripper_width`` (sensor_msgs/JointState, the single name ``gripper_width``, opening [m]),
    ``/sim/object_poses`` (lfd_msgs/TrackedObjects, ground truth, frame ``world``).
Subscribes
    ``/<arm_controller>/commands`` (std_msgs/Float64MultiArray, arm joint positions [rad] in the
    order of /joint_states), ``/gripper_controller/commands`` (one value: opening [m]).
Services
    ``/reset_scene`` (lfd_msgs/srv/ResetScene), ``/move_object`` (lfd_msgs/srv/MoveObject).

Parameters: :class:`SimNodeSettings`, declared read-only from its specs
(:func:`dmp_lfd.ros.parameters.declare_settings`).

The node is a thin adapter: :class:`~sim_bridge.simulation.Simulation` does the work. The
simulation is paced against a steady wall clock at ``real_time_factor`` (0 = as fast as possible)
and publishes ``/clock``, so every node with ``use_sim_time`` follows it. The published messages
are kept serialized and patched per sample (:mod:`sim_bridge.serialized`): at 500 Hz, building
and serializing message objects would cost more than the physics. The pacing timer and the
command subscriptions run on a companion node ``sim_node_loop`` served by
:class:`dmp_lfd.ros.wait_loop.WaitLoop` in a thread of its own; the services take the same lock.
"""

from __future__ import annotations

import functools
import threading
import time
from dataclasses import dataclass

import numpy as np
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from dmp_lfd.io.conversions import pose_from_msg, stamp_fields_from_seconds, xyzw_from_wxyz
from dmp_lfd.kinematics.robots import ROBOTS
from dmp_lfd.ros.parameters import declare_settings
from dmp_lfd.ros.run import run_node
from dmp_lfd.ros.wait_loop import WaitLoop, loop_node
from dmp_lfd.settings import setting
from lfd_msgs.msg import SceneObject, TrackedObjects
from lfd_msgs.srv import MoveObject, ResetScene

from .scene import SceneConfig
from .serialized import SerializedMessage, marker_doubles
from .simulation import Simulation
from .tasks import TASKS, task_kind

__all__ = ["SimNode", "SimNodeSettings", "main"]

PACING_BOUNDS = (0.001, 0.05)  # [s] of wall time: the automatic pacing period's bounds
TICK_BUDGET = 0.8  # fraction of a pacing period one tick may simulate for
FAST_TICK_BUDGET = 0.02  # [s] of wall time one tick may simulate for as fast as possible
MAX_LAG = 0.25  # [s] of wall time behind which the backlog is dropped (times the factor)


@dataclass
class SimNodeSettings:
    """The parameters of ``sim_node`` (see the module docstring).

    Attributes
    ----------
    robot : str
        Arm + gripper: ``ur5e`` (Robotiq 2F-140) or ``panda`` (Franka hand).
    arm_controller : str
        Arm commands arrive on ``/<arm_controller>/commands``.
    scene : str
        The task kind (``sim_bridge.tasks``) whose objects stand on the table, at its nominal
        placements (``/reset_scene`` moves them): ``coke_in_cup`` and ``pouring`` the can and
        the cup, ``stack`` two blocks, ``box`` the can and an open box, ``side_grasp`` a bar and
        a tray, ``sequence`` the can, the cup and a tray.
    joint_state_rate : float
        [Hz] Rate of ``/joint_states``, ``/gripper_width`` and ``/clock`` in simulated time.
    object_pose_rate : float
        [Hz] Rate of ``/sim/object_poses`` in simulated time.
    real_time_factor : float
        [1] Simulated seconds per wall-clock second; 0 = as fast as possible.
    timestep : float
        [s] Physics timestep.
    pacing_period : float
        [s] Wall-clock period of the pacing timer; 0 = one ``/joint_states`` period at the
        real-time factor (at least 1 ms), so ``/clock`` arrives sample by sample, not in bursts.
    seed : int
        [1] Seed of the simulation's random generator.
    """

    robot: str = setting("panda", choices=tuple(ROBOTS))
    arm_controller: str = setting("arm_controller")
    scene: str = setting("coke_in_cup", choices=TASKS)
    joint_state_rate: float = setting(500.0, 1.0, 1000.0)
    object_pose_rate: float = setting(100.0, 1.0, 1000.0)
    real_time_factor: float = setting(1.0, 0.0, 100.0)
    timestep: float = setting(0.001, 0.0002, 0.005)
    pacing_period: float = setting(0.0, 0.0, 0.05)
    seed: int = setting(0, 0, 2**31 - 1)


def _pacing_period(settings: SimNodeSettings) -> float:
    """[s] of wall time: one /joint_states period at the real-time factor, within
    :data:`PACING_BOUNDS`: the pacing period when the parameter ``pacing_period`` is 0."""
    rate = settings.joint_state_rate * max(settings.real_time_factor, 1e-9)
    return min(max(1.0 / rate, PACING_BOUNDS[0]), PACING_BOUNDS[1])


class _Samples:
    """States recorded after each publish period of a batch, published after the batch."""

    def __init__(self, n_joints: int, n_objects: int, capacity: int):
        self.capacity = capacity
        self.count = 0
        self.time = np.zeros(capacity)
        self.position, self.velocity, self.effort = (
            np.zeros((capacity, n_joints)) for _ in range(3)
        )
        self.width = np.zeros(capacity)
        self.objects_due = np.zeros(capacity, dtype=bool)
        self.object_poses = np.zeros(
            (capacity, n_objects, 7)
        )  # position x y z, quaternion x y z w

    def full(self) -> bool:
        return self.count == self.capacity


def _holding_sim_lock(method):
    """Run a callback holding the node's simulation lock (services and the wait loop share it)."""

    @functools.wraps(method)
    def locked(self, *args):
        with self._sim_lock:
            return method(self, *args)

    return locked


class SimNode(Node):
    """The simulation node (see the module docstring)."""

    def __init__(self, *, run_loop: bool = True, **kwargs):
        """``run_loop`` False leaves stepping and publishing to the caller (in-process tests)."""
        super().__init__("sim_node", **kwargs)
        own = self.node_settings = declare_settings(self, SimNodeSettings)
        self.joint_state_rate = own.joint_state_rate
        self.object_pose_rate = own.object_pose_rate
        self.real_time_factor = own.real_time_factor
        kind = task_kind(own.scene)
        scene = SceneConfig(
            objects=dict(kind.objects), placements=dict(kind.placements), timestep=own.timestep
        )
        self.sim = Simulation(own.robot, scene=scene, seed=own.seed)
        self.n_arm = len(self.sim.info.arm_joint_names)
        self._dt = dt = self.sim.timestep
        self._steps_per_publish = max(1, int(round(1.0 / (self.joint_state_rate * dt))))
        self._steps_per_objects = max(1, int(round(1.0 / (self.object_pose_rate * dt))))
        self._step_count = 0
        self._next_objects = 0.0

        reliable = QoSProfile(
            depth=10, reliability=ReliabilityPolicy.RELIABLE, history=HistoryPolicy.KEEP_LAST
        )
        self.pub_joints = self.create_publisher(JointState, "/joint_states", reliable)
        self.pub_width = self.create_publisher(JointState, "/gripper_width", reliable)
        self.pub_clock = self.create_publisher(ClockMsg, "/clock", reliable)
        self.pub_objects = self.create_publisher(TrackedObjects, "/sim/object_poses", reliable)
        # The pacing timer and the command subscriptions (500 Hz each) run on a companion node
        # served by a WaitLoop in a thread of its own (dmp_lfd.ros.wait_loop: a fifth of rclpy's
        # executor cost a callback); the services stay here and share the simulation under a lock.
        self._loop_node = loop_node(self)
        self._sim_lock = threading.Lock()
        self._loop_node.create_subscription(
            Float64MultiArray, f"/{own.arm_controller}/commands", self._on_arm_command, 10
        )
        self._loop_node.create_subscription(
            Float64MultiArray, "/gripper_controller/commands", self._on_gripper_command, 10
        )
        self.create_service(ResetScene, "/reset_scene", self._on_reset)
        self.create_service(MoveObject, "/move_object", self._on_move)

        self._build_messages()

        # Pace against a steady wall clock (independent of use_sim_time: this node makes the time).
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        # Nodes on simulated time tick when /clock arrives: publishing each sample when it is due
        # (not several per burst) keeps their timers, and the object-to-target latency, regular.
        self._tick_period = own.pacing_period or _pacing_period(own)
        self._wall_origin = None
        self._sim_origin = 0.0
        self._loop_node.create_timer(self._tick_period, self._on_tick, clock=self._wall)
        self._publish_state()
        self._wait_loop = WaitLoop(self._loop_node)
        if run_loop:
            self._wait_loop.start()
        self.get_logger().info(
            f"simulating {own.robot} at {self.joint_state_rate:g} Hz state rate, real-time factor "
            f"{self.real_time_factor:g}, arm commands on /{own.arm_controller}/commands"
        )

    def destroy_node(self):
        self._wait_loop.stop()
        self._loop_node.destroy_node()
        super().destroy_node()

    # ------------------------------------------------------------ callbacks
    @_holding_sim_lock
    def _on_arm_command(self, msg: Float64MultiArray) -> None:
        if len(msg.data) != self.n_arm:
            self.get_logger().warn(
                f"arm command needs {self.n_arm} values (order of /joint_states), "
                f"got {len(msg.data)}",
                throttle_duration_sec=1.0,
            )
            return
        try:
            self.sim.set_arm_command(np.asarray(msg.data, dtype=float))
        except ValueError as err:
            self.get_logger().warn(f"arm command rejected: {err}", throttle_duration_sec=1.0)

    @_holding_sim_lock
    def _on_gripper_command(self, msg: Float64MultiArray) -> None:
        if len(msg.data) != 1 or not np.isfinite(msg.data[0]):
            self.get_logger().warn(
                "gripper command needs one finite value (opening [m])", throttle_duration_sec=1.0
            )
            return
        self.sim.set_gripper_command(float(msg.data[0]))

    @_holding_sim_lock
    def _on_reset(self, request, response):
        try:
            poses = {o.name: pose_from_msg(o.pose) for o in request.objects}
            q = list(request.joint_positions) or None
            self.sim.reset(object_poses=poses or None, arm_configuration=q)
        except ValueError as err:
            response.success, response.message = False, str(err)
            return response
        self._wall_origin = None  # restart pacing from the new time origin
        self._step_count = 0
        self._next_objects = 0.0
        self._publish_state()
        response.success, response.message = True, "scene reset"
        return response

    @_holding_sim_lock
    def _on_move(self, request, response):
        try:
            p, q = pose_from_msg(request.pose)
            self.sim.move_object(request.name, p, q, float(request.duration))
        except ValueError as err:
            response.success, response.message = False, str(err)
            return response
        response.success = True
        response.message = (
            f"moving {request.name} over {request.duration:g} s"
            if request.duration > 0
            else "teleported"
        )
        return response

    @_holding_sim_lock
    def _on_tick(self) -> None:
        """Advance the simulation to where the wall clock says it should be, publishing on the
        way."""
        now = time.monotonic()
        if self._wall_origin is None:
            self._wall_origin, self._sim_origin = now, self.sim.time
        budget = TICK_BUDGET * self._tick_period if self.real_time_factor > 0 else FAST_TICK_BUDGET
        budget_end = now + budget
        if self.real_time_factor > 0:
            target = self._sim_origin + self.real_time_factor * (now - self._wall_origin)
            if target - self.sim.time > MAX_LAG * self.real_time_factor:
                # Too far behind (machine busy): drop the backlog instead of spiralling.
                self._wall_origin, self._sim_origin = now, self.sim.time
                target = self.sim.time
        else:
            target = np.inf
        dt = self._dt

        def behind() -> bool:
            return self.sim.time + 0.5 * dt < target and time.monotonic() < budget_end

        while self.context.ok() and behind():
            # Simulate a batch of publish periods, then publish their samples: physics and
            # publishing each keep their data in the cache (measured: ~15 % faster than
            # alternating).
            while behind() and not self._samples.full():
                n = self._steps_per_publish - (self._step_count % self._steps_per_publish)
                self.sim.step(n)
                self._step_count += n
                self._record_sample()
            self._publish_samples()

    # ------------------------------------------------------------ publishing
    def _build_messages(self) -> None:
        """Serialize the published messages once; each sample patches stamps and values in
        place."""
        clock = ClockMsg()
        self._clock = SerializedMessage.from_message(clock, clock.clock)

        names = list(self.sim.joint_names)
        joints = JointState(name=names)
        joints.position, joints.velocity, joints.effort = (
            marker_doubles(len(names)) for _ in range(3)
        )
        self._joints = SerializedMessage.from_message(joints, joints.header.stamp)
        self._position = self._joints.view(joints.position)
        self._velocity = self._joints.view(joints.velocity)
        self._effort = self._joints.view(joints.effort)

        width = JointState(name=["gripper_width"], position=marker_doubles(1))
        self._width_msg = SerializedMessage.from_message(width, width.header.stamp)
        self._width = self._width_msg.view(width.position)

        objects = TrackedObjects()
        objects.header.frame_id = "world"
        markers = {}
        for name in self.sim.object_names:
            obj = SceneObject(name=name)
            p, o = obj.pose.position, obj.pose.orientation
            markers[name] = marker_doubles(7)  # position x y z, quaternion x y z w
            p.x, p.y, p.z, o.x, o.y, o.z, o.w = markers[name]
            objects.objects.append(obj)
        self._objects = SerializedMessage.from_message(objects, objects.header.stamp)
        self._object_poses = {name: self._objects.view(values) for name, values in markers.items()}
        self._samples = _Samples(len(names), len(self.sim.object_names), capacity=10)

    def _publish_state(self) -> None:
        """Publish the current state now."""
        self._record_sample()
        self._publish_samples()

    def _record_sample(self) -> None:
        sim, samples = self.sim, self._samples
        i = samples.count
        samples.time[i] = t = sim.time
        sim.joint_positions(out=samples.position[i])
        sim.joint_velocities(out=samples.velocity[i])
        sim.joint_efforts(out=samples.effort[i])
        samples.width[i] = sim.gripper_width()
        samples.objects_due[i] = due = t + 0.5 * self._dt >= self._next_objects
        if due:
            self._next_objects = t + self._steps_per_objects * self._dt - 0.5 * self._dt
            poses = sim.object_poses()
            for pose, name in zip(samples.object_poses[i], sim.object_names):
                p, q = poses[name]
                pose[:3] = p
                pose[3:] = xyzw_from_wxyz(q)
        samples.count += 1

    def _publish_samples(self) -> None:
        """Publish the recorded samples in order and empty the record."""
        samples = self._samples
        for i in range(samples.count):
            sec, nsec = stamp_fields_from_seconds(samples.time[i])
            self._clock.set_stamp(sec, nsec)
            self.pub_clock.publish(self._clock.data())
            self._joints.set_stamp(sec, nsec)
            self._position[:] = samples.position[i]
            self._velocity[:] = samples.velocity[i]
            self._effort[:] = samples.effort[i]
            self.pub_joints.publish(self._joints.data())
            self._width_msg.set_stamp(sec, nsec)
            self._width[0] = samples.width[i]
            self.pub_width.publish(self._width_msg.data())
            if samples.objects_due[i]:
                self._objects.set_stamp(sec, nsec)
                for name, pose in zip(self.sim.object_names, samples.object_poses[i]):
                    self._object_poses[name][:] = pose
                self.pub_objects.publish(self._objects.data())
        samples.count = 0


def main(args=None) -> None:
    """Console script ``sim_node``."""
    run_node(SimNode, args)


if __name__ == "__main__":
    main()

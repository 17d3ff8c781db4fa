"""Messages patched in serialized form decode to what the message objects would have given."""

import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")

from rclpy.serialization import deserialize_message  # noqa: E402
from rosgraph_msgs.msg import Clock  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from sim_bridge.serialized import SerializedMessage, marker_doubles  # noqa: E402


def test_joint_state_stamp_and_arrays_patched_in_place():
    names = ["a", "bb", "ccc"]
    msg = JointState(
        name=names,
        position=marker_doubles(3),
        velocity=marker_doubles(3),
        effort=marker_doubles(3),
    )
    msg.header.frame_id = "base"
    template = SerializedMessage.from_message(msg, msg.header.stamp)
    position, velocity, effort = (
        template.view(v) for v in (msg.position, msg.velocity, msg.effort)
    )
    for k in range(3):
        template.set_stamp(12 + k, 345_000_000 + k)
        position[:] = [0.1 * k, -2.0, 3.5]
        velocity[:] = [1e-9, 0.0, -0.0]
        effort[:] = [k, 2 * k, np.inf]
        out = deserialize_message(template.data(), JointState)
        assert (out.header.stamp.sec, out.header.stamp.nanosec) == (12 + k, 345_000_000 + k)
        assert out.header.frame_id == "base" and list(out.name) == names
        assert list(out.position) == [0.1 * k, -2.0, 3.5]
        assert list(out.velocity) == [1e-9, 0.0, -0.0]
        assert list(out.effort) == [k, 2 * k, np.inf]


def test_clock_and_missing_markers():
    msg = Clock()
    template = SerializedMessage.from_message(msg, msg.clock)
    template.set_stamp(7, 999_999_999)
    out = deserialize_message(template.data(), Clock)
    assert (out.clock.sec, out.clock.nanosec) == (7, 999_999_999)
    with pytest.raises(ValueError, match="exactly once"):
        template.view([1.25])


def _sim_node(context, robot):
    from rclpy.parameter import Parameter

    from sim_bridge.sim_node import SimNode

    return SimNode(
        run_loop=False,  # the test steps and publishes itself
        context=context,
        parameter_overrides=[
            Parameter("robot", value=robot),
            Parameter("real_time_factor", value=0.0),
        ],
    )


def _step_and_publish(sim_node, n=25):
    """``n`` publications of the moving simulation, 2 steps (2 ms) apart; what each should
    carry: (time, joint positions, velocities, efforts, gripper width, object poses)."""
    sim = sim_node.sim
    sim.set_arm_command(sim.arm_joint_positions() + 0.2)  # moving, so the samples differ
    expected = []
    for _ in range(n):
        sim.step(2)
        sim_node._publish_state()
        poses = sim.object_poses()
        expected.append(
            (
                sim.time,
                sim.joint_positions(),
                sim.joint_velocities(),
                sim.joint_efforts(),
                sim.gripper_width(),
                poses,
            )
        )
    return expected


def _check_received(got, wanted, expected, sim):
    """The messages received per topic in ``got`` are the ``wanted`` counts and equal the
    ``expected`` states (objects every 10 ms)."""

    def stamp(s):
        return s.sec + 1e-9 * s.nanosec

    assert {t: len(m) for t, m in got.items()} == wanted  # objects at 100 Hz
    objects = iter(got["/sim/object_poses"])
    for (t, q, dq, eff, width, poses), js, w, clock in zip(
        expected, got["/joint_states"], got["/gripper_width"], got["/clock"]
    ):
        assert (
            stamp(js.header.stamp)
            == stamp(w.header.stamp)
            == stamp(clock.clock)
            == pytest.approx(t, abs=1e-9)
        )
        assert list(js.name) == sim.joint_names and list(w.name) == ["gripper_width"]
        assert np.array_equal(js.position, q) and np.array_equal(js.velocity, dq)
        assert np.array_equal(js.effort, eff)
        assert list(w.position) == [width] and len(w.velocity) == len(w.effort) == 0
        if abs(t / 0.01 - round(t / 0.01)) < 1e-6:
            truth = next(objects)
            assert (
                stamp(truth.header.stamp) == pytest.approx(t, abs=1e-9)
                and truth.header.frame_id == "world"
            )
            for obj in truth.objects:
                p, q_wxyz = poses[obj.name]
                o = obj.pose.orientation
                assert [obj.pose.position.x, obj.pose.position.y, obj.pose.position.z] == list(p)
                assert [o.w, o.x, o.y, o.z] == list(q_wxyz)
            assert [obj.name for obj in truth.objects] == sim.object_names


@pytest.mark.parametrize("robot", ["panda", "ur5e"])
def test_sim_node_publishes_the_simulation_state(robot):
    """What subscribers receive equals the simulation's state at the stamp, at every 2 ms."""
    from rclpy.executors import SingleThreadedExecutor

    from lfd_msgs.msg import TrackedObjects

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        sim_node = _sim_node(context, robot)
        listener = rclpy.create_node("listener", context=context)
        got = {"/joint_states": [], "/gripper_width": [], "/clock": [], "/sim/object_poses": []}
        types = {
            "/joint_states": JointState,
            "/gripper_width": JointState,
            "/clock": Clock,
            "/sim/object_poses": TrackedObjects,
        }
        for topic, kind in types.items():
            listener.create_subscription(kind, topic, got[topic].append, 1000)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(listener)  # sim_node is not spun: the test steps and publishes itself
        publishers = (
            sim_node.pub_joints,
            sim_node.pub_width,
            sim_node.pub_clock,
            sim_node.pub_objects,
        )
        end = time.monotonic() + 10.0
        while time.monotonic() < end and not all(p.get_subscription_count() for p in publishers):
            executor.spin_once(timeout_sec=0.05)
        sim = sim_node.sim
        expected = _step_and_publish(sim_node)
        end = time.monotonic() + 10.0
        wanted = {"/joint_states": 25, "/gripper_width": 25, "/clock": 25, "/sim/object_poses": 5}
        while time.monotonic() < end and any(len(got[t]) < n for t, n in wanted.items()):
            executor.spin_once(timeout_sec=0.05)

        _check_received(got, wanted, expected, sim)
        executor.shutdown()
        listener.destroy_node()
        sim_node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)

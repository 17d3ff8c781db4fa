"""sim_node and track_object across processes: topics, commands and services a user relies on."""

import time

import numpy as np
import pytest
from geometry_msgs.msg import Pose
from ros_testing import PYTHON, spin_until
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from lfd_msgs.msg import TrackedObjects
from lfd_msgs.srv import MoveObject, ResetScene


def _spin_for(node, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        node.executor_for_test.spin_once(timeout_sec=0.02)


def _spin_until_true(node, predicate, timeout):
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if predicate():
            return True
        node.executor_for_test.spin_once(timeout_sec=0.02)
    return predicate()


def _stamp(msg):
    return msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec


def _start_nodes(start_process):
    """sim_node (the Panda, 500 Hz joint states, real time) and track_object (the can, 20 Hz,
    0.2 s latency, 2 mm noise) as processes."""
    sim = start_process(
        PYTHON,
        "-m",
        "sim_bridge.sim_node",
        "--ros-args",
        "-p",
        "robot:=panda",
        "-p",
        "joint_state_rate:=500.0",
        "-p",
        "real_time_factor:=1.0",
    )
    tracker = start_process(
        PYTHON,
        "-m",
        "sim_bridge.track_object_node",
        "--ros-args",
        "-p",
        "use_sim_time:=true",
        "-p",
        "objects:=['can']",
        "-p",
        "rate:=20.0",
        "-p",
        "latency:=0.2",
        "-p",
        "noise_std:=0.002",
        "-p",
        "seed:=1",
    )
    return sim, tracker


def test_sim_node_topics_commands_and_services(ros_node, start_process):
    sim, tracker = _start_nodes(start_process)
    joints, widths, truth, tracked, clocks = [], [], [], [], []
    ros_node.create_subscription(JointState, "/joint_states", joints.append, 100)
    ros_node.create_subscription(JointState, "/gripper_width", widths.append, 100)
    ros_node.create_subscription(TrackedObjects, "/sim/object_poses", truth.append, 100)
    ros_node.create_subscription(TrackedObjects, "/tracked_objects", tracked.append, 10)
    ros_node.create_subscription(Clock, "/clock", clocks.append, 100)
    arm_pub = ros_node.create_publisher(Float64MultiArray, "/arm_controller/commands", 10)
    grip_pub = ros_node.create_publisher(Float64MultiArray, "/gripper_controller/commands", 10)

    assert _spin_until_true(ros_node, lambda: len(joints) > 200, timeout=25.0), (
        "no /joint_states from sim_node: " + (sim.stdout.read() if sim.poll() is not None else "")
    )
    names = list(joints[-1].name)
    assert names[:7] == [f"joint{i}" for i in range(1, 8)]
    assert names[7:] == ["gripper_finger_joint1", "gripper_finger_joint2"]

    # Rate in simulated time, from the stamps (robust to a busy test process).
    stamps = np.array([_stamp(m) for m in joints[-200:]])
    assert abs(np.median(np.diff(stamps)) - 0.002) < 1e-6, (
        "joint states every 2 ms of simulated time"
    )
    assert clocks and widths and list(widths[-1].name) == ["gripper_width"]
    assert 0.07 < widths[-1].position[0] < 0.09, "the Panda hand starts open (8 cm)"

    # A joint command moves the arm there; a gripper command closes the hand.
    target = np.array(joints[-1].position[:7]) + np.array([0.3, 0, 0, 0, 0, 0, 0])
    arm_pub.publish(Float64MultiArray(data=target.tolist()))
    grip_pub.publish(Float64MultiArray(data=[0.02]))
    assert _spin_until_true(
        ros_node,
        lambda: abs(joints[-1].position[0] - target[0]) < 0.01 and widths[-1].position[0] < 0.025,
        10.0,
    ), f"joint1 at {joints[-1].position[0]:.3f}, wanted {target[0]:.3f}"

    # move_object teleports the cup; the ground truth shows it there.
    move = ros_node.create_client(MoveObject, "/move_object")
    assert move.wait_for_service(timeout_sec=5.0)
    request = MoveObject.Request(name="cup", duration=0.0)
    request.pose = Pose()
    request.pose.position.x, request.pose.position.y = 0.55, 0.25
    request.pose.orientation.w = 1.0
    response = spin_until(ros_node, move.call_async(request))
    assert response.success, response.message

    def cup_there():
        cup = [o for o in truth[-1].objects if o.name == "cup"][0].pose.position
        return abs(cup.x - 0.55) < 3e-3 and abs(cup.y - 0.25) < 3e-3

    assert _spin_until_true(ros_node, cup_there, 5.0)
    bad = spin_until(ros_node, move.call_async(MoveObject.Request(name="nothing", duration=0.0)))
    assert not bad.success and "nothing" in bad.message

    # track_object: only the can, stamped 0.2 s behind the newest ground truth, noisy but close.
    assert _spin_until_true(ros_node, lambda: len(tracked) >= 5, 10.0), "no /tracked_objects"
    last = tracked[-1]
    assert [o.name for o in last.objects] == ["can"]
    lag = _stamp(truth[-1]) - _stamp(last)
    assert 0.15 < lag < 0.5, f"latency {lag:.3f} s"
    can = last.objects[0].pose.position
    assert abs(can.x - 0.45) < 0.02 and abs(can.y + 0.15) < 0.02

    # reset_scene puts the cup back and restarts the simulated time.
    reset = ros_node.create_client(ResetScene, "/reset_scene")
    assert reset.wait_for_service(timeout_sec=5.0)
    assert spin_until(ros_node, reset.call_async(ResetScene.Request())).success
    joints.clear()
    assert _spin_until_true(ros_node, lambda: any(_stamp(m) < 0.5 for m in joints), 5.0), (
        "time restarted"
    )
    after = [m for m in joints if _stamp(m) < 0.5]
    assert abs(after[-1].position[0]) < 0.01, "the arm is back home"
    assert sim.poll() is None and tracker.poll() is None


def test_sim_node_builds_the_scene_it_is_given(ros_node, start_process):
    """``scene:=side_grasp``: the bar and the tray, at their nominal places and yaws."""
    sim = start_process(
        PYTHON, "-m", "sim_bridge.sim_node", "--ros-args", "-p", "scene:=side_grasp"
    )
    truth = []
    ros_node.create_subscription(TrackedObjects, "/sim/object_poses", truth.append, 10)
    assert _spin_until_true(ros_node, lambda: truth, timeout=25.0), "no /sim/object_poses: " + (
        sim.stdout.read() if sim.poll() is not None else ""
    )
    poses = {o.name: o.pose for o in truth[-1].objects}
    assert sorted(poses) == ["bar", "tray"]
    tray = poses["tray"]
    yaw = 2 * np.arctan2(tray.orientation.z, tray.orientation.w)
    assert (tray.position.x, tray.position.y, yaw) == pytest.approx((0.42, 0.15, -0.2), abs=1e-3)

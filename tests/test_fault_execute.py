"""Faults at the execution's process boundary: a dead simulator, a reset world, hostile goals and
implausible tracking. Each test reproduces a defect of the fault-injection run and checks the
result a user sees (an error code within a bounded time, an arm that holds still).

One simulated Panda cell (sim_node at 2x real time, track_object, the Cartesian controller,
execute_node) runs for the whole module; the dead-simulator test kills sim_node and starts a new
one.
"""

import re
import signal
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")
pytest.importorskip("sim_bridge.sim_node")

from ros_testing import HOME, line_task, panda_world_commands, spin_until  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

from dmp_lfd.execution import ExecuteErrorCode  # noqa: E402
from dmp_lfd.kinematics.robots import ROBOTS  # noqa: E402
from dmp_lfd.ros.client import LfdClient, TaskResult  # noqa: E402
from dmp_lfd.ros.processes import start_process, stop_processes  # noqa: E402
from lfd_msgs.msg import SceneObject, TrackedObjects  # noqa: E402
from lfd_msgs.srv import ResetScene  # noqa: E402

ABOVE_CAN = np.array([0.0, 0.0, 0.25])  # goal offset in the can's frame [m]


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    logs = tmp_path_factory.mktemp("logs")
    tasks = tmp_path_factory.mktemp("tasks")
    commands = panda_world_commands({"task_directories": [str(tasks)]})
    procs = {k: start_process(v, logs / f"{k}.log", append=True) for k, v in commands.items()}
    yield {"procs": procs, "commands": commands, "logs": logs, "tasks": tasks}
    stop_processes(procs.values(), signal.SIGINT)


@pytest.fixture
def cell(world, ros_node):
    """The client, plus the joint states and tracked objects the test process sees."""
    client = LfdClient(node=ros_node, executor=ros_node.executor_for_test)
    assert client.wait_for_servers(30.0, learn=False), "execute_task server did not come up"
    seen = {"joints": [], "objects": []}
    subs = [
        ros_node.create_subscription(
            JointState,
            "/joint_states",
            lambda m: seen["joints"].append((time.monotonic(), m)),
            100,
        ),
        ros_node.create_subscription(
            TrackedObjects, "/tracked_objects", seen["objects"].append, 10
        ),
    ]
    seen["client"], seen["node"] = client, ros_node
    seen["spin"] = lambda t: _spin_for(client, t)
    _spin_for(client, 0.1)
    end = time.monotonic() + 20.0
    while not (seen["joints"] and seen["objects"]) and time.monotonic() < end:
        _spin_for(client, 0.1)
    assert seen["joints"] and seen["objects"], "no /joint_states or /tracked_objects"
    yield seen
    for sub in subs:
        ros_node.destroy_subscription(sub)
    client.close()


def _spin_for(client, seconds):
    end = time.monotonic() + seconds
    while time.monotonic() < end:
        client.executor.spin_once(timeout_sec=0.02)


def _wait_for_motion(cell, timeout=20.0):
    """Spin until the running goal moves the arm (some joint faster than 0.02 rad/s)."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        assert not cell["client"].is_task_complete(0.05), cell["client"].result_message
        recent = cell["joints"][-10:]
        if recent and max(np.abs(m.velocity[:7]).max() for _, m in recent) > 0.02:
            return
    pytest.fail("the arm did not start moving")


def _max_speed(samples):
    """Largest joint speed [rad/s] of each arm joint over (wall time, JointState) samples."""
    return np.max([np.abs(m.velocity[:7]) for _, m in samples], axis=0)


def _can(cell):
    msg = cell["objects"][-1]
    o = next(o for o in msg.objects if o.name == "can")
    return msg.header.stamp, np.array([o.pose.position.x, o.pose.position.y, o.pose.position.z])


def _reset_scene(cell):
    node = cell["node"]
    reset = node.create_client(ResetScene, "/reset_scene")
    try:
        assert reset.wait_for_service(timeout_sec=10.0)
        response = spin_until(node, reset.call_async(ResetScene.Request()))
        assert response.success, response.message
    finally:
        node.destroy_client(reset)


def test_time_scale_out_of_range_is_refused_at_once(cell):
    client = cell["client"]
    assert client.execute(task=line_task(HOME, 1.0), time_scale=1e9)  # the node's first goal
    client.wait(20)  # may wait for kernels and caches to load; the timed ones below may not
    for scale in (1e9, 4.5, 0.2, 1e-3, float("nan")):
        start = time.monotonic()
        assert client.execute(task=line_task(HOME + [0, 0.05, 0], 1.0), time_scale=scale)
        assert client.wait(10) == TaskResult.FAILED
        assert client.result_code == ExecuteErrorCode.INVALID_TIME_SCALE, (
            scale,
            client.result_message,
        )
        assert "0.25 .. 4" in client.result_message
        assert time.monotonic() - start < 2.0


def test_task_bag_paths_outside_task_directories_reveal_nothing(cell, world):
    client = cell["client"]
    messages = {}
    for path in ("/etc/hostname", "/etc/no_such_task_bag", f"{world['tasks']}/../../etc/hostname"):
        assert client.execute(task_bag_path=path)
        client.wait(10)
        assert client.result_code == ExecuteErrorCode.TASK_BAG_NOT_FOUND, client.result_message
        messages[path] = client.result_message.replace(repr(path), "<path>")
    assert len(set(messages.values())) == 1, messages  # existing or not: the same answer
    # Inside the task directories the codes still tell a missing bag from a broken one.
    broken = world["tasks"] / "broken"
    broken.mkdir()
    (broken / "metadata.yaml").write_text("not: [a bag")
    assert client.execute(task_bag_path=str(broken))
    client.wait(10)
    assert client.result_code == ExecuteErrorCode.TASK_BAG_UNREADABLE, client.result_message
    assert client.execute(task_bag_path=str(world["tasks"] / "missing"))
    client.wait(10)
    assert client.result_code == ExecuteErrorCode.TASK_BAG_NOT_FOUND, client.result_message


def test_inline_task_with_a_nan_goal_offset_is_invalid(cell):
    client = cell["client"]
    task = line_task(HOME, 1.0, reference="can", offset=(float("nan"), 0.0, 0.0))
    assert client.execute(task=task)
    assert client.wait(10) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.INVALID_TASK, client.result_message
    assert "goal_offset" in client.result_message


def test_nan_and_future_object_poses_are_dropped_and_counted(cell):
    client, node = cell["client"], cell["node"]
    publisher = node.create_publisher(TrackedObjects, "/tracked_objects", 10)
    try:
        _spin_for(client, 0.5)  # the execution node discovers the publisher
        stamp, can = _can(cell)
        assert client.execute(
            task=line_task(can + ABOVE_CAN, 3.0, reference="can", offset=ABOVE_CAN)
        )
        _wait_for_motion(cell)
        bad = TrackedObjects()
        bad.header.stamp.sec = stamp.sec + 1000  # far in the future
        bad.header.frame_id = "world"
        bad.objects = [SceneObject(name="can")]
        bad.objects[0].pose.position.x = float("nan")
        bad.objects[0].pose.orientation.w = 1.0
        future = TrackedObjects()
        future.header = bad.header
        future.objects = [SceneObject(name="can")]
        future.objects[0].pose.position.x, future.objects[0].pose.position.y = can[0], can[1]
        future.objects[0].pose.orientation.w = 1.0
        publisher.publish(bad)
        publisher.publish(future)
        dropped = 0
        while not client.is_task_complete(0.05):
            if client.feedback is not None:
                dropped = max(dropped, client.feedback.object_poses_dropped)
        assert client.result == TaskResult.SUCCEEDED, (client.result_code, client.result_message)
        assert dropped >= 2
        # The goal kept following the real poses (a kept future pose would have frozen it).
        assert client.result_msg.final_position_error < 0.01
    finally:
        node.destroy_publisher(publisher)


def test_an_object_jumping_away_holds_the_arm(cell):
    client, node = cell["client"], cell["node"]
    publisher = node.create_publisher(TrackedObjects, "/tracked_objects", 10)
    try:
        _spin_for(client, 0.5)
        stamp, can = _can(cell)
        assert client.execute(
            task=line_task(can + ABOVE_CAN, 6.0, reference="can", offset=ABOVE_CAN)
        )
        _wait_for_motion(cell)
        stamp, can = _can(cell)
        jump = TrackedObjects()
        # 0.1 s after the newest pose seen here: newer than the tracker's next ones, and within
        # the node's future_stamp_tolerance.
        jump.header.stamp.sec = stamp.sec + (stamp.nanosec + 100_000_000) // 1_000_000_000
        jump.header.stamp.nanosec = (stamp.nanosec + 100_000_000) % 1_000_000_000
        jump.header.frame_id = "world"
        jump.objects = [SceneObject(name="can")]
        jump.objects[0].pose.position.x = can[0] + 2.0  # 2 m away: out of reach
        jump.objects[0].pose.position.y = can[1]
        jump.objects[0].pose.orientation.w = 1.0
        cell["joints"].clear()
        sent = time.monotonic()
        publisher.publish(jump)
        assert client.wait(20) == TaskResult.FAILED
        ended = time.monotonic()
        assert client.result_code == ExecuteErrorCode.OBJECT_IMPLAUSIBLE, client.result_message
        assert ended - sent < 2.0
        _spin_for(client, 1.0)
        # From the jump until the arm holds (an answer within a joint-state period left an
        # empty window up to ``ended`` alone).
        during = [s for s in cell["joints"] if s[0] <= ended + 0.5]
        after = [s for s in cell["joints"] if s[0] > ended + 0.5]
        assert np.all(_max_speed(during) <= np.asarray(ROBOTS["panda"].velocity_limits)), (
            _max_speed(during)
        )
        assert _max_speed(after).max() < 0.01  # it holds still
    finally:
        node.destroy_publisher(publisher)


def test_a_reset_world_ends_the_goal_and_the_next_one_holds_still(cell):
    client = cell["client"]
    assert client.execute(task=line_task(HOME + [0.0, 0.15, -0.05], 15.0))
    _wait_for_motion(cell)
    _spin_for(client, 1.0)  # well away from the start, so the old IK seed is wrong after a reset
    _reset_scene(cell)
    assert client.wait(10) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.TIME_WENT_BACKWARDS, client.result_message
    _spin_for(client, 0.5)
    # The reset put the arm home: a task holding home must not move it.
    cell["joints"].clear()
    assert client.execute(task=line_task(HOME, 1.5))
    assert client.wait(20) == TaskResult.SUCCEEDED, client.result_message
    assert len(cell["joints"]) > 100
    assert _max_speed(cell["joints"]).max() < 0.01, _max_speed(cell["joints"])


def test_a_dead_simulator_ends_the_goal_on_the_wall_clock(cell, world):
    client, procs = cell["client"], world["procs"]
    assert client.execute(task=line_task(HOME + [0.0, -0.15, -0.05], 15.0))
    _wait_for_motion(cell)
    killed = time.monotonic()
    procs["sim"].send_signal(signal.SIGKILL)  # no /joint_states, no /clock from now on
    procs["sim"].wait(5)
    assert client.wait(10) == TaskResult.FAILED
    waited = time.monotonic() - killed
    assert client.result_code == ExecuteErrorCode.JOINT_STATES_STALE, client.result_message
    # The node noticed after its 0.5 s wall-time timeout (and one watchdog period) ...
    noticed = float(re.search(r"for ([0-9.]+) s of wall time", client.result_message).group(1))
    assert noticed <= 0.6, client.result_message
    assert waited < 3.0, f"result after {waited:.2f} s"  # ... and the result came soon after
    # A new simulator comes up; the old goal is over and does not resume in it.
    procs["sim"] = start_process(world["commands"]["sim"], world["logs"] / "sim.log", append=True)
    cell["joints"].clear()
    end = time.monotonic() + 30.0
    while len(cell["joints"]) < 50 and time.monotonic() < end:
        _spin_for(client, 0.1)
    assert len(cell["joints"]) >= 50, "the new simulator publishes no joint states"
    assert client.execute(task=line_task(HOME + [0.0, 0.03, 0.0], 1.0))
    assert client.wait(30) == TaskResult.SUCCEEDED, client.result_message

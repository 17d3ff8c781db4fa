"""The /execute_task action server against sim_node: cancel, preemption, faults (no launch).

One sim_node (Panda, faster than real time), one track_object node and the pipeline without the
learning node run for the whole module; each test sends short hand-made tasks through LfdClient.
"""
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")
pytest.importorskip("sim_bridge.sim_node")

from dmp_core import CartesianDMP  # noqa: E402

from dmp_lfd.client import LfdClient, TaskResult  # noqa: E402
from dmp_lfd.conversions import RclpyTypes, task_to_msg  # noqa: E402
from dmp_lfd.execution import ExecuteErrorCode  # noqa: E402
from dmp_lfd.pipeline import ros_args  # noqa: E402
from dmp_lfd.segmentation import EventKind, GripperAction  # noqa: E402
from dmp_lfd.task_learning import Task, TaskSegment  # noqa: E402

HOME = np.array([0.39983, 0.0, 0.34873])  # Panda tcp at the home configuration
DOWN = np.array([0.0, 1.0, 0.0, 0.0])


def _dmp(start, goal, duration):
    t = np.linspace(0.0, duration, int(duration * 50) + 1)
    u = t / duration
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    p = np.asarray(start) + np.outer(s, np.asarray(goal) - np.asarray(start))
    return CartesianDMP(n_basis=15).fit(t, p, np.tile(DOWN, (t.size, 1)))


def _task(goal, duration, reference=""):
    seg = TaskSegment(dmp=_dmp(HOME, goal, duration), reference_object=reference,
                      offset_position=np.zeros(3), offset_quaternion=np.array([1.0, 0, 0, 0]),
                      gripper_action=GripperAction.NONE, event_kind=EventKind.END, held_object="",
                      start_time=0.0, end_time=duration)
    task = Task(name="t", source="test", robot_description="panda", end_effector_frame="tcp",
                frame_id="world", stamp=(0, 0), object_names=[], object_positions=np.zeros((0, 3)),
                object_quaternions=np.zeros((0, 4)), segments=[seg])
    return task_to_msg(task, RclpyTypes())


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    logs = tmp_path_factory.mktemp("logs")
    cmds = {
        "sim": [sys.executable, "-m", "sim_bridge.sim_node",
                *ros_args({"robot": "panda", "real_time_factor": 2.0})],
        "track": [sys.executable, "-m", "sim_bridge.track_object_node",
                  *ros_args({"use_sim_time": True})],
        "controller": [sys.executable, "-m", "dmp_lfd.cartesian_controller_node",
                       *ros_args({"use_sim_time": True})],
        "execute": [sys.executable, "-m", "dmp_lfd.execute_node",
                    *ros_args({"use_sim_time": True, "object_timeout": 0.5, "control_rate": 250.0})],
    }
    procs = {k: subprocess.Popen(v, env=dict(os.environ), stdout=open(logs / f"{k}.log", "w"),
                                 stderr=subprocess.STDOUT) for k, v in cmds.items()}
    yield procs
    for p in procs.values():
        p.send_signal(signal.SIGINT)
    for p in procs.values():
        try:
            p.wait(10)
        except subprocess.TimeoutExpired:
            p.kill()


@pytest.fixture
def client(system, ros_node):
    c = LfdClient(node=ros_node, executor=ros_node.executor_for_test)
    assert c.wait_for_servers(30.0, learn=False), "execute_task server did not come up"
    yield c
    c.close()


def _wait_for_feedback(client, timeout=20.0):
    end = time.monotonic() + timeout
    while client.feedback is None:
        assert not client.is_task_complete(0.05), client.result_message
        assert time.monotonic() < end, "no feedback"


def test_invalid_goals_get_error_codes(client):
    assert client.execute(task_bag_path="/nonexistent/task_bag")
    assert client.wait(20) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.TASK_BAG_NOT_FOUND
    assert client.execute()  # neither task nor bag
    client.wait(20)
    assert client.result_code == ExecuteErrorCode.INVALID_TASK
    assert client.execute(task=_task(HOME + [0, 0.05, 0], 1.0), time_scale=-1.0)
    client.wait(20)
    assert client.result_code == ExecuteErrorCode.INVALID_TIME_SCALE


def test_cancel_stops_the_arm(client, ros_node):
    from sensor_msgs.msg import JointState

    states = []
    sub = ros_node.create_subscription(JointState, "/joint_states", states.append, 50)
    # 15 s of simulated time (7.5 s here): still running when the cancel comes, however busy the
    # machine (6 s was over before it on a loaded CI run).
    assert client.execute(task=_task(HOME + [0.0, 0.15, -0.05], 15.0))
    _wait_for_feedback(client)
    end = time.monotonic() + 5.0
    moving = 0.0
    while time.monotonic() < end and moving < 0.02:  # let it get going
        client.executor.spin_once(timeout_sec=0.05)
        moving = max((np.abs(m.velocity[:7]).max() for m in states[-20:]), default=0.0)
    assert client.cancel(), (f"cancel refused; goal over: {client.is_task_complete(0.1)} "
                             f"{client.result_code} {client.result_message}")
    assert client.wait(20) == TaskResult.CANCELED
    assert client.result_code == ExecuteErrorCode.CANCELED
    states.clear()
    end = time.monotonic() + 1.0
    while time.monotonic() < end:
        client.executor.spin_once(timeout_sec=0.05)
    ros_node.destroy_subscription(sub)
    assert moving >= 0.02  # it was moving ...
    assert max(np.abs(m.velocity[:7]).max() for m in states[-20:]) < 0.01  # ... and holds still


def test_a_second_goal_preempts_the_first(client, ros_node):
    first = LfdClient(node=ros_node, executor=ros_node.executor_for_test)
    try:
        assert first.execute(task=_task(HOME + [0.0, -0.15, -0.05], 6.0))
        _wait_for_feedback(first)
        assert client.execute(task=_task(HOME + [0.0, 0.0, -0.02], 1.0))
        assert first.wait(20) == TaskResult.FAILED
        assert first.result_code == ExecuteErrorCode.PREEMPTED
        assert client.wait(40) == TaskResult.SUCCEEDED, client.result_message
    finally:
        first.close()


def test_lost_reference_object_aborts(client):
    assert client.execute(task=_task(HOME, 2.0, reference="mug"))  # nobody tracks a mug
    assert client.wait(30) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.OBJECT_LOST
    assert "mug" in client.result_message


def test_unreachable_target_is_an_ik_failure(client):
    assert client.execute(task=_task(HOME + [1.2, 0.0, 0.0], 2.0))
    assert client.wait(40) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.IK_FAILED, client.result_message

"""The /execute_task action server against sim_node: cancel, preemption, faults (no launch).

One sim_node (Panda, faster than real time), one track_object node and the pipeline without the
learning node run for the whole module; each test sends short hand-made tasks through LfdClient.
"""

import signal
import time

import numpy as np
import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")
pytest.importorskip("sim_bridge.sim_node")

from ros_testing import HOME, line_task, panda_world_commands  # noqa: E402

from dmp_lfd.execution import ExecuteErrorCode  # noqa: E402
from dmp_lfd.ros.client import LfdClient, TaskResult  # noqa: E402
from dmp_lfd.ros.processes import start_process, stop_processes  # noqa: E402


@pytest.fixture(scope="module")
def system(tmp_path_factory):
    logs = tmp_path_factory.mktemp("logs")
    procs = {
        k: start_process(v, logs / f"{k}.log", append=True)
        for k, v in panda_world_commands().items()
    }
    yield procs
    stop_processes(procs.values(), signal.SIGINT)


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
    assert client.execute(task=line_task(HOME + [0, 0.05, 0], 1.0), time_scale=-1.0)
    client.wait(20)
    assert client.result_code == ExecuteErrorCode.INVALID_TIME_SCALE


def test_cancel_stops_the_arm(client, ros_node):
    from sensor_msgs.msg import JointState

    states = []
    sub = ros_node.create_subscription(JointState, "/joint_states", states.append, 50)
    # 15 s of simulated time (7.5 s here): still running when the cancel comes, however busy the
    # machine (6 s was over before it on a loaded CI run).
    assert client.execute(task=line_task(HOME + [0.0, 0.15, -0.05], 15.0))
    _wait_for_feedback(client)
    end = time.monotonic() + 5.0
    moving = 0.0
    while time.monotonic() < end and moving < 0.02:  # let it get going
        client.executor.spin_once(timeout_sec=0.05)
        moving = max((np.abs(m.velocity[:7]).max() for m in states[-20:]), default=0.0)
    assert client.cancel(), (
        f"cancel refused; goal over: {client.is_task_complete(0.1)} "
        f"{client.result_code} {client.result_message}"
    )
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
        assert first.execute(task=line_task(HOME + [0.0, -0.15, -0.05], 6.0))
        _wait_for_feedback(first)
        assert client.execute(task=line_task(HOME + [0.0, 0.0, -0.02], 1.0))
        assert first.wait(20) == TaskResult.FAILED
        assert first.result_code == ExecuteErrorCode.PREEMPTED
        assert client.wait(40) == TaskResult.SUCCEEDED, client.result_message
    finally:
        first.close()


def test_lost_reference_object_aborts(client):
    assert client.execute(task=line_task(HOME, 2.0, reference="mug"))  # nobody tracks a mug
    assert client.wait(30) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.OBJECT_LOST
    assert "mug" in client.result_message


def test_unreachable_target_is_an_ik_failure(client):
    assert client.execute(task=line_task(HOME + [1.2, 0.0, 0.0], 2.0))
    assert client.wait(40) == TaskResult.FAILED
    assert client.result_code == ExecuteErrorCode.IK_FAILED, client.result_message

"""The goal policy of the execute node, in-process (no simulator): reject or preempt."""

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")

from rclpy.action import GoalResponse  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from dmp_lfd.ros.execute_node import ExecuteNode  # noqa: E402


class _Running:
    is_active = True

    def __init__(self):
        self.aborted = False

    def abort(self):
        self.aborted = True
        self.is_active = False


class _New:
    def __init__(self):
        self.executed = False

    def execute(self):
        self.executed = True


def _node(context, policy):
    return ExecuteNode(
        context=context,
        parameter_overrides=[Parameter("goal_policy", Parameter.Type.STRING, policy)],
    )


def test_reject_policy_refuses_a_second_goal(context):
    node = _node(context, "reject")
    try:
        assert node._on_goal(None) == GoalResponse.ACCEPT
        node._goal_handle = _Running()
        assert node._on_goal(None) == GoalResponse.REJECT
    finally:
        node.destroy_node()


def test_preempt_policy_aborts_the_running_goal(context):
    node = _node(context, "preempt")
    try:
        running = _Running()
        node._goal_handle = running
        assert node._on_goal(None) == GoalResponse.ACCEPT
        new = _New()
        node._on_accepted(new)
        assert running.aborted and new.executed and node._goal_handle is new
    finally:
        node.destroy_node()


def test_unknown_policy_is_refused(context):
    with pytest.raises(ValueError):
        _node(context, "queue")

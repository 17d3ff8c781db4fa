"""The lfd_msgs interfaces: generated types, CDR round trips, and use across two processes."""

import pathlib

import pytest
from message_fill import filled
from rclpy.action import ActionClient
from rclpy.serialization import deserialize_message, serialize_message
from ros_testing import PYTHON, spin_until

from lfd_msgs.action import ExecuteTask
from lfd_msgs.msg import (
    DMP,
    DMPLfDTask,
    DMPLfDTaskSegment,
    LfDDemonstration,
    SceneObject,
    SegmentationParameters,
    TrackedObjects,
)
from lfd_msgs.srv import LearnDMPLfD, MoveObject, ResetScene

HERE = pathlib.Path(__file__).parent
ALL_MESSAGES = [
    SceneObject,
    TrackedObjects,
    LfDDemonstration,
    DMP,
    SegmentationParameters,
    DMPLfDTaskSegment,
    DMPLfDTask,
    LearnDMPLfD.Request,
    LearnDMPLfD.Response,
    ResetScene.Request,
    ResetScene.Response,
    MoveObject.Request,
    MoveObject.Response,
    ExecuteTask.Goal,
    ExecuteTask.Result,
    ExecuteTask.Feedback,
]


@pytest.mark.parametrize("message_type", ALL_MESSAGES, ids=lambda t: t.__name__)
def test_every_field_survives_a_cdr_round_trip(message_type):
    message = filled(message_type)
    assert message != message_type(), "the filler left the message at its defaults"
    data = serialize_message(message)
    assert deserialize_message(data, message_type) == message


def test_error_codes_are_named_and_distinct():
    for holder in (LearnDMPLfD.Response, ExecuteTask.Result):
        codes = {
            name: getattr(holder, name)
            for name in dir(holder)
            if name.isupper() and isinstance(getattr(holder, name), int)
        }
        assert codes["SUCCESS"] == 0
        assert len(set(codes.values())) == len(codes), f"{holder.__name__} reuses an error code"


def test_service_and_action_work_between_two_processes(ros_node, start_process):
    peer = start_process(PYTHON, str(HERE / "interface_peer.py"))
    assert peer.stdout.readline().strip() == "ready"

    client = ros_node.create_client(LearnDMPLfD, "learn_dmp_lfd")
    assert client.wait_for_service(timeout_sec=30.0), "the peer's service never appeared"
    request = LearnDMPLfD.Request(task_name="coke_in_cup")
    request.demonstration.gripper_width = [0.08, 0.07, 0.02]
    response = spin_until(ros_node, client.call_async(request))
    assert (response.success, response.error_code) == (
        False,
        LearnDMPLfD.Response.NO_GRIPPER_EVENT,
    )
    assert response.error_msg == "echo coke_in_cup with 3 samples"
    assert response.task.name == "coke_in_cup"

    action = ActionClient(ros_node, ExecuteTask, "execute_task")
    assert action.wait_for_server(timeout_sec=30.0)
    goal = ExecuteTask.Goal(time_scale=1.0)
    goal.task.name = "pouring"
    goal.task.segments = [DMPLfDTaskSegment(), DMPLfDTaskSegment(), DMPLfDTaskSegment()]
    feedback = []
    goal_handle = spin_until(
        ros_node,
        action.send_goal_async(
            goal, feedback_callback=lambda msg: feedback.append(msg.feedback.segment_index)
        ),
    )
    assert goal_handle.accepted
    result = spin_until(ros_node, goal_handle.get_result_async()).result
    assert (result.success, result.error_msg, result.segments_completed) == (True, "pouring", 3)
    deadline = ros_node.get_clock().now().nanoseconds + 10e9
    while len(feedback) < 3 and ros_node.get_clock().now().nanoseconds < deadline:
        ros_node.executor_for_test.spin_once(timeout_sec=0.05)
    assert feedback == [0, 1, 2]

"""A second process that serves the lfd_msgs service and action, for cross-process interface tests.

Serves ``/learn_dmp_lfd`` (answers with the request's task name and a NO_GRIPPER_EVENT error) and
``/execute_task`` (two feedback messages, then a result naming the goal's task). Exits on SIGTERM.
"""

import time

from rclpy.action import ActionServer
from rclpy.node import Node

from dmp_lfd.ros.run import run_node
from lfd_msgs.action import ExecuteTask
from lfd_msgs.srv import LearnDMPLfD


class InterfacePeer(Node):
    def __init__(self):
        super().__init__("interface_peer")
        self.create_service(LearnDMPLfD, "learn_dmp_lfd", self._learn)
        self._action = ActionServer(self, ExecuteTask, "execute_task", self._execute)

    def _learn(self, request, response):
        response.success = False
        response.error_code = LearnDMPLfD.Response.NO_GRIPPER_EVENT
        response.error_msg = (
            f"echo {request.task_name} with {len(request.demonstration.gripper_width)} samples"
        )
        response.task.name = request.task_name
        return response

    def _execute(self, goal_handle):
        count = len(goal_handle.request.task.segments)
        # Feedback is a topic: publish it only once the client's subscription is matched (bounded).
        for _ in range(100):
            if self.count_subscribers("/execute_task/_action/feedback") > 0:
                break
            time.sleep(0.05)
        for index in range(count):
            feedback = ExecuteTask.Feedback(segment_index=index, segment_count=count, phase=0.5)
            goal_handle.publish_feedback(feedback)
        # The client drops feedback that arrives after the result; let the feedback land first.
        time.sleep(0.5)
        goal_handle.succeed()
        return ExecuteTask.Result(
            success=True, error_msg=goal_handle.request.task.name, segments_completed=count
        )


def ready_peer() -> InterfacePeer:
    """An :class:`InterfacePeer`, announced with a line ``ready`` on stdout."""
    node = InterfacePeer()
    print("ready", flush=True)
    return node


def main():
    run_node(ready_peer)


if __name__ == "__main__":
    main()

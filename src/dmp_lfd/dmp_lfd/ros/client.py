"""``LfdClient``: a small snake_case facade over ``/learn_dmp_lfd`` and ``/execute_task``.

For scripts and tests (not for callbacks: the calls block while spinning the client's own
executor)::

    client = LfdClient()                       # its own node on the default context
    task, bag = client.learn("demo_bag_dir", "coke_in_cup", robot_description="ur5e")
    client.execute(task=task)                  # or task_bag_path=bag
    while not client.is_task_complete():
        print(client.feedback)
    print(client.result, client.result_message)
    client.close()
"""

from __future__ import annotations

import time
from enum import Enum

import rclpy
from action_msgs.msg import GoalStatus
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor

from dmp_lfd.execution import ExecuteErrorCode
from lfd_msgs.action import ExecuteTask
from lfd_msgs.srv import LearnDMPLfD

__all__ = ["LfdClient", "TaskResult", "LearnFailed"]


class TaskResult(Enum):
    """How the last ``execute`` ended."""

    UNKNOWN = 0
    SUCCEEDED = 1
    CANCELED = 2
    FAILED = 3
    REJECTED = 4


class LearnFailed(RuntimeError):
    """``/learn_dmp_lfd`` answered with an error (``code`` = LearnDMPLfD error code)."""

    def __init__(self, code: int, message: str):
        super().__init__(f"learning failed ({code}): {message}")
        self.code = code


class LfdClient:
    """Blocking client of the learning service and the execution action.

    Parameters
    ----------
    node : rclpy.node.Node, optional
        Node to use (its context); default: a new node ``lfd_client`` on the default context
        (``rclpy.init()`` must have been called).
    executor : rclpy executor, optional
        Executor spinning ``node``; default: a SingleThreadedExecutor of the client.
    """

    def __init__(
        self,
        node=None,
        executor=None,
        learn_service: str = "/learn_dmp_lfd",
        execute_action: str = "/execute_task",
    ):
        self._own_node = node is None
        self.node = node or rclpy.create_node("lfd_client")
        if executor is None:
            executor = SingleThreadedExecutor(context=self.node.context)
            executor.add_node(self.node)
            self._own_executor = True
        else:
            self._own_executor = False
        self.executor = executor
        self._learn = self.node.create_client(LearnDMPLfD, learn_service)
        self._action = ActionClient(self.node, ExecuteTask, execute_action)
        self._goal_handle = None
        self._result_future = None
        self.feedback: ExecuteTask.Feedback | None = None
        self.result = TaskResult.UNKNOWN
        self.result_code = ExecuteErrorCode.INTERNAL_ERROR
        self.result_message = ""
        self.result_msg: ExecuteTask.Result | None = None

    # -- helpers --------------------------------------------------------------------------------

    def _spin_until(self, future, timeout: float | None):
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        return future.done()

    def wait_for_servers(
        self, timeout: float = 10.0, learn: bool = True, execute: bool = True
    ) -> bool:
        """Wait until the service and the action server are there; False on timeout."""
        end = time.monotonic() + timeout
        ok = True
        if learn:
            ok &= self._wait(self._learn.service_is_ready, end)
        if execute:
            ok &= self._wait(self._action.server_is_ready, end)
        return bool(ok)

    def _wait(self, ready, end):
        while not ready():
            if time.monotonic() > end:
                return False
            self.executor.spin_once(timeout_sec=0.05)
        return True

    # -- learning -------------------------------------------------------------------------------

    def learn(
        self,
        demonstration,
        task_name: str,
        save: bool = True,
        robot_description: str = "",
        end_effector_frame: str = "tcp",
        joint_names=None,
        timeout: float = 60.0,
        overwrite: bool = False,
        sources=None,
    ):
        """Learn a task; returns ``(task message, saved bag path or "")``.

        Parameters
        ----------
        demonstration : lfd_msgs.msg.LfDDemonstration or str
            A message, or the path of a recorded demonstration bag on the node's machine (sent
            as ``demonstration_bag_path``; the node reads it with its source parameters).
        robot_description, end_effector_frame, joint_names
            For a bag: the demonstrating robot (empty: the node's ``robot_description``), its
            frame and the arm joints to keep (default: the chain to the frame).
        sources : dmp_lfd.io.sources.DemonstrationSources, optional
            For a bag: where its signals are (default: the node's source parameters).
        overwrite : bool
            With ``save``: replace a task bag of the same name (otherwise the service answers
            ``TASK_EXISTS``).

        Raises
        ------
        LearnFailed
            The service answered with an error.
        TimeoutError
            No answer within ``timeout`` [s].
        """
        request = LearnDMPLfD.Request()
        if isinstance(demonstration, str):
            request.demonstration_bag_path = demonstration
            request.robot_description = robot_description
            request.end_effector_frame = end_effector_frame if robot_description else ""
            if sources is not None:
                from dmp_lfd.io.conversions import RclpyTypes, sources_msg_from_sources

                request.sources = sources_msg_from_sources(sources, RclpyTypes())
            if joint_names:
                request.sources.arm_joints = list(joint_names)
        else:
            request.demonstration = demonstration
        request.task_name = task_name
        request.save = bool(save)
        request.overwrite = bool(overwrite)
        if not self._learn.wait_for_service(timeout_sec=min(timeout, 10.0)):
            raise TimeoutError("/learn_dmp_lfd is not available")
        future = self._learn.call_async(request)
        if not self._spin_until(future, timeout):
            raise TimeoutError(f"/learn_dmp_lfd did not answer within {timeout:g} s")
        response = future.result()
        if not response.success:
            raise LearnFailed(response.error_code, response.error_msg)
        return response.task, response.bag_path

    # -- execution ------------------------------------------------------------------------------

    def execute(
        self, task=None, task_bag_path: str = "", time_scale: float = 1.0, timeout: float = 10.0
    ) -> bool:
        """Send an ExecuteTask goal; True when accepted (then poll :meth:`is_task_complete`)."""
        goal = ExecuteTask.Goal()
        if task is not None:
            goal.task = task
        goal.task_bag_path = task_bag_path
        goal.time_scale = float(time_scale)
        self.feedback = None
        self.result = TaskResult.UNKNOWN
        self.result_msg = None
        if not self._action.wait_for_server(timeout_sec=timeout):
            raise TimeoutError("/execute_task is not available")
        future = self._action.send_goal_async(goal, feedback_callback=self._on_feedback)
        if not self._spin_until(future, timeout):
            raise TimeoutError("/execute_task did not answer the goal")
        handle = future.result()
        if not handle.accepted:
            self.result = TaskResult.REJECTED
            self.result_message = "goal rejected"
            self._goal_handle = None
            self._result_future = None
            return False
        self._goal_handle = handle
        self._result_future = handle.get_result_async()
        return True

    def _on_feedback(self, message) -> None:
        self.feedback = message.feedback

    def is_task_complete(self, spin_time: float = 0.1) -> bool:
        """Spin briefly; True once the running goal has a result (or there is none)."""
        if self._result_future is None:
            return True
        self.executor.spin_until_future_complete(self._result_future, timeout_sec=spin_time)
        if not self._result_future.done():
            return False
        wrapped = self._result_future.result()
        self.result_msg = wrapped.result
        self.result_code = ExecuteErrorCode(wrapped.result.error_code)
        self.result_message = wrapped.result.error_msg
        self.result = {
            GoalStatus.STATUS_SUCCEEDED: TaskResult.SUCCEEDED,
            GoalStatus.STATUS_CANCELED: TaskResult.CANCELED,
        }.get(wrapped.status, TaskResult.FAILED)
        self._result_future = None
        return True

    def wait(self, timeout: float = 300.0) -> TaskResult:
        """Block until the goal ends (or ``timeout`` [s] of wall time); returns :attr:`result`."""
        end = time.monotonic() + timeout
        while not self.is_task_complete(spin_time=0.2):
            if time.monotonic() > end:
                raise TimeoutError(f"the task did not finish within {timeout:g} s")
        return self.result

    def cancel(self, timeout: float = 5.0) -> bool:
        """Request cancellation of the running goal; True if the server accepted it."""
        if self._goal_handle is None:
            return False
        future = self._goal_handle.cancel_goal_async()
        if not self._spin_until(future, timeout):
            return False
        return len(future.result().goals_canceling) > 0

    def close(self) -> None:
        """Destroy what the client created."""
        self._action.destroy()
        self.node.destroy_client(self._learn)
        if self._own_executor:
            self.executor.shutdown()
        if self._own_node:
            self.node.destroy_node()

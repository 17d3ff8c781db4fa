"""Trials through the ROS graph: the processes a user runs, driven by the action.

One :class:`GraphTrials` starts ``sim_node`` (the executing arm and the task kind's scene),
``track_object`` (the trial's
tracking noise, latency and drop-outs), the Cartesian controller and ``execute_node``, one process
each, on a ROS domain of their own. Each trial of a :class:`sim_bridge.trials.Scenario` then

1. puts the scene in its start state through ``/reset_scene`` (objects and arm configuration),
2. sends the task bag as an ``/execute_task`` goal,
3. pushes the object through ``/move_object`` when :meth:`PushPlan.due` says so, from the goal's
   feedback (segment, phase, target pose as the tool position) and the simulator's true object
   poses on ``/sim/object_poses``,
4. judges the true poses with the kind's :class:`sim_bridge.tasks.TaskJudge` as they arrive, and
   after 1 s of settling at the end.

The record of a trial has the fields of :func:`sim_bridge.trials.trial_record`, so the in-process
and the graph rates come from the same scenarios and the same judge.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from types import SimpleNamespace

from dmp_lfd.execution import ExecuteErrorCode
from dmp_lfd.io.conversions import (
    RclpyTypes,
    arrays_from_poses,
    pose_from_msg,
    pose_msg_from_pose,
    seconds_from_time,
)
from dmp_lfd.ros.pipeline import ros_args, start_pipeline
from sim_bridge.tasks import TaskJudge, task_kind
from sim_bridge.trials import Scenario, trial_record

__all__ = ["GraphTrials"]

#: [s] of wall time a goal may take before it is canceled.
GOAL_TIMEOUT = 150.0


class GraphTrials:
    """The node processes for one executing arm and task kind, and trials run through them.

    Parameters
    ----------
    robot : str
        Executing arm (``"panda"`` or ``"ur5e"``).
    task_name : str
        The task kind (:mod:`sim_bridge.tasks`): ``sim_node``'s scene and judge.
    task_directory : str
        Where the task bags are (``execute_node``'s ``task_directories``).
    tracking : dict
        ``noise``, ``latency``, ``dropout`` of ``track_object``.
    log_directory : str
        Each process logs to a file there.
    real_time_factor : float
        ``sim_node``'s pacing.
    """

    def __init__(
        self,
        robot: str,
        task_name: str,
        task_directory: str,
        tracking: dict,
        log_directory: str,
        real_time_factor: float = 1.0,
    ):
        os.makedirs(log_directory, exist_ok=True)
        self.robot = robot
        kind = task_kind(task_name)
        log = os.path.join(log_directory, robot)
        self._logs = [open(f"{log}.sim", "w"), open(f"{log}.track", "w")]
        self.procs = [
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "sim_bridge.sim_node",
                    *ros_args(
                        {"robot": robot, "scene": task_name, "real_time_factor": real_time_factor}
                    ),
                ],
                stdout=self._logs[0],
                stderr=subprocess.STDOUT,
            ),
            subprocess.Popen(
                [
                    sys.executable,
                    "-m",
                    "sim_bridge.track_object_node",
                    *ros_args(
                        {
                            "use_sim_time": True,
                            "rate": 30.0,
                            "noise_std": tracking["noise"],
                            "latency": tracking["latency"],
                            "dropout_probability": tracking["dropout"],
                        }
                    ),
                ],
                stdout=self._logs[1],
                stderr=subprocess.STDOUT,
            ),
            *start_pipeline(
                {
                    "use_sim_time": True,
                    "robot_description": robot,
                    "execute_dmp_lfd:symmetric_objects": list(kind.symmetric_objects) or [""],
                    "execute_dmp_lfd:half_turn_objects": list(kind.half_turn_objects) or [""],
                    "execute_dmp_lfd:task_directories": [task_directory],
                },
                flags=["--no-learn"],
                log_path=log,
            ),
        ]
        self._connect()

    def _connect(self) -> None:
        import rclpy

        from dmp_lfd.ros.client import LfdClient
        from lfd_msgs.msg import TrackedObjects
        from lfd_msgs.srv import MoveObject, ResetScene

        if not rclpy.ok():
            rclpy.init()
        self.client = LfdClient()
        node = self.client.node
        self._latest = {}
        node.create_subscription(TrackedObjects, "/sim/object_poses", self._on_truth, 10)
        self._reset = node.create_client(ResetScene, "/reset_scene")
        self._move = node.create_client(MoveObject, "/move_object")
        self._types = RclpyTypes()
        if not (
            self.client.wait_for_servers(90.0, learn=False)
            and self._reset.wait_for_service(timeout_sec=30.0)
            and self._move.wait_for_service(timeout_sec=30.0)
        ):
            self.close()
            raise RuntimeError(f"the {self.robot} graph did not come up")

    def _on_truth(self, msg) -> None:
        p, q = arrays_from_poses([o.pose for o in msg.objects])
        stamp = seconds_from_time(msg.header.stamp)
        self._latest = {
            "time": stamp,
            "poses": {o.name: (p[i], q[i]) for i, o in enumerate(msg.objects)},
        }
        judge = getattr(self, "_judge", None)
        if judge is not None:
            judge.observe(self._latest["poses"])

    def _spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.client.executor.spin_once(timeout_sec=0.02)

    def _call(self, client, request, timeout: float = 10.0):
        future = client.call_async(request)
        self.client.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done() or not future.result().success:
            raise RuntimeError(
                f"{client.srv_name} failed: "
                f"{future.result().message if future.done() else 'no answer'}"
            )

    def _reset_scene(self, scenario: Scenario) -> None:
        from lfd_msgs.msg import SceneObject
        from lfd_msgs.srv import ResetScene

        request = ResetScene.Request()
        for name, (p, q) in scenario.object_poses().items():
            request.objects.append(
                SceneObject(name=name, pose=pose_msg_from_pose(self._types, p, q))
            )
        request.joint_positions = [float(v) for v in scenario.start_configuration]
        self._call(self._reset, request)
        self._latest = {}
        self._spin_for(0.5)  # the tracker and the nodes see the new scene

    def _push(self, push) -> None:
        from lfd_msgs.srv import MoveObject

        name, position, quaternion, duration = push
        request = MoveObject.Request(name=name, duration=float(duration))
        request.pose = pose_msg_from_pose(self._types, position, quaternion)
        self._move.call_async(request)  # answered at once; the push lasts ``duration``

    def run(self, scenario: Scenario, task_bag_path: str, index: int = 0) -> dict:
        """One trial through the graph; returns :func:`sim_bridge.trials.trial_record`."""
        from dmp_lfd.ros.client import TaskResult

        self._reset_scene(scenario)
        self._judge = TaskJudge(task_kind(scenario.task_name))
        t0 = time.monotonic()
        if not self.client.execute(task_bag_path=task_bag_path):
            raise RuntimeError("the goal was rejected")
        sim_start = None
        while not self.client.is_task_complete(spin_time=0.02):
            fb, truth = self.client.feedback, self._latest
            if sim_start is None and truth:
                sim_start = truth["time"]
            if fb is not None and truth:
                tool = pose_from_msg(fb.target_pose.pose)[0]
                push = scenario.push.due(
                    fb.segment_index, fb.phase, tool, truth["poses"], truth["time"]
                )
                if push is not None:
                    self._push(push)
            if time.monotonic() - t0 > GOAL_TIMEOUT:
                self.client.cancel()
        sim_end = self._latest.get("time", sim_start or 0.0)
        self._spin_for(1.0)  # the released object settles
        judge, self._judge = self._judge, None
        final = self._latest["poses"]
        success, judged = judge.verdict(final)
        r = self.client.result_msg
        result = SimpleNamespace(
            success=self.client.result == TaskResult.SUCCEEDED,
            error_code=self.client.result_code,
            error_msg=self.client.result_message,
            segments_completed=r.segments_completed if r is not None else 0,
            goal_updates=self.client.feedback.goal_updates if self.client.feedback else 0,
            duration=sim_end - (sim_start or sim_end),
        )
        if result.error_code == ExecuteErrorCode.SUCCESS and not result.success:
            result.error_code = ExecuteErrorCode.INTERNAL_ERROR
        return trial_record(
            scenario,
            success and result.success,
            judged,
            final,
            result,
            time.monotonic() - t0,
            index,
        )

    def close(self) -> None:
        """Stop the processes and the client."""
        import rclpy

        client = getattr(self, "client", None)
        if client is not None:
            client.close()
        rclpy.try_shutdown()
        for p in self.procs:
            p.terminate()
        for p in self.procs:
            try:
                p.wait(10)
            except subprocess.TimeoutExpired:
                p.kill()
        for handle in self._logs:
            handle.close()

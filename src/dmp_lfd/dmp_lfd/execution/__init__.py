"""ROS-free execution of learned tasks (thesis section 3.2.2).

- :mod:`~dmp_lfd.execution.codes` -- result codes and states;
- :mod:`~dmp_lfd.execution.settings` -- the execution's tunable numbers;
- :mod:`~dmp_lfd.execution.segments` -- a task's segments, commands and results;
- :mod:`~dmp_lfd.execution.goals` -- goal geometry: object frames, departure, descent, turned
  grasps;
- :mod:`~dmp_lfd.execution.guards` -- checks of tracked poses;
- :mod:`~dmp_lfd.execution.object_estimate` -- a still object's averaged position;
- :mod:`~dmp_lfd.execution.task_execution` -- the state machine over the segments;
- :mod:`~dmp_lfd.execution.control_loop` -- everything between sensor inputs and commands.
"""

from dmp_lfd.execution.codes import ExecuteErrorCode, ExecutionError, ExecutionState
from dmp_lfd.execution.control_loop import ControlLoop, LoopOutput, LoopSettings
from dmp_lfd.execution.goals import grasp_turn, rotation_angle
from dmp_lfd.execution.guards import observation_fault
from dmp_lfd.execution.segments import (
    ExecutionCommand,
    ExecutionResult,
    ExecutionSegment,
    segments_from_task,
)
from dmp_lfd.execution.settings import TIME_SCALE_RANGE, ExecutionSettings
from dmp_lfd.execution.task_execution import TaskExecution

__all__ = [
    "ExecuteErrorCode",
    "ExecutionError",
    "ExecutionState",
    "ControlLoop",
    "LoopOutput",
    "LoopSettings",
    "grasp_turn",
    "rotation_angle",
    "observation_fault",
    "ExecutionCommand",
    "ExecutionResult",
    "ExecutionSegment",
    "segments_from_task",
    "TIME_SCALE_RANGE",
    "ExecutionSettings",
    "TaskExecution",
]

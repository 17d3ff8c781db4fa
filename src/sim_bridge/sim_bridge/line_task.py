"""A one-segment task along a straight line, for executing a movement without a demonstration.

Tests and benches of the execution side need a :class:`dmp_lfd.learning.task_learning.Task` to
send to the execution node or to hand to :func:`dmp_lfd.execution.segments_from_task`, without
recording and learning a demonstration first. :func:`line_task` builds one: a Cartesian DMP fitted
to a minimum-jerk line, the tool pointing down, optionally with its goal relative to an object.

ROS-free; :func:`dmp_lfd.io.conversions.task_msg_from_task` turns the result into an
``lfd_msgs/msg/DMPLfDTask``. Positions are metres in the world frame, quaternions wxyz.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from dmp_core import CartesianDMP
from dmp_lfd.learning.segmentation import EventKind, GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path
from dmp_lfd.learning.task_learning import Task, TaskSegment

__all__ = ["DOWN", "IDENTITY", "line_task"]

#: The tool pointing straight down (:data:`dmp_lfd.kinematics.robots.TOOL_DOWN`, half a turn
#: about the world x axis), wxyz.
DOWN = np.array([0.0, 1.0, 0.0, 0.0])
#: The identity rotation, wxyz.
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


def line_task(
    start,
    goal,
    duration: float,
    reference_object: str = "",
    offset_position=(0.0, 0.0, 0.0),
    offset_quaternion=None,
    *,
    objects: Mapping[str, object] | None = None,
    name: str = "line",
    n_basis: int = 15,
    rate: float = 50.0,
) -> Task:
    """A task of one segment: a minimum-jerk line from ``start`` to ``goal``, tool pointing down.

    Parameters
    ----------
    start, goal : array_like, shape (3,)
        First and last position of the demonstrated line [m], world frame.
    duration : float
        Of the line [s].
    reference_object : str
        Object the goal refers to; empty: the goal stays in the world frame.
    offset_position : array_like, shape (3,)
        Goal in the reference object's frame [m] (stored as given, not checked, so that a
        test can hand in a broken one).
    offset_quaternion : array_like, shape (4,), optional
        Goal orientation in the reference object's frame, wxyz; by default the tool pointing
        down in an upright object's frame when there is a reference, identity otherwise.
    objects : mapping of str to array_like (3,), optional
        Objects of the scene at the task's start and their positions [m], standing upright.
    name : str
        The task's name.
    n_basis : int
        Basis functions of the DMP.
    rate : float
        Samples of the line the DMP is fitted to [Hz].

    Returns
    -------
    Task
        For robot ``"panda"``, end-effector frame ``"tcp"``, task frame ``"world"``; the one
        segment ends with ``EventKind.END`` and no gripper action.
    """
    if offset_quaternion is None:
        offset_quaternion = DOWN if reference_object else IDENTITY
    objects = dict(objects or {})
    t, positions = minimum_jerk_path(start, [(goal, duration)], rate=rate)
    dmp = CartesianDMP(n_basis=n_basis).fit(t, positions, np.tile(DOWN, (t.size, 1)))
    segment = TaskSegment(
        dmp=dmp,
        reference_object=reference_object,
        offset_position=np.asarray(offset_position, dtype=float),
        offset_quaternion=np.asarray(offset_quaternion, dtype=float),
        gripper_action=GripperAction.NONE,
        event_kind=EventKind.END,
        held_object="",
        start_time=0.0,
        end_time=float(duration),
    )
    return Task(
        name=name,
        source="line_task",
        robot_description="panda",
        end_effector_frame="tcp",
        frame_id="world",
        stamp=(0, 0),
        object_names=list(objects),
        object_positions=np.array([np.asarray(p, float) for p in objects.values()]).reshape(-1, 3),
        object_quaternions=np.tile(IDENTITY, (len(objects), 1)),
        segments=[segment],
    )

"""Helpers for tests that talk to ROS nodes (fixtures are in conftest.py)."""

import sys

import numpy as np

#: The interpreter of this run, for node subprocesses.
PYTHON = sys.executable

HOME = np.array([0.39983, 0.0, 0.34873])  # Panda tcp at the home configuration
DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tcp pointing down, wxyz


def spin_until(node, future, timeout_sec=30.0):
    """Spin ``node``'s executor until ``future`` is done; fail the test on timeout."""
    node.executor_for_test.spin_until_future_complete(future, timeout_sec=timeout_sec)
    assert future.done(), f"no answer within {timeout_sec} s"
    return future.result()


def line_task(goal, duration, reference="", offset=(0.0, 0.0, 0.0), start=HOME):
    """A one-segment ``DMPLfDTask`` message: a minimum-jerk line from ``start`` to ``goal``.

    With a ``reference`` object the goal is ``offset`` [m] in that object's frame, the tool
    pointing down.
    """
    from dmp_core import CartesianDMP
    from dmp_lfd.io.conversions import RclpyTypes, task_msg_from_task
    from dmp_lfd.learning.segmentation import EventKind, GripperAction
    from dmp_lfd.learning.task_learning import Task, TaskSegment

    t = np.linspace(0.0, duration, int(duration * 50) + 1)
    u = t / duration
    s = 10 * u**3 - 15 * u**4 + 6 * u**5
    p = np.asarray(start) + np.outer(s, np.asarray(goal) - np.asarray(start))
    dmp = CartesianDMP(n_basis=15).fit(t, p, np.tile(DOWN, (t.size, 1)))
    # With a reference (upright in the world), the offset keeps the tool pointing down.
    seg = TaskSegment(
        dmp=dmp,
        reference_object=reference,
        offset_position=np.asarray(offset, dtype=float),
        offset_quaternion=DOWN if reference else np.array([1.0, 0, 0, 0]),
        gripper_action=GripperAction.NONE,
        event_kind=EventKind.END,
        held_object="",
        start_time=0.0,
        end_time=duration,
    )
    task = Task(
        name="t",
        source="test",
        robot_description="panda",
        end_effector_frame="tcp",
        frame_id="world",
        stamp=(0, 0),
        object_names=[],
        object_positions=np.zeros((0, 3)),
        object_quaternions=np.zeros((0, 4)),
        segments=[seg],
    )
    return task_msg_from_task(task, RclpyTypes())


def panda_world_commands(execute_parameters=None):
    """Commands of a simulated Panda cell: sim_node (2x real time), track_object, the
    Cartesian controller and execute_node (``execute_parameters`` added to its own)."""
    from dmp_lfd.ros.pipeline import ros_args

    execute = {
        "use_sim_time": True,
        "object_timeout": 0.5,
        "control_rate": 250.0,
        **(execute_parameters or {}),
    }
    return {
        "sim": [
            PYTHON,
            "-m",
            "sim_bridge.sim_node",
            *ros_args({"robot": "panda", "real_time_factor": 2.0}),
        ],
        "track": [PYTHON, "-m", "sim_bridge.track_object_node", *ros_args({"use_sim_time": True})],
        "controller": [PYTHON, "-m", "dmp_lfd.ros.cartesian_controller_node"],
        "execute": [PYTHON, "-m", "dmp_lfd.ros.execute_node", *ros_args(execute)],
    }

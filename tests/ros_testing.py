"""Helpers for tests that talk to ROS nodes (fixtures are in conftest.py)."""

import sys

import numpy as np

#: The interpreter of this run, for node subprocesses.
PYTHON = sys.executable

HOME = np.array([0.39983, 0.0, 0.34873])  # Panda tcp at the home configuration


def spin_until(node, future, timeout_sec=30.0):
    """Spin ``node``'s executor until ``future`` is done; fail the test on timeout."""
    node.executor_for_test.spin_until_future_complete(future, timeout_sec=timeout_sec)
    assert future.done(), f"no answer within {timeout_sec} s"
    return future.result()


def line_task(goal, duration, reference="", offset=(0.0, 0.0, 0.0), start=HOME):
    """A one-segment ``DMPLfDTask`` message: a minimum-jerk line from ``start`` to ``goal``.

    With a ``reference`` object the goal is ``offset`` [m] in that object's frame, the tool
    pointing down (:func:`sim_bridge.line_task.line_task`).
    """
    from dmp_lfd.io.conversions import RclpyTypes, task_msg_from_task
    from sim_bridge.line_task import line_task as world_line_task

    task = world_line_task(start, goal, duration, reference, offset, name="t")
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


def start_learn_node(ros_node, start_process, parameters):
    """Start learn_node with ``parameters`` (see ``ros_args``) and wait for /learn_dmp_lfd.

    Returns the process and a ``LearnDMPLfD`` client of ``ros_node``; fails the test when the
    service does not come up within 60 s.
    """
    from dmp_lfd.ros.pipeline import ros_args
    from lfd_msgs.srv import LearnDMPLfD

    process = start_process(PYTHON, "-m", "dmp_lfd.ros.learn_node", *ros_args(parameters))
    client = ros_node.create_client(LearnDMPLfD, "/learn_dmp_lfd")
    assert client.wait_for_service(timeout_sec=60.0), "learn_node did not come up"
    return process, client

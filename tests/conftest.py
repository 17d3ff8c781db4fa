"""Fixtures for tests that talk to ROS nodes: a private rclpy context and node processes."""

import os
import subprocess

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from dmp_lfd.ros.processes import stop_processes


@pytest.fixture
def context():
    """A private rclpy context for nodes built in the test process; shut down after the test."""
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    yield ctx
    rclpy.try_shutdown(context=ctx)


@pytest.fixture
def ros_node():
    """An rclpy node on a context of its own, with an executor; torn down after the test."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node("test_client", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    node.executor_for_test = executor
    try:
        yield node
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


@pytest.fixture
def start_process():
    """Start ROS processes that inherit this run's DDS isolation; SIGTERM (then kill) them
    after."""
    processes = []

    def start(*args, **kwargs):
        process = subprocess.Popen(
            [*args],
            env=dict(os.environ),
            stdout=subprocess.PIPE,
            stderr=subprocess.STDOUT,
            text=True,
            **kwargs,
        )
        processes.append(process)
        return process

    yield start
    stop_processes(processes)

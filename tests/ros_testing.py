"""Helpers for tests that talk to ROS nodes (fixtures are in conftest.py)."""
import sys


def spin_until(node, future, timeout_sec=30.0):
    """Spin ``node``'s executor until ``future`` is done; fail the test on timeout."""
    node.executor_for_test.spin_until_future_complete(future, timeout_sec=timeout_sec)
    assert future.done(), f"no answer within {timeout_sec} s"
    return future.result()


#: The interpreter of this run, for node subprocesses.
PYTHON = sys.executable

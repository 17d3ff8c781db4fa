"""Workspace-wide pytest setup: DDS stays on loopback, on a ROS domain of this run's own.

Loaded before any test module, so before rclpy is initialised anywhere; subprocesses inherit it.
"""

from dmp_lfd.ros.ros_isolation import isolate_ros_environment

ROS_DOMAIN_ID = isolate_ros_environment()


def pytest_report_header(config):
    return f"ROS_DOMAIN_ID={ROS_DOMAIN_ID} ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST"

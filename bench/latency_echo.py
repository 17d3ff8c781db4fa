#!/usr/bin/env python3
"""The latency peer of ``bench_execution.py``: relays each /tracked_objects message at once.

It subscribes ``/tracked_objects`` and publishes the first object's pose as a PoseStamped on
``/bench/echo`` from the subscription callback, in a process of its own on a
SingleThreadedExecutor. Its publish time minus the bench's publish time is what DDS and one rclpy
callback cost on this machine under the same load: the floor below which no Python node can
answer, measured in the same run as the execution node.
"""

import rclpy
from geometry_msgs.msg import PoseStamped

from dmp_lfd.ros.run import run_node
from lfd_msgs.msg import TrackedObjects


def echo_node():
    """The node ``bench_latency_echo``: each /tracked_objects message out again on /bench/echo."""
    node = rclpy.create_node("bench_latency_echo")
    pub = node.create_publisher(PoseStamped, "/bench/echo", 10)

    def relay(msg: TrackedObjects) -> None:
        out = PoseStamped()
        out.header = msg.header
        out.pose = msg.objects[0].pose
        pub.publish(out)

    node.create_subscription(TrackedObjects, "/tracked_objects", relay, 10)
    return node


def main() -> None:
    run_node(echo_node)


if __name__ == "__main__":
    main()

"""Publishers and subscriptions without QoS event handlers, for the nodes in the 500 Hz loop.

rclpy gives every publisher and subscription two event handlers by default (incompatible QoS,
incompatible type), and its executors re-add each of them to the wait set, in Python, every time
they wait. The execution node waits about 2,000 times a second (/clock, /joint_states,
/gripper_width and its control timer, each at 500 Hz), so these handlers cost a large share of
its CPU time, and the ticks come late on a busy machine (``bench/bench_execution.py``). The price:
a QoS or type mismatch on these topics is not logged by the node itself (``ros2 topic info -v``
still shows it).
"""

from __future__ import annotations

from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks

__all__ = ["lean_publisher", "lean_subscription"]


def lean_publisher(node, msg_type, topic: str, qos, **kwargs):
    """``node.create_publisher`` without QoS event handlers."""
    return node.create_publisher(
        msg_type,
        topic,
        qos,
        event_callbacks=PublisherEventCallbacks(use_default_callbacks=False),
        **kwargs,
    )


def lean_subscription(node, msg_type, topic: str, callback, qos, **kwargs):
    """``node.create_subscription`` without QoS event handlers."""
    return node.create_subscription(
        msg_type,
        topic,
        callback,
        qos,
        event_callbacks=SubscriptionEventCallbacks(use_default_callbacks=False),
        **kwargs,
    )

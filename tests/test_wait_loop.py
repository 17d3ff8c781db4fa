"""dmp_lfd.ros.wait_loop: the fixed wait set that serves the 500 Hz nodes' subscriptions and
timers."""

import threading
import time

from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.time import Time
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from dmp_lfd.ros.wait_loop import WaitLoop, loop_node


def _wait_until(predicate, timeout=10.0):
    end = time.monotonic() + timeout
    while not predicate() and time.monotonic() < end:
        time.sleep(0.01)
    return predicate()


def test_messages_reach_their_callbacks_in_order_and_a_bad_one_does_not_stop_the_loop(context):
    owner = Node("wait_loop_owner", context=context)
    loop = loop_node(owner)
    got = []

    def on_message(msg):
        if msg.data[0] < 0:
            raise ValueError("a bad message")
        got.append(msg.data[0])

    loop.create_subscription(Float64MultiArray, "/wait_loop_test", on_message, 100)
    runner = WaitLoop(loop).start()
    pub = owner.create_publisher(Float64MultiArray, "/wait_loop_test", 100)
    try:
        assert _wait_until(lambda: pub.get_subscription_count() == 1)
        for value in (1.0, -1.0, 2.0, 3.0):
            pub.publish(Float64MultiArray(data=[value]))
        assert _wait_until(lambda: len(got) == 3), got
        assert got == [1.0, 2.0, 3.0]
        assert runner._thread.name.startswith("wait_loop_owner_loop")
    finally:
        runner.stop()
        assert not runner._thread.is_alive(), "stop() must end the thread"
        loop.destroy_node()
        owner.destroy_node()


def test_a_timer_reset_from_another_thread_runs_and_a_canceled_one_does_not(context):
    owner = Node("wait_loop_timer_owner", context=context)
    loop = loop_node(owner)
    ticks = []
    timer = loop.create_timer(0.01, lambda: ticks.append(time.monotonic()))
    timer.cancel()
    runner = WaitLoop(loop).start()
    try:
        time.sleep(0.2)
        assert ticks == [], "a canceled timer ran"
        threading.Thread(target=lambda: (timer.reset(), runner.wake())).start()
        assert _wait_until(lambda: len(ticks) >= 5)
        timer.cancel()
        time.sleep(0.05)
        n = len(ticks)
        time.sleep(0.2)
        assert len(ticks) == n, "the timer ran after its cancel"
    finally:
        runner.stop()
        loop.destroy_node()
        owner.destroy_node()


def test_on_simulated_time_timers_follow_clock_and_the_owner_clock_follows_too(context):
    """A ROS-time timer on the loop node ticks as /clock moves; the owner's clock is set from the
    loop node's /clock, and the owner no longer subscribes /clock itself."""
    owner = Node(
        "wait_loop_sim_owner",
        context=context,
        parameter_overrides=[Parameter("use_sim_time", Parameter.Type.BOOL, True)],
    )
    loop = loop_node(owner)
    assert not [s for s in owner.subscriptions if s.topic_name == "/clock"]
    assert owner.get_parameter("use_sim_time").value is True
    stamps = []
    loop.create_timer(0.1, lambda: stamps.append(loop.get_clock().now().nanoseconds))
    runner = WaitLoop(loop).start()
    pub = owner.create_publisher(Clock, "/clock", 10)
    try:
        assert _wait_until(lambda: pub.get_subscription_count() >= 1)
        for step in range(1, 31):  # 3 s of simulated time in 0.3 s
            pub.publish(Clock(clock=Time(nanoseconds=step * 100_000_000).to_msg()))
            time.sleep(0.01)
        assert _wait_until(lambda: owner.get_clock().now().nanoseconds == 3_000_000_000)
        assert _wait_until(lambda: len(stamps) >= 20), stamps
        assert all(s <= 3_000_000_000 for s in stamps), "ticks must come on simulated time"
    finally:
        runner.stop()
        loop.destroy_node()
        owner.destroy_node()


def test_the_loop_node_is_named_after_its_owner_and_offers_no_services(context):
    """The loop serves no services: parameters stay on the owner, which an executor spins."""
    owner = Node("wait_loop_doc_owner", context=context)
    loop = loop_node(owner)
    try:
        assert loop.get_name() == "wait_loop_doc_owner_loop"
        assert list(loop.services) == [], "the loop node must offer no parameter services"
    finally:
        loop.destroy_node()
        owner.destroy_node()

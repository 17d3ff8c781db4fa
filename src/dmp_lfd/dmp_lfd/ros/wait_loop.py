"""A node's subscriptions and timers served from one fixed wait set, in a thread of its own.

rclpy's executors rebuild their wait set in Python at every wait and walk every entity of every
node twice; on the 2-core test machine that costs about 250 µs a callback, against 50 µs here
(a JointState taken and handed to its callback). The 500 Hz loops (execute node, Cartesian
controller) take three to four messages a control period, so the difference decides whether a
tick comes on time (``bench/bench_execution.py``). rclpy's experimental EventsExecutor, the
library's own answer, spun at 100 % CPU without delivering a message here.

:class:`WaitLoop` serves subscriptions (callbacks taking the message only) and timers (also on
simulated time: rcl wakes the wait set when /clock moves a ROS-time timer) of a node that is in
no executor. Services, clients and waitables (actions) stay on a node spun by an rclpy executor:
:func:`loop_node` makes the companion node for the hot entities.
"""

from __future__ import annotations

import threading

from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock as ClockMsg

__all__ = ["WaitLoop", "loop_node"]


def loop_node(owner: Node, suffix: str = "loop") -> Node:
    """A node for ``owner``'s high-rate subscriptions and timers, served by a :class:`WaitLoop`.

    It is named ``<owner>_<suffix>`` in the owner's namespace and context, offers no services
    (no executor serves it) and follows the owner's ``use_sim_time`` as it is at construction. On
    simulated time the owner's clock is set from the loop node's /clock messages, and the owner's
    own /clock subscription is removed: it would wake the owner's executor at the simulator's
    publish rate.
    """
    sim_time = owner.get_parameter("use_sim_time").value
    node = Node(
        f"{owner.get_name()}_{suffix}",
        namespace=owner.get_namespace(),
        context=owner.context,
        start_parameter_services=False,
        parameter_overrides=[
            Parameter("use_sim_time", Parameter.Type.BOOL, sim_time),
            # No executor serves this node: a service on it would leave callers waiting.
            Parameter("start_type_description_service", Parameter.Type.BOOL, False),
        ],
    )
    if sim_time:
        for sub in list(owner.subscriptions):
            if sub.topic_name == "/clock":
                owner.destroy_subscription(sub)
        owner_clock = owner.get_clock()
        node.create_subscription(
            ClockMsg,
            "/clock",
            lambda msg: owner_clock.set_ros_time_override(Time.from_msg(msg.clock)),
            QoSProfile(depth=1, reliability=ReliabilityPolicy.BEST_EFFORT),
        )
    return node


class WaitLoop:
    """Waits on ``node``'s subscriptions, timers and guard conditions and runs their callbacks.

    The entities are read again at every wait, so they may be added while it runs. Call
    :meth:`stop` before destroying the node. An exception in a callback is logged and the loop
    goes on.
    """

    def __init__(self, node: Node, timeout: float = 0.5):
        self.node = node
        self._timeout_ns = int(timeout * 1e9)
        self._stopping = threading.Event()
        self._wake = node.create_guard_condition(lambda: None)
        self._thread = threading.Thread(
            target=self._spin, name=f"{node.get_name()} wait loop", daemon=True
        )

    def start(self) -> "WaitLoop":
        self._thread.start()
        return self

    def wake(self) -> None:
        """Make the loop wait again, e.g. after a timer was reset from another thread."""
        self._wake.trigger()

    def stop(self, timeout: float = 5.0) -> None:
        self._stopping.set()
        self.wake()
        if self._thread.is_alive() and threading.current_thread() is not self._thread:
            self._thread.join(timeout)

    def _spin(self) -> None:
        node, context = self.node, self.node.context
        entities = None
        while not self._stopping.is_set() and context.ok():
            subs, timers, guards = list(node.subscriptions), list(node.timers), list(node.guards)
            if entities != (subs, timers, guards):
                entities = (subs, timers, guards)
                wait_set = _rclpy.WaitSet(
                    len(subs), len(guards), len(timers), 0, 0, 0, context.handle
                )
                by_pointer = {s.handle.pointer: s for s in subs}
                timer_by_pointer = {t.handle.pointer: t for t in timers}
            try:
                wait_set.clear_entities()
                for s in subs:
                    wait_set.add_subscription(s.handle)
                for t in timers:
                    wait_set.add_timer(t.handle)
                for g in guards:
                    wait_set.add_guard_condition(g.handle)
                wait_set.wait(self._timeout_ns)
            except Exception:
                if self._stopping.is_set() or not context.ok():
                    break  # shut down while waiting: the handles are gone
                raise
            if self._stopping.is_set():
                break
            for pointer in wait_set.get_ready_entities("timer"):
                timer = timer_by_pointer[pointer]
                try:
                    timer.handle.call_timer()
                except Exception:  # destroyed or canceled meanwhile
                    continue
                self._run(timer.callback)
            for pointer in wait_set.get_ready_entities("subscription"):
                sub = by_pointer[pointer]
                taken = sub.handle.take_message(sub.msg_type, sub.raw)
                if taken is not None:
                    self._run(sub.callback, taken[0])

    def _run(self, callback, *args) -> None:
        try:
            callback(*args)
        except Exception as exc:  # a control loop must outlive one bad message
            self.node.get_logger().error(
                f"callback {getattr(callback, '__name__', callback)} "
                f"raised {type(exc).__name__}: {exc}"
            )

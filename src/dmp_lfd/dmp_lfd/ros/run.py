"""The one ``main()`` of every node: init, spin, and a quiet exit on Ctrl-C or shutdown.

After ros2/demos (jazzy) ``demo_nodes_py/topics/talker.py``: the executor spins inside
``try``/``except (KeyboardInterrupt, ExternalShutdownException)``, and ``finally`` destroys the
nodes and calls ``rclpy.try_shutdown()``, so SIGINT ends a node with exit code 0 and no
traceback. Each console script's ``main`` is one call::

    def main(args=None) -> None:
        run_node(ExecuteNode, args)
"""

from __future__ import annotations

from typing import Callable

import rclpy
from rclpy._rclpy_pybind11 import RCLError
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node

__all__ = ["run_node"]


def run_node(
    node_factory: Callable[[], Node | list],
    args: list[str] | None = None,
    executor: Callable[[], Executor] = SingleThreadedExecutor,
) -> None:
    """Initialise rclpy, build the node(s), spin them until shutdown, then clean up.

    Parameters
    ----------
    node_factory : callable
        ``() -> Node`` or ``() -> list of Node``, called after ``rclpy.init`` (a node class
        will do).
    args : list of str, optional
        Command line for ``rclpy.init`` (default: ``sys.argv``).
    executor : callable
        ``() -> Executor``, made after ``rclpy.init``; e.g.
        ``functools.partial(MultiThreadedExecutor, num_threads=4)``.

    Notes
    -----
    ``KeyboardInterrupt`` and ``ExternalShutdownException`` end the spin quietly, and so does
    an ``RCLError`` raised while the context is going away under a signal (any other one is
    re-raised). The executor is shut down before the nodes are destroyed (their own
    ``destroy_node`` stops their wait loops).
    """
    rclpy.init(args=args)
    nodes = []
    spinner = None
    try:
        made = node_factory()
        nodes = list(made) if isinstance(made, (list, tuple)) else [made]
        spinner = executor()
        for node in nodes:
            spinner.add_node(node)
        spinner.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RCLError:
        if rclpy.ok():  # a real error, not the context going away under a signal
            raise
    finally:
        if spinner is not None:
            spinner.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()

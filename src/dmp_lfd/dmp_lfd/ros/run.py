"""The one ``main()`` of every node: init, check the command line, spin, and a quiet exit.

Each console script's ``main`` is one call::

    def main(args=None) -> None:
        run_node(ExecuteNode, args)

The command line is checked once the nodes are built: an argument before ``--ros-args`` (the
nodes take none of their own) or a parameter override that no node given it declares ends the
process with a one-line error and exit code 2, instead of a node that runs on its defaults. ROS's
own parameters (:data:`ROS_PARAMETERS`, ``qos_overrides.*``) are not checked.

SIGINT and SIGTERM ask the spin loop to stop; the callback that runs then finishes, the executor is
shut down, the nodes destroyed and the context shut down last, and the process exits with code 0.
rclpy's own signal handlers are not installed: they shut the context down from a thread of their
own and raise ``KeyboardInterrupt`` wherever the main thread is, so a callback running at that
moment ended with ``RCLError: ... publisher's context is invalid`` or, when the interrupt landed in
pybind11's argument conversion of ``take_message``, with ``RuntimeError: Unable to convert call
argument``. A second signal while a callback still runs raises ``KeyboardInterrupt`` (a forced
stop).
"""

from __future__ import annotations

import signal
import socket
import sys
import threading
from typing import Callable, Iterable, NoReturn

import rclpy
from rclpy.executors import Executor, ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.task import Future
from rclpy.utilities import remove_ros_args

__all__ = [
    "EXIT_USAGE",
    "ROS_PARAMETERS",
    "command_line_errors",
    "run_node",
    "undeclared_overrides",
]

#: Exit code of a process started with a command line its nodes do not take.
EXIT_USAGE = 2
#: Parameters rclpy declares itself, or may be given for every node (not checked).
ROS_PARAMETERS = frozenset({"use_sim_time", "start_type_description_service"})
_ROS_PARAMETER_PREFIXES = ("qos_overrides.",)


def run_node(
    node_factory: Callable[[], Node | list],
    args: list[str] | None = None,
    executor: Callable[[], Executor] = SingleThreadedExecutor,
) -> None:
    """Initialise rclpy, build the node(s), check the command line, spin until stopped, clean up.

    Parameters
    ----------
    node_factory : callable
        ``() -> Node`` or ``() -> list of Node``, called after ``rclpy.init`` (a node class
        will do).
    args : list of str, optional
        Command line for ``rclpy.init``, program name first (default: ``sys.argv``).
    executor : callable
        ``() -> Executor``, made after ``rclpy.init``; e.g.
        ``functools.partial(MultiThreadedExecutor, num_threads=4)``.

    Raises
    ------
    SystemExit
        With :data:`EXIT_USAGE` after printing the error, for a command line the nodes do not
        take (:func:`command_line_errors`) or an override of the wrong type, out of range or not
        among the parameter's choices.

    Notes
    -----
    The executor is shut down before the nodes are destroyed (their own ``destroy_node`` stops
    their wait loops), and the context after both, so no callback runs on a context that is gone.
    ``ExternalShutdownException`` (the context shut down by someone else) ends the spin quietly.
    """
    stop = _StopRequest()
    stop.install()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    nodes, spinner = [], None
    try:
        nodes = _built(node_factory)
        errors = command_line_errors(nodes, sys.argv if args is None else args)
        if errors:
            _exit_usage("; ".join(errors))
        spinner = executor()
        for node in nodes:
            spinner.add_node(node)
        stop.spinning = True
        spinner.spin_until_future_complete(stop.stopped)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        stop.close()
        if spinner is not None:
            spinner.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        stop.restore()


def command_line_errors(nodes: Iterable[Node], argv: list[str]) -> list[str]:
    """What in the command line the nodes do not take, one message each (empty: all is used).

    Parameters
    ----------
    nodes : iterable of rclpy.node.Node
        The nodes of this process, built from ``argv``.
    argv : list of str
        The process's command line, program name first.

    Returns
    -------
    list of str
        A message for the arguments outside ``--ros-args`` and one per node with overrides
        that no node given them declares (:func:`undeclared_overrides`), naming the node's
        declared parameters.
    """
    errors = []
    stray = remove_ros_args(argv)[1:]
    if stray:
        errors.append(
            f"unexpected argument(s) {' '.join(stray)!r}: parameters go after --ros-args "
            "(--ros-args -p name:=value)"
        )
    for node, names in undeclared_overrides(nodes).items():
        declared = ", ".join(sorted(n for n in _declared(node) if not _is_ros_parameter(n)))
        quoted = ", ".join(repr(n) for n in names)
        errors.append(
            f"{node.get_fully_qualified_name()} has no parameter{'s' * (len(names) > 1)} "
            f"{quoted} (its parameters: {declared})"
        )
    return errors


def undeclared_overrides(nodes: Iterable[Node]) -> dict[Node, list[str]]:
    """The parameter overrides each node was given that no node given the same name declares.

    An override for every node of the process (``-p name:=value``) reaches each of them and is
    used if one of them declares it (``lfd_pipeline`` runs three nodes in one process); an
    override for one node (``-p node:name:=value``) must be declared by that node.

    Parameters
    ----------
    nodes : iterable of rclpy.node.Node
        Built, with their parameters declared.

    Returns
    -------
    dict
        Node -> sorted names of its unused overrides (ROS's own parameters left out); only nodes
        that have any.

    Notes
    -----
    rclpy (Jazzy) has no public accessor for a node's overrides: ``Node._parameter_overrides``
    holds those the command line's rules give this node (resolved by rcl for its name) and those
    of its ``parameter_overrides`` argument.
    """
    nodes = list(nodes)
    receivers: dict[str, list[Node]] = {}
    for node in nodes:
        for name in node._parameter_overrides:
            if not _is_ros_parameter(name):
                receivers.setdefault(name, []).append(node)
    unused: dict[Node, list[str]] = {}
    for name in sorted(receivers):
        if not any(node.has_parameter(name) for node in receivers[name]):
            for node in receivers[name]:
                unused.setdefault(node, []).append(name)
    return unused


def _built(node_factory) -> list[Node]:
    """The factory's node(s) as a list; an override of the wrong type, range or choice exits."""
    from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException

    from dmp_lfd.ros.parameters import ParameterValueError

    try:
        made = node_factory()
    except (
        InvalidParameterTypeException,
        InvalidParameterValueException,
        ParameterValueError,
    ) as err:
        _exit_usage(f"bad parameter override: {err}")
    return list(made) if isinstance(made, (list, tuple)) else [made]


def _declared(node: Node) -> list[str]:
    return node.list_parameters([], 0).names  # depth 0: every name


def _is_ros_parameter(name: str) -> bool:
    return name in ROS_PARAMETERS or name.startswith(_ROS_PARAMETER_PREFIXES)


def _exit_usage(message: str) -> NoReturn:
    print(f"error: {message}", file=sys.stderr, flush=True)
    raise SystemExit(EXIT_USAGE)


class _StopRequest:
    """SIGINT and SIGTERM complete :attr:`stopped`, a future the spin loop waits on.

    Python runs a signal handler in the main thread between two bytecodes, so not while the main
    thread waits in rcl: the signal's byte on :func:`signal.set_wakeup_fd` wakes a thread of this
    object instead, which completes :attr:`stopped` (whose done callback wakes the executor). The
    handler itself only counts: a second signal while the loop spins raises ``KeyboardInterrupt``
    (a stop that does not wait for the running callback). Outside the main thread no handler can
    be installed, and none is.
    """

    SIGNALS = (signal.SIGINT, signal.SIGTERM)
    _QUIT = b"\0"  # no signal has number 0

    def __init__(self):
        self.stopped = Future()
        self.spinning = False
        self._closed = False
        self._signals = 0
        self._lock = threading.Lock()
        self._previous = {}
        self._previous_fd = -1

    def install(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return
        self._reader, self._writer = socket.socketpair()
        self._writer.setblocking(False)  # set_wakeup_fd wants a non-blocking descriptor
        for sig in self.SIGNALS:
            self._previous[sig] = signal.signal(sig, self._on_signal)
        self._previous_fd = signal.set_wakeup_fd(self._writer.fileno(), warn_on_full_buffer=False)
        threading.Thread(target=self._complete_on_signal, name="stop request", daemon=True).start()

    def close(self) -> None:
        """No more waking: the executor is about to go."""
        with self._lock:
            self.spinning = False
            self._closed = True

    def restore(self) -> None:
        """Put the previous handlers back and end the thread."""
        if self._previous:
            signal.set_wakeup_fd(self._previous_fd)
            for sig, handler in self._previous.items():
                signal.signal(sig, handler)
            self._previous.clear()
            self._writer.send(self._QUIT)

    def _on_signal(self, _signum, _frame) -> None:
        self._signals += 1
        if self._signals > 1 and self.spinning:
            raise KeyboardInterrupt

    def _complete_on_signal(self) -> None:
        while (byte := self._reader.recv(1)) != self._QUIT:
            with self._lock:
                if not self._closed and not self.stopped.done():
                    self.stopped.set_result(byte[0])  # the signal's number
        self._reader.close()
        self._writer.close()

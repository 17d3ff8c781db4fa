"""Every node's ``main()`` (:func:`dmp_lfd.ros.run.run_node`) exits quietly on SIGINT.

The console scripts run as processes at once (the pipeline, on its MultiThreadedExecutor, with the
controller only and in a namespace of its own); each gets SIGINT once it serves or publishes, and
must end with exit code 0 and nothing on its output that reads "Traceback", "RCLError" or "Error".
``track_object`` runs in several instances besides the plain one, on simulated time at its highest
rate: a signal landing in one of its callbacks once ended it with a traceback (rclpy's own signal
handling, replaced in :func:`~dmp_lfd.ros.run.run_node`), and sim_node with ``RCLError``.
"""

import ast
import importlib
import inspect
import signal
import subprocess
import time

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")

from ros_testing import PYTHON  # noqa: E402

#: Instances of track_object besides the plain one, on simulated time at their highest rate.
TRACKERS = 5
#: Words a quiet exit never prints.
NOISE = ("Traceback", "RCLError", "Error")
UP_TIMEOUT = 120.0  # [s]


def _log_says(text):
    """Ready once the process's log holds ``text``."""
    return lambda node: lambda log: text in log


def _publishes(topic, type_name):
    """Ready once a message arrives on ``topic`` (the subscription is dropped then)."""

    def probe(node):
        message_type = _message_type(type_name)
        got = []
        subscription = node.create_subscription(message_type, topic, got.append, 10)

        def ready(_log):
            if got and subscription in node.subscriptions:
                node.destroy_subscription(subscription)
            return bool(got)

        return ready

    return probe


def _serves(service, type_name):
    """Ready once ``service`` answers requests."""

    def probe(node):
        client = node.create_client(_message_type(type_name), service)
        return lambda _log: client.service_is_ready()

    return probe


def _serves_action(action, type_name):
    """Ready once the action server ``action`` is ready."""

    def probe(node):
        from rclpy.action import ActionClient

        client = ActionClient(node, _message_type(type_name), action)
        return lambda _log: client.server_is_ready()

    return probe


def _message_type(type_name):
    module, name = type_name.rsplit(".", 1)
    return getattr(importlib.import_module(module), name)


def _tracker(index):
    """track_object ``index``: its own node name and topic, simulated time, 1 kHz."""
    return (
        [
            PYTHON,
            "-m",
            "sim_bridge.track_object_node",
            "--ros-args",
            "-r",
            f"__node:=track_object_{index}",
            "-r",
            f"/tracked_objects:=/tracked_objects_{index}",
            "-p",
            "use_sim_time:=true",
            "-p",
            "rate:=1000.0",
        ],
        [f"/track_object_{index}"],
        _publishes(f"/tracked_objects_{index}", "lfd_msgs.msg.TrackedObjects"),
    )


#: script -> (command, node names it makes, probe: ``node -> (log -> ready)``).
NODE_MAINS = {
    "learn_node": (
        [PYTHON, "-m", "dmp_lfd.ros.learn_node"],
        ["/learn_dmp_lfd"],
        _serves("/learn_dmp_lfd", "lfd_msgs.srv.LearnDMPLfD"),
    ),
    "execute_node": (
        [PYTHON, "-m", "dmp_lfd.ros.execute_node"],
        ["/execute_dmp_lfd"],
        _serves_action("/execute_task", "lfd_msgs.action.ExecuteTask"),
    ),
    "cartesian_controller_node": (
        [PYTHON, "-m", "dmp_lfd.ros.cartesian_controller_node"],
        ["/cartesian_controller"],
        _log_says("cartesian controller for"),
    ),
    "lfd_pipeline": (
        [
            PYTHON,
            "-m",
            "dmp_lfd.ros.pipeline",
            "--no-learn",
            "--no-execute",
            "--ros-args",
            "-r",
            "__ns:=/pipeline_main",
        ],
        ["/pipeline_main/cartesian_controller"],
        _log_says("cartesian controller for"),
    ),
    "sim_node": (
        [PYTHON, "-m", "sim_bridge.sim_node", "--ros-args", "-p", "real_time_factor:=0.5"],
        ["/sim_node"],
        _publishes("/sim/object_poses", "lfd_msgs.msg.TrackedObjects"),
    ),
    "track_object": (
        [PYTHON, "-m", "sim_bridge.track_object_node"],
        ["/track_object"],
        _publishes("/tracked_objects", "lfd_msgs.msg.TrackedObjects"),  # wall-clock timer
    ),
}


#: The modules of the console scripts above.
MODULES = (
    "dmp_lfd.ros.learn_node",
    "dmp_lfd.ros.execute_node",
    "dmp_lfd.ros.cartesian_controller_node",
    "dmp_lfd.ros.pipeline",
    "sim_bridge.sim_node",
    "sim_bridge.track_object_node",
)


@pytest.mark.parametrize("module", MODULES)
def test_every_main_is_run_node(module):
    """One node main(): each calls dmp_lfd.ros.run.run_node and spins nothing itself."""
    source = inspect.getsource(importlib.import_module(module))
    main = next(
        n for n in ast.parse(source).body if isinstance(n, ast.FunctionDef) and n.name == "main"
    )
    called = {
        getattr(c.func, "id", getattr(c.func, "attr", None))
        for c in ast.walk(main)
        if isinstance(c, ast.Call)
    }
    assert "run_node" in called
    for own in ("spin", "try_shutdown", "init"):
        assert own not in called, f"{module}.main calls {own} itself"
    assert "ExternalShutdownException" not in source


def _graph_names(node):
    return {f"{ns.rstrip('/')}/{name}" for name, ns in node.get_node_names_and_namespaces()}


class _Processes:
    """Node processes by name, each logging to a file under ``directory``."""

    def __init__(self, node, directory):
        self.node, self.directory = node, directory
        self.procs, self.logs, self.waiting = {}, {}, {}

    def start(self, name, command, names, probe):
        self.logs[name] = self.directory / f"{name}.log"
        with open(self.logs[name], "w") as log:
            self.procs[name] = subprocess.Popen(command, stdout=log, stderr=subprocess.STDOUT)
        self.waiting[name] = (set(names), probe(self.node))

    def wait_until_up(self, timeout=UP_TIMEOUT):
        """Spin until every started process has its nodes in the graph and is ready."""
        deadline = time.monotonic() + timeout
        while self.waiting and time.monotonic() < deadline:
            self.node.executor_for_test.spin_once(timeout_sec=0.05)
            seen = _graph_names(self.node)
            for name, (names, ready) in list(self.waiting.items()):
                log = self.logs[name].read_text()
                assert self.procs[name].poll() is None, f"{name} ended:\n{log}"
                if names <= seen and ready(log):
                    del self.waiting[name]
        assert not self.waiting, f"not up within {timeout:g} s: {sorted(self.waiting)}"

    def interrupt(self, names):
        """SIGINT each of ``names`` at once; assert each exits 0 and quietly."""
        for name in names:
            self.procs[name].send_signal(signal.SIGINT)
        failures = []
        for name in names:
            code = self.procs[name].wait(timeout=30)
            log = self.logs[name].read_text()
            noise = [word for word in NOISE if word in log]
            if code != 0 or noise:
                failures.append(f"{name}: exit code {code}, printed {noise}:\n{log}")
        assert not failures, "\n".join(failures)

    def kill_all(self):
        for proc in self.procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()


def test_every_node_exits_quietly_on_sigint(ros_node, tmp_path):
    processes = _Processes(ros_node, tmp_path)
    try:
        for name, spec in NODE_MAINS.items():
            processes.start(name, *spec)
        for index in range(TRACKERS):
            processes.start(f"track_object_{index}", *_tracker(index))
        processes.wait_until_up()
        time.sleep(0.5)  # publishing
        processes.interrupt(list(processes.procs))
    finally:
        processes.kill_all()

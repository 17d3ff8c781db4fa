"""Every node's ``main()`` (:func:`dmp_lfd.ros.run.run_node`) exits quietly on SIGINT.

The six console scripts run as processes at once (the pipeline, on its MultiThreadedExecutor,
with the controller only and in a namespace of its own); each gets SIGINT once it serves, and
must end with exit code 0 and no traceback.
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

#: script -> (command, node names it makes, log line that says it serves or None).
NODE_MAINS = {
    "learn_node": (
        [PYTHON, "-m", "dmp_lfd.ros.learn_node"],
        ["/learn_dmp_lfd"],
        "serving /learn_dmp_lfd",
    ),
    "execute_node": (
        [PYTHON, "-m", "dmp_lfd.ros.execute_node"],
        ["/execute_dmp_lfd"],
        "/execute_task ready",
    ),
    "cartesian_controller_node": (
        [PYTHON, "-m", "dmp_lfd.ros.cartesian_controller_node"],
        ["/cartesian_controller"],
        "cartesian controller for",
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
        "cartesian controller for",
    ),
    "sim_node": (
        [PYTHON, "-m", "sim_bridge.sim_node", "--ros-args", "-p", "real_time_factor:=0.2"],
        ["/sim_node"],
        "simulating",
    ),
    "track_object": ([PYTHON, "-m", "sim_bridge.track_object_node"], ["/track_object"], None),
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


def test_every_node_exits_quietly_on_sigint(ros_node, tmp_path):
    logs = {name: tmp_path / f"{name}.log" for name in NODE_MAINS}
    procs = {
        name: subprocess.Popen(command, stdout=open(logs[name], "w"), stderr=subprocess.STDOUT)
        for name, (command, _, _) in NODE_MAINS.items()
    }
    try:
        waiting = dict(NODE_MAINS)
        deadline = time.monotonic() + 180.0
        while waiting and time.monotonic() < deadline:
            ros_node.executor_for_test.spin_once(timeout_sec=0.1)
            seen = _graph_names(ros_node)
            for name, (_, names, ready) in list(waiting.items()):
                assert procs[name].poll() is None, f"{name} ended: {logs[name].read_text()}"
                if set(names) <= seen and (ready is None or ready in logs[name].read_text()):
                    del waiting[name]
        assert not waiting, f"not up within 180 s: {sorted(waiting)}"
        time.sleep(1.0)  # spinning
        for proc in procs.values():
            proc.send_signal(signal.SIGINT)
        for name, proc in procs.items():
            code = proc.wait(timeout=30)
            log = logs[name].read_text()
            assert code == 0, f"{name} exit code {code}:\n{log}"
            assert "Traceback" not in log, f"{name}:\n{log}"
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.wait()

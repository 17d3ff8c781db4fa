"""Start the LfD nodes without ``ros2 launch``: learning, execution and the Cartesian controller.

``lfd_pipeline`` (console script, or ``python -m dmp_lfd.ros.pipeline``) runs ``learn_dmp_lfd``,
``execute_dmp_lfd`` and ``cartesian_controller`` in one process on a MultiThreadedExecutor.
Parameters go the usual way, per node or for all::

    python -m dmp_lfd.ros.pipeline --ros-args -p use_sim_time:=true \\
        -p execute_dmp_lfd:robot_description:=panda \\
        -p cartesian_controller:robot_description:=panda

:func:`start_pipeline` starts the same nodes as subprocesses, one a node, for scripts and tests,
with the environment of the caller (keep it DDS-isolated:
:func:`dmp_lfd.ros.ros_isolation.isolate_ros_environment`).
"""

from __future__ import annotations

import functools
import os
import subprocess
import sys

__all__ = ["build_nodes", "main", "start_pipeline", "ros_args"]


def _learn_node_class():
    """:class:`dmp_lfd.ros.learn_node.LearnNode`, or None if the learning node is not installed."""
    try:
        from dmp_lfd.ros.learn_node import LearnNode
    except ImportError:
        return None
    return LearnNode


def build_nodes(learn: bool = True, execute: bool = True, controller: bool = True, **node_kwargs):
    """Create the pipeline's nodes on the current default context; returns a list of nodes."""
    from dmp_lfd.ros.cartesian_controller_node import CartesianControllerNode
    from dmp_lfd.ros.execute_node import ExecuteNode

    nodes = []
    if learn:
        cls = _learn_node_class()
        if cls is None:
            raise RuntimeError("dmp_lfd.ros.learn_node is not available")
        nodes.append(cls(**node_kwargs))
    if controller:
        nodes.append(CartesianControllerNode(**node_kwargs))
    if execute:
        nodes.append(ExecuteNode(**node_kwargs))
    return nodes


def main(args=None) -> None:
    """Console script ``lfd_pipeline``: flags ``--no-learn``, ``--no-execute``,
    ``--no-controller``."""
    from rclpy.executors import MultiThreadedExecutor

    from dmp_lfd.ros.run import run_node

    argv = list(sys.argv[1:] if args is None else args)
    flags = {"--no-learn", "--no-execute", "--no-controller"}
    chosen = {a for a in argv if a in flags}
    rest = [a for a in argv if a not in flags]
    nodes = functools.partial(
        build_nodes,
        learn="--no-learn" not in chosen,
        execute="--no-execute" not in chosen,
        controller="--no-controller" not in chosen,
    )
    run_node(
        nodes,
        [sys.argv[0], *rest],
        executor=functools.partial(MultiThreadedExecutor, num_threads=4),
    )


def ros_args(parameters: dict, node: str | None = None) -> list[str]:
    """``--ros-args -p name:=value ...`` for a dict of parameters (lists as YAML)."""
    out = ["--ros-args"]
    for name, value in parameters.items():
        if isinstance(value, bool):
            text = "true" if value else "false"
        elif isinstance(value, (list, tuple)):
            text = "[" + ", ".join(repr(v) if isinstance(v, str) else str(v) for v in value) + "]"
        else:
            text = str(value)
        out += ["-p", f"{node + ':' if node else ''}{name}:={text}"]
    return out


_NODE_MODULES = (
    ("--no-learn", "dmp_lfd.ros.learn_node", ".learn"),
    ("--no-controller", "dmp_lfd.ros.cartesian_controller_node", ".controller"),
    ("--no-execute", "dmp_lfd.ros.execute_node", ".execute"),
)


def start_pipeline(
    parameters: dict | None = None, flags=(), log_path: str | None = None, **popen_kwargs
) -> list[subprocess.Popen]:
    """Start the pipeline's nodes as subprocesses, one process a node; returns them.

    ``parameters`` go to every node (``"node:name"`` keys to one; a node refuses a parameter
    it does not declare, so name the node of any that not all declare), ``flags`` as for
    :func:`main` leave nodes out, and each node logs to ``log_path`` + ``.learn``,
    ``.controller`` or ``.execute``. One process a node, because in one Python process the
    500 Hz control timer, the controller's IK and a learning request share one interpreter lock:
    on a two-core machine that put the object-to-target latency at tens of milliseconds
    (``bench/bench_execution.py``).
    """
    procs = []
    for flag, module, suffix in _NODE_MODULES:
        if flag in flags or (module == "dmp_lfd.ros.learn_node" and _learn_node_class() is None):
            continue
        node_parameters = dict(parameters or {})
        if module == "dmp_lfd.ros.cartesian_controller_node":
            node_parameters.pop("use_sim_time", None)  # it steps by the targets' stamps
        out = open(log_path + suffix, "w") if log_path else subprocess.DEVNULL
        procs.append(
            subprocess.Popen(
                [sys.executable, "-m", module]
                + (ros_args(node_parameters) if node_parameters else []),
                env=dict(os.environ),
                stdout=out,
                stderr=subprocess.STDOUT,
                **popen_kwargs,
            )
        )
    return procs


if __name__ == "__main__":
    main()

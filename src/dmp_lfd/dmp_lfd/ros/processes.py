"""Start and stop the node processes of a ROS graph: for the demo, the benchmarks and the tests.

A process gets a copy of this process's environment, so it inherits the DDS isolation the caller
set up (:func:`dmp_lfd.ros.ros_isolation.isolate_ros_environment`); its output goes to a log file.
Stopping signals every process first and then waits for each, so they shut down in parallel, and
kills what does not exit in time::

    procs = [start_process([sys.executable, "-m", "sim_bridge.sim_node"], "sim_node.log")]
    try:
        ...
    finally:
        stop_processes(procs)

Nothing here imports rclpy.
"""

from __future__ import annotations

import os
import signal
import subprocess
from typing import Iterable, Sequence

__all__ = ["start_process", "stop_processes"]


def start_process(
    command: Sequence[str], log_path: str | os.PathLike | None = None, append: bool = False
) -> subprocess.Popen:
    """Start ``command`` with a copy of this process's environment.

    Parameters
    ----------
    command : sequence of str
        The program and its arguments.
    log_path : path-like, optional
        File that receives the process's stdout and stderr (``os.devnull`` to discard them).
        None (the default): the process writes to this process's stdout and stderr.
    append : bool
        Append to ``log_path`` instead of truncating it.

    Returns
    -------
    subprocess.Popen
    """
    if log_path is None:
        return subprocess.Popen(list(command), env=dict(os.environ))
    with open(log_path, "a" if append else "w") as log:  # the child keeps its own descriptor
        return subprocess.Popen(
            list(command), env=dict(os.environ), stdout=log, stderr=subprocess.STDOUT
        )


def stop_processes(
    processes: Iterable[subprocess.Popen], sig: int = signal.SIGTERM, timeout: float = 10.0
) -> None:
    """Send ``sig`` to every process still running, then wait for each; kill the late ones.

    Parameters
    ----------
    processes : iterable of subprocess.Popen
    sig : int
        The signal asking them to exit (default SIGTERM; SIGINT runs a node's KeyboardInterrupt
        path).
    timeout : float
        How long to wait for each process [s] before SIGKILL.
    """
    processes = list(processes)
    for process in processes:
        if process.poll() is None:
            process.send_signal(sig)
    for process in processes:
        try:
            process.wait(timeout)
        except subprocess.TimeoutExpired:
            process.kill()
            process.wait()

"""A node started with a command line it does not take exits with code 2 and a one-line error.

:func:`dmp_lfd.ros.run.run_node` checks, once the nodes are built, for arguments outside
``--ros-args`` and for parameter overrides no node given them declares (``-p noise:=0.01`` for
``track_object``, whose parameter is ``noise_std``): the node must not run on its defaults.
"""

import subprocess

import pytest

pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")

from rclpy.node import Node  # noqa: E402
from ros_testing import PYTHON  # noqa: E402

from dmp_lfd.ros.run import EXIT_USAGE, command_line_errors, undeclared_overrides  # noqa: E402

TRACK = [PYTHON, "-m", "sim_bridge.track_object_node"]

#: case -> (command, words its one error line must hold).
REFUSED = {
    "global override": (
        [*TRACK, "--ros-args", "-p", "noise:=0.01"],
        ["/track_object has no parameter 'noise'", "noise_std", "latency", "rate"],
    ),
    "override for the node": (
        [*TRACK, "--ros-args", "-p", "track_object:noise:=0.01"],
        ["/track_object has no parameter 'noise'", "noise_std"],
    ),
    "override without --ros-args": (
        [*TRACK, "-p", "noise:=0.01"],
        ["unexpected argument(s) '-p noise:=0.01'", "--ros-args -p name:=value"],
    ),
    "override of the wrong type": (
        [*TRACK, "--ros-args", "-p", "rate:=fast"],
        ["bad parameter override", "'rate'", "DOUBLE"],
    ),
    "sim_node": (
        [PYTHON, "-m", "sim_bridge.sim_node", "--ros-args", "-p", "rtf:=2.0"],
        ["/sim_node has no parameter 'rtf'", "real_time_factor"],
    ),
    "a value not among the choices": (
        [PYTHON, "-m", "sim_bridge.sim_node", "--ros-args", "-p", "scene:=kitchen"],
        ["bad parameter override", "sim_node", "scene = 'kitchen' is not one of", "side_grasp"],
    ),
}


def test_nodes_refuse_what_they_do_not_take():
    """Each process exits with code 2, its error on one line naming what is wrong (in parallel:
    a node process takes seconds to import)."""
    procs = {
        case: subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        for case, (command, _) in REFUSED.items()
    }
    try:
        for case, proc in procs.items():
            out, err = proc.communicate(timeout=60)
            lines = [line for line in err.splitlines() if line.startswith("error: ")]
            assert proc.returncode == EXIT_USAGE, f"{case}: exit code {proc.returncode}\n{err}"
            assert len(lines) == 1 and "Traceback" not in err, f"{case}:\n{err}"
            for word in REFUSED[case][1]:
                assert word in lines[0], f"{case}: {word!r} not in {lines[0]!r}"
    finally:
        for proc in procs.values():
            if proc.poll() is None:
                proc.kill()
                proc.communicate()


def _node(context, name, declared, ros_args):
    node = Node(name, context=context, cli_args=["--ros-args", *ros_args])
    for parameter in declared:
        node.declare_parameter(parameter, 0.0)
    return node


def test_an_override_one_node_of_the_process_declares_is_used(context):
    """``lfd_pipeline`` runs several nodes: ``-p name:=value`` reaches all, one declaring it is
    enough; ``-p node:name:=value`` must be declared by that node."""
    args = ["-p", "shared:=1.0", "-p", "b:own:=1.0", "-p", "b:typo:=1.0", "-p", "nobody:=1.0"]
    a = _node(context, "a", ["shared"], args)
    b = _node(context, "b", ["own"], args)
    try:
        assert undeclared_overrides([a, b]) == {a: ["nobody"], b: ["nobody", "typo"]}
        assert undeclared_overrides([a]) == {a: ["nobody"]}
    finally:
        a.destroy_node()
        b.destroy_node()


def test_ros_parameters_and_declared_ones_pass(context):
    args = [
        "-p",
        "use_sim_time:=true",
        "-p",
        "qos_overrides./x.publisher.depth:=5",
        "-p",
        "k:=1.0",
    ]
    node = _node(context, "n", ["k"], args)
    try:
        assert command_line_errors([node], ["prog", "--ros-args", *args]) == []
    finally:
        node.destroy_node()


def test_the_error_names_the_declared_parameters(context):
    node = _node(context, "n", ["rate", "noise_std"], ["-p", "noise:=0.01"])
    try:
        errors = command_line_errors([node], ["prog", "extra"])
    finally:
        node.destroy_node()
    assert errors == [
        "unexpected argument(s) 'extra': parameters go after --ros-args "
        "(--ros-args -p name:=value)",
        "/n has no parameter 'noise' (its parameters: noise_std, rate)",
    ]

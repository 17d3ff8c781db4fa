"""The workspace's promises to a new user: CI runs the README's test command, DDS stays local."""
import os
import pathlib
import subprocess

from ros_testing import PYTHON

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in readme
    assert any(line.strip() == "make test" for line in ci.splitlines()), ".ci/run must call `make test`"


def test_ros_processes_keep_dds_on_this_machine():
    # Checked in a child process: what every node a test starts inherits.
    code = ("import os; print(os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'), "
            "os.environ.get('ROS_STATIC_PEERS'), os.environ.get('ROS_DOMAIN_ID'))")
    out = subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, check=True).stdout.split()
    assert out[0] == "LOCALHOST"
    assert out[1] == "None"
    assert 1 <= int(out[2]) <= 60


def test_two_runs_never_share_a_ros_domain():
    # A second run started now must claim a different domain than this one holds.
    code = "from dmp_lfd.ros_isolation import isolate_ros_environment as i; print(i())"
    other = int(subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, check=True).stdout)
    assert other != int(os.environ["ROS_DOMAIN_ID"])


def test_env_script_isolates_an_interactive_shell():
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID",)}
    env["ROS_STATIC_PEERS"] = "192.0.2.1"
    out = subprocess.run(["bash", "-c", f"source {ROOT}/scripts/env.sh && echo $ROS_AUTOMATIC_DISCOVERY_RANGE "
                          "${ROS_STATIC_PEERS:-unset} $ROS_DOMAIN_ID"],
                         capture_output=True, text=True, env=env, check=True).stdout.split()
    assert out[:2] == ["LOCALHOST", "unset"]
    assert 61 <= int(out[2]) <= 101

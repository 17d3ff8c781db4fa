"""The workspace's promises to a new user: CI runs the README's test command, DDS stays local."""

import os
import pathlib
import socket
import subprocess
import sys
import time

from rclpy.task import Future
from ros_testing import PYTHON, spin_until
from std_msgs.msg import String

from dmp_lfd.ros.ros_isolation import FASTDDS_PROFILE

ROOT = pathlib.Path(__file__).resolve().parents[1]
LOOPBACK = ("127.0.0.1", "::1")
#: A node in a process of its own: publishes on /loopback_check until SIGTERM.
PUBLISHER = """
import rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node("loopback_publisher")
publisher = node.create_publisher(String, "loopback_check", 10)
node.create_timer(0.1, lambda: publisher.publish(String(data="on loopback")))
rclpy.spin(node)
"""


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text()
    assert "make test" in readme
    assert any(line.strip() == "make test" for line in ci.splitlines()), (
        ".ci/run must call `make test`"
    )


def test_ros_processes_keep_dds_on_this_machine():
    # Checked in a child process: what every node a test starts inherits.
    code = (
        "import os; print(os.environ.get('ROS_AUTOMATIC_DISCOVERY_RANGE'), "
        "os.environ.get('ROS_STATIC_PEERS'), os.environ.get('ROS_DOMAIN_ID'), "
        "os.environ.get('FASTRTPS_DEFAULT_PROFILES_FILE'), "
        "os.environ.get('RMW_FASTRTPS_USE_QOS_FROM_XML'))"
    )
    out = subprocess.run(
        [PYTHON, "-c", code], capture_output=True, text=True, check=True
    ).stdout.split()
    assert out[0] == "LOCALHOST"
    assert out[1] == "None"
    assert 1 <= int(out[2]) <= 60
    assert out[3] == str(FASTDDS_PROFILE) and FASTDDS_PROFILE.is_file()
    assert out[4] == "None"


def test_two_runs_never_share_a_ros_domain():
    # A second run started now must claim a different domain than this one holds.
    code = "from dmp_lfd.ros.ros_isolation import isolate_ros_environment as i; print(i())"
    other = int(
        subprocess.run([PYTHON, "-c", code], capture_output=True, text=True, check=True).stdout
    )
    assert other != int(os.environ["ROS_DOMAIN_ID"])


def test_env_script_isolates_an_interactive_shell():
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_DOMAIN_ID",)}
    env["ROS_STATIC_PEERS"] = "192.0.2.1"
    env["RMW_FASTRTPS_USE_QOS_FROM_XML"] = "1"
    out = subprocess.run(
        [
            "bash",
            "-c",
            f"source {ROOT}/scripts/env.sh && echo $ROS_AUTOMATIC_DISCOVERY_RANGE "
            "${ROS_STATIC_PEERS:-unset} $ROS_DOMAIN_ID $FASTRTPS_DEFAULT_PROFILES_FILE "
            "${RMW_FASTRTPS_USE_QOS_FROM_XML:-unset}",
        ],
        capture_output=True,
        text=True,
        env=env,
        check=True,
    ).stdout.split()
    assert out[:2] == ["LOCALHOST", "unset"]
    assert 61 <= int(out[2]) <= 101
    assert pathlib.Path(out[3]).resolve() == FASTDDS_PROFILE.resolve()
    assert out[4] == "unset"


def udp_sockets(pid):
    """``(address, port, bytes queued unread)`` of every UDP socket process ``pid`` holds, from
    /proc."""
    inodes = set()
    for fd in os.listdir(f"/proc/{pid}/fd"):
        try:
            link = os.readlink(f"/proc/{pid}/fd/{fd}")
        except OSError:  # closed meanwhile
            continue
        if link.startswith("socket:["):
            inodes.add(link[len("socket:[") : -1])
    found = []
    for table, family in (("udp", socket.AF_INET), ("udp6", socket.AF_INET6)):
        for line in pathlib.Path("/proc/net", table).read_text().splitlines()[1:]:
            fields = line.split()
            if fields[9] in inodes:
                address, port = fields[1].split(":")
                # The kernel prints each 32-bit word of the address in host byte order.
                words = [bytes.fromhex(address[i : i + 8]) for i in range(0, len(address), 8)]
                raw = b"".join(w[::-1] if sys.byteorder == "little" else w for w in words)
                found.append(
                    (
                        socket.inet_ntop(family, raw),
                        int(port, 16),
                        int(fields[4].split(":")[1], 16),
                    )
                )
    return found


def test_a_node_binds_its_dds_sockets_to_loopback(ros_node, start_process):
    publisher = start_process(PYTHON, "-c", PUBLISHER)
    received = Future()
    ros_node.create_subscription(
        String, "loopback_check", lambda msg: received.done() or received.set_result(msg.data), 10
    )
    # A message across processes: the publisher's participant exists and discovery ran.
    assert spin_until(ros_node, received, timeout_sec=30.0) == "on loopback"

    sockets = udp_sockets(publisher.pid)
    assert sockets, "the node holds no UDP socket"
    # The one exception (README): rmw_fastrtps's own UDP transport keeps its send sockets on
    # 0.0.0.0 and each interface, on ephemeral ports; nothing reads them. Every DDS port must be
    # on loopback.
    low, high = map(
        int, pathlib.Path("/proc/sys/net/ipv4/ip_local_port_range").read_text().split()
    )
    elsewhere = {(address, port) for address, port, _ in sockets if address not in LOOPBACK}
    assert all(low <= port <= high for _, port in elsewhere), (
        f"DDS listens beyond loopback: {sockets}"
    )
    for address, port in elsewhere:
        family = socket.AF_INET6 if ":" in address else socket.AF_INET
        with socket.socket(family, socket.SOCK_DGRAM) as probe:
            probe.sendto(
                b"probe", ({"0.0.0.0": "127.0.0.1", "::": "::1"}.get(address, address), port)
            )
    time.sleep(0.5)
    unread = {(address, port) for address, port, queued in udp_sockets(publisher.pid) if queued}
    assert elsewhere <= unread, f"a socket beyond loopback is read: {sockets}"

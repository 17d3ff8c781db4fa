"""Keep DDS on this machine and give each run a ROS domain of its own.

Every ROS process the tests, the demo and the benchmarks start must use loopback discovery only, no
static peers, DDS sockets bound to loopback (`FASTDDS_PROFILE`), and a domain no concurrent run
uses. `isolate_ros_environment` sets all of it in an environment mapping (default: this process's),
before rclpy is initialised.
"""

from __future__ import annotations

import fcntl
import os
import pathlib
import tempfile
from collections.abc import MutableMapping

#: Fast DDS profile binding every DDS socket to 127.0.0.1 (shared memory kept); next to this
#: module, so the symlink install finds it without a rebuild.
FASTDDS_PROFILE = pathlib.Path(__file__).with_name("fastdds_loopback.xml")

#: Domains claimed by runs of this workspace; 0 (the ROS default) is left to other software,
#: 61-101 to interactive shells (scripts/env.sh), and ids above 101 clash with Linux's ephemeral
#: ports.
DOMAIN_RANGE = range(1, 61)
_LOCK_DIR = os.path.join(tempfile.gettempdir(), "lfd_dmp_ros_domains")
_held_locks: dict[int, int] = {}


def claim_domain_id() -> int:
    """Claim a ROS domain id no other live run of this workspace holds.

    The claim is an exclusive ``flock`` on a file per domain, held until this process exits, so two
    test runs or demos started at the same moment never share a domain.

    Returns
    -------
    int
        A domain id in `DOMAIN_RANGE`.

    Raises
    ------
    RuntimeError
        If every domain in `DOMAIN_RANGE` is held.
    """
    os.makedirs(_LOCK_DIR, exist_ok=True)
    for domain_id in DOMAIN_RANGE:
        if domain_id in _held_locks:
            return domain_id
        fd = os.open(os.path.join(_LOCK_DIR, f"{domain_id}.lock"), os.O_CREAT | os.O_RDWR, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            continue
        _held_locks[domain_id] = fd
        return domain_id
    raise RuntimeError(f"all ROS domains {DOMAIN_RANGE.start}..{DOMAIN_RANGE.stop - 1} are in use")


def isolate_ros_environment(env: MutableMapping[str, str] | None = None) -> int:
    """Keep DDS on loopback, drop static peers and claim a domain in ``env``.

    ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` limits whom a participant discovers, not where its
    sockets listen: Fast DDS still binds 0.0.0.0 and eth0. `FASTDDS_PROFILE`, set as
    ``FASTRTPS_DEFAULT_PROFILES_FILE``, binds them to 127.0.0.1 (only rmw_fastrtps's own send-only
    sockets stay elsewhere; README, "DDS stays on this machine"). ``RMW_FASTRTPS_USE_QOS_FROM_XML``
    is removed: set, it makes rmw_fastrtps take QoS from XML, and the profile holds transports
    only, so the nodes keep the QoS they code.

    Parameters
    ----------
    env
        Environment to change; default ``os.environ`` (so child processes inherit it).

    Returns
    -------
    int
        The ROS domain id now set in ``ROS_DOMAIN_ID``.

    Raises
    ------
    FileNotFoundError
        If `FASTDDS_PROFILE` is missing (Fast DDS would fall back to binding every interface).
    """
    env = os.environ if env is None else env
    if not FASTDDS_PROFILE.is_file():
        raise FileNotFoundError(f"Fast DDS loopback profile missing: {FASTDDS_PROFILE}")
    env["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
    env.pop("ROS_STATIC_PEERS", None)
    env["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(FASTDDS_PROFILE)
    env.pop("RMW_FASTRTPS_USE_QOS_FROM_XML", None)
    domain_id = claim_domain_id()
    env["ROS_DOMAIN_ID"] = str(domain_id)
    return domain_id

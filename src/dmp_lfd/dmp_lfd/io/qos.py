"""Offered QoS profiles of a rosbag2 topic as ROS 2 Jazzy (rosbag2 0.26) records them.

Profiles follow ``rosbag2_storage/src/rosbag2_storage/qos.cpp`` (ros2/rosbag2, jazzy branch) as
it encodes them for metadata version 9: history, depth, reliability, durability, deadline
{sec, nsec}, lifespan, liveliness, liveliness_lease_duration, avoid_ros_namespace_conventions,
the policies by their ``rmw_qos_*_policy_to_str`` names. The values are what the ROS graph
reports for a remote publisher, as in real Jazzy bags: ``history: unknown`` (discovery does not
carry it), unset durations as infinite (9223372036 s 854775807 ns), ``liveliness: automatic``.

:func:`qos_yaml` is the text of ``serialize_rclcpp_qos_vector`` (version 9) that goes into MCAP
channel metadata and the sqlite3 ``topics`` table: a YAML list of profiles. It and
``metadata.yaml`` are styled like yaml-cpp's output (indented sequences, ``""``, ``~``, no final
newline), which :func:`yaml_cpp_text` produces.
"""

from __future__ import annotations

import yaml

__all__ = [
    "INFINITE_DURATION",
    "QOS_PRESETS",
    "qos_profile",
    "default_qos",
    "resolve_qos",
    "qos_yaml",
    "yaml_cpp_text",
]

#: RMW_DURATION_INFINITE as the graph reports an unset deadline, lifespan or lease duration.
INFINITE_DURATION = {"sec": 9223372036, "nsec": 854775807}


def qos_profile(
    reliability: str = "reliable",
    durability: str = "volatile",
    depth: int = 10,
    lifespan: dict | None = None,
    history: str = "unknown",
) -> dict:
    """One offered QoS profile in rosbag2's version-9 form.

    Parameters
    ----------
    reliability : {"reliable", "best_effort"}
    durability : {"volatile", "transient_local"}
    depth : int
        History depth of the publisher.
    lifespan : dict, optional
        ``{"sec", "nsec"}``; infinite by default.
    history : str
        ``"unknown"`` as the graph reports remote publishers, or ``"keep_last"``/``"keep_all"``.

    Returns
    -------
    dict
        The nine policies in ``qos.cpp``'s order.
    """
    return {
        "history": history,
        "depth": int(depth),
        "reliability": reliability,
        "durability": durability,
        "deadline": dict(INFINITE_DURATION),
        "lifespan": dict(lifespan or INFINITE_DURATION),
        "liveliness": "automatic",
        "liveliness_lease_duration": dict(INFINITE_DURATION),
        "avoid_ros_namespace_conventions": False,
    }


#: Named profiles for :meth:`~dmp_lfd.io.bag_writer.Rosbag2Writer.add_topic`: ``reliable``
#: (rclcpp's default, depth 10), ``sensor_data`` (best effort, depth 5, as
#: ``rmw_qos_profile_sensor_data``), ``transient_local`` (latched, depth 1, as tf2_ros's static
#: broadcaster), ``tf`` (tf2_ros's dynamic broadcaster, depth 100) and ``rosout`` (rcl's
#: ``/rosout`` publisher: latched, depth 1000, lifespan 10 s).
QOS_PRESETS = {
    "reliable": qos_profile(),
    "sensor_data": qos_profile("best_effort", depth=5),
    "transient_local": qos_profile(durability="transient_local", depth=1),
    "tf": qos_profile(depth=100),
    "rosout": qos_profile(
        durability="transient_local", depth=1000, lifespan={"sec": 10, "nsec": 0}
    ),
}
_QOS_KEYS = tuple(QOS_PRESETS["reliable"])
_SENSOR_TYPES = {
    "sensor_msgs/msg/Image",
    "sensor_msgs/msg/CompressedImage",
    "sensor_msgs/msg/CameraInfo",
    "sensor_msgs/msg/PointCloud2",
    "sensor_msgs/msg/LaserScan",
    "sensor_msgs/msg/Imu",
}


def default_qos(topic: str, msgtype: str) -> str:
    """The preset a real publisher of ``topic`` offers, as
    :meth:`~dmp_lfd.io.bag_writer.Rosbag2Writer.add_topic` uses.

    ``/tf_static`` -> ``transient_local``; ``/tf`` -> ``tf``; ``/rosout`` -> ``rosout``; camera,
    point-cloud, scan and IMU types -> ``sensor_data`` (best effort); everything else (joint
    states, service events, the project's topics) -> ``reliable``.
    """
    by_topic = {"/tf_static": "transient_local", "/tf": "tf", "/rosout": "rosout"}
    if topic in by_topic:
        return by_topic[topic]
    return "sensor_data" if msgtype in _SENSOR_TYPES else "reliable"


def resolve_qos(qos, topic: str, msgtype: str) -> list:
    """``qos`` (None, a preset name, a profile dict or a list of them, one per publisher) as a
    list of profile dicts.

    Raises
    ------
    ValueError
        An unknown preset name, or a profile without exactly the keys of :func:`qos_profile`.
    """
    if qos is None:
        qos = default_qos(topic, msgtype)
    items = qos if isinstance(qos, (list, tuple)) else [qos]
    profiles = []
    for item in items:
        if isinstance(item, str):
            if item not in QOS_PRESETS:
                raise ValueError(
                    f"{topic}: unknown QoS preset {item!r}, not {sorted(QOS_PRESETS)}"
                )
            item = QOS_PRESETS[item]
        if not isinstance(item, dict) or tuple(item) != _QOS_KEYS:
            raise ValueError(f"{topic}: a QoS profile needs exactly the keys {_QOS_KEYS}")
        profiles.append({k: dict(v) if isinstance(v, dict) else v for k, v in item.items()})
    return profiles


# -- YAML as yaml-cpp emits it --------------------------------------------------------------------


class _YamlCppDumper(yaml.SafeDumper):
    """yaml-cpp's block style: sequences indented under their key, ``""`` and ``~``."""

    def increase_indent(self, flow=False, indentless=False):
        return super().increase_indent(flow, False)


def _represent_str(dumper, value):
    if value == "":
        return dumper.represent_scalar("tag:yaml.org,2002:str", "", style='"')
    return dumper.represent_str(value)


_YamlCppDumper.add_representer(str, _represent_str)
_YamlCppDumper.add_representer(
    type(None), lambda dumper, _: dumper.represent_scalar("tag:yaml.org,2002:null", "~")
)


def yaml_cpp_text(data) -> str:
    """``data`` as yaml-cpp emits it (block style, keys in the given order, no final newline),
    the style of rosbag2's ``metadata.yaml`` and QoS text."""
    text = yaml.dump(
        data, Dumper=_YamlCppDumper, sort_keys=False, default_flow_style=False, width=1 << 16
    )
    return text.rstrip("\n")


def qos_yaml(profiles: list) -> str:
    """The QoS profiles as text, as ``serialize_rclcpp_qos_vector`` (version 9) writes them into
    MCAP channel metadata and the sqlite3 ``topics`` table: a YAML list of profiles."""
    return yaml_cpp_text(list(profiles))

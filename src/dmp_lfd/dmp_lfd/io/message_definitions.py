"""Message definitions and type hashes of a topic as ROS 2 Jazzy's rosbag2 (0.26) stores them.

- Definitions as ``rosbag2_cpp/src/rosbag2_cpp/message_definitions/
  local_message_definition_source.cpp`` (ros2/rosbag2, jazzy branch) builds them: the ``.msg``
  file text as installed (found through the ament index, resource ``rosidl_interfaces``), then
  for every dependency, depth first, in sorted order and once, a newline, 80 ``=``,
  ``MSG: <name as written>`` and its text. A service event type ``pkg/srv/Name_Event`` gets the
  delimiter ``SRV: pkg/srv/Name`` and the ``.srv`` text first, its dependencies after. Types
  without installed files fall back to the typestore's generated definition.
- RIHS01 type description hashes from the ``.json`` type descriptions rosidl installs next to
  the ``.msg`` files (what a publisher advertises); the typestore's ``hash_rihs01`` where there
  is none (rosbags 0.11.9 hashes ``char`` fields differently, e.g.
  ``service_msgs/msg/ServiceEventInfo``).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

__all__ = ["message_definition", "type_description_hash"]

# A field type at the start of a line ("pkg/Type[] name"), local_message_definition_source.cpp.
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_PRIMITIVES = {
    "bool", "byte", "char", "float32", "float64", "int8", "uint8",
    "int16", "uint16", "int32", "uint32", "int64", "uint64", "string",
}  # fmt: skip
_DELIMITER = "=" * 80 + "\n"
_EVENT_SUFFIX = "_Event"


def _interface_path(package: str, filename: str) -> Path | None:
    """Installed interface file ``filename`` of ``package`` (ament index ``rosidl_interfaces``)."""
    try:
        from ament_index_python.packages import get_resource

        listing, prefix = get_resource("rosidl_interfaces", package)
    except Exception:  # no ament index, or the package is not installed
        return None
    for line in listing.splitlines():
        if line and Path(line).name == filename:
            path = Path(prefix) / "share" / package / line
            return path if path.is_file() else None
    return None


def _split_type(name: str) -> tuple[str, str]:
    """(package, type) of ``pkg/Type`` or ``pkg/msg/Type``."""
    parts = name.split("/")
    if len(parts) < 2 or not all(re.fullmatch(r"[A-Za-z0-9_]+", p) for p in parts):
        raise ValueError(f"message type {name!r} is not 'package/[msg/]Type'")
    return parts[0], parts[-1]


def _dependencies(text: str, package: str) -> list:
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        name = match.group(1)
        if name not in _PRIMITIVES:
            found.add(name if "/" in name else f"{package}/{name}")
    return sorted(found)


def _append_dependencies(text: str, package: str, seen: set) -> str:
    """``text`` followed by its unseen dependencies, depth first (rosbag2's append_recursive)."""
    out = text
    for dep in _dependencies(text, package):
        if dep in seen:
            continue
        seen.add(dep)
        dep_package, dep_type = _split_type(dep)
        path = _interface_path(dep_package, dep_type + ".msg")
        if path is None:
            raise FileNotFoundError(dep)
        out += "\n" + _DELIMITER + f"MSG: {dep}\n"
        out += _append_dependencies(path.read_text(), dep_package, seen)
    return out


def _installed_definition(msgtype: str) -> str | None:
    package, name = _split_type(msgtype)
    try:
        if "/srv/" in msgtype and name.endswith(_EVENT_SUFFIX):
            service = msgtype[: -len(_EVENT_SUFFIX)]
            path = _interface_path(package, name[: -len(_EVENT_SUFFIX)] + ".srv")
            if path is None:
                return None
            head = _DELIMITER + f"SRV: {service}\n"
            return head + _append_dependencies(path.read_text(), package, {service})
        path = _interface_path(package, name + ".msg")
        return None if path is None else _append_dependencies(path.read_text(), package, set())
    except FileNotFoundError:  # a dependency is not installed
        return None


def message_definition(msgtype: str, typestore=None) -> tuple[str, str]:
    """The definition rosbag2 stores for ``msgtype``.

    Parameters
    ----------
    msgtype : str
        ``pkg/msg/Type``, or ``pkg/srv/Name_Event`` for a service-event topic.
    typestore : rosbags Typestore, optional
        Generates the definition of a type without installed ``.msg`` files.

    Returns
    -------
    encoding : str
        ``"ros2msg"``.
    text : str
        The concatenated definition (see the module docstring).

    Raises
    ------
    ValueError
        Neither installed files nor the typestore know the type.
    """
    text = _installed_definition(msgtype)
    if text is None:
        if typestore is None or msgtype not in typestore.fielddefs:
            raise ValueError(f"no message definition for {msgtype!r} (not installed, not typed)")
        text = typestore.generate_msgdef(msgtype, ros_version=2)[0]
    return "ros2msg", text


def type_description_hash(msgtype: str, typestore=None) -> str:
    """RIHS01 hash of ``msgtype``: rosidl's installed ``.json`` type description, else the
    typestore's ``hash_rihs01``.

    Raises
    ------
    ValueError
        Neither source knows the type.
    """
    package, name = _split_type(msgtype)
    is_event = "/srv/" in msgtype and name.endswith(_EVENT_SUFFIX)
    source = name[: -len(_EVENT_SUFFIX)] + ".srv" if is_event else name + ".msg"
    path = _interface_path(package, source)
    if path is not None and path.with_suffix(".json").is_file():
        for entry in json.loads(path.with_suffix(".json").read_text()).get("type_hashes", []):
            if entry.get("type_name") == msgtype:
                return entry["hash_string"]
    if typestore is not None and msgtype in typestore.fielddefs:
        return typestore.hash_rihs01(msgtype)
    raise ValueError(f"no type hash for {msgtype!r} (not installed, not typed)")

"""Build ROS messages with every field set to a distinct non-default value (for round-trip
tests)."""

import importlib
import itertools
import re

_counter = itertools.count(1)
_SEQUENCE = re.compile(r"^sequence<(.+?)(?:, \d+)?>$")
_ARRAY = re.compile(r"^(.+)\[(\d+)\]$")
_INTEGER_MAX = {
    "octet": 255,
    "uint8": 255,
    "int8": 127,
    "uint16": 65535,
    "int16": 32767,
    "uint32": 2**32 - 1,
    "int32": 2**31 - 1,
    "uint64": 2**63,
    "int64": 2**62,
    "char": 127,
    "byte": 255,
}


def _value(field_type: str):
    n = next(_counter)
    if m := _SEQUENCE.match(field_type):
        return [_value(m.group(1)) for _ in range(2)]
    if m := _ARRAY.match(field_type):
        return [_value(m.group(1)) for _ in range(int(m.group(2)))]
    if field_type in ("float", "double", "float32", "float64"):
        return n + 0.25
    if field_type in _INTEGER_MAX:
        return n % _INTEGER_MAX[field_type] or 1
    if field_type == "boolean":
        return True
    if field_type.startswith("string") or field_type.startswith("wstring"):
        return f"value_{n}"
    package, name = field_type.split("/")
    return filled(getattr(importlib.import_module(f"{package}.msg"), name))


def filled(message_type):
    """Return an instance of ``message_type`` whose every field, recursively, is set."""
    message = message_type()
    for field, field_type in message_type.get_fields_and_field_types().items():
        setattr(message, field, _value(field_type))
    return message

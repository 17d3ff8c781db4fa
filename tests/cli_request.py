"""What ``ros2 service call SERVICE TYPE "YAML"`` sends, built without ros2cli.

ros2cli parses the request argument with ``yaml.safe_load`` and copies it into a default request
field by field (``rosidl_runtime_py.set_message_fields``), refusing unknown fields; that package
is not among the PyPI wheels, so this module does the same for the tests: a request that works
here is one the real command line builds.
"""

import yaml


def set_message_fields(msg, values: dict) -> None:
    """Copy ``values`` into ``msg`` like ``rosidl_runtime_py.set_message_fields``.

    Raises
    ------
    AttributeError
        For a key that is not a field of the message (ros2cli refuses those too).
    """
    for name, value in values.items():
        if name not in msg.get_fields_and_field_types():
            raise AttributeError(f"{type(msg).__name__} has no field {name!r}")
        current = getattr(msg, name)
        if isinstance(value, dict):
            set_message_fields(current, value)
        else:
            setattr(msg, name, value)


def request_from_yaml(service_type, text: str):
    """The request ``ros2 service call`` builds from its YAML argument ``text``."""
    request = service_type.Request()
    set_message_fields(request, yaml.safe_load(text) or {})
    return request

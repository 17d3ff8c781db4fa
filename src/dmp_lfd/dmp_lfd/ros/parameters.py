"""Node parameters from the settings schema (:mod:`dmp_lfd.settings`): one declare/read pair.

:func:`declare_settings` declares every spec of a settings dataclass as a parameter of a node
(type and default, description with the unit, ``floating_point_range`` or ``integer_range``,
read-only flag, the choices as ``additional_constraints``) and returns the settings the
parameters hold; :func:`declare_arm_settings` declares the arm, then a node's settings whose
defaults depend on it. :func:`read_settings` reads them again (a parameter a node reads at each
use).
Both check the values against the specs (:func:`dmp_lfd.settings.validate`): ROS enforces the
ranges, not the choices. See :mod:`dmp_lfd.settings` for how empty arrays and None defaults
become parameters.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Mapping

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.node import Node
from rclpy.parameter import Parameter

from dmp_lfd.settings import Spec, setting, specs, validate

__all__ = [
    "ParameterValueError",
    "ArmSettings",
    "declare_settings",
    "declare_arm_settings",
    "read_settings",
    "descriptor",
    "parameter_type",
]

_TYPES = {
    bool: Parameter.Type.BOOL,
    int: Parameter.Type.INTEGER,
    float: Parameter.Type.DOUBLE,
    str: Parameter.Type.STRING,
    tuple[str, ...]: Parameter.Type.STRING_ARRAY,
    tuple[float, ...]: Parameter.Type.DOUBLE_ARRAY,
}


@dataclass
class ArmSettings:
    """The arm a node works on (``execute_node``, ``cartesian_controller``); declared first, as
    the node's other defaults (joints, posture, gripper widths) depend on it.

    Attributes
    ----------
    robot_description : str
        URDF/MJCF path or built-in robot name (``panda``, ``ur5e``) of the arm.
    end_effector_frame : str
        End-effector frame (the controlled frame).
    """

    robot_description: str = setting("panda")
    end_effector_frame: str = setting("tcp")


def parameter_type(s: Spec) -> Parameter.Type:
    """The ROS parameter type of a spec."""
    return _TYPES[s.type]


def descriptor(s: Spec) -> ParameterDescriptor:
    """The ParameterDescriptor of a spec: description with the unit, range, read-only flag."""
    d = ParameterDescriptor(description=s.text, read_only=s.read_only)
    limits = s.parameter_range
    if limits is not None and s.type is int:
        d.integer_range = [
            IntegerRange(from_value=int(limits[0]), to_value=int(limits[1]), step=1)
        ]
    elif limits is not None and s.type in (float, tuple[float, ...]):
        d.floating_point_range = [
            FloatingPointRange(from_value=float(limits[0]), to_value=float(limits[1]), step=0.0)
        ]
    if s.choices is not None:
        d.additional_constraints = "one of: " + ", ".join(str(c) for c in s.choices)
    return d


class ParameterValueError(ValueError):
    """A parameter's value is outside its spec (a choice ROS does not check); the message names
    the parameter. :func:`dmp_lfd.ros.run.run_node` reports it on one line and exits."""


def declare_settings(
    node: Node, settings: type, defaults: Mapping | None = None, exclude=(), prefix: str = ""
):
    """Declare every spec of ``settings`` as a parameter of ``node``; return the settings.

    Parameters
    ----------
    node : rclpy.node.Node
    settings : type
        A settings dataclass whose fields carry specs (:func:`dmp_lfd.settings.spec`).
    defaults : mapping, optional
        Field name -> default (a field value) replacing the spec's default, for defaults known
        only at run time (a built-in robot's joints).
    exclude : sequence of str
        Fields not declared (the node sets them otherwise); they keep their dataclass defaults.
    prefix : str
        Put before each parameter name (``"ik."``: ``ik.damping``).

    Returns
    -------
    object
        ``settings(...)`` with the parameters' values (overrides applied).

    Raises
    ------
    ParameterValueError
        A value outside its spec (a choice ROS does not check).
    ValueError
        An unknown name in ``defaults``.
    rclpy.exceptions.InvalidParameterValueException
        An override outside the parameter's range.

    Notes
    -----
    A name the node has declared already (a field two settings share, such as
    ``future_stamp_tolerance``) is read, not declared again.
    """
    declared = [s for s in specs(settings) if s.name not in exclude]
    defaults = dict(defaults or {})
    unknown = set(defaults) - {s.name for s in declared}
    if unknown:
        raise ValueError(f"defaults for no parameter of {settings.__name__}: {sorted(unknown)}")
    for s in declared:
        name = prefix + s.name
        if node.has_parameter(name):
            continue
        value = s.parameter_value(defaults.get(s.name, s.default))
        node.declare_parameter(name, parameter_type(s) if value is None else value, descriptor(s))
    return read_settings(node, settings, exclude=exclude, prefix=prefix)


def declare_arm_settings(
    node: Node, settings: type, robot_defaults: Callable[[ArmSettings], Mapping]
):
    """Declare :class:`ArmSettings`, then ``settings`` with the defaults the arm gives.

    Parameters
    ----------
    node : rclpy.node.Node
    settings : type
        The node's own settings dataclass, some of whose defaults depend on the arm.
    robot_defaults : callable
        ``ArmSettings -> {field name: default}`` (a built-in robot's joints, posture, gripper
        widths; empty for a robot description file).

    Returns
    -------
    tuple
        ``(ArmSettings, settings)`` with the parameters' values, as :func:`declare_settings`.
    """
    arm = declare_settings(node, ArmSettings)
    return arm, declare_settings(node, settings, defaults=robot_defaults(arm))


def read_settings(node: Node, settings: type, exclude=(), prefix: str = ""):
    """The settings ``node``'s parameters hold now (declared by :func:`declare_settings`).

    Raises
    ------
    ParameterValueError
        A value outside its spec (see :func:`dmp_lfd.settings.validate`).
    """
    values = {}
    for s in specs(settings):
        if s.name not in exclude:
            name = prefix + s.name
            values[s.name] = s.field_value(node.get_parameter_or(name, Parameter(name)).value)
    result = settings(**values)
    try:
        validate(result, exclude=exclude)
    except ValueError as err:
        raise ParameterValueError(f"{node.get_name()}: {err}") from None
    return result

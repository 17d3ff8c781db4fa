"""The parameter schema: each settings field says what it is, in one place.

A field of a settings dataclass carries its :class:`Spec` (description, unit, range, choices,
read-only-ness) in its metadata, made by :func:`spec`; :func:`setting` declares such a field in
one call (default first, then the arguments of :func:`spec`)::

    @dataclass
    class ExecutionSettings:
        goal_update_position: float = setting(0.001, "Goal change passed to the DMP", "m", 0, 0.1)
        symmetric_objects: tuple = setting((), "Objects symmetric about z", type=tuple[str, ...])

where the first is ``field(default=0.001, metadata=spec("Goal change ...", "m", 0, 0.1))``.

:func:`specs` lists a dataclass's specs in field order, :func:`validate` checks an instance
against them. The same specs are the nodes' ROS parameters (:mod:`dmp_lfd.ros.parameters`
declares each with its description and unit, range and read-only flag, and reads it back) and
``learn_cli``'s options. This module is ROS-free.

Types
-----
A spec's type is that of the field's default: ``bool``, ``int``, ``float``, ``str``, or a tuple of
``str`` or of ``float`` (``tuple[str, ...]``, ``tuple[float, ...]``); an empty or None default
names its type with ``type=``. Between a field and its parameter (:meth:`Spec.parameter_value`,
:meth:`Spec.field_value`):

- an empty string array is the parameter ``[""]`` (ROS cannot type an empty list), and empty
  strings are dropped from every string array read back; an empty float array is declared by
  type only;
- a None default with ``none=`` (a number below ``low``) is the parameter ``none``, and the
  parameter's range reaches down to it; any value below ``low`` reads as None;
- any other None default is a parameter declared by type only (unset), read back as None.

Units
-----
Numbers have a unit: SI symbols (``"m"``, ``"rad"``, ``"s"``, ``"Hz"``, ``"m/s"``), counts
(``"samples"``, ``"joints"``, ``"bytes"``), or ``"1"`` for a dimensionless number (a gain, a
factor, an index). :attr:`Spec.text` is the description with the unit in brackets, ``"1"`` and
``""`` left out.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

__all__ = ["Spec", "spec", "setting", "same_as", "specs", "spec_of", "validate", "SPEC_TYPES"]

_KEY = "dmp_lfd.settings.spec"

#: The types a spec may have.
SPEC_TYPES = (bool, int, float, str, tuple[str, ...], tuple[float, ...])
_NUMBERS = (int, float)
_ARRAYS = (tuple[str, ...], tuple[float, ...])


@dataclass(frozen=True)
class Spec:
    """What one settings field is: its parameter's name, default, type, text, unit and range.

    Attributes
    ----------
    name : str
        The field's (and the parameter's) name.
    default : object
        The field's default (None when the field has none, or when it is None).
    type : type
        One of :data:`SPEC_TYPES`.
    description : str
        What the value does, without the unit.
    unit : str
        See the module docstring; ``""`` for strings and booleans.
    low, high : float or None
        Inclusive range of a number (of each element of a float array); None = unbounded.
    choices : tuple or None
        The allowed values of a string.
    read_only : bool
        False when a node reads the value at each use, so a change applies at once.
    none : float or None
        The parameter value standing for a None field (see the module docstring).
    """

    name: str
    default: Any
    type: Any
    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple | None = None
    read_only: bool = True
    none: float | None = None

    @property
    def text(self) -> str:
        """The description with the unit in brackets (none for ``"1"`` and ``""``)."""
        return self.description if self.unit in ("", "1") else f"{self.description} [{self.unit}]"

    @property
    def is_number(self) -> bool:
        """An ``int`` or ``float`` spec."""
        return self.type in _NUMBERS

    @property
    def parameter_range(self) -> tuple[float, float] | None:
        """``(low, high)`` of the parameter (down to ``none`` when there is one), or None."""
        if self.low is None or self.high is None:
            return None
        return (self.low if self.none is None else min(self.none, self.low)), self.high

    def parameter_value(self, value: Any) -> Any:
        """The parameter value of a field value (None: declared by type only, unset)."""
        if value is None:
            return self.none
        if self.type == tuple[str, ...]:
            return [str(v) for v in value] or [""]
        if self.type == tuple[float, ...]:
            return [float(v) for v in value] or None
        return self.type(value)

    def field_value(self, value: Any) -> Any:
        """The field value of a parameter value (an unset parameter is None, or an empty tuple
        for an array whose default is not None)."""
        if value is None:
            return () if self.type in _ARRAYS and self.default is not None else None
        if self.type == tuple[str, ...]:
            return tuple(str(v) for v in value if v)
        if self.type == tuple[float, ...]:
            return tuple(float(v) for v in value)
        if self.none is not None and value < self.low:
            return None
        return self.type(value)

    def check(self, value: Any) -> None:
        """Raise ``ValueError`` naming the field when ``value`` is outside the spec.

        Raises
        ------
        ValueError
            A number outside ``low .. high`` (or not finite), a string not among ``choices``,
            None for a field whose default is not None.
        """
        if value is None:
            if self.default is None:
                return
            raise ValueError(f"{self.name} must not be None")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{self.name} = {value!r} is not one of {list(self.choices)}")
        if self.type == tuple[float, ...]:
            for v in value:
                self._check_number(v)
        elif self.is_number:
            self._check_number(value)

    def _check_number(self, value) -> None:
        lo = -math.inf if self.low is None else self.low
        hi = math.inf if self.high is None else self.high
        unit = "" if self.unit in ("", "1") else f" {self.unit}"
        if not (math.isfinite(float(value)) and lo <= float(value) <= hi):
            raise ValueError(f"{self.name} = {value}{unit} is outside [{lo}, {hi}]")
        if self.type is int and float(value) != int(value):
            raise ValueError(f"{self.name} = {value} is not an integer")


def spec(
    description: str,
    unit: str = "",
    low: float | None = None,
    high: float | None = None,
    *,
    choices=None,
    read_only: bool = True,
    none: float | None = None,
    type=None,
) -> dict:
    """The metadata of a settings field: ``field(default=..., metadata=spec(...))``, which
    :func:`setting` writes in one call.

    Parameters
    ----------
    description : str
        What the value does, without the unit.
    unit : str
        Unit of a number (``"1"`` when dimensionless); see the module docstring.
    low, high : float, optional
        Inclusive range of a number.
    choices : sequence, optional
        The allowed values of a string.
    read_only : bool
        False for a parameter a node reads at each use.
    none : float, optional
        For a field whose default is None: the parameter value that stands for None.
    type : type, optional
        One of :data:`SPEC_TYPES`; needed when the default is empty or None.

    Returns
    -------
    dict
        ``metadata`` for :func:`dataclasses.field`; :func:`specs` completes it with the field's
        name and default.
    """
    if (low is None) != (high is None):
        raise ValueError(f"{description!r}: give both low and high, or neither")
    if none is not None and (low is None or not none < low):
        raise ValueError(f"{description!r}: none must lie below low")
    return {
        _KEY: Spec(
            "",
            None,
            type,
            description,
            unit,
            low,
            high,
            tuple(choices) if choices is not None else None,
            read_only,
            none,
        )
    }


def setting(
    default: Any,
    description: str,
    unit: str = "",
    low: float | None = None,
    high: float | None = None,
    **spec_options,
):
    """A dataclass field with a default and a spec: the one way a settings field is declared.

    ``setting(default, description, ...)`` is ``field(default=default,
    metadata=spec(description, unit, low, high, **spec_options))``.

    Parameters
    ----------
    default : object
        The field's default: an immutable value (a number, string, tuple or None).
    description, unit, low, high
        As in :func:`spec`.
    **spec_options
        ``choices``, ``read_only``, ``none``, ``type`` of :func:`spec`.

    Returns
    -------
    dataclasses.Field
        The field, to assign to an annotated class attribute of a dataclass.

    Examples
    --------
    >>> @dataclass
    ... class Gains:
    ...     stiffness: float = setting(100.0, "Goal spring constant", "1/s^2", 0.0, 1e4)
    >>> spec_of(Gains, "stiffness").text
    'Goal spring constant [1/s^2]'
    """
    return dataclasses.field(
        default=default, metadata=spec(description, unit, low, high, **spec_options)
    )


def same_as(settings, name: str) -> dict:
    """The metadata of field ``name`` of another settings dataclass, for a field both share
    (one spec, one parameter): ``field(default=..., metadata=same_as(Other, "name"))``."""
    for f in dataclasses.fields(settings):
        if f.name == name and _KEY in f.metadata:
            return dict(f.metadata)
    raise KeyError(f"{name!r} is no specified field of {getattr(settings, '__name__', settings)}")


def _type_of(name: str, value: Any, given):
    if given is not None:
        kind = given
    elif isinstance(value, bool):
        kind = bool
    elif isinstance(value, (int, float, str)):
        kind = type(value)
    elif isinstance(value, (tuple, list)) and value and isinstance(value[0], (str, float)):
        kind = tuple[type(value[0]), ...]
    else:
        raise TypeError(f"{name}: give the type of the default {value!r} with spec(type=...)")
    if kind not in SPEC_TYPES:
        raise TypeError(f"{name}: type {kind} is none of {SPEC_TYPES}")
    return kind


def specs(settings) -> tuple[Spec, ...]:
    """The specs of a settings dataclass (or instance), in field order; fields without one are
    left out.

    Raises
    ------
    TypeError
        When a spec's type cannot be told from its default.
    """
    out = []
    for f in dataclasses.fields(settings):
        partial = f.metadata.get(_KEY)
        if partial is None:
            continue
        if f.default is not dataclasses.MISSING:
            default = f.default
        elif f.default_factory is not dataclasses.MISSING:
            default = f.default_factory()
        else:
            default = None
        kind = _type_of(f.name, default, partial.type)
        out.append(dataclasses.replace(partial, name=f.name, default=default, type=kind))
    return tuple(out)


def spec_of(settings, name: str) -> Spec:
    """The spec of field ``name`` of a settings dataclass (``KeyError`` when it has none)."""
    for s in specs(settings):
        if s.name == name:
            return s
    raise KeyError(f"{name!r} is no specified field of {getattr(settings, '__name__', settings)}")


def validate(settings, exclude=()) -> None:
    """Check every specified field of a settings instance against its spec.

    Parameters
    ----------
    settings : dataclass instance
    exclude : sequence of str
        Fields not to check.

    Raises
    ------
    ValueError
        Naming the first field outside its spec (see :meth:`Spec.check`).
    """
    for s in specs(settings):
        if s.name not in exclude:
            s.check(getattr(settings, s.name))

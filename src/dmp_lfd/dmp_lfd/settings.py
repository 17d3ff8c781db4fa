"""The parameter schema: each settings field says what it is, in one place.

A settings dataclass declares each field in one line with :func:`setting` (the default, the
range, then options) and describes it in the numpydoc ``Attributes`` section of its docstring,
the one place where a field's description and unit live::

    @dataclass
    class Approach:
        '''How the arm approaches an object.

        Attributes
        ----------
        speed : float
            [m/s] Approach speed; 0 = the demonstrated one.
        position_tolerance, angle_tolerance : float
            [m], [rad] The arm must be this close to the object to grasp it.
        objects : tuple of str
            Objects approached from above (e.g. ``can``).
        '''

        speed: float = setting(0.0, 0.0, 1.0, read_only=False)
        position_tolerance: float = setting(0.005, 0.0001, 0.1)
        angle_tolerance: float = setting(0.05, 0.001, 1.0)
        objects: tuple = setting((), type=tuple[str, ...])

A field made by :func:`setting` is ``field(default=..., metadata=spec(low, high, ...))``: its
:class:`Spec` holds the range, choices, read-only flag and type; :func:`specs` lists the specs of
a dataclass in field order, completed with each field's name and default and the description
and unit of its ``Attributes`` entry, and :func:`validate` checks an instance against them. The
same specs are the nodes' ROS parameters (:mod:`dmp_lfd.ros.parameters` declares each with its
description and unit, range and read-only flag, and reads it back) and ``learn_cli``'s options.
This module is ROS-free.

Attributes entries
------------------
An entry is a ``name : type`` line followed by its indented text; ``a, b : float`` gives several
fields one text. An entry of a base class serves its subclasses, and a field shared with another
class (:func:`same_as`, :func:`shared_setting`) keeps the other class's text.

- **Unit**: the text starts with the unit in square brackets (``[m] ...``); every number (an
  ``int``, a ``float``, a tuple of ``float``) has one, strings, booleans and string arrays have
  none. A grouped entry may start with one unit for all its names or with one per name, in
  order (``[m], [rad] ...``).
- **Description**: the rest of the text as one line, reST markup reduced to plain text
  (````x```` is ``x``; a role such as ``:func:`a.b``` is its name as written, ``:data:`~a.B```
  the last dotted part ``B``), the first letter capitalized and a final period dropped. A ROS
  user reads it in ``ros2 param describe``, the unit in brackets after it (:attr:`Spec.text`),
  so it says what ranges mean (``0 = off``), which error code a limit raises, and so on.

A field without an entry, a number without a unit, a unit on anything else and a unit list of the
wrong length raise ``ValueError`` naming the class and the field (when :func:`specs` first reads
the class).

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
SI symbols (``m``, ``rad``, ``s``, ``Hz``, ``m/s``), counts (``samples``, ``joints``, ``bytes``),
or ``1`` for a dimensionless number (a gain, a factor, an index). :attr:`Spec.text` is the
description with the unit in brackets, ``1`` left out.
"""

from __future__ import annotations

import dataclasses
import functools
import inspect
import math
import re
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Spec",
    "spec",
    "setting",
    "live_setting",
    "same_as",
    "shared_setting",
    "specs",
    "spec_of",
    "validate",
    "SPEC_TYPES",
]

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
        What the value does, without the unit: the field's Attributes entry (module docstring).
    unit : str
        The unit at the start of that entry (``"1"`` when dimensionless); ``""`` for strings,
        booleans and string arrays.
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

    def value_from_text(self, text: str) -> Any:
        """The field value written on a command line: an array comma-separated (empty items
        dropped), a boolean ``true`` or ``false``, otherwise the spec's type of ``text``.

        Raises
        ------
        ValueError
            Text that is not of the spec's type.
        """
        if self.type in _ARRAYS:
            item = str if self.type == tuple[str, ...] else float
            return tuple(item(v) for v in text.split(",") if v.strip())
        if self.type is bool:
            if text.lower() not in ("true", "false"):
                raise ValueError(f"{self.name} must be true or false, got {text!r}")
            return text.lower() == "true"
        return self.type(text)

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
    low: float | None = None,
    high: float | None = None,
    *,
    choices=None,
    read_only: bool = True,
    none: float | None = None,
    type=None,
) -> dict:
    """The metadata of a settings field: ``field(default=..., metadata=spec(...))``, which
    :func:`setting` writes in one call. The description and unit come from the class docstring
    (see the module docstring).

    Parameters
    ----------
    low, high : float, optional
        Inclusive range of a number (of each element of a float array).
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
        name, default, description and unit.

    Raises
    ------
    ValueError
        One of ``low``, ``high`` without the other, or ``none`` not below ``low``.
    TypeError
        A string for ``low`` or ``high``: a description or unit, which belong in the class
        docstring.
    """
    if isinstance(low, str) or isinstance(high, str):
        raise TypeError(
            f"spec() takes the range low .. high, not {low!r}, {high!r}: a field's description "
            "and unit are its Attributes entry in the class docstring"
        )
    if (low is None) != (high is None):
        raise ValueError(f"range {low} .. {high}: give both low and high, or neither")
    if none is not None and (low is None or not none < low):
        raise ValueError(f"none = {none} must lie below low = {low}")
    choices = tuple(choices) if choices is not None else None
    # No description yet (None): specs() reads it from the class docstring.
    return {_KEY: Spec("", None, type, None, "", low, high, choices, read_only, none)}


def setting(default: Any, low: float | None = None, high: float | None = None, **options):
    """A dataclass field with a default and a spec: the one way a settings field is declared,
    ``field(default=default, metadata=spec(low, high, **options))``; its description and unit
    are its entry in the class docstring's ``Attributes`` section.

    Parameters
    ----------
    default : object
        The field's default: an immutable value (a number, string, tuple or None).
    low, high, **options
        As in :func:`spec`: the range, then ``choices``, ``read_only``, ``none``, ``type``.

    Returns
    -------
    dataclasses.Field
        The field, to assign to an annotated class attribute of a dataclass.

    Examples
    --------
    >>> @dataclass
    ... class Gains:
    ...     '''Gains of a DMP.
    ...
    ...     Attributes
    ...     ----------
    ...     stiffness : float
    ...         [1/s^2] Spring constant of the goal attractor.
    ...     '''
    ...
    ...     stiffness: float = setting(100.0, 0.0, 1e4)
    >>> spec_of(Gains, "stiffness").text
    'Spring constant of the goal attractor [1/s^2]'
    """
    metadata = spec(low, high, **options)
    return dataclasses.field(default=default, metadata=metadata)


def live_setting(default: Any, low: float | None = None, high: float | None = None, **options):
    """:func:`setting` of a value a node reads at each use (a request's limits, a bag's
    sources): its parameter is not read-only, so a change applies to the next request."""
    return setting(default, low, high, read_only=False, **options)


def same_as(settings, name: str) -> dict:
    """The metadata of field ``name`` of another settings dataclass, for a field both share
    (one spec, one parameter, one text): ``field(default=..., metadata=same_as(Other, "name"))``.

    Raises
    ------
    KeyError
        When ``settings`` has no specified field ``name``.
    """
    return {_KEY: spec_of(settings, name)}


def shared_setting(settings, name: str):
    """A dataclass field that is field ``name`` of another settings dataclass (its default and
    :func:`same_as` spec), declared in one line."""
    return dataclasses.field(
        default=spec_of(settings, name).default, metadata=same_as(settings, name)
    )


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


_UNIT = re.compile(r"\[([^\[\]]+)\]\s*")
_NUMBER = re.compile(r"[-+]?[0-9.]+(e[-+]?[0-9]+)?")
_MARKUP = re.compile(
    r":[\w.+-]+(?::[\w.+-]+)*:`(?P<role>[^`]+)`"
    r"|``(?P<literal>.+?)``"
    r"|`(?P<reference>[^`]+)`_{0,2}"
    r"|(?<![\w*])(?P<stars>\*\*?)(?=\S)(?P<emphasis>.+?)(?<=\S)(?P=stars)(?![\w*])"
)


def _is_underline(line: str) -> bool:
    return len(line.strip()) >= 3 and set(line.strip()) == {"-"}


def _section(doc: str, title: str) -> list[str]:
    """The lines of the numpydoc section ``title`` of ``doc``, between its underline and the
    next section's title."""
    lines = inspect.cleandoc(doc).splitlines()
    for i in range(len(lines) - 1):
        if lines[i].strip() == title and _is_underline(lines[i + 1]):
            body = lines[i + 2 :]
            for j in range(len(body) - 1):
                if body[j][:1].strip() and _is_underline(body[j + 1]):
                    return body[:j]
            return body
    return []


def _entries(section: list[str]) -> list[tuple[tuple[str, ...], str]]:
    """``(names, text)`` of each ``names : type`` line and its indented text (one line)."""
    entries = []
    for line in section:
        if line[:1].strip():
            names = line.partition(":")[0].split(",")
            entries.append((tuple(n.strip() for n in names), []))
        elif entries and line.strip():
            entries[-1][1].append(line.strip())
    return [(names, " ".join(text)) for names, text in entries]


def _leading_units(text: str) -> tuple[tuple[str, ...], str]:
    """The units in brackets at the start of ``text`` (``[m], [rad] ...``) and the rest."""
    units = []
    while match := _UNIT.match(text):
        units.append(match.group(1).strip())
        text = text[match.end() :]
        if not (text.startswith(",") and _UNIT.match(text[1:].lstrip())):
            break
        text = text[1:].lstrip()
    return tuple(units), text.strip()


def _plain_markup(match: re.Match) -> str:
    """The plain text of one piece of reST markup (a literal in single quotes unless it is a
    number; a role shows its title, or the last dotted part of a ``~`` target)."""
    if match["literal"] is not None:
        literal = match["literal"]
        return literal if _NUMBER.fullmatch(literal) else f"'{literal}'"
    if match["emphasis"] is not None:
        return match["emphasis"]
    target = (match["role"] or match["reference"]).strip()
    if target.endswith(">") and "<" in target:
        return target[: target.rindex("<")].strip()
    return target[1:].rsplit(".", 1)[-1] if target.startswith("~") else target


def _description(text: str) -> str:
    """``text`` as plain text, first letter capitalized (not that of a literal), a final period
    dropped (not that of an abbreviation)."""
    plain = _MARKUP.sub(_plain_markup, text).strip()
    if plain.endswith(".") and not plain.endswith(("..", "e.g.", "i.e.", "etc.")):
        plain = plain[:-1]
    return plain[:1].upper() + plain[1:]


@functools.cache
def _attribute_texts(cls: type) -> dict[str, tuple[str, str]]:
    """``{name: (unit, description)}`` of the Attributes section of ``cls``'s own docstring
    (unit ``""`` when the text starts with none), by the rules of the module docstring.

    A small parser of its own: numpydoc is not installed in the workspace (nor a dependency of
    any package), and its parser would still leave the units and the markup to take apart.

    Raises
    ------
    ValueError
        A grouped entry with a unit list whose length is neither 1 nor that of its names, or a
        text that goes on after its units with something other than a word (``[m/s], the``).
    """
    texts = {}
    for names, text in _entries(_section(cls.__dict__.get("__doc__") or "", "Attributes")):
        units, rest = _leading_units(text)
        if len(units) > 1 and len(units) != len(names):
            raise ValueError(
                f"{cls.__name__}.{', '.join(names)}: {len(units)} units {list(units)} for "
                f"{len(names)} names in the Attributes entry"
            )
        if units and not rest[:1].isalnum() and not rest.startswith("``"):
            raise ValueError(
                f"{cls.__name__}.{', '.join(names)}: the text after the units {list(units)} "
                f"starts with {rest[:1]!r}, not a word"
            )
        for i, name in enumerate(names):
            texts[name] = (units[i] if len(units) > 1 else "".join(units), _description(rest))
    return texts


def _unit_and_description(cls: type, name: str, partial: Spec) -> tuple[str, str]:
    """The unit and description of field ``name``: those of the other class's spec for a field
    made by :func:`same_as`, or its Attributes entry in the docstring of ``cls`` or of a base
    class."""
    if partial.description is not None:
        return partial.unit, partial.description
    for owner in cls.__mro__:
        if name in _attribute_texts(owner):
            return _attribute_texts(owner)[name]
    raise ValueError(
        f"{cls.__name__}.{name} has no entry in the Attributes section of the class docstring"
    )


def specs(settings) -> tuple[Spec, ...]:
    """The specs of a settings dataclass (or instance), in field order; fields without one are
    left out. The class docstring is read once.

    Raises
    ------
    TypeError
        When a spec's type cannot be told from its default.
    ValueError
        Naming the class and the field: a field without an Attributes entry, a number without a
        unit, a unit on anything else, a unit list of the wrong length.
    """
    return _class_specs(settings if isinstance(settings, type) else type(settings))


@functools.cache
def _class_specs(cls: type) -> tuple[Spec, ...]:
    out = []
    for f in dataclasses.fields(cls):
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
        unit, description = _unit_and_description(cls, f.name, partial)
        number = kind in _NUMBERS or kind == tuple[float, ...]
        if number and not unit:
            raise ValueError(
                f"{cls.__name__}.{f.name} is a number without a unit: start its Attributes "
                "entry with it in brackets ('[1]' when dimensionless)"
            )
        if unit and not number:
            raise ValueError(f"{cls.__name__}.{f.name} is no number, so has no unit [{unit}]")
        out.append(
            dataclasses.replace(
                partial,
                name=f.name,
                default=default,
                type=kind,
                description=description,
                unit=unit,
            )
        )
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

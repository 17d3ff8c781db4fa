"""The parameter schema without ROS: every settings field has its spec, described in its class
docstring; validate enforces it."""

import dataclasses
import importlib
import math
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from dmp_lfd.execution import TIME_SCALE_RANGE, ExecuteErrorCode, ExecutionError, ExecutionSettings
from dmp_lfd.execution.control_loop import LoopSettings
from dmp_lfd.io.sources import DemonstrationSources
from dmp_lfd.kinematics.ik import IKSettings
from dmp_lfd.learn_cli import _parser
from dmp_lfd.learning.parameters import (
    DEMONSTRATION_LIMIT_NAMES,
    DmpSettings,
    LearningLimits,
    SegmentationParameters,
)
from dmp_lfd.settings import (
    SPEC_TYPES,
    Spec,
    same_as,
    setting,
    shared_setting,
    spec,
    spec_of,
    specs,
    validate,
)

SETTINGS = (
    ExecutionSettings,
    LoopSettings,
    IKSettings,
    SegmentationParameters,
    LearningLimits,
    DmpSettings,
    DemonstrationSources,
)
#: Fields that are no number, bool or string (nor an array of them) and need no spec.
WITHOUT_SPEC = {"LearningLimits.model_directories"}


@pytest.mark.parametrize("cls", SETTINGS, ids=lambda c: c.__name__)
def test_every_field_has_a_spec(cls):
    named = {s.name for s in specs(cls)}
    missing = [
        f.name
        for f in dataclasses.fields(cls)
        if f.name not in named and f"{cls.__name__}.{f.name}" not in WITHOUT_SPEC
    ]
    assert not missing, f"{cls.__name__} fields without a spec: {missing}"


@pytest.mark.parametrize("cls", SETTINGS, ids=lambda c: c.__name__)
def test_every_spec_has_description_unit_and_a_range_holding_its_default(cls):
    validate(cls())
    for s in specs(cls):
        assert s.description and s.description[0].isupper(), s
        assert s.type in SPEC_TYPES
        assert s.default == getattr(cls(), s.name)
        if s.is_number or s.type == tuple[float, ...]:
            assert s.unit, f"{cls.__name__}.{s.name} is a number without a unit ('1' if none)"
        if s.is_number:
            assert s.low is not None and s.high is not None, f"{s.name} has no range"
        if s.unit not in ("", "1"):
            assert s.text.endswith(f"[{s.unit}]")
        s.check(s.default)  # the default lies in the range


@pytest.mark.parametrize("cls", SETTINGS, ids=lambda c: c.__name__)
def test_validate_enforces_every_range(cls):
    for s in (s for s in specs(cls) if s.low is not None):
        for inside in (s.low, s.high):
            validate(dataclasses.replace(cls(), **{s.name: s.type(inside)}))
        step = 1 if s.type is int else max(abs(s.high - s.low) * 1e-6, 1e-12)
        for outside in (s.low - step, s.high + step, math.nan, math.inf):
            if s.type is int and not math.isfinite(outside):
                continue
            with pytest.raises(ValueError, match=s.name):
                validate(dataclasses.replace(cls(), **{s.name: s.type(outside)}))


def test_the_settings_own_validate_methods_use_the_specs():
    with pytest.raises(ValueError, match="min_segment_duration"):
        SegmentationParameters(min_segment_duration=-1.0).validate()
    with pytest.raises(ValueError, match="roll_axis"):
        SegmentationParameters(roll_axis=3).validate()
    with pytest.raises(ValueError, match="object_timeout"):
        ExecutionSettings(object_timeout=0.0).validate()
    for scale in (TIME_SCALE_RANGE[0] / 2, TIME_SCALE_RANGE[1] * 2, math.nan):
        with pytest.raises(ExecutionError) as info:
            ExecutionSettings(time_scale=scale).validate()
        assert info.value.code == ExecuteErrorCode.INVALID_TIME_SCALE


def test_choices_and_integers():
    with pytest.raises(ValueError, match="formulation"):
        validate(DmpSettings(formulation="quadratic"))
    with pytest.raises(ValueError, match="finger_axis"):
        validate(ExecutionSettings(finger_axis=3))
    with pytest.raises(ValueError, match="n_basis .* not an integer"):
        validate(DmpSettings(n_basis=2.5))


def test_loop_and_execution_share_one_future_stamp_tolerance():
    assert spec_of(LoopSettings, "future_stamp_tolerance") == spec_of(
        ExecutionSettings, "future_stamp_tolerance"
    )
    assert LoopSettings().future_stamp_tolerance == ExecutionSettings().future_stamp_tolerance
    assert same_as(LoopSettings, "control_rate") == {
        key: spec_of(LoopSettings, "control_rate")
        for key in dataclasses.fields(LoopSettings)[0].metadata
    }

    @dataclass
    class Shared:
        """No entry: the shared fields keep the texts of LoopSettings."""

        control_rate: float = field(default=100.0, metadata=same_as(LoopSettings, "control_rate"))
        feedback_rate: float = shared_setting(LoopSettings, "feedback_rate")

    rate, feedback = specs(Shared)
    assert rate == dataclasses.replace(spec_of(LoopSettings, "control_rate"), default=100.0)
    assert feedback == spec_of(LoopSettings, "feedback_rate") and Shared().feedback_rate == 20.0
    with pytest.raises(KeyError, match="no_such_field"):
        same_as(LoopSettings, "no_such_field")


@dataclass
class _Example:
    """A settings class of the tests.

    Attributes
    ----------
    names : tuple of str
        Names.
    gain : float or None
        [1/s] A gain; -1 = automatic.
    paths : tuple of str or None
        Paths.
    posture : tuple of float
        [rad] Posture.
    unspecified : int
        Not a setting, so needs no unit.
    """

    names: tuple = setting((), type=tuple[str, ...])
    gain: float | None = setting(None, 0.0, 10.0, none=-1.0, type=float)
    paths: tuple | None = setting(None, type=tuple[str, ...])
    posture: tuple = setting((0.5, 0.25))
    unspecified: int = 3


def test_parameter_values_of_empty_arrays_and_none():
    names, gain, paths, posture = specs(_Example)
    assert [s.name for s in specs(_Example)] == ["names", "gain", "paths", "posture"]
    assert names.parameter_value(()) == [""] and names.field_value(["", "a", ""]) == ("a",)
    assert gain.parameter_value(None) == -1.0 and gain.parameter_range == (-1.0, 10.0)
    assert gain.field_value(-1.0) is None and gain.field_value(-0.5) is None
    assert gain.field_value(0.0) == 0.0 and gain.field_value(2) == 2.0
    assert paths.parameter_value(None) is None and paths.field_value(None) is None
    assert posture.type == tuple[float, ...] and posture.field_value([1, 2]) == (1.0, 2.0)
    assert posture.parameter_value(()) is None and posture.field_value(None) == ()
    validate(_Example())
    with pytest.raises(ValueError, match="gain"):
        validate(_Example(gain=-0.5))


def test_a_spec_needs_its_type_when_the_default_does_not_tell():
    @dataclass
    class Bad:
        """A tuple default that does not tell its type.

        Attributes
        ----------
        names : tuple of str
            Names.
        """

        names: tuple = setting(())

    with pytest.raises(TypeError, match="names"):
        specs(Bad)
    with pytest.raises(ValueError, match="low and high"):
        spec(0.0)
    with pytest.raises(ValueError, match="below low"):
        spec(0.0, 1.0, none=0.5)
    with pytest.raises(TypeError):
        spec(0.0, 1.0, 2.0)


def test_spec_text_carries_the_unit():
    s = Spec("x", 1.0, float, "Distance; 0 = off", "m", 0.0, 1.0)
    assert s.text == "Distance; 0 = off [m]"
    assert Spec("x", 1.0, float, "A gain", "1").text == "A gain"


@dataclass
class _Described:
    """Docstring forms the parser reads.

    Parameters
    ----------
    ignored : float
        [m] Another section is not read.

    Attributes
    ----------
    reach, turn : float
        [m], [rad] How far the arm may
        move (``0`` = not at all).
    width, depth : float
        [m] Size of the :class:`~dmp_lfd.kinematics.robots.Gripper` box, see
        :func:`dmp_lfd.kinematics.ik.damped_step` and `the guide <https://example.org>`_.
    frame : str
        **Frame** of *every* pose, e.g. ``tool0``.
    speed : float
        [m/s] speed in [0, 1], 2 * x + 1.

    Notes
    -----
    frame : str
        [s] A later section is not read either.
    """

    reach: float = setting(0.5, 0.0, 1.0)
    turn: float = setting(0.1, 0.0, 3.0)
    width: float = setting(0.08, 0.0, 0.2)
    depth: float = setting(0.02, 0.0, 0.2)
    frame: str = setting("tcp")
    speed: float = setting(0.1, 0.0, 1.0)


@dataclass
class _SubDescribed(_Described):
    """A subclass whose docstring describes only its own field.

    Attributes
    ----------
    extra : int
        [samples] One more.
    """

    extra: int = setting(3, 0, 10)


def test_the_attributes_section_gives_description_and_unit():
    reach, turn, width, depth, frame, speed = specs(_Described)
    assert (reach.unit, turn.unit) == ("m", "rad")
    assert reach.description == turn.description == "How far the arm may move (0 = not at all)"
    assert (width.unit, depth.unit) == ("m", "m") and width.description == depth.description
    assert width.description == (
        "Size of the Gripper box, see dmp_lfd.kinematics.ik.damped_step and the guide"
    )
    assert (frame.unit, frame.description) == ("", "Frame of every pose, e.g. 'tool0'")
    assert speed.text == "Speed in [0, 1], 2 * x + 1 [m/s]"
    assert specs(_SubDescribed)[:6] == specs(_Described)
    assert spec_of(_SubDescribed, "extra").text == "One more [samples]"
    assert specs(_Described) is specs(_Described())  # read once per class


def _described_class(entry: str, gap: dataclasses.Field):
    """A settings class with one Attributes entry (its lines indented by 4) and a field ``gap``."""
    doc = "A class.\n\nAttributes\n----------\n" + entry
    return dataclasses.make_dataclass("Broken", [("gap", float, gap)], namespace={"__doc__": doc})


@pytest.mark.parametrize(
    "entry, gap, message",
    [
        ("other : float\n    [m] Not this field.\n", setting(0.1, 0.0, 1.0), "gap has no entry"),
        ("gap : float\n    A gap.\n", setting(0.1, 0.0, 1.0), "gap is a number without a unit"),
        ("gap : str\n    [m] A name.\n", setting("a"), "gap is no number"),
        ("gap, far : float\n    [m], [s], [1] Gaps.\n", setting(0.1), "gap, far: 3 units"),
    ],
    ids=["no entry", "no unit", "unit on a string", "unit list length"],
)
def test_a_docstring_that_does_not_describe_a_field_is_refused(entry, gap, message):
    with pytest.raises(ValueError, match=f"Broken.{message}"):
        specs(_described_class(entry, gap))


def test_a_description_or_unit_in_the_declaration_is_refused():
    """The docstring is the one place of a field's text: the declaration holds only its range."""
    with pytest.raises(TypeError, match="Attributes entry"):
        setting(2.0, "Rate", "Hz")
    with pytest.raises(TypeError, match="Attributes entry"):
        spec("Mode", choices=("a", "b"))
    with pytest.raises(TypeError):
        setting(2.0, "Rate", "Hz", 1.0, 10.0, read_only=False)


def _settings_modules():
    """The modules of the tree that declare settings fields."""
    src = Path(__file__).resolve().parents[2]
    for path in sorted(src.glob("*/*/**/*.py")):
        package_root = path.relative_to(src).parts[0]
        text = path.read_text()
        if "test" not in path.parts[2:] and any(
            word in text for word in ("setting(", "same_as(", "shared_setting(")
        ):
            yield ".".join(path.relative_to(src / package_root).with_suffix("").parts)


def _settings_classes():
    found = []
    for name in _settings_modules():
        try:
            module = importlib.import_module(name)
        except ModuleNotFoundError as missing:  # an optional dependency, not our own module
            if missing.name.split(".")[0] in ("dmp_core", "dmp_lfd", "sim_bridge", "lfd_msgs"):
                raise
            continue
        for value in vars(module).values():
            if (
                isinstance(value, type)
                and dataclasses.is_dataclass(value)
                and value.__module__ == name
                and any(dataclasses.fields(value))
            ):
                found.append(value)
    return found


def test_every_settings_class_in_the_tree_describes_every_field():
    classes = _settings_classes()
    assert set(SETTINGS) <= set(classes)
    for cls in classes:
        described = specs(cls)  # ValueError naming the class and field when an entry is missing
        for s in described:
            assert s.description and s.description[0].isupper(), s
            assert not s.description.endswith("."), s
            is_number = s.is_number or s.type == tuple[float, ...]
            assert bool(s.unit) == is_number, s


def test_learn_cli_options_are_the_specs():
    """learn_cli: an option per segmentation and DMP spec and per demonstration limit."""
    actions = {a.dest: a for a in _parser(False)._actions}
    wanted = [
        *specs(SegmentationParameters),
        *specs(DmpSettings),
        *(s for s in specs(LearningLimits) if s.name in DEMONSTRATION_LIMIT_NAMES),
    ]
    for s in wanted:
        action = actions[s.name]
        assert action.default == s.default, s.name
        if s.type is bool:
            assert action.option_strings == ["--no-" + s.name.replace("_", "-")]
        else:
            assert action.option_strings == ["--" + s.name.replace("_", "-")]
            assert action.type is s.type and action.choices == s.choices
    args = _parser(False).parse_args(
        [
            "bag",
            "--out",
            "o",
            "--roll-axis",
            "0",
            "--no-put-back-reference",
            "--n-basis",
            "12",
            "--max-joints",
            "7",
        ]
    )
    assert (args.roll_axis, args.put_back_reference, args.n_basis, args.max_joints) == (
        0,
        False,
        12,
        7,
    )


@dataclass
class _Literals:
    """Literals and abbreviations in descriptions.

    Attributes
    ----------
    policy : str
        ``preempt`` the old goal or ``reject`` the new one.
    frame : str
        Frame of the tool, e.g.
    """

    policy: str = setting("preempt")
    frame: str = setting("tcp")


def test_a_word_literal_is_quoted_and_not_capitalized_and_an_abbreviation_keeps_its_period():
    policy, frame = specs(_Literals)
    assert policy.description == "'preempt' the old goal or 'reject' the new one"
    assert frame.description == "Frame of the tool, e.g."


@dataclass
class _StrayComma:
    """A unit followed by a comma.

    Attributes
    ----------
    speed : float
        [m/s], the speed.
    """

    speed: float = setting(0.1, 0.0, 1.0)


def test_a_text_that_goes_on_after_its_unit_with_a_comma_is_refused():
    with pytest.raises(ValueError, match=r"_StrayComma.speed: the text after the units"):
        specs(_StrayComma)


def test_a_value_written_on_a_command_line_is_read_by_its_spec():
    policy, frame = specs(_Literals)
    assert policy.value_from_text("reject") == "reject"
    names = Spec("objects", (), tuple[str, ...], "Objects")
    assert (
        names.value_from_text("box,tray,") == ("box", "tray") and names.value_from_text("") == ()
    )
    gains = Spec("gains", (), tuple[float, ...], "Gains", "1")
    assert gains.value_from_text("1, 2.5") == (1.0, 2.5)
    flag = Spec("fast", False, bool, "Fast")
    assert flag.value_from_text("True") is True and flag.value_from_text("false") is False
    with pytest.raises(ValueError, match="true or false"):
        flag.value_from_text("yes")
    with pytest.raises(ValueError):
        Spec("rate", 1.0, float, "Rate", "Hz").value_from_text("fast")

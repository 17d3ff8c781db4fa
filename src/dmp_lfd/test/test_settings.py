"""The parameter schema without ROS: every settings field has its spec, validate enforces it."""

import dataclasses
import math
from dataclasses import dataclass, field

import pytest

from dmp_lfd.execution import TIME_SCALE_RANGE, ExecuteErrorCode, ExecutionError, ExecutionSettings
from dmp_lfd.execution.control_loop import LoopSettings
from dmp_lfd.kinematics.ik import IKSettings
from dmp_lfd.learn_cli import _parser
from dmp_lfd.learning.parameters import (
    DEMONSTRATION_LIMIT_NAMES,
    DmpSettings,
    LearningLimits,
    SegmentationParameters,
)
from dmp_lfd.settings import SPEC_TYPES, Spec, same_as, spec, spec_of, specs, validate

SETTINGS = (
    ExecutionSettings,
    LoopSettings,
    IKSettings,
    SegmentationParameters,
    LearningLimits,
    DmpSettings,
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
    assert same_as(LoopSettings, "control_rate") == dict(
        dataclasses.fields(LoopSettings)[0].metadata
    )


@dataclass
class _Example:
    names: tuple = field(default=(), metadata=spec("Names", type=tuple[str, ...]))
    gain: float | None = field(
        default=None,
        metadata=spec("A gain; -1 = automatic", "1/s", 0.0, 10.0, none=-1.0, type=float),
    )
    paths: tuple | None = field(default=None, metadata=spec("Paths", type=tuple[str, ...]))
    posture: tuple = field(default=(0.5, 0.25), metadata=spec("Posture", "rad"))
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
        names: tuple = field(default=(), metadata=spec("Names"))

    with pytest.raises(TypeError, match="names"):
        specs(Bad)
    with pytest.raises(ValueError, match="low and high"):
        spec("Half a range", "m", 0.0)
    with pytest.raises(ValueError, match="below low"):
        spec("A sentinel inside the range", "m", 0.0, 1.0, none=0.5)


def test_spec_text_carries_the_unit():
    s = Spec("x", 1.0, float, "Distance; 0 = off", "m", 0.0, 1.0)
    assert s.text == "Distance; 0 = off [m]"
    assert Spec("x", 1.0, float, "A gain", "1").text == "A gain"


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

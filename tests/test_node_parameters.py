"""Parameters of the learning and execution nodes reach the code they tune (in-process nodes)."""

from dataclasses import fields

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")

from rclpy.parameter import Parameter  # noqa: E402

from dmp_lfd.execution import ExecutionSettings  # noqa: E402
from dmp_lfd.ros.execute_node import ExecuteNode  # noqa: E402
from dmp_lfd.ros.learn_node import LearnNode  # noqa: E402


def test_every_execution_setting_is_a_declared_parameter(context):
    """Every number of ExecutionSettings (but the per-goal time scale) can be set by name."""
    node = ExecuteNode(
        context=context,
        parameter_overrides=[
            Parameter("phase_stop_gain", Parameter.Type.DOUBLE, 50.0),
            Parameter("descent_slope", Parameter.Type.DOUBLE, 2.5),
        ],
    )
    try:
        numbers = {f.name for f in fields(ExecutionSettings) if f.type in (float, "float")}
        assert len(numbers) >= 19
        missing = sorted(n for n in numbers - {"time_scale"} if not node.has_parameter(n))
        assert not missing, f"not declared: {missing}"
        assert node.settings_template.phase_stop_gain == 50.0
        assert node.settings_template.descent_slope == 2.5
        assert (
            node.settings_template.goal_angle_tolerance == ExecutionSettings().goal_angle_tolerance
        )
    finally:
        node.destroy_node()


def test_learn_node_passes_roll_axis_put_back_reference_and_rotation_end_events(context):
    node = LearnNode(
        context=context,
        parameter_overrides=[
            Parameter("put_back_reference", Parameter.Type.BOOL, False),
            Parameter("roll_axis", Parameter.Type.INTEGER, 0),
            Parameter("rotation_end_events", Parameter.Type.BOOL, False),
        ],
    )
    try:
        params = node._settings()[0]
        assert params.put_back_reference is False and params.roll_axis == 0
        assert params.rotation_end_events is False
    finally:
        node.destroy_node()

"""Each node's parameters are its settings dataclasses' specs, and the parameters users know.

``PARAMETERS`` is every node's parameter table (type, default, read-only, range) as it was before
the schema (:mod:`dmp_lfd.settings`) replaced the hand-written declarations, plus the two
parameters added since (``max_tick_gap``, ``watchdog_period``): a change to a name, default,
type or range fails here.
"""

import array
from dataclasses import dataclass

import pytest

rclpy = pytest.importorskip("rclpy")
pytest.importorskip("lfd_msgs")

from rcl_interfaces.msg import ParameterType  # noqa: E402
from rclpy.exceptions import InvalidParameterValueException  # noqa: E402
from rclpy.parameter import Parameter  # noqa: E402

from dmp_lfd.execution import ExecutionSettings  # noqa: E402
from dmp_lfd.execution.control_loop import LoopSettings  # noqa: E402
from dmp_lfd.io.sources import DemonstrationSources  # noqa: E402
from dmp_lfd.kinematics.ik import IKSettings  # noqa: E402
from dmp_lfd.learning.parameters import (
    DmpSettings,
    LearningLimits,  # noqa: E402
    SegmentationParameters,
)
from dmp_lfd.ros.cartesian_controller_node import (
    CartesianControllerNode,  # noqa: E402
    ControllerSettings,
)
from dmp_lfd.ros.execute_node import (
    UNDECLARED_EXECUTION_SETTINGS,
    ExecuteNode,  # noqa: E402
    ExecuteNodeSettings,
)
from dmp_lfd.ros.learn_node import LearnNode, LearnNodeSettings  # noqa: E402
from dmp_lfd.ros.parameters import (
    ArmSettings,
    declare_settings,
    descriptor,  # noqa: E402
    parameter_type,
    read_settings,
)
from dmp_lfd.settings import setting, specs  # noqa: E402
from sim_bridge.sim_node import SimNode, SimNodeSettings  # noqa: E402
from sim_bridge.track_object_node import TrackObjectNode, TrackObjectSettings  # noqa: E402
from sim_bridge.tracking import TrackerConfig  # noqa: E402

B, INT, D, S = (
    ParameterType.PARAMETER_BOOL,
    ParameterType.PARAMETER_INTEGER,
    ParameterType.PARAMETER_DOUBLE,
    ParameterType.PARAMETER_STRING,
)
SA, DA = ParameterType.PARAMETER_STRING_ARRAY, ParameterType.PARAMETER_DOUBLE_ARRAY
#: rclpy's own parameters, on every node.
BUILTIN = {"use_sim_time", "start_type_description_service"}
PANDA_JOINTS = [f"joint{i}" for i in range(1, 8)]

#: name -> (type, default, read_only, (low, high) or None), at the default robot (panda).
PARAMETERS = {
    "execute_dmp_lfd": {
        "arrival_angle_tolerance": (D, 0.05, True, (0.001, 1.0)),
        "arrival_position_tolerance": (D, 0.006, True, (0.0001, 0.1)),
        "carried_height": (D, 0.03, True, (0.0, 1.0)),
        "control_rate": (D, 500.0, True, (10.0, 2000.0)),
        "departure_distance": (D, 0.05, True, (0.0, 1.0)),
        "descent_slope": (D, 8.0, True, (0.0, 100.0)),
        "descent_tolerance": (D, 0.003, True, (0.0, 0.1)),
        "end_effector_frame": (S, "tcp", True, None),
        "feedback_rate": (D, 20.0, True, (0.1, 500.0)),
        "finger_axis": (INT, 1, True, (0, 2)),
        "frame_id": (S, "world", True, None),
        "future_stamp_tolerance": (D, 0.2, True, (0.0, 10.0)),
        "goal_angle_tolerance": (D, 0.03, True, (0.001, 1.0)),
        "goal_filter_gain": (D, 8.0, True, (0.0, 100.0)),
        "goal_policy": (S, "preempt", True, None),
        "goal_position_tolerance": (D, 0.004, True, (0.0001, 0.1)),
        "goal_update_angle": (D, 0.01, True, (0.0, 1.0)),
        "goal_update_position": (D, 0.001, True, (0.0, 0.1)),
        "grasp_clearance": (D, 0.2, True, (0.0, 1.0)),
        "grasp_min_width": (D, 0.01, True, (0.0, 0.2)),
        "gripper_closed_width": (D, 0.0, True, (0.0, 0.5)),
        "gripper_controller": (S, "gripper_controller", True, None),
        "gripper_min_time": (D, 0.3, True, (0.0, 10.0)),
        "gripper_open_width": (D, 0.079, True, (0.0, 0.5)),
        "gripper_still_speed": (D, 0.005, True, (0.0, 1.0)),
        "gripper_still_time": (D, 0.2, True, (0.0, 10.0)),
        "gripper_timeout": (D, 3.0, True, (0.1, 60.0)),
        "joint_names": (SA, PANDA_JOINTS, True, None),
        "joint_state_timeout": (D, 0.25, True, (0.005, 10.0)),
        "joint_state_wall_timeout": (D, 0.5, True, (0.1, 10.0)),
        "max_object_speed": (D, 2.0, True, (0.0, 100.0)),
        "max_tick_gap": (D, 0.1, True, (0.001, 1.0)),  # new
        "object_jump_tolerance": (D, 0.1, True, (0.0, 1.0)),
        "object_timeout": (D, 1.0, True, (0.01, 60.0)),
        "phase_stop_gain": (D, 200.0, True, (0.0, 1000000.0)),
        "reach_radius": (D, -1.0, True, (-1.0, 100.0)),
        "release_into_radius": (D, 0.05, True, (0.0, 0.5)),
        "robot_description": (S, "panda", True, None),
        "settle_timeout": (D, 2.0, True, (0.0, 30.0)),
        "symmetric_objects": (SA, [""], True, None),
        "half_turn_objects": (SA, [""], True, None),
        "target_topic": (S, "/cartesian_controller/target", True, None),
        "task_directories": (SA, ["~/.ros/dmp_lfd/tasks"], True, None),
        "tracking_gate": (D, 0.02, True, (0.0, 1.0)),
        "tracking_window": (D, 1.0, True, (0.0, 60.0)),
        "watchdog_period": (D, 0.05, True, (0.001, 1.0)),  # new
    },
    "cartesian_controller": {
        "controller_name": (S, "arm_controller", True, None),
        "damping": (D, 0.0001, True, (0.0, 1.0)),
        "end_effector_frame": (S, "tcp", True, None),
        "joint_names": (SA, PANDA_JOINTS, True, None),
        "orientation_tolerance": (D, 0.03, True, (1e-05, 3.2)),
        "position_margin": (D, 0.02, True, (0.0, 0.5)),
        "position_tolerance": (D, 0.005, True, (1e-05, 1.0)),
        "posture": (DA, [0.0, -0.4617, 0.0, -2.5122, 0.0, 2.0505, 0.7854], True, None),
        "posture_gain": (D, -1.0, True, (-1.0, 100.0)),
        "reseed_after": (D, 0.5, True, (0.001, 10.0)),
        "robot_description": (S, "panda", True, None),
        "target_topic": (S, "/cartesian_controller/target", True, None),
        "unreachable_timeout": (D, 2.0, True, (0.0, 10.0)),
        "velocity_scale": (D, 1.0, True, (0.01, 1.0)),
    },
    "learn_dmp_lfd": {
        "joint_states_topic": (S, "/joint_states", False, None),
        "arm_joints": (SA, [""], False, None),
        "gripper_topic": (S, "/gripper_width", False, None),
        "gripper_joint": (S, "", False, None),
        "gripper_mapping": (S, "auto", False, None),
        "gripper_scale": (D, 1.0, False, (-100.0, 100.0)),
        "gripper_offset": (D, 0.0, False, (-10.0, 10.0)),
        "objects_source": (S, "tracked_objects", False, None),
        "objects_topic": (S, "/tracked_objects", False, None),
        "object_frames": (SA, [""], False, None),
        "object_topics": (SA, [""], False, None),
        "base_frame": (S, "", False, None),
        "tf_topic": (S, "/tf", False, None),
        "tf_static_topic": (S, "/tf_static", False, None),
        "robot_description": (S, "", False, None),
        "end_effector_frame": (S, "tcp", False, None),
        "demonstration_directories": (SA, ["~"], True, None),
        "max_bag_size": (INT, 4000000000, True, (1, 1000000000000)),
        "formulation": (S, "modified", False, None),
        "gripper_change_distance_duration": (D, 1.5, False, (0.0, 60.0)),
        "gripper_change_min_duration": (D, 0.1, False, (0.0, 60.0)),
        "gripper_change_threshold": (D, 0.01, False, (1e-06, 10.0)),
        "max_description_joints": (INT, 128, True, (1, 256)),
        "max_description_size": (INT, 1048576, True, (1024, 67108864)),
        "max_duration": (D, 3600.0, True, (1.0, 86400.0)),
        "max_gripper_width": (D, 0.5, True, (0.001, 10.0)),
        "max_joints": (INT, 16, True, (1, 1000)),
        "max_message_samples": (INT, 25000, True, (2, 100000000)),
        "max_objects": (INT, 32, True, (1, 1000)),
        "max_samples": (INT, 200000, True, (2, 100000000)),
        "min_sample_spacing": (D, 0.0001, True, (1e-06, 1.0)),
        "min_segment_duration": (D, 1.0, False, (0.0, 60.0)),
        "model_directories": (SA, None, True, None),  # declared by type only: unset
        "n_basis": (INT, 30, False, (2, 1000)),
        "object_distance_threshold": (D, 0.13, False, (0.0, 10.0)),
        "output_directory": (S, "~/.ros/dmp_lfd/tasks", False, None),
        "put_back_radius": (D, 0.05, False, (0.0, 1.0)),
        "put_back_reference": (B, True, False, None),
        "roll_angle_change_distance_duration": (D, 1.0, False, (0.0, 60.0)),
        "roll_angle_change_min_duration": (D, 0.5, False, (0.0, 60.0)),
        "roll_angle_change_threshold": (D, 0.2, False, (1e-06, 100.0)),
        "roll_axis": (INT, 2, False, (0, 2)),
        "rotation_end_events": (B, True, False, None),
        "smoothing_sigma": (D, 0.05, False, (0.0, 10.0)),
    },
    "sim_node": {
        "arm_controller": (S, "arm_controller", True, None),
        "joint_state_rate": (D, 500.0, True, (1.0, 1000.0)),
        "object_pose_rate": (D, 100.0, True, (1.0, 1000.0)),
        "pacing_period": (D, 0.0, True, (0.0, 0.05)),
        "real_time_factor": (D, 1.0, True, (0.0, 100.0)),
        "robot": (S, "panda", True, None),
        "scene": (S, "coke_in_cup", True, None),
        "seed": (INT, 0, True, (0, 2147483647)),
        "timestep": (D, 0.001, True, (0.0002, 0.005)),
    },
    "track_object": {
        "dropout_probability": (D, 0.0, True, (0.0, 1.0)),
        "hidden_windows": (SA, [""], True, None),
        "latency": (D, 0.0, True, (0.0, 10.0)),
        "noise_std": (D, 0.0, True, (0.0, 1.0)),
        "objects": (SA, [""], True, None),
        "rate": (D, 30.0, True, (0.1, 1000.0)),
        "seed": (INT, 0, True, (0, 2147483647)),
    },
}

#: node name -> (class, constructor keywords, [(settings dataclass, fields not declared)]).
NODES = {
    "execute_dmp_lfd": (
        ExecuteNode,
        {},
        [
            (ArmSettings, ()),
            (ExecuteNodeSettings, ()),
            (ExecutionSettings, UNDECLARED_EXECUTION_SETTINGS),
            (LoopSettings, ()),
        ],
    ),
    "cartesian_controller": (
        CartesianControllerNode,
        {},
        [(ArmSettings, ()), (ControllerSettings, ()), (IKSettings, ())],
    ),
    "learn_dmp_lfd": (
        LearnNode,
        {},
        [
            (SegmentationParameters, ()),
            (DmpSettings, ()),
            (DemonstrationSources, ()),
            (LearnNodeSettings, ()),
            (LearningLimits, ()),
        ],
    ),
    "sim_node": (SimNode, {"run_loop": False}, [(SimNodeSettings, ())]),
    "track_object": (TrackObjectNode, {}, [(TrackObjectSettings, ()), (TrackerConfig, ())]),
}
#: Defaults that come from the built-in robot, not from the spec.
ROBOT_DEFAULTS = {"joint_names", "posture", "gripper_open_width", "gripper_closed_width"}


@pytest.fixture(scope="module")
def nodes():
    """Every node, built once at its defaults on a context of this module."""
    context = rclpy.Context()
    rclpy.init(context=context)
    built = {}
    try:
        for name, (cls, kwargs, _) in NODES.items():
            built[name] = cls(context=context, **kwargs)
        yield built
    finally:
        for node in built.values():
            node.destroy_node()
        rclpy.try_shutdown(context=context)


def _value(node, name):
    value = node.get_parameter_or(name, Parameter(name)).value
    return list(value) if isinstance(value, (array.array, list, tuple)) else value


def _range(d):
    r = d.floating_point_range or d.integer_range
    return (r[0].from_value, r[0].to_value) if r else None


@pytest.mark.parametrize("name", NODES)
def test_node_parameters_are_the_specs_of_its_settings(nodes, name):
    node = nodes[name]
    expected = {}
    for settings, exclude in NODES[name][2]:
        for s in specs(settings):
            if s.name not in exclude:
                expected.setdefault(s.name, s)
    declared = set(node.list_parameters([], 0).names) - BUILTIN
    assert declared == set(expected), (
        sorted(declared - set(expected)),
        sorted(set(expected) - declared),
    )
    for pname, s in expected.items():
        got, want = node.describe_parameter(pname), descriptor(s)
        assert got.description == want.description == s.text, pname
        assert got.read_only == s.read_only, pname
        assert _range(got) == _range(want), pname
        assert got.additional_constraints == want.additional_constraints, pname
        assert got.type == parameter_type(s).value, pname
        if pname not in ROBOT_DEFAULTS:
            assert _value(node, pname) == s.parameter_value(s.default), pname


@pytest.mark.parametrize("name", NODES)
def test_node_parameters_are_those_users_know(nodes, name):
    """Names, types, defaults, read-only flags and ranges as before the schema."""
    node = nodes[name]
    table = {}
    for pname in set(node.list_parameters([], 0).names) - BUILTIN:
        d = node.describe_parameter(pname)
        table[pname] = (d.type, _value(node, pname), d.read_only, _range(d))
    assert table == PARAMETERS[name]


def test_execute_node_settings_reach_the_loop_and_the_execution(context):
    node = ExecuteNode(
        context=context,
        parameter_overrides=[
            Parameter("max_tick_gap", value=0.02),
            Parameter("watchdog_period", value=0.01),
            Parameter("reach_radius", value=0.7),
            Parameter("symmetric_objects", value=["can", ""]),
            Parameter("goal_policy", value="reject"),
        ],
    )
    try:
        assert node.loop.settings.max_tick_gap == 0.02
        assert node.loop.settings.watchdog_period == 0.01
        assert node._watchdog_timer.timer_period_ns == 10_000_000
        assert node.settings_template.reach_radius == 0.7
        assert node.settings_template.symmetric_objects == ("can",)
        assert node.goal_policy == "reject"
    finally:
        node.destroy_node()
    node = ExecuteNode(context=context)  # reach_radius -1: the kinematic chain's bound
    try:
        assert node.settings_template.reach_radius == pytest.approx(node.kinematics.reach()[1])
        assert node.settings_template.reach_center == tuple(node.kinematics.reach()[0])
    finally:
        node.destroy_node()


def test_controller_posture_gain_minus_one_is_the_automatic_gain(context):
    node = CartesianControllerNode(context=context)
    try:
        assert node.ik.settings.posture_gain == 2.0  # the Panda is redundant
    finally:
        node.destroy_node()
    node = CartesianControllerNode(
        context=context,
        parameter_overrides=[
            Parameter("posture_gain", value=0.5),
            Parameter("velocity_scale", value=0.5),
        ],
    )
    try:
        assert node.ik.settings.posture_gain == 0.5
    finally:
        node.destroy_node()


@dataclass
class _Toy:
    """A settings class of the tests.

    Attributes
    ----------
    rate : float
        [Hz] Rate.
    count : int
        [1] Count.
    mode : str
        Mode.
    names : tuple of str
        Names.
    gain : float or None
        [1/s] Gain; -1 = automatic.
    paths : tuple of str or None
        Paths.
    """

    rate: float = setting(2.0, 1.0, 10.0, read_only=False)
    count: int = setting(3, 0, 5)
    mode: str = setting("a", choices=("a", "b"), read_only=False)
    names: tuple = setting((), type=tuple[str, ...])
    gain: float | None = setting(None, 0.0, 1.0, none=-1.0, type=float)
    paths: tuple | None = setting(None, type=tuple[str, ...])
    internal: int = 7


def test_declare_and_read_settings(context):
    node = rclpy.create_node(
        "toy", context=context, parameter_overrides=[Parameter("toy.count", value=4)]
    )
    try:
        toy = declare_settings(node, _Toy, defaults={"names": ("x",)}, prefix="toy.")
        assert toy == _Toy(count=4, names=("x",))
        d = node.describe_parameter("toy.rate")
        assert (d.description, d.read_only, _range(d)) == ("Rate [Hz]", False, (1.0, 10.0))
        assert node.describe_parameter("toy.mode").additional_constraints == "one of: a, b"
        assert _value(node, "toy.gain") == -1.0 and _value(node, "toy.paths") is None
        assert not node.has_parameter("toy.internal")
        node.set_parameters([Parameter("toy.rate", value=5.0)])
        assert read_settings(node, _Toy, prefix="toy.").rate == 5.0
        node.set_parameters([Parameter("toy.mode", value="c")])
        with pytest.raises(ValueError, match="mode"):
            read_settings(node, _Toy, prefix="toy.")
        with pytest.raises(ValueError, match="no parameter"):
            declare_settings(node, _Toy, defaults={"internal": 1}, prefix="other.")
    finally:
        node.destroy_node()


def test_out_of_range_overrides_are_refused(context):
    node = rclpy.create_node(
        "toy", context=context, parameter_overrides=[Parameter("rate", value=20.0)]
    )
    try:
        with pytest.raises(InvalidParameterValueException):
            declare_settings(node, _Toy)
    finally:
        node.destroy_node()

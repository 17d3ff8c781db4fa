"""The ``learn_dmp_lfd`` node: the ``/learn_dmp_lfd`` service (``lfd_msgs/srv/LearnDMPLfD``).

A thin adapter (thesis section 4.1.2, ``learn_dmp_lfd_srv``): the request's demonstration becomes
numpy (:mod:`dmp_lfd.io.conversions`), :func:`dmp_lfd.learning.task_learning.learn_task` learns the task, and
the task goes back in the response and, when asked, into a rosbag2 bag (MCAP) in the
``output_directory`` parameter (an existing bag only with ``overwrite``). Bad input gets
``success = false``, an error code and a message naming the problem; the node keeps serving.

Parameters: every entry of thesis Table 4.1 (see :mod:`dmp_lfd.learning.parameters`, read at each request,
so ``ros2 param set`` applies to the next one), ``roll_axis``, ``put_back_reference``,
``n_basis``, ``formulation``, ``output_directory``; and, read-only (a client able to change them
could lift them), the request limits of :data:`dmp_lfd.learning.parameters.LIMIT_SPECS` (``max_samples``,
``max_message_samples``, ``min_sample_spacing``, ``max_duration``, ``max_joints``,
``max_objects``, ``max_gripper_width``, ``max_description_size``, ``max_description_joints``)
and ``model_directories``, the only directories a ``robot_description`` file may be read from
(default none: built-in robot names and URDF/MJCF text only).
"""

from __future__ import annotations

import os
from pathlib import Path

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter

from lfd_msgs.srv import LearnDMPLfD

from dmp_lfd.io import bags
from dmp_lfd.io.conversions import RclpyTypes, demonstration_from_msg, task_msg_from_task
from dmp_lfd.learning.demonstration import check_sizes
from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.learning.parameters import (LIMIT_SPECS, PARAMETER_SPECS, DmpSettings, LearningLimits,
                         SegmentationParameters)
from dmp_lfd.learning.task_learning import check_task_bag_free, learn_task, validate_task_name

NODE_NAME = "learn_dmp_lfd"
SERVICE_NAME = "learn_dmp_lfd"
DEFAULT_OUTPUT_DIRECTORY = "~/.ros/dmp_lfd/tasks"


class LearnNode(Node):
    """Serves ``/learn_dmp_lfd``."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        for spec in PARAMETER_SPECS:
            self.declare_parameter(spec.name, float(spec.default), ParameterDescriptor(
                description=f"{spec.description} [{spec.unit}]",
                floating_point_range=[FloatingPointRange(
                    from_value=float(spec.minimum), to_value=float(spec.maximum), step=0.0)],
            ))
        self.declare_parameter("roll_axis", 2, ParameterDescriptor(
            description="End-effector axis whose rotation is the roll: 0 = x, 1 = y, 2 = z "
                        "(the approach axis of the usual tool frames)",
            integer_range=[IntegerRange(from_value=0, to_value=2, step=1)]))
        self.declare_parameter("put_back_reference", SegmentationParameters.put_back_reference,
                               ParameterDescriptor(
                                   description="A release may also refer to the place the released "
                                               "object was grasped from (false: the thesis's "
                                               "rule, the nearest other object)"))
        self.declare_parameter("n_basis", DmpSettings.n_basis, ParameterDescriptor(
            description="Basis functions per DMP dimension",
            integer_range=[IntegerRange(from_value=2, to_value=1000, step=1)]))
        self.declare_parameter("formulation", DmpSettings.formulation, ParameterDescriptor(
            description="DMP transformation system: 'modified' (thesis eq. 2.5) or 'original' "
                        "(eq. 2.1)"))
        self.declare_parameter("output_directory", DEFAULT_OUTPUT_DIRECTORY, ParameterDescriptor(
            description="Directory the task bags are saved in (created when needed)"))
        for spec in LIMIT_SPECS:
            if isinstance(spec.default, int):
                self.declare_parameter(spec.name, spec.default, ParameterDescriptor(
                    description=f"{spec.description} [{spec.unit}]", read_only=True,
                    integer_range=[IntegerRange(from_value=int(spec.minimum),
                                                to_value=int(spec.maximum), step=1)]))
            else:
                self.declare_parameter(spec.name, float(spec.default), ParameterDescriptor(
                    description=f"{spec.description} [{spec.unit}]", read_only=True,
                    floating_point_range=[FloatingPointRange(
                        from_value=float(spec.minimum), to_value=float(spec.maximum), step=0.0)]))
        self.declare_parameter("model_directories", Parameter.Type.STRING_ARRAY,
                               ParameterDescriptor(
                                   description="Directories a robot_description file may be in "
                                               "(links and '..' resolved); empty: only built-in "
                                               "robot names and URDF/MJCF text",
                                   read_only=True))
        directories = self.get_parameter_or(
            "model_directories", Parameter("model_directories", value=[])).value or []
        self._limits = LearningLimits(
            **{spec.name: type(spec.default)(self._parameter(spec.name)) for spec in LIMIT_SPECS},
            model_directories=tuple(d for d in directories if d))
        self._types = RclpyTypes()
        self._robot_models: dict = {}
        _warm_up()
        self._service = self.create_service(LearnDMPLfD, SERVICE_NAME, self._on_learn)
        self.get_logger().info(f"serving /{SERVICE_NAME}")

    def _parameter(self, name):
        return self.get_parameter(name).value

    def _settings(self) -> tuple[SegmentationParameters, DmpSettings, LearningLimits, Path]:
        params = SegmentationParameters(
            **{spec.name: float(self._parameter(spec.name)) for spec in PARAMETER_SPECS},
            roll_axis=int(self._parameter("roll_axis")),
            put_back_reference=bool(self._parameter("put_back_reference")),
        )
        formulation = str(self._parameter("formulation"))
        if formulation not in ("modified", "original"):
            raise LearningError(ErrorCode.INVALID_PARAMETERS,
                                f"parameter formulation {formulation!r}: 'modified' or 'original'")
        dmp = DmpSettings(n_basis=int(self._parameter("n_basis")), formulation=formulation)
        out = Path(os.path.expanduser(str(self._parameter("output_directory"))))
        return params, dmp, self._limits, out

    def _on_learn(self, request, response):
        try:
            params, dmp, limits, out_dir = self._settings()
            msg = request.demonstration
            n_joints = len(msg.joint_trajectory.joint_names)
            per_sample = max(len(msg.joint_trajectory.points), len(msg.end_effector_poses))
            check_sizes(  # before converting a huge message
                max(per_sample, len(msg.sample_times), len(msg.gripper_width),
                    -(-len(msg.joint_positions) // max(n_joints, 1))),
                n_joints, len(msg.objects), limits, n_message_samples=per_sample)
            name = request.task_name or ("" if request.save else "task")
            if request.save:
                bag_path = _bag_path(out_dir, name)
                check_task_bag_free(bag_path, request.overwrite)  # before learning
            demo = demonstration_from_msg(msg, source="service request")
            result = learn_task(demo, name, params, dmp, robot_models=self._robot_models,
                                limits=limits)
            response.task = task_msg_from_task(result.task, self._types)
            if request.save:
                try:
                    out_dir.mkdir(parents=True, exist_ok=True)
                    response.bag_path = bags.write_task(result.task, bag_path,
                                                          overwrite=request.overwrite)
                except FileExistsError as exc:  # appeared while learning, or not a bag
                    code = ErrorCode.SAVE_FAILED if request.overwrite else ErrorCode.TASK_EXISTS
                    raise LearningError(code, f"saving to {bag_path}: {exc}")
                except OSError as exc:
                    raise LearningError(ErrorCode.SAVE_FAILED, f"saving to {bag_path}: {exc}")
            response.success = True
            response.error_code = int(ErrorCode.SUCCESS)
            response.error_msg = ""
            self.get_logger().info(
                f"learned {name!r}: {len(result.task.segments)} segments from {demo.n_samples} "
                f"samples{' -> ' + response.bag_path if response.bag_path else ''}")
        except LearningError as exc:
            response.success = False
            response.error_code = int(exc.code)
            response.error_msg = str(exc)
            self.get_logger().warning(f"learn request rejected ({exc.code.name}): {exc}")
        except Exception as exc:  # the node keeps serving whatever happens
            response.success = False
            response.error_code = int(ErrorCode.INTERNAL_ERROR)
            response.error_msg = f"{type(exc).__name__}: {exc}"
            self.get_logger().error(f"learn request failed: {response.error_msg}")
        return response


def _bag_path(out_dir: Path, name: str) -> Path:
    """``out_dir / name``, refused when it would not be inside ``out_dir`` (``INVALID_TASK_NAME``)."""
    validate_task_name(name)
    root = out_dir.resolve()
    path = (root / name).resolve()
    if path.parent != root:
        raise LearningError(ErrorCode.INVALID_TASK_NAME,
                            f"task_name {name!r} would write outside {root}")
    return path


def _warm_up() -> None:
    """Load the compiled kernels once so the first request is as fast as the others."""
    from dmp_lfd.kinematics.robot_model import warm_up as warm_up_kinematics
    from dmp_lfd.learning.synthetic_demos import touch

    warm_up_kinematics()
    learn_task(touch(rate=50.0, noise=False).demonstration, "warm_up")
    bags.lfd_typestore()


def main(args=None):
    rclpy.init(args=args)
    node = None
    try:
        node = LearnNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()

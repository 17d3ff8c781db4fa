"""The ``learn_dmp_lfd`` node: the ``/learn_dmp_lfd`` service (``lfd_msgs/srv/LearnDMPLfD``).

A thin adapter (thesis section 4.1.2, ``learn_dmp_lfd_srv``): the request's demonstration becomes
numpy (:mod:`dmp_lfd.io.conversions`), :func:`dmp_lfd.learning.task_learning.learn_task` learns the
task, and the task goes back in the response and, when asked, into a rosbag2 bag (MCAP) in the
``output_directory`` parameter (an existing bag only with ``overwrite``). Bad input gets
``success = false``, an error code and a message naming the problem; the node keeps serving.

Parameters (:func:`dmp_lfd.ros.parameters.declare_settings` of the settings dataclasses): every
entry of thesis Table 4.1 (:class:`~dmp_lfd.learning.parameters.SegmentationParameters`, read at
each request, so ``ros2 param set`` applies to the next one), ``roll_axis``,
``put_back_reference``, ``n_basis``, ``formulation``
(:class:`~dmp_lfd.learning.parameters.DmpSettings`), ``output_directory``; and, read-only (a
client able to change them could lift them), the request limits of
:class:`~dmp_lfd.learning.parameters.LearningLimits` (``max_samples``, ``max_message_samples``,
``min_sample_spacing``, ``max_duration``, ``max_joints``, ``max_objects``,
``max_gripper_width``, ``max_description_size``, ``max_description_joints``) and
``model_directories``, the only directories a ``robot_description`` file may be read from
(default none: built-in robot names and URDF/MJCF text only).
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field, replace
from pathlib import Path

from rclpy.node import Node

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io import bags
from dmp_lfd.io.conversions import RclpyTypes, demonstration_from_msg, task_msg_from_task
from dmp_lfd.learning.demonstration import check_sizes
from dmp_lfd.learning.parameters import DmpSettings, LearningLimits, SegmentationParameters
from dmp_lfd.learning.task_learning import check_task_bag_free, learn_task, validate_task_name
from dmp_lfd.ros.parameters import declare_settings, read_settings
from dmp_lfd.ros.run import run_node
from dmp_lfd.settings import spec
from lfd_msgs.srv import LearnDMPLfD

NODE_NAME = "learn_dmp_lfd"
SERVICE_NAME = "learn_dmp_lfd"


@dataclass
class LearnNodeSettings:
    """The node's own parameters (besides the segmentation, DMP and limit settings)."""

    output_directory: str = field(
        default="~/.ros/dmp_lfd/tasks",
        metadata=spec(
            "Directory the task bags are saved in (created when needed)", read_only=False
        ),
    )
    model_directories: tuple | None = field(
        default=None,
        metadata=spec(
            "Directories a robot_description file may be in (links and '..' resolved); empty: "
            "only built-in robot names and URDF/MJCF text",
            type=tuple[str, ...],
        ),
    )


#: The settings read at each request (their parameters are not read-only).
PER_REQUEST_SETTINGS = (SegmentationParameters, DmpSettings)


class LearnNode(Node):
    """Serves ``/learn_dmp_lfd``."""

    def __init__(self, **kwargs):
        super().__init__(NODE_NAME, **kwargs)
        for settings in PER_REQUEST_SETTINGS:
            declare_settings(self, settings)
        own = declare_settings(self, LearnNodeSettings)
        limits = declare_settings(self, LearningLimits)
        self._limits = replace(limits, model_directories=own.model_directories or ())
        self._types = RclpyTypes()
        self._robot_models: dict = {}
        _warm_up()
        self._service = self.create_service(LearnDMPLfD, SERVICE_NAME, self._on_learn)
        self.get_logger().info(f"serving /{SERVICE_NAME}")

    def _settings(self) -> tuple[SegmentationParameters, DmpSettings, LearningLimits, Path]:
        """The parameters now: segmentation, DMP settings, limits, output directory."""
        try:
            params, dmp = (read_settings(self, settings) for settings in PER_REQUEST_SETTINGS)
        except ValueError as exc:
            raise LearningError(ErrorCode.INVALID_PARAMETERS, f"parameter {exc}") from exc
        own = read_settings(self, LearnNodeSettings)
        return params, dmp, self._limits, Path(os.path.expanduser(own.output_directory))

    def _on_learn(self, request, response):
        try:
            params, dmp, limits, out_dir = self._settings()
            msg = request.demonstration
            n_joints = len(msg.joint_trajectory.joint_names)
            per_sample = max(len(msg.joint_trajectory.points), len(msg.end_effector_poses))
            check_sizes(  # before converting a huge message
                max(
                    per_sample,
                    len(msg.sample_times),
                    len(msg.gripper_width),
                    -(-len(msg.joint_positions) // max(n_joints, 1)),
                ),
                n_joints,
                len(msg.objects),
                limits,
                n_message_samples=per_sample,
            )
            name = request.task_name or ("" if request.save else "task")
            if request.save:
                bag_path = _bag_path(out_dir, name)
                check_task_bag_free(bag_path, request.overwrite)  # before learning
            demo = demonstration_from_msg(msg, source="service request")
            result = learn_task(
                demo, name, params, dmp, robot_models=self._robot_models, limits=limits
            )
            response.task = task_msg_from_task(result.task, self._types)
            if request.save:
                try:
                    out_dir.mkdir(parents=True, exist_ok=True)
                    response.bag_path = bags.write_task(
                        result.task, bag_path, overwrite=request.overwrite
                    )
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
                f"samples{' -> ' + response.bag_path if response.bag_path else ''}"
            )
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
    """``out_dir / name``, refused when it would not be inside ``out_dir``
    (``INVALID_TASK_NAME``)."""
    validate_task_name(name)
    root = out_dir.resolve()
    path = (root / name).resolve()
    if path.parent != root:
        raise LearningError(
            ErrorCode.INVALID_TASK_NAME, f"task_name {name!r} would write outside {root}"
        )
    return path


def _warm_up() -> None:
    """Load the compiled kernels once so the first request is as fast as the others."""
    from dmp_lfd.kinematics.robot_model import warm_up as warm_up_kinematics
    from dmp_lfd.learning.synthetic_demos import touch

    warm_up_kinematics()
    learn_task(touch(rate=50.0, noise=False).demonstration, "warm_up")
    bags.lfd_typestore()


def main(args=None) -> None:
    """Console script ``learn_node``."""
    run_node(LearnNode, args)


if __name__ == "__main__":
    main()

"""The ``learn_dmp_lfd`` node: the ``/learn_dmp_lfd`` service (``lfd_msgs/srv/LearnDMPLfD``).

A thin adapter (thesis section 4.1.2, ``learn_dmp_lfd_srv``): the request's demonstration, given
inline (``demonstration``, made numpy by :mod:`dmp_lfd.io.conversions`) or as a recorded bag on
the node's machine (``demonstration_bag_path``, read by
:func:`dmp_lfd.io.demonstration_reader.read_demonstration` with the request's ``sources`` over the
node's source parameters), is learned by :func:`dmp_lfd.learning.task_learning.learn_task`; the
task goes back in the response (unless ``omit_task`` with ``save``) and, when asked, into a
rosbag2 bag (MCAP) in the ``output_directory`` parameter (an existing bag only with
``overwrite``). Bad input gets ``success = false``, an error code and a message naming the
problem; the node keeps serving.

Parameters (:func:`dmp_lfd.ros.parameters.declare_settings` of the settings dataclasses): every
entry of thesis Table 4.1 (:class:`~dmp_lfd.learning.parameters.SegmentationParameters`, read at
each request, so ``ros2 param set`` applies to the next one), ``roll_axis``,
``put_back_reference``, ``rotation_end_events``, ``n_basis``, ``formulation``
(:class:`~dmp_lfd.learning.parameters.DmpSettings`), the demonstration sources of
:class:`~dmp_lfd.io.sources.DemonstrationSources` (``joint_states_topic``, ``gripper_joint``,
``objects_source``, ...), ``output_directory``, and ``robot_description`` and
``end_effector_frame`` for bag requests that name none; and, read-only (a
client able to change them could lift them), the request limits of
:class:`~dmp_lfd.learning.parameters.LearningLimits` (``max_samples``, ``max_message_samples``,
``min_sample_spacing``, ``max_duration``, ``max_joints``, ``max_objects``,
``max_gripper_width``, ``max_description_size``, ``max_description_joints``) and
``model_directories``, the only directories a ``robot_description`` file may be read from
(default none: built-in robot names and URDF/MJCF text only), ``demonstration_directories``, the
only directories a ``demonstration_bag_path`` may be in (default the home directory), and
``max_bag_size``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, replace
from pathlib import Path

from rclpy.node import Node

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io import bags
from dmp_lfd.io.conversions import (
    RclpyTypes,
    demonstration_from_msg,
    sources_from_msg,
    task_msg_from_task,
)
from dmp_lfd.io.demonstration_reader import read_demonstration
from dmp_lfd.io.sources import DemonstrationSources
from dmp_lfd.kinematics.robots import builtin_robot
from dmp_lfd.learning.demonstration import check_sizes
from dmp_lfd.learning.parameters import DmpSettings, LearningLimits, SegmentationParameters
from dmp_lfd.learning.task_learning import (
    chain_joint_names,
    check_task_bag_free,
    learn_task,
    robot_model,
    validate_task_name,
)
from dmp_lfd.ros.allowed_paths import real_directories, real_path_under
from dmp_lfd.ros.parameters import declare_settings, read_settings
from dmp_lfd.ros.run import run_node
from dmp_lfd.settings import setting
from lfd_msgs.srv import LearnDMPLfD

NODE_NAME = "learn_dmp_lfd"
SERVICE_NAME = "learn_dmp_lfd"


@dataclass
class LearnNodeSettings:
    """The node's own parameters (besides the segmentation, DMP and limit settings).

    Attributes
    ----------
    output_directory : str
        Directory the task bags are saved in (created when needed).
    robot_description : str
        Robot of bag requests that name none: a built-in name, URDF/MJCF text or a file under
        ``model_directories``.
    end_effector_frame : str
        End-effector frame of bag requests that name no robot.
    demonstration_directories : tuple of str
        Directories a ``demonstration_bag_path`` may be in (links and ``..`` resolved).
    max_bag_size : int
        [bytes] Largest demonstration bag read (all its files).
    model_directories : tuple of str or None
        Directories a ``robot_description`` file may be in (links and ``..`` resolved); empty:
        only built-in robot names and URDF/MJCF text.
    """

    output_directory: str = setting("~/.ros/dmp_lfd/tasks", read_only=False)
    robot_description: str = setting("", read_only=False)
    end_effector_frame: str = setting("tcp", read_only=False)
    demonstration_directories: tuple = setting(("~",), type=tuple[str, ...])
    max_bag_size: int = setting(4_000_000_000, 1, 10**12)
    model_directories: tuple | None = setting(None, type=tuple[str, ...])


#: The settings read at each request (their parameters are not read-only).
PER_REQUEST_SETTINGS = (SegmentationParameters, DmpSettings, DemonstrationSources)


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

    def _settings(self):
        """The parameters now: segmentation, DMP settings, sources, and the node's own."""
        try:
            per_request = [read_settings(self, settings) for settings in PER_REQUEST_SETTINGS]
            own = read_settings(self, LearnNodeSettings)
        except ValueError as exc:
            raise LearningError(ErrorCode.INVALID_PARAMETERS, f"parameter {exc}") from exc
        return (*per_request, own)

    def _on_learn(self, request, response):
        try:
            params, dmp, sources, own = self._settings()
            out_dir = Path(os.path.expanduser(own.output_directory))
            name = request.task_name or ("" if request.save else "task")
            if request.save:
                bag_path = _bag_path(out_dir, name)
                check_task_bag_free(bag_path, request.overwrite)  # before learning
            if request.demonstration_bag_path:
                demo = self._demonstration_from_bag(request, sources, own)
            else:
                demo = self._demonstration_from_msg(request.demonstration)
            result = learn_task(
                demo, name, params, dmp, robot_models=self._robot_models, limits=self._limits
            )
            if not (request.save and request.omit_task):
                response.task = task_msg_from_task(result.task, self._types)
            if request.save:
                response.bag_path = _save(result.task, bag_path, out_dir, request.overwrite)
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

    def _demonstration_from_msg(self, msg):
        """The inline demonstration, its sizes checked before converting a huge message."""
        n_joints = len(msg.joint_trajectory.joint_names)
        per_sample = max(len(msg.joint_trajectory.points), len(msg.end_effector_poses))
        check_sizes(
            max(
                per_sample,
                len(msg.sample_times),
                len(msg.gripper_width),
                -(-len(msg.joint_positions) // max(n_joints, 1)),
            ),
            n_joints,
            len(msg.objects),
            self._limits,
            n_message_samples=per_sample,
        )
        return demonstration_from_msg(msg, source="service request")

    def _demonstration_from_bag(self, request, sources, own):
        """The demonstration of ``request.demonstration_bag_path``, read with the request's
        sources over the node's."""
        if _has_inline_demonstration(request.demonstration):
            raise LearningError(
                ErrorCode.INVALID_SOURCES,
                "give either demonstration or demonstration_bag_path, not both",
            )
        path = _allowed_bag(
            request.demonstration_bag_path, own.demonstration_directories, own.max_bag_size
        )
        sources = sources_from_msg(request.sources, sources)
        robot = request.robot_description or own.robot_description
        frame = request.end_effector_frame or (own.end_effector_frame if robot else "")
        if not robot:
            raise LearningError(
                ErrorCode.INVALID_ROBOT_DESCRIPTION,
                "a bag request needs a robot: set robot_description in the request or the "
                "node's robot_description parameter",
            )
        model = robot_model(robot, frame, self._robot_models, self._limits)
        logger = self.get_logger()
        return read_demonstration(
            path,
            robot,
            frame,
            sources,
            joint_names=chain_joint_names(model),
            robot=builtin_robot(robot),
            log=logger.warning,
        )


def _has_inline_demonstration(msg) -> bool:
    """Whether the request's ``demonstration`` message carries any sample or object."""
    return bool(
        msg.joint_trajectory.points
        or len(msg.sample_times)
        or len(msg.joint_positions)
        or msg.end_effector_poses
        or len(msg.gripper_width)
        or msg.objects
    )


def _allowed_bag(path: str, directories, max_size: int) -> str:
    """The real path of ``path`` if it is under one of ``directories`` and small enough.

    Outside every directory the message is the same whether the path exists or not, so the
    service cannot probe for files; inside, a missing path is ``BAG_NOT_FOUND``.
    """
    real = real_path_under(path, directories)
    if real is None:
        raise LearningError(
            ErrorCode.BAG_NOT_FOUND,
            "demonstration_bag_path is not under demonstration_directories "
            f"{real_directories(directories)}",
        )
    if not os.path.exists(real):
        raise LearningError(ErrorCode.BAG_NOT_FOUND, f"{path}: no such file or directory")
    if not (os.path.isdir(real) or os.path.isfile(real)):  # no FIFO or device to block on
        raise LearningError(ErrorCode.BAG_UNREADABLE, f"{path}: not a bag directory or file")
    files = (
        [real]
        if os.path.isfile(real)
        else [
            os.path.join(real, f)
            for f in os.listdir(real)
            if os.path.isfile(os.path.join(real, f))
        ]
    )
    size = sum(os.path.getsize(f) for f in files)
    if size > max_size:
        raise LearningError(
            ErrorCode.DEMONSTRATION_TOO_LARGE,
            f"{path}: {size} bytes, more than the node's max_bag_size {max_size}",
        )
    return real


def _save(task, bag_path: Path, out_dir: Path, overwrite: bool) -> str:
    """Write the task bag; ``TASK_EXISTS`` / ``SAVE_FAILED`` when that fails."""
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        return bags.write_task(task, bag_path, overwrite=overwrite)
    except FileExistsError as exc:  # appeared while learning, or not a bag
        code = ErrorCode.SAVE_FAILED if overwrite else ErrorCode.TASK_EXISTS
        raise LearningError(code, f"saving to {bag_path}: {exc}")
    except OSError as exc:
        raise LearningError(ErrorCode.SAVE_FAILED, f"saving to {bag_path}: {exc}")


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

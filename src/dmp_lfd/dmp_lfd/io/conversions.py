"""The one place where messages become numpy and back.

Messages are read by attribute (``msg.joint_trajectory.points[i].positions``), which works the same
for rclpy message objects and for rosbags' deserialized messages. They are written through a
:class:`MessageFactory`: :class:`RclpyTypes` builds rclpy messages (``lfd_msgs.msg.DMPLfDTask``),
:class:`RosbagsTypes` builds rosbags messages for writing bags without ROS. Every field is always
passed, so both kinds of classes accept them.

Quaternion order: messages (``geometry_msgs/Pose``) are **xyzw**; everything returned here, and
the whole ROS-free core, is **wxyz**. The conversion happens in :func:`wxyz_from_xyzw` and
:func:`xyzw_from_wxyz` only.
"""

from __future__ import annotations

import array
import dataclasses
import importlib

import numpy as np

from dmp_core import quaternion_wxyz_from_xyzw, quaternion_xyzw_from_wxyz
from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.sources import DemonstrationSources
from dmp_lfd.learning.demonstration import Demonstration
from dmp_lfd.learning.parameters import SegmentationParameters
from dmp_lfd.learning.segmentation import EventKind, GripperAction
from dmp_lfd.learning.task_learning import Task, TaskSegment

__all__ = [
    "MessageFactory",
    "RclpyTypes",
    "RosbagsTypes",
    "wxyz_from_xyzw",
    "xyzw_from_wxyz",
    "demonstration_from_msg",
    "demonstration_msg_from_demonstration",
    "task_msg_from_task",
    "task_from_msg",
    "dmp_msg_from_dmp",
    "dmp_from_msg",
    "pose_msg_from_pose",
    "pose_from_msg",
    "arrays_from_poses",
    "parameters_msg_from_parameters",
    "parameters_from_msg",
    "sources_from_msg",
    "sources_msg_from_sources",
    "time_from_seconds",
    "header_from_seconds",
    "joint_state_msg",
    "seconds_from_time",
    "stamp_fields_from_seconds",
]


# Quaternions (..., 4): xyzw in messages, wxyz in the core; the reordering is dmp_core's.
wxyz_from_xyzw = quaternion_wxyz_from_xyzw
xyzw_from_wxyz = quaternion_xyzw_from_wxyz


# -- factories ------------------------------------------------------------------------------------


class MessageFactory:
    """Builds messages by type name (``"lfd_msgs/msg/DMP"``) from keyword fields."""

    def __call__(self, type_name: str, **fields):
        raise NotImplementedError

    def float_array(self, values) -> object:
        """A ``float64[]`` field value."""
        raise NotImplementedError


class RclpyTypes(MessageFactory):
    """rclpy message classes (needs the built interfaces on the Python path)."""

    def __init__(self):
        self._cache = {}

    def _cls(self, type_name):
        cls = self._cache.get(type_name)
        if cls is None:
            pkg, kind, name = type_name.split("/")
            cls = getattr(importlib.import_module(f"{pkg}.{kind}"), name)
            self._cache[type_name] = cls
        return cls

    def __call__(self, type_name, **fields):
        return self._cls(type_name)(**fields)

    def float_array(self, values):
        out = array.array("d")
        out.frombytes(np.ascontiguousarray(values, dtype=np.float64).tobytes())
        return out


class RosbagsTypes(MessageFactory):
    """Message classes of a rosbags typestore (with the lfd_msgs types registered)."""

    def __init__(self, typestore):
        self.typestore = typestore

    def __call__(self, type_name, **fields):
        return self.typestore.types[type_name](**fields)

    def float_array(self, values):
        return np.ascontiguousarray(values, dtype=np.float64).reshape(-1)


# -- small types ----------------------------------------------------------------------------------


def stamp_fields_from_seconds(seconds: float) -> tuple[int, int]:
    """The ``(sec, nanosec)`` fields of a ``builtin_interfaces/Time`` for a time in seconds.

    Fills a stamp in place (``stamp.sec, stamp.nanosec = stamp_fields_from_seconds(t)``) or a
    serialized message's stamp.

    Parameters
    ----------
    seconds : float
        Time [s], >= 0 (rounded to the nearest nanosecond).

    Returns
    -------
    sec : int
        Whole seconds.
    nanosec : int
        Nanoseconds, in [0, 1e9).
    """
    ns = int(round(float(seconds) * 1e9))
    return ns // 1_000_000_000, ns % 1_000_000_000


def time_from_seconds(types: MessageFactory, seconds: float, kind: str = "Time"):
    """``builtin_interfaces/Time`` (or ``Duration``) of ``seconds`` >= 0 [s]."""
    sec, nanosec = stamp_fields_from_seconds(seconds)
    return types(f"builtin_interfaces/msg/{kind}", sec=sec, nanosec=nanosec)


def seconds_from_time(stamp) -> float:
    """Seconds [s] of a ``builtin_interfaces/Time`` or ``Duration`` (``sec`` + ``nanosec``)."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def header_from_seconds(types: MessageFactory, seconds: float, frame_id: str = ""):
    """``std_msgs/Header`` in ``frame_id`` stamped ``seconds`` >= 0 [s] (to the nearest ns)."""
    return types("std_msgs/msg/Header", stamp=time_from_seconds(types, seconds), frame_id=frame_id)


def joint_state_msg(
    types: MessageFactory, seconds: float, names, position, velocity=(), effort=(), frame_id=""
):
    """``sensor_msgs/JointState`` stamped ``seconds`` [s], as a joint state broadcaster sends it.

    Parameters
    ----------
    types : MessageFactory
    seconds : float
        ``header.stamp`` [s], >= 0.
    names : sequence of str
        Joint names (n,).
    position : array_like, shape (n,)
        Joint positions [rad or m].
    velocity, effort : array_like, shape (n,) or (0,)
        Joint velocities [rad/s or m/s] and efforts [N m or N]; empty by default.
    frame_id : str
        ``header.frame_id`` (empty, as the broadcasters leave it, by default).
    """
    return types(
        "sensor_msgs/msg/JointState",
        header=header_from_seconds(types, seconds, frame_id),
        name=list(names),
        position=types.float_array(position),
        velocity=types.float_array(velocity),
        effort=types.float_array(effort),
    )


def _header(types, stamp, frame_id):
    return types(
        "std_msgs/msg/Header",
        stamp=types("builtin_interfaces/msg/Time", sec=int(stamp[0]), nanosec=int(stamp[1])),
        frame_id=frame_id,
    )


def pose_msg_from_pose(types, position, quaternion_wxyz):
    """``geometry_msgs/Pose`` from a position (3,) [m] and a quaternion (4,) wxyz."""
    x, y, z, w = (float(v) for v in xyzw_from_wxyz(quaternion_wxyz))
    return types(
        "geometry_msgs/msg/Pose",
        position=types(
            "geometry_msgs/msg/Point",
            x=float(position[0]),
            y=float(position[1]),
            z=float(position[2]),
        ),
        orientation=types("geometry_msgs/msg/Quaternion", x=x, y=y, z=z, w=w),
    )


def _vector3(types, v):
    return types("geometry_msgs/msg/Vector3", x=float(v[0]), y=float(v[1]), z=float(v[2]))


def arrays_from_poses(poses) -> tuple[np.ndarray, np.ndarray]:
    """Positions (n, 3) [m] and quaternions (n, 4) wxyz of a sequence of ``geometry_msgs/Pose``."""
    n = len(poses)
    out = np.empty((n, 7))
    for i, p in enumerate(poses):
        a, o = p.position, p.orientation
        out[i] = (a.x, a.y, a.z, o.w, o.x, o.y, o.z)
    return out[:, :3], out[:, 3:]


def pose_from_msg(msg) -> tuple[np.ndarray, np.ndarray]:
    """Position (3,) [m] and quaternion (4,) **wxyz** of one ``geometry_msgs/Pose`` (xyzw)."""
    positions, quaternions = arrays_from_poses([msg])
    return positions[0], quaternions[0]


def _stamp_of(header) -> tuple[int, int]:
    """``(sec, nanosec)`` of a ``std_msgs/Header``'s stamp, as :func:`_header` takes it."""
    return int(header.stamp.sec), int(header.stamp.nanosec)


def _scene_object_msgs(types, names, positions, quaternions) -> list:
    """``lfd_msgs/SceneObject`` messages of named objects at positions (m, 3) [m] and
    quaternions (m, 4) wxyz."""
    return [
        types("lfd_msgs/msg/SceneObject", name=name, pose=pose_msg_from_pose(types, p, q))
        for name, p, q in zip(names, positions, quaternions)
    ]


def _scene_objects_from_msgs(objects) -> tuple[list, np.ndarray, np.ndarray]:
    """Names, positions (m, 3) [m] and quaternions (m, 4) wxyz of ``lfd_msgs/SceneObject``
    messages."""
    positions, quaternions = arrays_from_poses([o.pose for o in objects])
    return [o.name for o in objects], positions, quaternions


# -- demonstration --------------------------------------------------------------------------------


def _stacked_floats(rows, width: int, what: str) -> np.ndarray:
    """Stack per-point float64 sequences (rclpy array.array or numpy) into (n, width)."""
    n = len(rows)
    lengths = [len(r) for r in rows]
    bad = [i for i, length in enumerate(lengths) if length != width]
    if bad:
        raise LearningError(
            ErrorCode.INCONSISTENT_LENGTHS,
            f"{what.format(bad[0])} has {lengths[bad[0]]} values, expected {width} "
            f"(one per joint name); {len(bad)} such points",
        )
    if n == 0 or width == 0:
        return np.zeros((n, width))
    try:
        buf = b"".join(memoryview(r).cast("B") for r in rows)
        return np.frombuffer(buf, dtype=np.float64).reshape(n, width).copy()
    except (TypeError, ValueError):
        return np.asarray([list(r) for r in rows], dtype=float).reshape(n, width)


def demonstration_from_msg(msg, source: str = "service request") -> Demonstration:
    """``lfd_msgs/msg/LfDDemonstration`` -> :class:`Demonstration` (times from the first sample).

    Raises
    ------
    LearningError
        ``INCONSISTENT_LENGTHS`` when a point's positions do not match the joint names.
    """
    traj = msg.joint_trajectory
    points = traj.points
    joint_names = list(traj.joint_names)
    sample_times = np.asarray(msg.sample_times, dtype=float)
    if len(points) and sample_times.size:
        raise LearningError(
            ErrorCode.INCONSISTENT_LENGTHS,
            f"joint_trajectory.points ({len(points)}) and sample_times ({sample_times.size}) are "
            "both given: use one form",
        )
    if sample_times.size:  # the compact form
        n = sample_times.size
        flat = np.asarray(msg.joint_positions, dtype=float)
        if flat.size != n * len(joint_names):
            raise LearningError(
                ErrorCode.INCONSISTENT_LENGTHS,
                f"joint_positions has {flat.size} values, expected len(sample_times) x "
                f"len(joint_names) = {n} x {len(joint_names)}",
            )
        jp = flat.reshape(n, len(joint_names))
        t = sample_times.copy()
    else:
        n = len(points)
        jp = _stacked_floats(
            [p.positions for p in points],
            len(joint_names),
            "joint_trajectory.points[{}].positions",
        )
        t = np.fromiter(
            (p.time_from_start.sec + 1e-9 * p.time_from_start.nanosec for p in points),
            dtype=float,
            count=n,
        )
    if n:
        t = t - t[0]
    positions = quaternions = None
    if len(msg.end_effector_poses):
        positions, quaternions = arrays_from_poses(msg.end_effector_poses)
    names, op, oq = _scene_objects_from_msgs(msg.objects)
    return Demonstration(
        t=t,
        joint_names=joint_names,
        joint_positions=jp,
        gripper_width=np.asarray(msg.gripper_width, dtype=float).reshape(-1),
        object_names=names,
        object_positions=op,
        object_quaternions=oq,
        positions=positions,
        quaternions=quaternions,
        robot_description=msg.robot_description,
        end_effector_frame=msg.end_effector_frame,
        frame_id=msg.header.frame_id,
        stamp=_stamp_of(msg.header),
        source=source,
    )


def demonstration_msg_from_demonstration(
    demo: Demonstration, types: MessageFactory, compact: bool = True
):
    """:class:`Demonstration` -> ``lfd_msgs/msg/LfDDemonstration``.

    ``compact`` (default) fills ``sample_times``/``joint_positions`` instead of one
    ``JointTrajectoryPoint`` per sample: the same content, orders of magnitude faster to send.
    """
    if compact:
        points = []
        sample_times = types.float_array(demo.t)
        joint_positions = types.float_array(np.asarray(demo.joint_positions, float).reshape(-1))
    else:
        points = [
            types(
                "trajectory_msgs/msg/JointTrajectoryPoint",
                positions=types.float_array(demo.joint_positions[i]),
                velocities=types.float_array([]),
                accelerations=types.float_array([]),
                effort=types.float_array([]),
                time_from_start=time_from_seconds(types, demo.t[i], "Duration"),
            )
            for i in range(demo.n_samples)
        ]
        sample_times = joint_positions = types.float_array([])
    traj = types(
        "trajectory_msgs/msg/JointTrajectory",
        header=_header(types, demo.stamp, demo.frame_id),
        joint_names=list(demo.joint_names),
        points=points,
    )
    poses = []
    if demo.has_poses:
        poses = [pose_msg_from_pose(types, p, q) for p, q in zip(demo.positions, demo.quaternions)]
    return types(
        "lfd_msgs/msg/LfDDemonstration",
        header=_header(types, demo.stamp, demo.frame_id),
        robot_description=demo.robot_description,
        end_effector_frame=demo.end_effector_frame,
        joint_trajectory=traj,
        sample_times=sample_times,
        joint_positions=joint_positions,
        end_effector_poses=poses,
        gripper_width=types.float_array(demo.gripper_width),
        objects=_scene_object_msgs(
            types, demo.object_names, demo.object_positions, demo.object_quaternions
        ),
    )


# -- parameters -----------------------------------------------------------------------------------

_MSG_PARAMETERS = (
    "min_segment_duration",
    "gripper_change_threshold",
    "gripper_change_min_duration",
    "gripper_change_distance_duration",
    "roll_angle_change_threshold",
    "roll_angle_change_min_duration",
    "roll_angle_change_distance_duration",
    "object_distance_threshold",
    "smoothing_sigma",
)


def parameters_msg_from_parameters(params: SegmentationParameters, types: MessageFactory):
    """:class:`SegmentationParameters` -> ``lfd_msgs/msg/SegmentationParameters``."""
    return types(
        "lfd_msgs/msg/SegmentationParameters",
        **{k: float(getattr(params, k)) for k in _MSG_PARAMETERS},
        roll_axis=int(params.roll_axis),
        put_back_reference=bool(params.put_back_reference),
        put_back_radius=float(params.put_back_radius),
        rotation_end_events=bool(params.rotation_end_events),
    )


def parameters_from_msg(msg) -> SegmentationParameters:
    """Task parameters from a message (from a task bag older than ``roll_axis``,
    ``put_back_reference`` or ``put_back_radius``, which did not record them: their defaults; older
    than ``rotation_end_events``: false, the rule it was segmented by)."""
    d = SegmentationParameters
    return SegmentationParameters(
        **{k: float(getattr(msg, k)) for k in _MSG_PARAMETERS},
        roll_axis=int(getattr(msg, "roll_axis", d.roll_axis)),
        put_back_reference=bool(getattr(msg, "put_back_reference", d.put_back_reference)),
        put_back_radius=float(getattr(msg, "put_back_radius", d.put_back_radius)),
        rotation_end_events=bool(getattr(msg, "rotation_end_events", False)),
    )


def sources_from_msg(msg, defaults: DemonstrationSources) -> DemonstrationSources:
    """``lfd_msgs/msg/DemonstrationSources`` over ``defaults``: every empty string or list of the
    message keeps the default; ``gripper_scale`` and ``gripper_offset`` are the message's when it
    names a ``gripper_mapping``."""
    given = {}
    for name in (f.name for f in dataclasses.fields(DemonstrationSources)):
        value = getattr(msg, name)
        if isinstance(value, str) and value:
            given[name] = value
        elif not isinstance(value, (str, float, int)) and len(value):
            given[name] = tuple(str(v) for v in value)
    if msg.gripper_mapping:
        given.update(
            gripper_scale=float(msg.gripper_scale), gripper_offset=float(msg.gripper_offset)
        )
    return dataclasses.replace(defaults, **given)


def sources_msg_from_sources(sources: DemonstrationSources, types: MessageFactory):
    """:class:`DemonstrationSources` -> ``lfd_msgs/msg/DemonstrationSources``, every field set."""
    fields = {}
    for f in dataclasses.fields(DemonstrationSources):
        value = getattr(sources, f.name)
        fields[f.name] = list(value) if isinstance(value, tuple) else value
    return types("lfd_msgs/msg/DemonstrationSources", **fields)


# -- DMP ------------------------------------------------------------------------------------------

_FORMULATIONS = {"original": 0, "modified": 1}


def dmp_msg_from_dmp(dmp, types: MessageFactory):
    """dmp_core ``CartesianDMP`` (fitted) -> ``lfd_msgs/msg/DMP``."""
    d = dmp.to_dict()
    twist = types(
        "geometry_msgs/msg/Twist",
        linear=_vector3(types, d["start_velocity"]),
        angular=_vector3(types, d["start_angular_velocity"]),
    )
    return types(
        "lfd_msgs/msg/DMP",
        formulation=_FORMULATIONS[d["formulation"]],
        k=float(d["k"]),
        d=float(d["d"]),
        alpha_s=float(d["alpha_s"]),
        duration=float(d["duration"]),
        goal_filter_alpha=float(d["goal_filter_gain"]),
        phase_stop_alpha=float(d["phase_stop_gain"]),
        centers=types.float_array(d["centers"]),
        widths=types.float_array(d["widths"]),
        weights=types.float_array(np.asarray(d["weights"], dtype=float).reshape(-1)),
        start=pose_msg_from_pose(types, d["start_position"], d["start_quaternion"]),
        goal=pose_msg_from_pose(types, d["goal_position"], d["goal_quaternion"]),
        start_velocity=twist,
    )


def dmp_from_msg(msg):
    """``lfd_msgs/msg/DMP`` -> dmp_core ``CartesianDMP``."""
    from dmp_core import CartesianDMP

    centers = np.asarray(msg.centers, dtype=float)
    n_basis = centers.shape[0]
    weights = np.asarray(msg.weights, dtype=float)
    if weights.size != 6 * n_basis:
        raise ValueError(f"DMP.weights has {weights.size} values, expected 6 x {n_basis}")
    formulation = {v: k for k, v in _FORMULATIONS.items()}.get(int(msg.formulation))
    if formulation is None:
        raise ValueError(f"DMP.formulation {msg.formulation} is not 0 or 1")
    sp, sq = arrays_from_poses([msg.start])
    gp, gq = arrays_from_poses([msg.goal])
    v, w = msg.start_velocity.linear, msg.start_velocity.angular
    return CartesianDMP.from_dict(
        {
            "type": "CartesianDMP",
            "quaternion_order": "wxyz",
            "formulation": formulation,
            "k": float(msg.k),
            "d": float(msg.d),
            "alpha_s": float(msg.alpha_s),
            "n_basis": n_basis,
            "centers": centers.tolist(),
            "widths": np.asarray(msg.widths, dtype=float).tolist(),
            "goal_filter_gain": float(msg.goal_filter_alpha),
            "phase_stop_gain": float(msg.phase_stop_alpha),
            "weights": weights.reshape(6, n_basis).tolist(),
            "start_position": sp[0].tolist(),
            "start_quaternion": sq[0].tolist(),
            "goal_position": gp[0].tolist(),
            "goal_quaternion": gq[0].tolist(),
            "start_velocity": [v.x, v.y, v.z],
            "start_angular_velocity": [w.x, w.y, w.z],
            "duration": float(msg.duration),
        }
    )


# -- task -----------------------------------------------------------------------------------------


def task_msg_from_task(task: Task, types: MessageFactory):
    """:class:`Task` -> ``lfd_msgs/msg/DMPLfDTask``."""
    segments = [
        types(
            "lfd_msgs/msg/DMPLfDTaskSegment",
            dmp=dmp_msg_from_dmp(s.dmp, types),
            reference_object=s.reference_object,
            goal_offset=pose_msg_from_pose(types, s.offset_position, s.offset_quaternion),
            gripper_action=int(s.gripper_action),
            event_kind=int(s.event_kind),
            held_object=s.held_object,
            start_time=float(s.start_time),
            end_time=float(s.end_time),
        )
        for s in task.segments
    ]
    return types(
        "lfd_msgs/msg/DMPLfDTask",
        header=_header(types, task.stamp, task.frame_id),
        name=task.name,
        source=task.source,
        robot_description=task.robot_description,
        end_effector_frame=task.end_effector_frame,
        objects=_scene_object_msgs(
            types, task.object_names, task.object_positions, task.object_quaternions
        ),
        segments=segments,
        parameters=parameters_msg_from_parameters(task.parameters, types),
    )


def task_from_msg(msg) -> Task:
    """``lfd_msgs/msg/DMPLfDTask`` (rclpy or rosbags) -> :class:`Task`."""
    segments = []
    for s in msg.segments:
        op, oq = arrays_from_poses([s.goal_offset])
        segments.append(
            TaskSegment(
                dmp=dmp_from_msg(s.dmp),
                reference_object=s.reference_object,
                offset_position=op[0],
                offset_quaternion=oq[0],
                gripper_action=GripperAction(int(s.gripper_action)),
                event_kind=EventKind(int(s.event_kind)),
                held_object=s.held_object,
                start_time=float(s.start_time),
                end_time=float(s.end_time),
            )
        )
    names, op, oq = _scene_objects_from_msgs(msg.objects)
    return Task(
        name=msg.name,
        source=msg.source,
        robot_description=msg.robot_description,
        end_effector_frame=msg.end_effector_frame,
        frame_id=msg.header.frame_id,
        stamp=_stamp_of(msg.header),
        object_names=names,
        object_positions=op,
        object_quaternions=oq,
        segments=segments,
        parameters=parameters_from_msg(msg.parameters),
    )

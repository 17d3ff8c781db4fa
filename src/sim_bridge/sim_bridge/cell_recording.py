"""What ``ros2 bag record -a`` stores in a real robot cell, made from a simulated demonstration.

A real cell has no ``/gripper_width`` or ``/tracked_objects``; :class:`CellBagWriter` writes what
its drivers publish instead, through :class:`dmp_lfd.io.bag_writer.Rosbag2Writer` (so the bag is
laid out as Jazzy's recorder lays it out):

``/joint_states`` (``sensor_msgs/msg/JointState``), two publishers
    the arm driver (arm joints with position, velocity and effort, 500 Hz in the teacher) and the
    gripper driver (only the finger joint as the real driver names it, the catalog's
    ``gripper_driver_joint``:
    ``finger_joint`` of the UR5e's Robotiq 2F-140 in rad, ``panda_finger_joint1`` of the Franka
    hand in m, the simulator's gripper coordinate) at its own rate and with its own stamps.
``/tf_static`` (``tf2_msgs/msg/TFMessage``, latched), once at the start
    ``<base> -> camera_link -> camera_color_optical_frame``: a camera above the table looking
    down (:class:`CameraMount`; camera_link x forward, z up; the optical frame z forward, x right,
    y down, REP 103).
``/tf``
    ``camera_color_optical_frame -> <object>_tag`` as a tag detector publishes it: the tracker's
    noisy, delayed object poses expressed in the camera frame (tag frame = object frame), stamped
    when observed.
Noise a real bag has
    ``/rosout`` (``rcl_interfaces/msg/Log``), ``/camera/color/image_raw`` (``sensor_msgs/msg/
    Image``, small rgb8 frames, best effort) and a service-event topic
    (:data:`SERVICE_EVENT_TOPIC`, ``rcl_interfaces/srv/GetParameters_Event``) whose schema is the
    ``SRV:`` text Jazzy's rosbag2 writes for service events, which rosbags' ``AnyReader`` cannot
    parse (as with real ``-a`` recordings).

Every message is logged a little after its stamp (:data:`RECEIVE_DELAY`), as a recorder receives
it; times are simulated seconds (``--use-sim-time``). :func:`write_cell_recording` writes a
teacher run (:func:`sim_bridge.teacher.perform`) this way.
"""

from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from dmp_lfd.io.bag_writer import Rosbag2Writer
from dmp_lfd.io.conversions import (
    RosbagsTypes,
    header_from_seconds,
    joint_state_msg,
    time_from_seconds,
)
from dmp_lfd.io.qos import qos_profile
from dmp_lfd.io.sources import DemonstrationSources
from dmp_lfd.kinematics.robots import ROBOTS
from dmp_lfd.transforms import pose_compose, pose_inverse, quaternion_from_matrix

__all__ = [
    "CAMERA_LINK",
    "CAMERA_OPTICAL_FRAME",
    "TAG_SUFFIX",
    "IMAGE_TOPIC",
    "SERVICE_EVENT_TOPIC",
    "SERVICE_EVENT_TYPE",
    "RECEIVE_DELAY",
    "CameraMount",
    "cell_typestore",
    "CellBagWriter",
    "write_cell_recording",
    "cell_sources",
]

CAMERA_LINK = "camera_link"
CAMERA_OPTICAL_FRAME = "camera_color_optical_frame"
TAG_SUFFIX = "_tag"
IMAGE_TOPIC = "/camera/color/image_raw"
SERVICE_EVENT_TOPIC = "/controller_manager/get_parameters/_service_event"
SERVICE_EVENT_TYPE = "rcl_interfaces/srv/GetParameters_Event"
#: Delay [s] from a message's publication to its reception by the recorder, per topic.
RECEIVE_DELAY = {
    "/joint_states": 0.0003,
    "/tf": 0.0005,
    "/tf_static": 0.0005,
    "/rosout": 0.0002,
    IMAGE_TOPIC: 0.002,
    SERVICE_EVENT_TOPIC: 0.0002,
}
#: camera_color_optical_frame in camera_link (wxyz): optical z = link x, x = -link y, y = -link z.
_OPTICAL_IN_LINK = np.array([0.5, -0.5, 0.5, -0.5])
# rcl_interfaces/msg/Log levels and service_msgs/msg/ServiceEventInfo event types.
_INFO, _WARN = 20, 30
_REQUEST_RECEIVED, _RESPONSE_SENT = 1, 2

# The GetParameters service types as rosidl generates them (REP 2012: the event carries the
# request and response as sequences of at most one); rosbags' Jazzy store has no services.
_GET_PARAMETERS_IDL = """
module rcl_interfaces { module srv {
  struct GetParameters_Request { sequence<string> names; };
  struct GetParameters_Response { sequence<rcl_interfaces::msg::ParameterValue> values; };
  struct GetParameters_Event {
    service_msgs::msg::ServiceEventInfo info;
    sequence<rcl_interfaces::srv::GetParameters_Request, 1> request;
    sequence<rcl_interfaces::srv::GetParameters_Response, 1> response;
  };
}; };
"""


def cell_typestore():
    """rosbags' ROS 2 Jazzy typestore plus the ``rcl_interfaces/srv/GetParameters_*`` types."""
    from rosbags.typesys import Stores, get_types_from_idl, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    store.register(get_types_from_idl(_GET_PARAMETERS_IDL))
    return store


@dataclass(frozen=True)
class CameraMount:
    """Where the cell's camera is, in the robot's base frame.

    Attributes
    ----------
    position : tuple of float
        Origin of ``camera_link`` [m].
    target : tuple of float
        Point [m] the camera looks at (camera_link x); its image up (camera_link z) points away
        from the robot (+x of the base).
    optical_offset : tuple of float
        Origin [m] of ``camera_color_optical_frame`` in ``camera_link`` (the colour sensor sits
        beside the link origin, as on a RealSense D435).
    """

    position: tuple = (0.55, 0.0, 1.10)
    target: tuple = (0.45, 0.0, 0.0)
    optical_offset: tuple = (0.0, 0.015, 0.0)

    def link_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``camera_link`` in the base frame: position (3,) [m], quaternion (4,) wxyz."""
        position = np.asarray(self.position, dtype=float)
        forward = np.asarray(self.target, dtype=float) - position
        forward /= np.linalg.norm(forward)
        up = np.array([1.0, 0.0, 0.0]) - forward[0] * forward
        up /= np.linalg.norm(up)
        rotation = np.column_stack([forward, np.cross(up, forward), up])
        return position, quaternion_from_matrix(rotation)

    def optical_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``camera_color_optical_frame`` in the base frame (position, quaternion wxyz)."""
        p, q = self.link_pose()
        return pose_compose(p, q, np.asarray(self.optical_offset, float), _OPTICAL_IN_LINK)


class CellBagWriter:
    """Write a cell's recording message by message (see the module docstring).

    Times are seconds; each message is stamped with the time given and logged
    :data:`RECEIVE_DELAY` later. Use it as a context manager, or call :meth:`close`.

    Parameters
    ----------
    path : path-like
        Bag directory to create (it must not exist).
    robot : {"ur5e", "panda"}
        A built-in robot: names the gripper joint (the catalog's ``gripper_driver_joint``).
    base_frame : str
        The robot base, parent of the camera (the project's ``world``: the arm's base frame).
    mount : CameraMount, optional
    storage, chunk_compression, max_bag_size
        As :class:`~dmp_lfd.io.bag_writer.Rosbag2Writer`.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        robot: str = "ur5e",
        *,
        base_frame: str = "world",
        mount: CameraMount | None = None,
        storage: str = "mcap",
        chunk_compression: str = "",
        max_bag_size: int = 0,
    ):
        if robot not in ROBOTS:
            raise ValueError(f"robot must be one of {sorted(ROBOTS)}, got {robot!r}")
        self.gripper_joint = ROBOTS[robot].gripper_driver_joint
        self.base_frame = base_frame
        self.mount = mount or CameraMount()
        self._optical = pose_inverse(*self.mount.optical_pose())  # base -> optical coordinates
        self._store = cell_typestore()
        self._types = RosbagsTypes(self._store)
        self._writer = Rosbag2Writer(
            path,
            storage,
            chunk_compression=chunk_compression,
            max_bag_size=max_bag_size,
            typestore=self._store,
        )
        self.path = self._writer.path
        drivers = [qos_profile(), qos_profile()]  # arm and gripper joint_state_broadcasters
        for topic, msgtype, qos in (
            ("/joint_states", "sensor_msgs/msg/JointState", drivers),
            ("/tf_static", "tf2_msgs/msg/TFMessage", None),
            ("/tf", "tf2_msgs/msg/TFMessage", None),
            (IMAGE_TOPIC, "sensor_msgs/msg/Image", None),
            ("/rosout", "rcl_interfaces/msg/Log", None),
            (SERVICE_EVENT_TOPIC, SERVICE_EVENT_TYPE, None),
        ):
            self._writer.add_topic(topic, msgtype, qos)

    def __enter__(self) -> "CellBagWriter":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Finish the bag (writes ``metadata.yaml``)."""
        self._writer.close()

    # -- message pieces ---------------------------------------------------------------------------
    def _transform(self, t: float, parent: str, child: str, p, q):
        v3, quat = "geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion"
        transform = self._types(
            "geometry_msgs/msg/Transform",
            translation=self._types(v3, x=float(p[0]), y=float(p[1]), z=float(p[2])),
            rotation=self._types(quat, w=float(q[0]), x=float(q[1]), y=float(q[2]), z=float(q[3])),
        )
        return self._types(
            "geometry_msgs/msg/TransformStamped",
            header=header_from_seconds(self._types, t, parent),
            child_frame_id=child,
            transform=transform,
        )

    def _write(self, topic: str, t: float, msg) -> None:
        # The MCAP publish time stays the log time, as rosbag2's MCAP plugin writes it.
        self._writer.write(topic, int(round((t + RECEIVE_DELAY[topic]) * 1e9)), msg)

    # -- topics -----------------------------------------------------------------------------------
    def arm_joint_state(self, t: float, names, position, velocity, effort) -> None:
        """The arm driver's ``/joint_states`` at ``t`` [s]: names (n,), rad, rad/s, N m."""
        msg = joint_state_msg(self._types, t, names, position, velocity, effort)
        self._write("/joint_states", t, msg)

    def gripper_joint_state(self, t: float, position: float, velocity: float = 0.0) -> None:
        """The gripper driver's ``/joint_states`` at ``t`` [s]: the finger joint alone."""
        msg = joint_state_msg(self._types, t, [self.gripper_joint], [position], [velocity])
        self._write("/joint_states", t, msg)

    def static_camera(self, t: float) -> None:
        """``/tf_static``: base -> camera_link -> camera_color_optical_frame, stamped ``t``."""
        link = self._transform(t, self.base_frame, CAMERA_LINK, *self.mount.link_pose())
        optical = self._transform(
            t, CAMERA_LINK, CAMERA_OPTICAL_FRAME, self.mount.optical_offset, _OPTICAL_IN_LINK
        )
        self._write(
            "/tf_static", t, self._types("tf2_msgs/msg/TFMessage", transforms=[link, optical])
        )

    def object_tags(self, t: float, poses: dict, stamp: float | None = None) -> None:
        """``/tf`` published at ``t``: one ``<name>_tag`` per object, observed at ``stamp``.

        ``poses``: name -> (position (3,) [m], quaternion (4,) wxyz) in the base frame.
        """
        stamp = t if stamp is None else stamp
        transforms = [
            self._transform(
                stamp, CAMERA_OPTICAL_FRAME, name + TAG_SUFFIX, *pose_compose(*self._optical, p, q)
            )
            for name, (p, q) in poses.items()
        ]
        self._write("/tf", t, self._types("tf2_msgs/msg/TFMessage", transforms=transforms))

    def image(self, t: float, rgb: np.ndarray) -> None:
        """One ``rgb8`` frame (height, width, 3) uint8 from the colour camera at ``t`` [s]."""
        rgb = np.ascontiguousarray(rgb, dtype=np.uint8)
        height, width = rgb.shape[:2]
        msg = self._types(
            "sensor_msgs/msg/Image",
            header=header_from_seconds(self._types, t, CAMERA_OPTICAL_FRAME),
            height=height,
            width=width,
            encoding="rgb8",
            is_bigendian=0,
            step=3 * width,
            data=rgb.reshape(-1),
        )
        self._write(IMAGE_TOPIC, t, msg)

    def log(self, t: float, node: str, text: str, level: int = _INFO, function: str = "") -> None:
        """One ``/rosout`` line of ``node`` at ``t`` [s] (level 10 debug ... 50 fatal)."""
        msg = self._types(
            "rcl_interfaces/msg/Log",
            stamp=time_from_seconds(self._types, t),
            level=level,
            name=node,
            msg=text,
            file="",
            function=function,
            line=0,
        )
        self._write("/rosout", t, msg)

    def parameter_request(self, t: float, sequence: int, names) -> None:
        """A ``get_parameters`` request for ``names`` received by the server at ``t`` [s], as
        service introspection (contents) publishes it."""
        request = self._types("rcl_interfaces/srv/GetParameters_Request", names=list(names))
        self._service_event(t, _REQUEST_RECEIVED, sequence, [request], [])

    def parameter_response(self, t: float, sequence: int, values) -> None:
        """The response with integer ``values`` the server sent at ``t`` [s]."""
        new = self._types
        response = new(
            "rcl_interfaces/srv/GetParameters_Response",
            values=[_integer_parameter(new, v) for v in values],
        )
        self._service_event(t, _RESPONSE_SENT, sequence, [], [response])

    def _service_event(self, t: float, kind: int, sequence: int, request, response) -> None:
        info = self._types(
            "service_msgs/msg/ServiceEventInfo",
            event_type=kind,
            stamp=time_from_seconds(self._types, t),
            client_gid=np.arange(1, 17, dtype=np.uint8),  # the calling client's gid
            sequence_number=sequence,
        )
        event = self._types(SERVICE_EVENT_TYPE, info=info, request=request, response=response)
        self._write(SERVICE_EVENT_TOPIC, t, event)

    def project(self, poses: dict, width: int, height: int, focal: float) -> dict:
        """Pixel (column, row) of each object's origin (``poses`` as :meth:`object_tags`) in a
        ``width`` x ``height`` pinhole image of the optical frame, focal length ``focal`` [px];
        objects behind the camera are left out."""
        pixels = {}
        for name, (p, _q) in poses.items():
            x, y, z = pose_compose(*self._optical, p, np.array([1.0, 0, 0, 0]))[0]
            if z > 1e-3:
                pixels[name] = (focal * x / z + width / 2, focal * y / z + height / 2)
        return pixels


def _integer_parameter(new, value: int):
    empty = np.zeros(0)
    return new(
        "rcl_interfaces/msg/ParameterValue",
        type=2,  # ParameterType.PARAMETER_INTEGER
        bool_value=False,
        integer_value=int(value),
        double_value=0.0,
        string_value="",
        byte_array_value=np.zeros(0, np.uint8),
        bool_array_value=np.zeros(0, bool),
        integer_array_value=np.zeros(0, np.int64),
        double_array_value=empty,
        string_array_value=[],
    )


_OBJECT_COLOURS = {"can": (200, 30, 30), "cup": (30, 60, 200)}


def _camera_frame(writer: CellBagWriter, poses: dict, width=32, height=24) -> np.ndarray:
    """A tiny synthetic colour frame: the table, a 3x3 patch per object where it projects."""
    frame = np.empty((height, width, 3), np.uint8)
    frame[:] = (150, 120, 90)
    for name, (u, v) in writer.project(poses, width, height, focal=40.0).items():
        col, row = int(round(u)), int(round(v))
        if 0 <= col < width and 0 <= row < height:
            colour = _OBJECT_COLOURS.get(name, (90, 90, 90))
            frame[max(row - 1, 0) : row + 2, max(col - 1, 0) : col + 2] = colour
    return frame


def _gripper_samples(recorder, info, rate: float, phase: float):
    """The gripper driver's samples: (t, position, velocity) at ``rate`` [Hz] from ``phase`` [s]
    after the first joint sample.

    A real driver reports the motor position, which stops where the fingers meet the object.
    The simulated 2F-140's driving joint keeps closing into its compliant linkage (0.035 m of
    opening by its coordinate while the pads hold a 0.064 m can), so the reported joint is the
    coordinate of the measured pad opening: the catalog's opening table inverted.
    """
    t = np.array([w[0] for w in recorder.widths])
    table = np.asarray(info.gripper_opening_table, dtype=float)
    order = np.argsort(table[:, 1])
    q = np.interp([w[1] for w in recorder.widths], table[order, 1], table[order, 0])
    times = np.arange(t[0] + phase, t[-1], 1.0 / rate)
    q_at = np.interp(times, t, q)
    return zip(times, q_at, np.gradient(q_at, times) if len(times) > 1 else np.zeros(len(times)))


def _latest_before(samples, times):
    """For each of ``times`` the last tracker sample published by then (or None)."""
    published = np.array([s[0] for s in samples])
    index = np.searchsorted(published, times, side="right") - 1
    return [samples[i] if i >= 0 else None for i in index]


def write_cell_recording(
    path: str | os.PathLike,
    sim,
    recorder,
    storage: str = "mcap",
    gripper_rate: float = 50.0,
    image_rate: float = 5.0,
) -> str:
    """Write a teacher run as a real cell records it (see the module docstring).

    Parameters
    ----------
    path : path-like
        Bag directory to create.
    sim : Simulation
        The simulation of the run (robot, joint names).
    recorder : object
        The run's samples, as :func:`sim_bridge.teacher.perform` returns them: ``joints``
        (t, q, dq, effort) with q over ``sim.joint_names``, ``widths`` (t, pad opening [m]) and
        ``objects`` (t, stamp, poses).
    storage : {"mcap", "sqlite3"}
    gripper_rate, image_rate : float
        Rates [Hz] of the gripper driver and the camera.

    Returns
    -------
    str
        The absolute bag path.
    """
    n_arm = len(sim.info.arm_joint_names)
    names = sim.joint_names[:n_arm]
    t0, t_end = recorder.joints[0][0], recorder.joints[-1][0]
    with CellBagWriter(path, sim.robot, storage=storage) as bag:
        # (publication time [s], topic, writer method, arguments), written as received.
        calls = [(t0, "/tf_static", bag.static_camera, (t0,))]
        calls += [
            (
                t,
                "/joint_states",
                bag.arm_joint_state,
                (t, names, q[:n_arm], dq[:n_arm], eff[:n_arm]),
            )
            for t, q, dq, eff in recorder.joints
        ]
        calls += [
            (t, "/joint_states", bag.gripper_joint_state, (t, q, dq))
            for t, q, dq in _gripper_samples(recorder, sim.info, gripper_rate, phase=0.007)
        ]
        calls += [(t, "/tf", bag.object_tags, (t, p, s)) for t, s, p in recorder.objects]
        image_times = np.arange(t0 + 0.013, t_end, 1.0 / image_rate)
        for t, sample in zip(image_times, _latest_before(recorder.objects, image_times)):
            frame = _camera_frame(bag, sample[2] if sample is not None else {})
            calls.append((t, IMAGE_TOPIC, bag.image, (t, frame)))
        calls += _cell_chatter(bag, t0, t_end)
        for _t, _topic, method, args in sorted(calls, key=lambda c: c[0] + RECEIVE_DELAY[c[1]]):
            method(*args)
    return str(bag.path)


def _cell_chatter(bag: CellBagWriter, t0: float, t_end: float) -> list:
    """The ``/rosout`` lines and the parameter call of a cell's drivers during the run."""
    lines = [
        (t0 + 0.001, "ur_ros2_control_node", "Robot connected to reverse interface.", _INFO),
        (t0 + 0.004, "robotiq_gripper_controller", "Gripper activated.", _INFO),
        (t0 + 0.010, "apriltag", "Detecting tag family 36h11, 2 tags configured.", _INFO),
        ((t0 + t_end) / 2, "apriltag", "Detection rate below 30 Hz.", _WARN),
        (t_end - 0.002, "ur_ros2_control_node", "Program stopped.", _INFO),
    ]
    calls = [(t, "/rosout", bag.log, (t, node, text, level)) for t, node, text, level in lines]
    t_call = t0 + 0.5
    served = t_call + 0.0008
    calls.append(
        (t_call, SERVICE_EVENT_TOPIC, bag.parameter_request, (t_call, 1, ["update_rate"]))
    )
    calls.append((served, SERVICE_EVENT_TOPIC, bag.parameter_response, (served, 1, [500])))
    return calls


def cell_sources(robot: str, object_names) -> DemonstrationSources:
    """The demonstration sources that read a bag of :class:`CellBagWriter`: the gripper driver's
    finger joint on ``/joint_states`` and the objects as tag frames on ``/tf``."""
    return DemonstrationSources(
        gripper_joint=ROBOTS[robot].gripper_driver_joint,
        objects_source="tf",
        object_frames=tuple(f"{name}={name}{TAG_SUFFIX}" for name in object_names),
    )

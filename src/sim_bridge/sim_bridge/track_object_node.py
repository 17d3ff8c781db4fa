"""ROS 2 node ``track_object``: the thesis's fake object recognition.

Subscribes ``/sim/object_poses`` (ground truth, lfd_msgs/TrackedObjects) and publishes
``/tracked_objects`` (lfd_msgs/TrackedObjects) at ``rate`` for the objects named in ``objects``,
with position noise, latency and drop-outs (:mod:`sim_bridge.tracking` does the work).

Times: observation stamps are those of the ground truth (simulated time); the latency is counted
on that time base, from the newest ground truth received. The publishing timer runs on the node's
clock, so with ``use_sim_time`` the rate is in simulated time.
"""

from __future__ import annotations

import rclpy
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node

from lfd_msgs.msg import SceneObject, TrackedObjects

from dmp_lfd.io.conversions import (RclpyTypes, pose_from_msg, pose_msg_from_pose,
                                   seconds_from_time, stamp_fields_from_seconds)

from .tracking import ObjectTracker, TrackerConfig, parse_hidden_windows

__all__ = ["TrackObjectNode", "main"]


def _range(lo, hi):
    return [FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)]


class TrackObjectNode(Node):
    """The tracking node (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__("track_object", **kwargs)
        ro = dict(read_only=True)
        objects = self.declare_parameter(
            "objects",
            ["can", "cup"],
            ParameterDescriptor(description="Names of the objects to track (empty = all)", **ro),
        ).value
        rate = self.declare_parameter(
            "rate", 30.0, ParameterDescriptor(description="Publishing rate [Hz]", floating_point_range=_range(0.1, 1000.0), **ro)
        ).value
        noise = self.declare_parameter(
            "noise_std",
            0.0,
            ParameterDescriptor(description="Position noise standard deviation [m]", floating_point_range=_range(0.0, 1.0), **ro),
        ).value
        latency = self.declare_parameter(
            "latency",
            0.0,
            ParameterDescriptor(description="Delay from observation to publication [s]", floating_point_range=_range(0.0, 10.0), **ro),
        ).value
        dropout = self.declare_parameter(
            "dropout_probability",
            0.0,
            ParameterDescriptor(
                description="Probability that an object is missing from one message", floating_point_range=_range(0.0, 1.0), **ro
            ),
        ).value
        hidden = self.declare_parameter(
            "hidden_windows",
            [""],
            ParameterDescriptor(
                description="Objects hidden for a time window, 'name:start:end' [s of observation time]", **ro
            ),
        ).value
        seed = self.declare_parameter(
            "seed",
            0,
            ParameterDescriptor(
                description="Seed of noise and drop-outs",
                integer_range=[IntegerRange(from_value=0, to_value=2**31 - 1, step=1)],
                **ro,
            ),
        ).value
        self.frame_id = "world"
        self.tracker = ObjectTracker(
            TrackerConfig(
                objects=[o for o in objects if o] or None,
                noise_std=noise,
                latency=latency,
                dropout_probability=dropout,
                hidden=parse_hidden_windows(hidden),
                seed=seed,
            )
        )
        self._latest = None
        self.pub = self.create_publisher(TrackedObjects, "/tracked_objects", 10)
        self.create_subscription(TrackedObjects, "/sim/object_poses", self._on_truth, 10)
        self.create_timer(1.0 / rate, self._on_timer)

    def _on_truth(self, msg: TrackedObjects) -> None:
        t = seconds_from_time(msg.header.stamp)
        if self._latest is not None and t < self._latest:
            # The simulation was reset: time went backwards, start over.
            self.tracker = ObjectTracker(self.tracker.config)
        self._latest = t
        self.frame_id = msg.header.frame_id or self.frame_id
        self.tracker.observe(t, {o.name: pose_from_msg(o.pose) for o in msg.objects})

    def _on_timer(self) -> None:
        if self._latest is None:
            return
        sample = self.tracker.sample(self._latest)
        if sample is None:
            return
        stamp, poses = sample
        out = TrackedObjects()
        out.header.stamp.sec, out.header.stamp.nanosec = stamp_fields_from_seconds(stamp)
        out.header.frame_id = self.frame_id
        for name, (p, q) in poses.items():
            obj = SceneObject()
            obj.name = name
            obj.pose = pose_msg_from_pose(RclpyTypes(), p, q)
            out.objects.append(obj)
        self.pub.publish(out)


def main(args=None) -> None:
    """Console script ``track_object``."""
    rclpy.init(args=args)
    node = None
    try:
        node = TrackObjectNode()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main()

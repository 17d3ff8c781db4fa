"""ROS 2 node ``track_object``: the thesis's fake object recognition.

Subscribes ``/sim/object_poses`` (ground truth, lfd_msgs/TrackedObjects) and publishes
``/tracked_objects`` (lfd_msgs/TrackedObjects) at ``rate`` for the objects named in ``objects``,
with position noise, latency and drop-outs (:mod:`sim_bridge.tracking` does the work).
Parameters: :class:`TrackObjectSettings` and the numbers of
:class:`~sim_bridge.tracking.TrackerConfig`, declared read-only from their specs
(:func:`dmp_lfd.ros.parameters.declare_settings`).

Times: observation stamps are those of the ground truth (simulated time); the latency is counted
on that time base, from the newest ground truth received. The publishing timer runs on the node's
clock, so with ``use_sim_time`` the rate is in simulated time.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from rclpy.node import Node

from dmp_lfd.io.conversions import (
    RclpyTypes,
    pose_from_msg,
    pose_msg_from_pose,
    seconds_from_time,
    stamp_fields_from_seconds,
)
from dmp_lfd.ros.parameters import declare_settings
from dmp_lfd.ros.run import run_node
from dmp_lfd.settings import setting
from lfd_msgs.msg import SceneObject, TrackedObjects

from .tracking import ObjectTracker, TrackerConfig, parse_hidden_windows

__all__ = ["TrackObjectNode", "TrackObjectSettings", "main"]


@dataclass
class TrackObjectSettings:
    """The node's own parameters (besides the numbers of
    :class:`~sim_bridge.tracking.TrackerConfig`).

    Attributes
    ----------
    objects : tuple of str
        Names of the objects to track (empty = all).
    rate : float
        [Hz] Publishing rate.
    hidden_windows : tuple of str
        Objects hidden for a time window, ``name:start:end`` with start and end in seconds of
        observation time.
    """

    objects: tuple = setting((), type=tuple[str, ...])
    rate: float = setting(30.0, 0.1, 1000.0)
    hidden_windows: tuple = setting((), type=tuple[str, ...])


class TrackObjectNode(Node):
    """The tracking node (see the module docstring)."""

    def __init__(self, **kwargs):
        super().__init__("track_object", **kwargs)
        own = self.node_settings = declare_settings(self, TrackObjectSettings)
        config = declare_settings(self, TrackerConfig)
        self.frame_id = "world"
        self.tracker = ObjectTracker(
            replace(
                config,
                objects=list(own.objects) or None,
                hidden=parse_hidden_windows(own.hidden_windows),
            )
        )
        self._latest = None
        self.pub = self.create_publisher(TrackedObjects, "/tracked_objects", 10)
        self.create_subscription(TrackedObjects, "/sim/object_poses", self._on_truth, 10)
        self.create_timer(1.0 / own.rate, self._on_timer)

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
    run_node(TrackObjectNode, args)


if __name__ == "__main__":
    main()

"""A recorded teacher demonstration is a readable rosbag2 bag that holds the true event times."""

import json
import os

import numpy as np
from rosbags.rosbag2 import Reader

from dmp_lfd.io.bags import lfd_typestore
from dmp_lfd.kinematics.robots import ROBOTS
from sim_bridge.teacher import record_demonstration


def test_recorded_coke_in_cup_demo_is_a_readable_bag_with_true_events(tmp_path):
    bag_path, truth = record_demonstration("coke_in_cup", seed=0, out_dir=str(tmp_path))
    assert truth["success"], "the demonstration itself must put the can in the cup"
    with open(bag_path + ".json") as handle:
        assert json.load(handle)["events"] == truth["events"]
    assert [e["kind"] for e in truth["events"]] == ["grasp", "release", "grasp", "release"]
    assert os.path.isfile(os.path.join(bag_path, "metadata.yaml"))

    store = lfd_typestore()
    joints, widths, objects = [], [], []
    with Reader(bag_path) as reader:
        assert {c.topic: c.msgtype for c in reader.connections} == {
            "/joint_states": "sensor_msgs/msg/JointState",
            "/gripper_width": "sensor_msgs/msg/JointState",
            "/tracked_objects": "lfd_msgs/msg/TrackedObjects",
        }
        assert all(c.msgcount > 0 for c in reader.connections)
        for conn, stamp, raw in reader.messages():
            msg = store.deserialize_cdr(raw, conn.msgtype)
            t = msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec
            if conn.topic == "/joint_states":
                joints.append((t, list(msg.name), msg.position.copy()))
            elif conn.topic == "/gripper_width":
                assert list(msg.name) == ["gripper_width"]
                widths.append((t, msg.position[0]))
            else:
                assert msg.header.frame_id == "world"
                objects.append((t, {o.name: o for o in msg.objects}))

    t_joint = np.array([j[0] for j in joints])
    assert joints[0][1][:6] == ROBOTS["ur5e"].arm_joint_names
    assert 495 < 1.0 / np.median(np.diff(t_joint)) < 505, "joint states at 500 Hz"
    t_obj = np.array([o[0] for o in objects])
    assert 25 < 1.0 / np.median(np.diff(t_obj)) < 35, "tracked objects at about 30 Hz"
    assert {"can", "cup"} <= set(objects[0][1])

    # Event times are measured from the first joint-state sample; the gripper must really act then.
    t0 = t_joint[0]
    tw = np.array([w[0] for w in widths]) - t0
    w = np.array([w[1] for w in widths])

    def width_at(t):
        return float(np.interp(t, tw, w))

    for event in truth["events"]:
        before, after = width_at(event["t"] - 0.05), width_at(event["t_end"] + 0.3)
        if event["kind"] == "grasp":
            assert before > 0.09 and 0.05 < after < 0.07, (
                event,
                before,
                after,
            )  # closed on the can
        else:
            assert before < 0.07 and after > 0.09, (event, before, after)
    assert truth["duration"] == round(t_joint[-1] - t0, 6)

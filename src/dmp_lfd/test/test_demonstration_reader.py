"""read_demonstration on bags shaped like real cells' recordings.

Each bag is written message by message with the project's Jazzy-format writer from one synthetic
Panda demonstration: the arm driver and the hand driver both publish on /joint_states, objects
come as mocap PoseStamped (in a mocap frame tied to the base by /tf_static) or as tags on /tf
behind a static camera chain; stamps are epoch nanoseconds with odd digits. The demonstration read
back must be the one written, and bad bags must get their codes.
"""

import numpy as np
import pytest

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.bag_writer import Rosbag2Writer
from dmp_lfd.io.bags import lfd_typestore
from dmp_lfd.io.demonstration_reader import read_demonstration
from dmp_lfd.io.sources import DemonstrationSources
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.kinematics.robots import ROBOTS
from dmp_lfd.learning import synthetic_demos as sd
from dmp_lfd.learning.task_learning import chain_joint_names, learn_task
from dmp_lfd.transforms import pose_compose, pose_inverse

EPOCH_NS = 1_765_432_109_876_543_211  # odd nanoseconds: float seconds would lose them
MOCAP_IN_WORLD = (np.array([0.3, -0.2, 0.05]), np.array([np.cos(0.3), 0.0, 0.0, np.sin(0.3)]))
PANDA = ROBOTS["panda"]


@pytest.fixture(scope="module")
def robot():
    return RobotModel.from_description("panda", "right_hand")


def _panda_demo(robot, **kwargs):
    """A synthetic demonstration with openings a Panda hand can make (at most 75 mm)."""
    demo = sd.joint_space_demo(robot, **kwargs).demonstration
    demo.gripper_width = np.minimum(demo.gripper_width, 0.075)
    return demo


@pytest.fixture(scope="module")
def demo(robot):
    return _panda_demo(robot, duration=12.0, rate=500.0, seed=1)


class _Bag:
    """A Rosbag2Writer with message constructors of the rosbags typestore."""

    def __init__(self, path, topics):
        self.store = lfd_typestore()
        self.writer = Rosbag2Writer(path, typestore=self.store)
        for topic, msgtype in topics.items():
            self.writer.add_topic(topic, msgtype)

    def new(self, msgtype, **fields):
        return self.store.types[msgtype](**fields)

    def header(self, stamp_ns, frame=""):
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        stamp = self.new("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)
        return self.new("std_msgs/msg/Header", stamp=stamp, frame_id=frame)

    def joint_state(self, topic, stamp_ns, names, q, log_ns=None):
        msg = self.new(
            "sensor_msgs/msg/JointState",
            header=self.header(stamp_ns),
            name=list(names),
            position=np.asarray(q, dtype=float).reshape(-1),
            velocity=np.zeros(0),
            effort=np.zeros(0),
        )
        self.writer.write(topic, int(stamp_ns if log_ns is None else log_ns), msg)

    def pose(self, p, q):
        return self.new(
            "geometry_msgs/msg/Pose",
            position=self.new("geometry_msgs/msg/Point", x=p[0], y=p[1], z=p[2]),
            orientation=self.new("geometry_msgs/msg/Quaternion", w=q[0], x=q[1], y=q[2], z=q[3]),
        )

    def transforms(self, topic, stamp_ns, edges, log_ns=None):
        """``edges``: (parent, child, p, q wxyz) each; logged at ``log_ns`` (default the
        stamp)."""
        v3, quat = "geometry_msgs/msg/Vector3", "geometry_msgs/msg/Quaternion"
        stamped = [
            self.new(
                "geometry_msgs/msg/TransformStamped",
                header=self.header(stamp_ns, parent),
                child_frame_id=child,
                transform=self.new(
                    "geometry_msgs/msg/Transform",
                    translation=self.new(v3, x=p[0], y=p[1], z=p[2]),
                    rotation=self.new(quat, w=q[0], x=q[1], y=q[2], z=q[3]),
                ),
            )
            for parent, child, p, q in edges
        ]
        msg = self.new("tf2_msgs/msg/TFMessage", transforms=stamped)
        self.writer.write(topic, int(stamp_ns if log_ns is None else log_ns), msg)

    def close(self):
        self.writer.close()


def _finger_from_width(width):
    """The Panda hand driver's panda_finger_joint1 [m] of an opening [m] (catalog table)."""
    table = np.asarray(PANDA.gripper_opening_table)
    order = np.argsort(table[:, 1])
    return np.interp(width, table[order, 1], table[order, 0])


def _write_arm_and_hand(bag, demo, hand_every=10, skip_joint=None):
    """Arm at every sample, the hand driver at every ``hand_every``-th, both on /joint_states."""
    names = [j for j in demo.joint_names if j != skip_joint]
    columns = [demo.joint_names.index(j) for j in names]
    for i, t in enumerate(demo.t):
        stamp = EPOCH_NS + int(round(t * 1e9))
        bag.joint_state("/joint_states", stamp, names, demo.joint_positions[i, columns])
        if i % hand_every == 0:
            finger = _finger_from_width(demo.gripper_width[i])
            bag.joint_state("/joint_states", stamp + 3_000_000, ["panda_finger_joint1"], [finger])


def _mocap_bag(path, demo, **kwargs):
    topics = {
        "/joint_states": "sensor_msgs/msg/JointState",
        "/tf_static": "tf2_msgs/msg/TFMessage",
    }
    topics |= {f"/mocap/{n}/pose": "geometry_msgs/msg/PoseStamped" for n in demo.object_names}
    bag = _Bag(path, topics)
    bag.transforms("/tf_static", EPOCH_NS, [("world", "mocap", *MOCAP_IN_WORLD)])
    _write_arm_and_hand(bag, demo, **kwargs)
    inverse = pose_inverse(*MOCAP_IN_WORLD)
    for k in range(0, int(demo.t[-1] * 120)):  # 120 Hz mocap, still objects
        stamp = EPOCH_NS + k * 8_333_333
        for n, p, q in zip(demo.object_names, demo.object_positions, demo.object_quaternions):
            msg = bag.new(
                "geometry_msgs/msg/PoseStamped",
                header=bag.header(stamp, "mocap"),
                pose=bag.pose(*pose_compose(*inverse, p, q)),
            )
            bag.writer.write(f"/mocap/{n}/pose", stamp + 1_000_000, msg)
    bag.close()
    return str(path)


MOCAP = DemonstrationSources(
    gripper_joint="panda_finger_joint1",
    objects_source="pose_stamped",
    object_topics=("can=/mocap/can/pose", "cup=/mocap/cup/pose"),
    base_frame="world",
)


def test_panda_hand_and_mocap_poses_read_back_as_recorded(tmp_path, robot, demo):
    path = _mocap_bag(tmp_path / "mocap", demo)
    read = read_demonstration(path, "panda", "right_hand", MOCAP, chain_joint_names(robot))
    assert read.n_samples == demo.n_samples  # the arm's rate, not the two publishers'
    assert read.joint_names == chain_joint_names(robot)
    np.testing.assert_array_equal(read.joint_positions, demo.joint_positions)
    # Integer stamps until the origin is subtracted: the sample times are the written ones.
    expected_t = np.array([int(round(t * 1e9)) for t in demo.t]) * 1e-9
    np.testing.assert_allclose(read.t, expected_t, rtol=0, atol=1e-12)
    assert read.stamp == divmod(EPOCH_NS, 1_000_000_000)
    # The hand at 50 Hz, 3 ms late, interpolated: within a millimetre while it moves.
    assert np.max(np.abs(read.gripper_width - demo.gripper_width)) < 1e-3
    assert read.object_names == ["can", "cup"] and read.frame_id == "world"
    np.testing.assert_allclose(read.object_positions, demo.object_positions, atol=1e-9)
    ours = learn_task(read, "mocap").task.segments
    truth = learn_task(demo, "truth").task.segments
    assert [s.reference_object for s in ours] == [s.reference_object for s in truth]
    for a, b in zip(ours, truth):
        assert abs(a.end_time - b.end_time) <= 0.020


def test_tags_on_tf_behind_a_static_camera_chain(tmp_path, robot, demo):
    camera = (np.array([0.5, 0.0, 1.2]), np.array([0.0, 1.0, 0.0, 0.0]))  # looking down
    optical = (np.zeros(3), np.array([0.5, -0.5, 0.5, -0.5]))
    topics = {"/joint_states": "sensor_msgs/msg/JointState", "/tf": "tf2_msgs/msg/TFMessage"}
    bag = _Bag(tmp_path / "tags", topics | {"/tf_static": "tf2_msgs/msg/TFMessage"})
    bag.transforms(
        "/tf_static",
        0,  # latched static transforms may carry any stamp
        [("world", "camera_link", *camera), ("camera_link", "camera_optical", *optical)],
    )
    _write_arm_and_hand(bag, demo)
    in_optical = pose_inverse(*pose_compose(*camera, *optical))
    for k in range(0, int(demo.t[-1] * 30)):
        stamp = EPOCH_NS + k * 33_333_333
        edges = [
            ("camera_optical", f"{n}_tag", *pose_compose(*in_optical, p, q))
            for n, p, q in zip(demo.object_names, demo.object_positions, demo.object_quaternions)
        ]
        bag.transforms("/tf", stamp, edges)
    bag.close()
    sources = DemonstrationSources(
        gripper_joint="panda_finger_joint1",
        objects_source="tf",
        object_frames=("can=can_tag", "cup=cup_tag"),
    )
    read = read_demonstration(
        bag.writer.path, "panda", "right_hand", sources, chain_joint_names(robot)
    )
    assert read.frame_id == "world"  # the root of the tree
    np.testing.assert_allclose(read.object_positions, demo.object_positions, atol=1e-9)
    q = read.object_quaternions
    dots = np.abs(np.sum(q * demo.object_quaternions, axis=1))
    np.testing.assert_allclose(dots, 1.0, atol=1e-9)


def _code(work):
    with pytest.raises(LearningError) as info:
        work()
    return info.value.code, str(info.value)


def test_bad_cell_bags_get_their_codes(tmp_path, robot, demo):
    chain = chain_joint_names(robot)
    short = _panda_demo(robot, duration=6.0, rate=100.0, seed=2)
    path = _mocap_bag(tmp_path / "no_joint7", short, skip_joint="joint7")
    code, text = _code(lambda: read_demonstration(path, "panda", "right_hand", MOCAP, chain))
    assert code == ErrorCode.MISSING_JOINT and "joint7" in text

    path = _mocap_bag(tmp_path / "good", short)
    missing = DemonstrationSources(
        gripper_joint="panda_finger_joint1",
        objects_source="pose_stamped",
        object_topics=("can=/vicon/can", "cup=/vicon/cup"),
    )
    code, text = _code(lambda: read_demonstration(path, "panda", "right_hand", missing, chain))
    assert code == ErrorCode.MISSING_TOPICS
    assert "/vicon/can" in text and "/vicon/cup" in text and "/mocap/can/pose" in text

    linear = DemonstrationSources(**{**MOCAP.__dict__, "gripper_mapping": "linear"})
    linear.gripper_scale = 10.0  # a joint in metres read as if it were a much larger unit
    code, text = _code(lambda: read_demonstration(path, "panda", "right_hand", linear, chain))
    assert code == ErrorCode.INVALID_GRIPPER_WIDTH and "panda_finger_joint1" in text

    width_topic = DemonstrationSources(
        gripper_topic="/joint_states",
        objects_source="pose_stamped",
        object_topics=MOCAP.object_topics,
    )
    code, text = _code(lambda: read_demonstration(path, "panda", "right_hand", width_topic, chain))
    assert code == ErrorCode.INVALID_SOURCES and "not an opening width" in text


def _tracked_objects(bag, demo, stamp_ns):
    objects = [
        bag.new("lfd_msgs/msg/SceneObject", name=n, pose=bag.pose(p, q))
        for n, p, q in zip(demo.object_names, demo.object_positions, demo.object_quaternions)
    ]
    header = bag.header(stamp_ns, "world")
    msg = bag.new("lfd_msgs/msg/TrackedObjects", header=header, objects=objects)
    bag.writer.write("/tracked_objects", int(stamp_ns) + 5_000_000, msg)


LFD_TOPICS = {
    "/joint_states": "sensor_msgs/msg/JointState",
    "/gripper_width": "sensor_msgs/msg/JointState",
    "/tracked_objects": "lfd_msgs/msg/TrackedObjects",
}


def _closed_and_refused(bag, demo, robot):
    """Finish ``bag`` with the objects of ``demo``; the code and message reading it raises."""
    _tracked_objects(bag, demo, EPOCH_NS)
    bag.close()
    chain = chain_joint_names(robot)
    return _code(lambda: read_demonstration(bag.writer.path, "panda", "", joint_names=chain))


def test_two_publishers_of_one_arm_joint_are_refused(tmp_path, robot):
    short = _panda_demo(robot, duration=2.0, rate=100.0, seed=3)
    bag = _Bag(tmp_path / "dup", LFD_TOPICS)
    for i, t in enumerate(short.t):
        stamp = EPOCH_NS + int(round(t * 1e9))
        bag.joint_state("/joint_states", stamp, short.joint_names, short.joint_positions[i])
        bag.joint_state("/joint_states", stamp + 1, ["joint7"], short.joint_positions[i, -1:])
        bag.joint_state("/gripper_width", stamp, ["gripper_width"], [0.05])
    code, text = _closed_and_refused(bag, short, robot)
    assert code == ErrorCode.DUPLICATE_JOINT_NAME and "joint7" in text


def test_simulated_time_zero_and_repeated_stamps(tmp_path, robot):
    """A stamp of 0 is a stamp (log times 2 ms later are not used); a driver's repeated stamp
    is merged with a line in the log, not refused."""
    short = _panda_demo(robot, duration=3.0, rate=100.0, seed=4)
    bag = _Bag(tmp_path / "sim", LFD_TOPICS)
    for i, t in enumerate(short.t):
        stamp = int(round(t * 1e9))
        q = short.joint_positions[i]
        bag.joint_state("/joint_states", stamp, short.joint_names, q, log_ns=stamp + 2_000_000)
        if i == 10:  # the driver publishes the same stamp twice
            bag.joint_state("/joint_states", stamp, short.joint_names, q, log_ns=stamp + 2_100_000)
        bag.joint_state("/gripper_width", stamp, ["gripper_width"], [short.gripper_width[i]])
    _tracked_objects(bag, short, 0)
    bag.close()
    lines = []
    read = read_demonstration(
        bag.writer.path, "panda", "", joint_names=chain_joint_names(robot), log=lines.append
    )
    assert read.stamp == (0, 0) and read.t[0] == 0.0
    np.testing.assert_allclose(read.t, short.t, atol=1e-9)
    assert read.n_samples == short.n_samples
    assert any("1 samples with a repeated stamp merged" in line for line in lines), lines


# -- recorders and drivers that do things their own way -------------------------------------------


def _cell_bag(path, demo, *, gripper_stamped=True, velocity_driver=False, gripper_topic=None):
    """Arm on /joint_states; the hand driver there (or on ``gripper_topic``), its stamps 0 when
    not ``gripper_stamped``; optionally a velocity-only conveyor driver; still objects as
    TrackedObjects in a ``camera`` frame tied to world by /tf_static."""
    topics = dict(LFD_TOPICS) | {"/tf_static": "tf2_msgs/msg/TFMessage"}
    del topics["/gripper_width"]
    if gripper_topic:
        topics[gripper_topic] = "sensor_msgs/msg/JointState"
    bag = _Bag(path, topics)
    camera = (np.array([0.2, 0.0, 1.0]), np.array([1.0, 0.0, 0.0, 0.0]))
    bag.transforms("/tf_static", EPOCH_NS, [("world", "camera", *camera)])
    for i, t in enumerate(demo.t):
        stamp = EPOCH_NS + int(round(t * 1e9))
        bag.joint_state("/joint_states", stamp, demo.joint_names, demo.joint_positions[i])
        finger = _finger_from_width(demo.gripper_width[i])
        gripper_stamp = stamp + 1_000_000 if gripper_stamped else 0
        bag.joint_state(
            gripper_topic or "/joint_states",
            gripper_stamp,
            ["panda_finger_joint1"],
            [finger],
            log_ns=stamp + 1_000_000,
        )
        if velocity_driver:
            msg = bag.new(
                "sensor_msgs/msg/JointState",
                header=bag.header(stamp),
                name=["conveyor"],
                position=np.zeros(0),
                velocity=np.array([0.1]),
                effort=np.zeros(0),
            )
            bag.writer.write("/joint_states", stamp + 2, msg)
    in_camera = demo.object_positions - camera[0]
    objects = [
        bag.new("lfd_msgs/msg/SceneObject", name=n, pose=bag.pose(p, [2.0, 0.0, 0.0, 0.0]))
        for n, p in zip(demo.object_names, in_camera)  # a non-unit quaternion from the tracker
    ]
    header = bag.header(EPOCH_NS, "/camera")
    msg = bag.new("lfd_msgs/msg/TrackedObjects", header=header, objects=objects)
    bag.writer.write("/tracked_objects", EPOCH_NS + 5_000_000, msg)
    bag.close()
    return str(bag.writer.path)


def test_drivers_that_do_things_their_own_way(tmp_path, robot):
    """An unstamped hand driver, a velocity-only driver, objects in a camera frame given with a
    leading slash and a non-unit quaternion: the demonstration reads as recorded."""
    short = _panda_demo(robot, duration=6.0, rate=100.0, seed=6)
    path = _cell_bag(tmp_path / "own_way", short, gripper_stamped=False, velocity_driver=True)
    sources = DemonstrationSources(gripper_joint="panda_finger_joint1", base_frame="world")
    lines = []
    read = read_demonstration(
        path, "panda", "right_hand", sources, chain_joint_names(robot), log=lines.append
    )
    assert any("['panda_finger_joint1'] is 0" in line for line in lines), lines
    assert np.max(np.abs(read.gripper_width - short.gripper_width)) < 2e-3
    np.testing.assert_allclose(read.object_positions, short.object_positions, atol=1e-9)
    np.testing.assert_allclose(read.object_quaternions, [[1.0, 0.0, 0.0, 0.0]] * 2)
    assert read.frame_id == "world"
    assert [s.reference_object for s in learn_task(read, "own").task.segments] == [
        s.reference_object for s in learn_task(short, "truth").task.segments
    ]


def test_a_hand_on_its_own_topic(tmp_path, robot):
    """franka_gripper publishes the fingers on its own JointState topic."""
    short = _panda_demo(robot, duration=4.0, rate=100.0, seed=7)
    topic = "/franka_gripper/joint_states"
    path = _cell_bag(tmp_path / "franka", short, gripper_topic=topic)
    sources = DemonstrationSources(
        gripper_topic=topic, gripper_joint="panda_finger_joint1", base_frame="world"
    )
    read = read_demonstration(path, "panda", "", sources, chain_joint_names(robot))
    assert np.max(np.abs(read.gripper_width - short.gripper_width)) < 2e-3


def test_unstamped_tags_are_timed_by_the_log(tmp_path, robot):
    """Tags on /tf with every stamp 0: the first sighting is the first logged, not the last."""
    short = _panda_demo(robot, duration=4.0, rate=100.0, seed=8)
    topics = {"/joint_states": "sensor_msgs/msg/JointState", "/tf": "tf2_msgs/msg/TFMessage"}
    bag = _Bag(tmp_path / "unstamped_tags", topics)
    _write_arm_and_hand(bag, short)
    for k in range(60):  # the can carried from y = +0.2 to y = -0.2, every stamp 0
        p = np.array([0.5, 0.2 - 0.4 * k / 59, 0.05])
        edge = ("world", "can_tag", p, np.array([1.0, 0.0, 0.0, 0.0]))
        bag.transforms("/tf", 0, [edge], log_ns=EPOCH_NS + k * 66_000_000)
    bag.close()
    sources = DemonstrationSources(
        gripper_joint="panda_finger_joint1", objects_source="tf", object_frames=("can=/can_tag",)
    )
    lines = []
    read = read_demonstration(
        bag.writer.path, "panda", "", sources, chain_joint_names(robot), log=lines.append
    )
    np.testing.assert_allclose(read.object_positions[0], [0.5, 0.2, 0.05], atol=1e-9)
    assert any("/tf: every header stamp is 0" in line for line in lines), lines


def test_too_little_to_learn_from(tmp_path, robot):
    short = _panda_demo(robot, duration=1.0, rate=100.0, seed=9)
    bag = _Bag(tmp_path / "one", LFD_TOPICS)
    bag.joint_state("/joint_states", EPOCH_NS, short.joint_names, short.joint_positions[0])
    bag.joint_state("/joint_states", EPOCH_NS, short.joint_names, short.joint_positions[1])
    bag.joint_state("/gripper_width", EPOCH_NS, ["gripper_width"], [0.05])
    code, text = _closed_and_refused(bag, short, robot)
    assert code == ErrorCode.EMPTY_DEMONSTRATION and "1 arm sample" in text
    hand_only = DemonstrationSources(  # a joint-state topic with the gripper alone
        joint_states_topic="/gripper_width", gripper_joint="gripper_width"
    )
    code, text = _code(lambda: read_demonstration(bag.writer.path, "", "", hand_only))
    assert code == ErrorCode.MISSING_JOINT and "arm_joints" in text

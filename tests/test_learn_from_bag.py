"""/learn_dmp_lfd with a bag path, as ``ros2 service call`` sends it, against a learn_node process.

The teacher records one demonstration twice: in the project's three topics, and as a real cell
records it (the gripper's finger joint from a second /joint_states publisher, camera tags on /tf
chained through /tf_static, /rosout, an image and service events). The one-line request of the
README learns and saves the first, with the answer short (``omit_task``); the cell bag, learned
through the service and through ``learn_cli``, gives the same task; bad paths and missing topics
get their codes.
"""

import os

import pytest
from cli_request import request_from_yaml
from ros_testing import spin_until, start_learn_node

from dmp_lfd.io import bags
from dmp_lfd.learn_cli import run as learn_cli
from lfd_msgs.srv import LearnDMPLfD

teacher = pytest.importorskip("sim_bridge.teacher")

R = LearnDMPLfD.Response


def _call(node, client, text):
    request = request_from_yaml(LearnDMPLfD, text)
    return spin_until(node, client.call_async(request), timeout_sec=60.0)


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    out = tmp_path_factory.mktemp("demos")
    config = teacher.TeacherConfig(recording="both")
    bag, truth = teacher.record_demonstration("coke_in_cup", 0, str(out), config)
    return bag, truth, os.path.join(str(out), truth["cell_bag"])


CELL_SOURCES = (
    "{gripper_joint: finger_joint, objects_source: tf, object_frames: [can=can_tag, cup=cup_tag]}"
)


def _same_task(a, b, tolerance=0.020):
    """Same segments (boundaries within ``tolerance`` [s]), references and gripper actions."""
    assert [s.reference_object for s in a.segments] == [s.reference_object for s in b.segments]
    assert [s.gripper_action for s in a.segments] == [s.gripper_action for s in b.segments]
    for x, y in zip(a.segments, b.segments):
        assert abs(x.end_time - y.end_time) <= tolerance, (x.end_time, y.end_time)


def _refusals(bag, tmp_path):
    """(request YAML, code, words of the message) of bad bag requests."""
    refusals = [
        (
            f"{{demonstration_bag_path: {tmp_path}/nowhere, task_name: a}}",
            R.BAG_NOT_FOUND,
            "no such",
        ),
        (
            "{demonstration_bag_path: /etc, task_name: a}",
            R.BAG_NOT_FOUND,
            "demonstration_directories",
        ),
        (
            f"{{demonstration_bag_path: {bag}, task_name: a, "
            "sources: {objects_topic: /apriltag/detections}}",
            R.MISSING_TOPICS,
            "/apriltag/detections",
        ),
        (
            f"{{demonstration_bag_path: {bag}, task_name: a, sources: {{objects_source: tf}}}}",
            R.INVALID_SOURCES,
            "object_frames",
        ),
        (
            f"{{demonstration_bag_path: {bag}, task_name: a, "
            "demonstration: {gripper_width: [0.1, 0.1]}}",
            R.INVALID_SOURCES,
            "not both",
        ),
    ]
    (tmp_path / "empty").mkdir()
    refusals.append(
        (f"{{demonstration_bag_path: {tmp_path}/empty, task_name: a}}", R.BAG_NOT_FOUND, "empty")
    )
    return refusals


def test_the_readme_one_line_call_learns_a_recorded_bag(
    ros_node, start_process, tmp_path, recorded
):
    bag, truth, cell_bag = recorded
    out = tmp_path / "tasks"
    _, client = start_learn_node(
        ros_node,
        start_process,
        {
            "output_directory": out,
            "robot_description": "ur5e",
            "roll_axis": teacher.ROLL_AXIS,
            "demonstration_directories": [os.path.dirname(bag), str(tmp_path)],
        },
    )

    response = _call(
        ros_node,
        client,
        f"{{demonstration_bag_path: {bag}, task_name: coke, save: true, omit_task: true}}",
    )
    assert response.success, response.error_msg
    assert response.bag_path == str(out / "coke")
    assert len(response.task.segments) == 0  # left out: the answer is a few lines
    saved = bags.read_task(response.bag_path)
    refs = [s.reference_object for s in saved.segments]
    assert "can" in refs and "cup" in refs
    grasp = next(e["t"] for e in truth["events"] if e["kind"] == "grasp")
    assert min(abs(s.end_time - grasp) for s in saved.segments) < 0.1

    for text, code, words in _refusals(bag, tmp_path):
        response = _call(ros_node, client, text)
        assert not response.success and response.error_code == code, (text, response.error_msg)
        assert words in response.error_msg, (text, response.error_msg)

    response = _call(ros_node, client, f"{{demonstration_bag_path: {bag}, task_name: again}}")
    assert response.success and len(response.task.segments) == len(saved.segments)

    response = _call(
        ros_node,
        client,
        f"{{demonstration_bag_path: {cell_bag}, task_name: cell, save: true, omit_task: true, "
        f"sources: {CELL_SOURCES}}}",
    )
    assert response.success, response.error_msg
    _same_task(saved, bags.read_task(response.bag_path))


def test_learn_cli_learns_the_cell_bag_like_the_three_topic_bag(tmp_path, recorded, capsys):
    bag, _, cell_bag = recorded
    common = ["--robot", "ur5e", "--ee-frame", "tcp", "--out", str(tmp_path)]
    assert learn_cli([bag, *common, "--name", "lfd"]) == 0
    cell = [
        cell_bag,
        *common,
        "--name",
        "cell",
        "--gripper-joint",
        "finger_joint",
        "--objects-source",
        "tf",
        "--object-frames",
        "can=can_tag,cup=cup_tag",
    ]
    assert learn_cli(cell) == 0
    _same_task(bags.read_task(tmp_path / "lfd"), bags.read_task(tmp_path / "cell"))
    capsys.readouterr()
    # Pointing the width topic option at the finger joint's topic is refused, not misread.
    wrong = cell[:-6] + ["--gripper-topic", "/joint_states", "--name", "wrong", *cell[-4:]]
    assert learn_cli(wrong) == 2
    assert "not an opening width" in capsys.readouterr().err


def test_the_teachers_bag_is_in_the_order_a_recorder_writes(recorded):
    """Every topic up to any cut: a recorder killed mid-run leaves all three topics."""
    from mcap.reader import make_reader

    bag, _, _ = recorded
    mcap = next(f for f in os.listdir(bag) if f.endswith(".mcap"))
    with open(os.path.join(bag, mcap), "rb") as handle:
        reader = make_reader(handle)
        stream = [(m.log_time, c.topic) for _, c, m in reader.iter_messages(log_time_order=False)]
    log_times = [t for t, _ in stream]
    assert log_times == sorted(log_times)
    first_tenth = {topic for _, topic in stream[: len(stream) // 10]}
    assert first_tenth == {"/joint_states", "/gripper_width", "/tracked_objects"}

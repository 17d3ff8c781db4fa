"""``learn_cli`` on bags a recorder left behind: every storage fault is one line and exit 2.

A truncated MCAP without ``metadata.yaml`` (the recorder was killed) still learns, with a warning
saying how much was read; a wrong path, an empty directory, a broken ``metadata.yaml`` or storage
file, and missing topics are refused in one line naming the problem.
"""

import os
import shutil

import pytest

from dmp_lfd.io import bags
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.learn_cli import run as learn_cli
from dmp_lfd.learning import synthetic_demos as sd


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    robot = RobotModel.from_description("panda", "right_hand")
    demo = sd.joint_space_demo(robot, duration=12.0, rate=200.0, seed=5).demonstration
    path = bags.write_demonstration(demo, tmp_path_factory.mktemp("bags") / "demo")
    return robot, path


def _cli(bag, out, *extra):
    args = [str(bag), "--robot", "panda", "--ee-frame", "right_hand", "--out", str(out)]
    return learn_cli([*args, "--name", "task", "--overwrite", *extra])


def _one_line_error(capsys, *words):
    err = capsys.readouterr().err
    lines = [line for line in err.splitlines() if line]
    assert len(lines) == 1 and lines[0].startswith("error "), err
    assert "Traceback" not in err
    for word in words:
        assert word in lines[0], (word, lines[0])
    return lines[0]


def test_a_killed_recorders_bag_learns_up_to_the_cut(tmp_path, recorded, capsys):
    _, path = recorded
    killed = tmp_path / "killed"
    killed.mkdir()
    mcap = next(f for f in os.listdir(path) if f.endswith(".mcap"))
    data = open(os.path.join(path, mcap), "rb").read()
    (killed / mcap).write_bytes(data[: int(len(data) * 0.97)])  # no footer, no metadata.yaml
    assert _cli(killed, tmp_path / "out") == 0
    captured = capsys.readouterr()
    assert "truncated" in captured.err and "Traceback" not in captured.err
    assert os.path.isdir(tmp_path / "out" / "task")


def test_storage_faults_are_one_line_and_exit_2(tmp_path, recorded, capsys):
    _, path = recorded
    assert _cli(tmp_path / "nowhere", tmp_path) == 2
    _one_line_error(capsys, "BAG_NOT_FOUND", "nowhere")

    (tmp_path / "empty").mkdir()
    assert _cli(tmp_path / "empty", tmp_path) == 2
    _one_line_error(capsys, "BAG_NOT_FOUND")

    broken = tmp_path / "broken_metadata"
    shutil.copytree(path, broken)
    (broken / "metadata.yaml").write_text("rosbag2_bagfile_information: [unclosed\n")
    assert _cli(broken, tmp_path) == 2
    _one_line_error(capsys, "BAG_UNREADABLE", "metadata.yaml")

    garbage = tmp_path / "garbage"
    shutil.copytree(path, garbage)
    for name in os.listdir(garbage):
        if name.endswith(".mcap"):
            (garbage / name).write_bytes(b"not a bag at all" * 100)
    assert _cli(garbage, tmp_path) == 2
    _one_line_error(capsys, "BAG_UNREADABLE")

    assert _cli(path, tmp_path, "--objects-topic", "/apriltag/detections") == 2
    line = _one_line_error(capsys, "MISSING_TOPICS", "/apriltag/detections", "/tracked_objects")
    assert "/joint_states (sensor_msgs/msg/JointState)" in line


def test_a_storage_file_names_the_task_after_its_bag(tmp_path, recorded):
    _, path = recorded
    mcap = next(f for f in os.listdir(path) if f.endswith(".mcap"))
    args = [os.path.join(path, mcap), "--robot", "panda", "--ee-frame", "right_hand"]
    assert learn_cli([*args, "--out", str(tmp_path)]) == 0
    assert os.path.isdir(tmp_path / "demo") and not os.path.exists(tmp_path / mcap)

"""Forward kinematics: the vectorised chain equals Pinocchio; clear errors for bad input."""

import numpy as np
import pinocchio as pin
import pytest

from dmp_lfd.errors import ErrorCode, FrameNotFound, InvalidRobotDescription, UnknownJoint
from dmp_lfd.kinematics import robot_model as rm_module
from dmp_lfd.kinematics.robot_model import RobotModel
from dmp_lfd.transforms import quaternion_from_matrix


def _joint(name, kind, parent, child, xyz, rpy, axis, lower="-3", upper="3"):
    """One URDF ``<joint>`` element of the toy robot, on three lines."""
    return (
        f'  <joint name="{name}" type="{kind}">'
        f'<parent link="{parent}"/><child link="{child}"/>\n'
        f'    <origin xyz="{xyz}" rpy="{rpy}"/><axis xyz="{axis}"/>\n'
        f'    <limit lower="{lower}" upper="{upper}" effort="1" velocity="1"/></joint>\n'
    )


URDF = (
    '<?xml version="1.0"?>\n<robot name="toy">\n  <link name="base"/>\n'
    '  <link name="l1"/><link name="l2"/><link name="l3"/><link name="tool"/>\n'
    + _joint("j1", "revolute", "base", "l1", "0 0 0.3", "0 0 0.2", "0 0 1")
    + _joint("j2", "revolute", "l1", "l2", "0.1 0 0.2", "0.3 0 0", "0 0.6 0.8")
    + _joint("j3", "prismatic", "l2", "l3", "0 0.1 0.2", "0 0.4 0", "1 0 0", "0", "0.2")
    + _joint("j4", "revolute", "l3", "tool", "0 0 0.1", "0 0 0", "0 -1 0")
    + "</robot>\n"
)


@pytest.fixture(scope="module")
def toy_urdf(tmp_path_factory):
    path = tmp_path_factory.mktemp("robot") / "toy.urdf"
    path.write_text(URDF)
    return str(path)


def _pinocchio_reference(model: RobotModel, names, q):
    full = model.full_configurations(names, q)
    pos, quat = [], []
    for row in full:
        pin.forwardKinematics(model.model, model.data, row)
        placement = pin.updateFramePlacement(model.model, model.data, model.frame_id)
        pos.append(placement.translation.copy())
        quat.append(quaternion_from_matrix(placement.rotation))
    return np.array(pos), np.array(quat)


def _check_against_pinocchio(model, names, n=300, seed=0):
    q = np.random.default_rng(seed).uniform(-2.5, 2.5, (n, len(names)))
    pos, quat = model.forward_kinematics(names, q)
    ref_pos, ref_quat = _pinocchio_reference(model, names, q)
    np.testing.assert_allclose(pos, ref_pos, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", quat, ref_quat)), 1.0, atol=1e-12)
    assert np.all(quat[:, 0] >= 0)


@pytest.mark.parametrize("robot", ["panda", "ur5e"])
def test_mjcf_robot_matches_pinocchio(robot):
    try:
        model = RobotModel.from_description(robot, "right_hand")
    except InvalidRobotDescription:
        pytest.skip(f"no {robot} model available")
    _check_against_pinocchio(model, model.joint_names)
    # Joint order given by the demonstration, not the model's.
    _check_against_pinocchio(model, list(reversed(model.joint_names)))


def test_urdf_unaligned_axes_and_prismatic(toy_urdf, monkeypatch):
    model = RobotModel.from_description(toy_urdf, "tool")
    assert model.joint_names == ["j1", "j2", "j3", "j4"]
    _check_against_pinocchio(model, model.joint_names)
    monkeypatch.setattr(rm_module, "_chain_fk_kernel", None)  # the numpy path, without numba
    _check_against_pinocchio(model, model.joint_names)
    _check_against_pinocchio(model, ["j2", "j4"])  # the others stay neutral


def test_unknown_joint_lists_valid(toy_urdf):
    model = RobotModel.from_description(toy_urdf, "tool")
    with pytest.raises(UnknownJoint) as info:
        model.forward_kinematics(["j1", "elbow"], np.zeros((2, 2)))
    assert info.value.code == ErrorCode.UNKNOWN_JOINT
    assert "elbow" in str(info.value) and "j3" in str(info.value)


def test_unknown_frame_lists_frames(toy_urdf):
    with pytest.raises(FrameNotFound) as info:
        RobotModel.from_description(toy_urdf, "gripper")
    assert info.value.code == ErrorCode.UNKNOWN_FRAME
    assert "tool" in str(info.value)


def test_invalid_descriptions(tmp_path):
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link")
    for description in ["", str(tmp_path / "missing.urdf"), str(bad), "no_such_robot_name"]:
        with pytest.raises(InvalidRobotDescription) as info:
            RobotModel.from_description(description, "tool")
        assert info.value.code == ErrorCode.INVALID_ROBOT_DESCRIPTION

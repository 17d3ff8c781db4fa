"""Cartesian IK (dmp_lfd.kinematics.ik) on the Panda and UR5e models, without ROS."""

import importlib.util
import os

import numpy as np
import pytest

pin = pytest.importorskip("pinocchio")

from dmp_lfd.kinematics.ik import CartesianIK, IKSettings  # noqa: E402
from dmp_lfd.kinematics.ik_exceptions import (  # noqa: E402
    FrameNotFound,
    IKError,
    InvalidTarget,
    JointNotFound,
    TargetUnreachable,
)

PANDA_HOME = np.array([0.0, -0.4617, 0.0, -2.5122, 0.0, 2.0505, 0.7854])
DT = 0.002


def _robosuite_panda():
    spec = importlib.util.find_spec("robosuite")
    if spec is None:
        pytest.skip("robosuite assets not installed")
    path = os.path.join(
        list(spec.submodule_search_locations)[0],
        "models",
        "assets",
        "robots",
        "panda",
        "robot.xml",
    )
    return pin.buildModelFromMJCF(path)


@pytest.fixture(scope="module")
def panda_model():
    try:
        from sim_bridge.robots import model_path

        return pin.buildModelFromMJCF(model_path("panda")), "tcp"
    except ImportError:
        return _robosuite_panda(), "right_hand"


@pytest.fixture
def panda(panda_model):
    model, frame = panda_model
    ik = CartesianIK(model, frame, posture=PANDA_HOME)
    ik.reset(PANDA_HOME)
    return ik


def test_frame_not_found_lists_frames(panda_model):
    model, _ = panda_model
    with pytest.raises(FrameNotFound) as info:
        CartesianIK(model, "no_such_frame")
    assert info.value.frame == "no_such_frame"
    assert len(info.value.valid) == len(model.frames)
    assert isinstance(info.value, IKError)


def test_unknown_joint(panda_model):
    model, frame = panda_model
    with pytest.raises(JointNotFound) as info:
        CartesianIK(model, frame, ["joint1", "elbow"])
    assert info.value.joints == ["elbow"]


def test_default_joints_are_the_arm_chain(panda):
    assert panda.joint_names == [f"joint{i}" for i in range(1, 8)]


def test_tracks_a_moving_target(panda):
    p0, q0 = panda.forward_kinematics(PANDA_HOME)
    worst = 0.0
    for i in range(1500):
        t = i * DT
        target = p0 + np.array([0.1 * np.sin(t), 0.08 * np.sin(2 * t), 0.05 * (1 - np.cos(t))])
        q = panda.step(target, q0, DT)
        if i > 5:
            p, qq = panda.forward_kinematics(q)
            worst = max(worst, np.linalg.norm(p - target))
    assert worst < 1e-4
    assert abs(abs(np.dot(qq, q0)) - 1.0) < 1e-8


def test_respects_position_and_velocity_limits(panda):
    p0, q0 = panda.forward_kinematics(PANDA_HOME)
    prev = panda.q.copy()
    lo = panda.lower_limits + panda.settings.position_margin - 1e-9
    hi = panda.upper_limits - panda.settings.position_margin + 1e-9
    with pytest.raises(TargetUnreachable):
        for _ in range(2000):  # far away and low: drives several joints into their limits
            q = panda.step(p0 + [0.6, 0.0, -0.6], q0, DT)
            assert np.all(q >= lo) and np.all(q <= hi)
            assert np.all(np.abs(q - prev) <= panda.velocity_limits * DT + 1e-12)
            prev = q.copy()


def test_unreachable_target_carries_context(panda):
    p0, q0 = panda.forward_kinematics(PANDA_HOME)
    target = p0 + [2.0, 0.0, 0.0]
    with pytest.raises(TargetUnreachable) as info:
        for _ in range(int(3.0 / DT)):  # longer than the unreachable timeout
            panda.step(target, q0, DT)
    err = info.value
    np.testing.assert_allclose(err.position, target)
    assert err.position_error > 0.5
    assert err.q.shape == (7,)


def test_solve_reports_failure_instead_of_looping(panda):
    p0, q0 = panda.forward_kinematics(PANDA_HOME)
    with pytest.raises(TargetUnreachable):
        panda.solve(p0 + [2.0, 0.0, 0.0], q0, PANDA_HOME, max_iterations=50)


def test_solve_reaches_random_reachable_poses(panda):
    rng = np.random.default_rng(3)
    for _ in range(5):
        q_goal = PANDA_HOME + rng.uniform(-0.4, 0.4, 7)
        p, q = panda.forward_kinematics(q_goal)
        panda.solve(p, q, PANDA_HOME)
        p2, q2 = panda.forward_kinematics(panda.q)
        assert np.linalg.norm(p2 - p) < 1e-4
        assert abs(abs(np.dot(q2, q)) - 1.0) < 1e-6


def test_solve_without_posture_reaches_the_pose_exactly(panda):
    """The posture term biases a damped solve on the redundant Panda; without it, any tolerance."""
    rng = np.random.default_rng(5)
    gain = panda.settings.posture_gain
    for _ in range(3):
        q_goal = PANDA_HOME + rng.uniform(-0.4, 0.4, 7)
        p, q = panda.forward_kinematics(q_goal)
        with pytest.raises(TargetUnreachable):
            panda.solve(p, q, PANDA_HOME, position_tolerance=1e-8, orientation_tolerance=1e-8)
        assert panda.settings.posture_gain == gain > 0.0  # restored after the solve
        panda.solve(
            p, q, PANDA_HOME, position_tolerance=1e-8, orientation_tolerance=1e-8, posture_gain=0.0
        )
        p2, q2 = panda.forward_kinematics(panda.q)
        assert np.linalg.norm(p2 - p) < 1e-8
        assert abs(abs(np.dot(q2, q)) - 1.0) < 1e-12
        assert panda.settings.posture_gain == gain


def test_null_space_posture_keeps_the_end_effector(panda_model):
    model, frame = panda_model
    ik = CartesianIK(model, frame, posture=PANDA_HOME, settings=IKSettings(posture_gain=5.0))
    start = PANDA_HOME + np.array([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 0.0])
    ik.reset(start)
    p, q = ik.forward_kinematics(start)
    ik.solve(p, q, start)  # settle the end effector exactly
    before = np.linalg.norm(ik.q - PANDA_HOME)
    for _ in range(1000):
        ik.step(p, q, DT)
    p2, _ = ik.forward_kinematics(ik.q)
    assert np.linalg.norm(ik.q - PANDA_HOME) < 0.9 * before  # only the self-motion part can go
    assert np.linalg.norm(p2 - p) < 1e-4


def test_invalid_targets(panda):
    p0, q0 = panda.forward_kinematics(PANDA_HOME)
    with pytest.raises(InvalidTarget):
        panda.step(p0, 2.0 * q0, DT)
    with pytest.raises(InvalidTarget):
        panda.step([np.nan, 0.0, 0.0], q0, DT)


def test_ur5e_tracks_without_posture_bias():
    try:
        from dmp_lfd.kinematics.robots import ROBOTS
        from sim_bridge.robots import model_path
    except ImportError:
        pytest.skip("sim_bridge not available")
    model = pin.buildModelFromMJCF(model_path("ur5e"))
    ik = CartesianIK(model, "tcp")
    assert ik.settings.posture_gain == 0.0
    home = np.array(ROBOTS["ur5e"].home_configuration)
    p0, q0 = ik.forward_kinematics(home)
    ik.solve(p0 + [0.1, 0.1, 0.05], q0, home)
    p, _ = ik.forward_kinematics(ik.q)
    assert np.linalg.norm(p - (p0 + [0.1, 0.1, 0.05])) < 1e-4

"""Task execution in-process on sim_bridge's Simulation (sim_bridge.in_process), without ROS.

The tasks here are built by hand from minimum-jerk paths, so these tests do not depend on the
learning pipeline (tests/test_end_to_end.py covers learn + execute).
"""

import numpy as np
import pytest

pytest.importorskip("mujoco")
sim_mod = pytest.importorskip("sim_bridge.simulation")
from dmp_core import CartesianDMP  # noqa: E402
from dmp_lfd.execution import (
    ExecuteErrorCode,
    ExecutionError,
    ExecutionSegment,  # noqa: E402
    ExecutionSettings,
    ExecutionState,
    TaskExecution,
)
from dmp_lfd.learning.segmentation import GripperAction  # noqa: E402
from sim_bridge import judge  # noqa: E402
from sim_bridge.in_process import SimulatedTracker, run_in_simulation  # noqa: E402

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down, fingers closing along world y (wxyz)
GRASP_Z = 0.07  # tcp above the can's base when grasping [m]
RELEASE_Z = 0.21  # tcp above the cup's base when releasing [m]


def _min_jerk_path(points, durations, rate=100.0):
    t, p = [0.0], [np.asarray(points[0], dtype=float)]
    t0 = 0.0
    for a, b, d in zip(points[:-1], points[1:], durations):
        a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
        for x in np.arange(1, int(d * rate) + 1) / rate:
            u = x / d
            t.append(t0 + x)
            p.append(a + (b - a) * (10 * u**3 - 15 * u**4 + 6 * u**5))
        t0 += d
    return np.array(t), np.array(p)


def _segment(points, durations, **kw):
    t, p = _min_jerk_path(points, durations)
    dmp = CartesianDMP(n_basis=30).fit(t, p, np.tile(DOWN, (len(t), 1)))
    return ExecutionSegment(dmp, **kw)


def coke_in_cup_segments(sim, grasp_offset=(0.0, 0.0, GRASP_Z)):
    """Approach + grasp the can, carry it above the cup + release, retreat (thesis experiment
    I)."""
    poses = sim.object_poses()
    can, cup = poses["can"][0], poses["cup"][0]
    home = sim.end_effector_pose()[0]
    g = np.asarray(grasp_offset)
    r = np.array([0.0, 0.0, RELEASE_Z])
    return [
        _segment(
            [home, can + [0, 0, 0.22], can + g],
            [1.5, 1.2],
            reference_object="can",
            goal_offset_position=g,
            goal_offset_quaternion=DOWN,
            gripper_action=GripperAction.GRASP,
        ),
        _segment(
            [can + g, can + [0, 0, 0.25], cup + r],
            [1.0, 1.5],
            reference_object="cup",
            goal_offset_position=r,
            goal_offset_quaternion=DOWN,
            gripper_action=GripperAction.RELEASE,
            held_object="can",
        ),
        _segment([cup + r, cup + [0, 0, 0.32]], [1.0]),
    ]


@pytest.fixture(scope="module")
def panda_sim():
    sim = sim_mod.Simulation("panda")
    yield sim
    sim.close()


@pytest.fixture
def sim(panda_sim):
    panda_sim.reset()
    return panda_sim


def _push_cup(dy):
    def push(s):
        p, q = s.object_poses()["cup"]
        s.move_object("cup", p + [0.0, dy, 0.0], q, duration=1.0)

    return push


def test_error_codes_match_the_action_definition():
    action = pytest.importorskip("lfd_msgs.action")
    result = action.ExecuteTask.Result
    for code in ExecuteErrorCode:
        assert getattr(result, code.name) == code.value


def test_can_ends_in_the_cup_after_the_cup_is_pushed_mid_run(sim):
    segments = coke_in_cup_segments(sim)
    run = run_in_simulation(
        sim,
        segments,
        events=[(3.8, _push_cup(0.10))],
        tracker=SimulatedTracker(rate=30, noise=0.001, latency=0.03, seed=1),
    )
    assert run.result.success, run.result.error_msg
    assert run.result.segments_completed == 3
    assert run.result.goal_updates > 3
    assert judge.can_in_cup(*(sim.object_poses()[n] for n in ("can", "cup")))
    assert sim.object_poses()["cup"][0][1] == pytest.approx(0.25, abs=0.01)


def test_commanded_motion_is_smooth_across_segments(sim):
    segments = coke_in_cup_segments(sim)
    targets = []
    run = run_in_simulation(
        sim, segments, on_tick=lambda s, e, c: targets.append(c.position.copy())
    )
    assert run.result.success, run.result.error_msg
    steps = np.linalg.norm(np.diff(np.array(targets), axis=0), axis=1)
    assert steps.max() < 0.002  # < 1 m/s at 500 Hz: no jump at a hand-over


def test_short_tracking_dropout_holds_the_goal(sim):
    segments = coke_in_cup_segments(sim)
    tracker = SimulatedTracker(hidden={"cup": (3.0, 3.6)})
    settings = ExecutionSettings(object_timeout=1.0)
    run = run_in_simulation(sim, segments, tracker=tracker, settings=settings)
    assert run.result.success, run.result.error_msg
    assert judge.can_in_cup(*(sim.object_poses()[n] for n in ("can", "cup")))


def test_tracking_loss_past_the_timeout_aborts_and_holds_the_arm(sim):
    segments = coke_in_cup_segments(sim)
    tracker = SimulatedTracker(hidden={"cup": (2.0, 99.0)})
    settings = ExecutionSettings(object_timeout=0.5)
    run = run_in_simulation(sim, segments, tracker=tracker, settings=settings, settle_after=0.0)
    assert not run.result.success
    assert run.result.error_code == ExecuteErrorCode.OBJECT_LOST
    assert "cup" in run.result.error_msg
    held = sim.arm_command()
    sim.step(300)
    np.testing.assert_array_equal(sim.arm_command(), held)
    assert np.linalg.norm(sim.arm_joint_velocities()) < 0.05


def test_grasping_nothing_is_a_gripper_failure(sim):
    segments = coke_in_cup_segments(sim, grasp_offset=(0.0, 0.15, GRASP_Z))
    run = run_in_simulation(sim, segments[:1])
    assert run.result.error_code == ExecuteErrorCode.GRIPPER_FAILED


def test_invalid_inputs(sim):
    segments = coke_in_cup_segments(sim)
    with pytest.raises(ExecutionError) as info:
        TaskExecution([], 0.08)
    assert info.value.code == ExecuteErrorCode.INVALID_TASK
    with pytest.raises(ExecutionError) as info:
        TaskExecution(segments, 0.08, settings=ExecutionSettings(time_scale=0.0))
    assert info.value.code == ExecuteErrorCode.INVALID_TIME_SCALE


def test_waits_for_a_first_sighting_then_gives_up(sim):
    segments = coke_in_cup_segments(sim)
    execution = TaskExecution(segments, 0.08, settings=ExecutionSettings(object_timeout=1.0))
    p, q = sim.end_effector_pose()
    execution.start(0.0, p, q)
    assert execution.state == ExecutionState.WAITING
    cmd = execution.step(0.5, 0.002, p, q)
    np.testing.assert_allclose(cmd.position, p)  # holds where it is
    with pytest.raises(ExecutionError) as info:
        execution.step(1.1, 0.002, p, q)
    assert info.value.code == ExecuteErrorCode.OBJECT_LOST
    assert "never seen" in str(info.value)


def test_symmetric_objects_keep_the_demonstrated_orientation(sim):
    segments = coke_in_cup_segments(sim)[:1]
    segments[0].reference_demo_quaternion = np.array([1.0, 0.0, 0.0, 0.0])
    yaw = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])  # can spun by 90 deg
    p, q = sim.end_effector_pose()
    can = sim.object_poses()["can"][0]
    for symmetric, expect_turn in (((), True), (("can",), False)):
        execution = TaskExecution(
            segments, 0.08, settings=ExecutionSettings(symmetric_objects=symmetric)
        )
        execution.update_object("can", can, yaw, 0.0)
        execution.start(0.0, p, q)
        gp, gq = execution.goal
        np.testing.assert_allclose(gp, can + [0, 0, GRASP_Z], atol=1e-12)
        turned = abs(abs(float(np.dot(gq, DOWN))) - 1.0) > 1e-6
        assert turned == expect_turn

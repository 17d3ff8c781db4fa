"""The ROS-free control loop (:class:`dmp_lfd.execution.control_loop.ControlLoop`) on its own.

Without ROS and without a simulator: the tasks are hand-made one- or two-segment DMPs, the arm's
"joints" are its end-effector position (forward kinematics ``q -> (q, tool down)``), and the
clocks are numbers the test chooses. Each test checks what a user of the node or of the trials
would see: the step length the DMP integrates, when a goal ends and with which error code, which
commands go out (gripper only on a change, goal only on a change, feedback at its rate), how
tracked poses are taken or dropped, and what the result says.
"""

import math

import numpy as np
import pytest

from dmp_core import CartesianDMP
from dmp_lfd.execution import (
    ExecuteErrorCode,
    ExecutionError,
    ExecutionSegment,
    ExecutionState,
    TaskExecution,
)
from dmp_lfd.execution.control_loop import ControlLoop, LoopOutput, LoopSettings
from dmp_lfd.kinematics.ik_exceptions import IKError
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool pointing down, wxyz
UNIT = np.array([1.0, 0.0, 0.0, 0.0])
START = np.array([0.40, 0.0, 0.35])
CAN = np.array([0.45, -0.15, 0.0])
OFFSET = np.array([0.0, 0.0, 0.25])  # goal above the can, in the can's frame
OPEN, CLOSED = 0.08, 0.0  # gripper openings [m]


def _fk(q):
    """Forward kinematics of the test arm: its joint vector is the tool position."""
    return np.asarray(q, dtype=float)[:3].copy(), DOWN.copy()


def _segment(start, end, duration, **kw):
    t, p = minimum_jerk_path(start, [(end, duration)])
    dmp = CartesianDMP(n_basis=15).fit(t, p, np.tile(DOWN, (t.size, 1)))
    return ExecutionSegment(dmp, **kw)


class _Spy(TaskExecution):
    """A TaskExecution that records the ``(now, dt)`` of every step the loop makes."""

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self.steps = []

    def step(self, now, dt, position, quaternion, gripper_width=None):
        self.steps.append((now, dt))
        return super().step(now, dt, position, quaternion, gripper_width)


def _line(duration=1.0, **kw):
    """A spied execution of one segment 10 cm along x without a reference object."""
    return _Spy([_segment(START, START + [0.1, 0.0, 0.0], duration)], OPEN, CLOSED, **kw)


def _approach(duration=1.0):
    """A spied execution of one segment to above the can, referring to it."""
    return _Spy(
        [
            _segment(
                START,
                CAN + OFFSET,
                duration,
                reference_object="can",
                goal_offset_position=OFFSET,
                goal_offset_quaternion=DOWN,
            )
        ],
        OPEN,
        CLOSED,
    )


def _started(execution, now=1.0, **settings):
    """A loop with a fresh joint state at ``now`` running ``execution`` (not yet ticked)."""
    loop = ControlLoop(_fk, LoopSettings(**settings))
    loop.on_joint_state(START, now, now)
    loop.begin(execution, now)
    return loop


def _drive(loop, times, width=None, follow=True):
    """Tick at each of ``times``, a joint state (the last target: a perfect arm) before each."""
    outputs, q = [], START.copy()
    for now in times:
        if follow:
            loop.on_joint_state(q, now, now)
        if width is not None:
            loop.on_gripper_width(width)
        out = loop.tick(now)
        outputs.append(out)
        if out is not None and out.command is not None:
            q = out.command.position.copy()
        if out is not None and out.ended is not None:
            break
    return outputs


# -- step length -----------------------------------------------------------------------------


def test_the_step_is_the_time_that_passed_capped_at_max_tick_gap():
    ex = _line()
    loop = _started(ex, 1.0, control_rate=100.0, max_tick_gap=0.1)
    for now in (1.0, 1.013, 1.5, 1.505):
        loop.on_joint_state(START, now, now)
        assert loop.tick(now).ended is None
    assert [t for t, _ in ex.steps] == [1.0, 1.013, 1.5, 1.505]
    # The first tick integrates one period, a late one its real duration, a stall max_tick_gap.
    assert [dt for _, dt in ex.steps] == [0.01, 1.013 - 1.0, 0.1, 1.505 - 1.5]


def test_no_step_while_the_clock_stands_still():
    ex = _line()
    loop = _started(ex, 2.0, control_rate=100.0)
    first = loop.tick(2.0)
    assert isinstance(first, LoopOutput) and first.command is not None
    loop.on_joint_state(START, 2.0, 2.5)  # joint states keep coming, /clock does not move
    assert loop.tick(2.0) is None
    assert loop.tick(2.0) is None
    assert len(ex.steps) == 1
    assert loop.tick(2.01) is not None
    assert [dt for _, dt in ex.steps] == [0.01, 2.01 - 2.0]


def test_tick_without_a_goal_returns_none():
    loop = ControlLoop(_fk)
    loop.on_joint_state(START, 0.0, 0.0)
    assert loop.tick(0.0) is None
    assert loop.execution is None and loop.summary() is None


# -- joint-state staleness -------------------------------------------------------------------


def test_joint_states_stale_over_ticks_end_the_goal():
    ex = _line()
    loop = _started(ex, 0.0, control_rate=100.0, joint_state_timeout=0.025)
    outs = _drive(loop, [k / 100 for k in range(10)], follow=False)  # no joint state after begin
    # Ticks 1, 2 count 0.01 s and 0.02 s without a joint state; tick 3 (0.03 s > 0.025) ends.
    assert len(outs) == 4
    assert all(o.ended is None and o.command is not None for o in outs[:3])
    code, message = outs[3].ended
    assert code == ExecuteErrorCode.JOINT_STATES_STALE
    assert "of control ticks" in message and "timeout 0.025 s" in message
    assert outs[3].command is None  # no new target: the arm holds the last one
    assert loop.tick(0.05) is None  # the goal is over
    assert loop.summary().error_code == ExecuteErrorCode.JOINT_STATES_STALE
    assert ex.state == ExecutionState.FAILED


def test_a_held_up_process_counts_one_late_tick_not_its_whole_delay():
    ex = _line()
    loop = _started(ex, 0.0, control_rate=100.0, joint_state_timeout=0.025)
    assert loop.tick(0.0).ended is None
    # This process stalled for a second: the tick after it counts 2 periods (0.02 s), not 1 s.
    assert loop.tick(1.0).ended is None
    loop.on_joint_state(START, 1.001, 1.001)  # the joint state waiting in the queue
    assert loop.tick(1.01).ended is None
    assert loop.tick(1.02).ended is None  # counting restarted with that joint state


def test_the_wall_clock_watchdog_ends_the_goal_when_joint_states_stop():
    ex = _line()
    loop = _started(ex, 0.0, joint_state_wall_timeout=0.52, watchdog_period=0.05)
    assert loop.tick(0.0).ended is None
    # The simulator died: /clock stands (no ticks step) and no joint state comes.
    ended_at = None
    for k in range(1, 30):
        assert loop.tick(0.0) is None
        ended = loop.watchdog(0.05 * k, 0.0)
        if ended is not None:
            ended_at = k
            break
    # Check 1 starts the count; checks 2..12 add 0.05 s each; 0.55 s > 0.52 s at check 12.
    assert ended_at == 12
    code, message = ended
    assert code == ExecuteErrorCode.JOINT_STATES_STALE
    assert "of wall time" in message and "joint_state_wall_timeout 0.52 s" in message
    assert loop.watchdog(0.05 * 13, 0.0) is None  # over
    assert loop.summary().error_code == ExecuteErrorCode.JOINT_STATES_STALE


def test_the_watchdog_keeps_a_goal_whose_joint_states_come():
    ex = _line()
    loop = _started(ex, 0.0, joint_state_wall_timeout=0.52, watchdog_period=0.05)
    loop.tick(0.0)
    for k in range(1, 40):
        loop.on_joint_state(START, 0.0, 0.05 * k - 0.01)
        assert loop.watchdog(0.05 * k, 0.0) is None
    # A check 5 s late (this process was held up) counts two periods only.
    assert loop.watchdog(0.05 * 39 + 5.0, 0.0) is None
    assert loop.execution.state != ExecutionState.FAILED


# -- clock and controller faults --------------------------------------------------------------


def test_the_clock_going_back_ends_the_goal():
    ex = _line()
    loop = _started(ex, 5.0)
    assert loop.tick(5.0).ended is None
    loop.on_joint_state(START, 4.0, 5.1)
    out = loop.tick(4.0)
    assert out.command is None
    assert out.ended[0] == ExecuteErrorCode.TIME_WENT_BACKWARDS
    assert "went back from 5.000 s to 4.000 s" in out.ended[1]
    assert loop.summary().error_code == ExecuteErrorCode.TIME_WENT_BACKWARDS


def test_the_watchdog_sees_the_clock_going_back_too():
    ex = _line()
    loop = _started(ex, 5.0)
    loop.tick(5.0)
    ended = loop.watchdog(10.0, 0.5)
    assert ended is not None and ended[0] == ExecuteErrorCode.TIME_WENT_BACKWARDS
    assert loop.tick(5.1) is None


def test_a_controller_error_ends_the_goal_ik_failed():
    ex = _line()
    loop = _started(ex, 1.0)
    loop.on_controller_error("")  # empty status messages are no error
    assert loop.tick(1.0).ended is None
    loop.on_controller_error("target unreachable: 0.3 m off")
    out = loop.tick(1.0)  # even while the clock stands
    assert out.command is None
    assert out.ended == (ExecuteErrorCode.IK_FAILED, "target unreachable: 0.3 m off")
    summary = loop.summary()
    assert summary.error_code == ExecuteErrorCode.IK_FAILED
    assert summary.error_msg == "target unreachable: 0.3 m off"


def test_a_controller_error_from_before_the_goal_does_not_end_it():
    loop = ControlLoop(_fk)
    loop.on_controller_error("left over from the previous goal")
    loop.on_joint_state(START, 1.0, 1.0)
    loop.begin(_line(), 1.0)
    assert loop.tick(1.0).ended is None


class _FakeIK:
    """An IK that records its calls and returns the target position as the joint command."""

    def __init__(self, error=None, after=0):
        self.error, self.after = error, after
        self.resets, self.steps = [], []

    def reset(self, q):
        self.resets.append(np.array(q))

    def step(self, position, quaternion, dt):
        self.steps.append(dt)
        if self.error is not None and len(self.steps) > self.after:
            raise self.error
        return np.asarray(position, dtype=float) * 2.0


def test_with_an_ik_each_tick_gives_the_joint_command():
    ik = _FakeIK()
    loop = ControlLoop(_fk, LoopSettings(control_rate=100.0), ik=ik)
    loop.on_joint_state(START, 1.0, 1.0)
    loop.begin(_line(), 1.0)
    out = loop.tick(1.0)
    np.testing.assert_array_equal(out.joint_command, out.command.position * 2.0)
    assert len(ik.resets) == 1 and np.array_equal(ik.resets[0], START)  # seeded at the start
    loop.on_joint_state(START, 1.02, 1.02)
    loop.tick(1.02)
    assert ik.steps == [0.01, 1.02 - 1.0] and len(ik.resets) == 1


def test_an_ik_error_ends_the_goal_ik_failed_and_a_bug_internal_error():
    loop = ControlLoop(_fk, ik=_FakeIK(IKError("target out of reach"), after=1))
    loop.on_joint_state(START, 1.0, 1.0)
    loop.begin(_line(), 1.0)
    assert loop.tick(1.0).ended is None
    loop.on_joint_state(START, 1.002, 1.002)
    assert loop.tick(1.002).ended == (ExecuteErrorCode.IK_FAILED, "target out of reach")
    loop = ControlLoop(_fk, ik=_FakeIK(ValueError("bad shape")))
    loop.on_joint_state(START, 1.0, 1.0)
    loop.begin(_line(), 1.0)
    assert loop.tick(1.0).ended == (ExecuteErrorCode.INTERNAL_ERROR, "ValueError: bad shape")


# -- outputs ---------------------------------------------------------------------------------


def _grasp_then_release():
    above = START + [0.05, 0.0, 0.0]
    return TaskExecution(
        [
            _segment(START, above, 0.5, gripper_action=GripperAction.GRASP),
            _segment(above, START, 0.5, gripper_action=GripperAction.RELEASE),
        ],
        OPEN,
        CLOSED,
    )


def test_a_gripper_command_is_output_only_when_it_changes():
    loop = _started(_grasp_then_release(), 0.0, control_rate=100.0)
    outs = _drive(loop, [k / 100 for k in range(1000)], width=0.04)
    assert outs[-1].ended == (ExecuteErrorCode.SUCCESS, "")
    commanded = [o.command.gripper_width for o in outs if o.command.gripper_width is not None]
    sent = [o.gripper_width for o in outs if o.gripper_width is not None]
    assert sent == [CLOSED, OPEN]  # the grasp, then the release: once each
    assert len(commanded) > 50  # while the execution asks for it on every tick
    # A new goal sends its first gripper command again, whatever was sent before.
    loop.on_joint_state(START, 20.0, 20.0)
    loop.begin(_grasp_then_release(), 20.0)
    outs = _drive(loop, [20.0 + k / 100 for k in range(1000)], width=0.04)
    assert [o.gripper_width for o in outs if o.gripper_width is not None] == [CLOSED, OPEN]


def test_feedback_is_due_at_feedback_rate():
    loop = _started(_line(duration=2.0), 0.0, control_rate=128.0, feedback_rate=16.0)
    outs = _drive(loop, [k / 128 for k in range(64)])  # half a second, exact binary times
    assert len(outs) == 64 and all(o.ended is None for o in outs)
    assert [k for k, o in enumerate(outs) if o.feedback] == list(range(0, 64, 8))


def test_the_goal_is_output_at_the_start_and_when_the_reference_object_moves():
    loop = ControlLoop(_fk, LoopSettings(control_rate=100.0))
    loop.on_objects(["can"], CAN[None], UNIT[None], 0.9, 1.0)
    loop.on_joint_state(START, 1.0, 1.0)
    loop.begin(_approach(), 1.0)
    outs = _drive(loop, [1.0 + k / 100 for k in range(10)])
    moved = CAN + [0.05, 0.0, 0.0]  # pushed 5 cm: beyond the tracking gate and the update step
    loop.on_objects(["can"], moved[None], UNIT[None], 1.095, 1.1)
    outs += _drive(loop, [1.1 + k / 100 for k in range(10)])
    goals = [(k, o.goal) for k, o in enumerate(outs) if o.goal is not None]
    assert [k for k, _ in goals] == [0, 10]
    np.testing.assert_allclose(goals[0][1][0], CAN + OFFSET, atol=1e-12)
    np.testing.assert_allclose(goals[0][1][1], DOWN, atol=1e-12)
    assert goals[0][1][2] == 0.9  # stamped with the observation
    np.testing.assert_allclose(goals[1][1][0], moved + OFFSET, atol=1e-12)
    assert goals[1][1][2] == 1.095


def test_a_task_without_reference_object_outputs_its_learned_goal_unstamped():
    loop = _started(_line(), 1.0)
    out = loop.tick(1.0)
    np.testing.assert_allclose(out.goal[0], START + [0.1, 0.0, 0.0], atol=1e-3)
    assert math.isnan(out.goal[2])


# -- tracked objects -------------------------------------------------------------------------


def test_a_pose_of_the_running_reference_object_asks_for_a_tick_now():
    loop = ControlLoop(_fk)
    assert loop.on_objects(["can"], CAN[None], UNIT[None], 0.9, 1.0) == ([], False)  # no goal
    loop.on_joint_state(START, 1.0, 1.0)
    loop.begin(_approach(), 1.0)
    # Not started yet (the first tick starts it): nothing to react to.
    assert loop.on_objects(["can"], CAN[None], UNIT[None], 0.95, 1.0) == ([], False)
    loop.tick(1.0)
    assert loop.on_objects(["can"], CAN[None], UNIT[None], 1.0, 1.0) == ([], True)
    assert loop.on_objects(["cup"], CAN[None], UNIT[None], 1.0, 1.0) == ([], False)
    both = np.stack([CAN, CAN + [0.0, 0.3, 0.0]])
    assert loop.on_objects(["cup", "can"], both, np.stack([UNIT, UNIT]), 1.0, 1.0) == ([], True)


def test_faulty_poses_are_reported_counted_and_not_kept():
    loop = ControlLoop(_fk, LoopSettings(future_stamp_tolerance=0.05))
    loop.on_objects(["can"], CAN[None], UNIT[None], 0.9, 1.0)
    loop.on_joint_state(START, 1.0, 1.0)
    ex = _approach()
    loop.begin(ex, 1.0)
    loop.tick(1.0)
    nan = np.array([[math.nan, 0.0, 0.0]])
    faults, _ = loop.on_objects(["can"], nan, UNIT[None], 1.0, 1.0)
    assert faults == [("can", "non-finite")]
    ahead = (CAN + [0.05, 0.0, 0.0])[None]
    faults, _ = loop.on_objects(["can"], ahead, UNIT[None], 2.0, 1.0)
    assert faults == [("can", "stamped 1.000 s in the future")]
    assert ex.poses_dropped == 2
    np.testing.assert_array_equal(ex.objects["can"][0], CAN)
    assert ex.objects["can"][2] == 0.9
    # Not kept for the next goal either: it starts from the last good pose.
    loop.stop(ExecuteErrorCode.CANCELED, "canceled", 1.0)
    nxt = _approach()
    loop.on_joint_state(START, 1.01, 1.01)
    loop.begin(nxt, 1.01)
    assert set(nxt.objects) == {"can"}
    np.testing.assert_array_equal(nxt.objects["can"][0], CAN)
    assert nxt.objects["can"][2] == 0.9
    assert nxt.poses_dropped == 0


def test_objects_seen_before_begin_are_handed_to_the_execution():
    loop = ControlLoop(_fk)
    cup = np.array([0.40, 0.15, 0.0])
    loop.on_objects(["can", "cup"], np.stack([CAN, cup]), np.stack([UNIT, UNIT]), 0.8, 0.8)
    loop.on_objects(["can"], CAN[None], UNIT[None], 0.9, 0.9)
    loop.on_joint_state(START, 1.0, 1.0)
    ex = _approach()
    assert ex.objects == {}
    loop.begin(ex, 1.0)
    assert set(ex.objects) == {"can", "cup"}
    np.testing.assert_array_equal(ex.objects["can"][0], CAN)
    assert ex.objects["can"][2] == 0.9 and ex.objects["cup"][2] == 0.8
    out = loop.tick(1.0)
    assert out.command.state == ExecutionState.MOVING  # no wait for a first sighting


# -- goals -----------------------------------------------------------------------------------


def test_begin_without_fresh_joint_states_raises_joint_states_stale():
    loop = ControlLoop(_fk, LoopSettings(joint_state_timeout=0.25))
    with pytest.raises(ExecutionError) as info:
        loop.begin(_line(), 1.0)  # none ever
    assert info.value.code == ExecuteErrorCode.JOINT_STATES_STALE
    assert loop.execution is None
    loop.on_joint_state(START, 1.0, 1.0)
    assert not loop.joint_states_fresh(1.3)
    with pytest.raises(ExecutionError) as info:
        loop.begin(_line(), 1.3)  # 0.3 s old
    assert info.value.code == ExecuteErrorCode.JOINT_STATES_STALE
    assert loop.execution is None and loop.tick(1.3) is None
    assert loop.joint_states_fresh(1.2)
    ex = _line()
    loop.begin(ex, 1.2)
    assert loop.execution is ex


def test_stop_ends_the_goal_with_the_given_code_in_the_result():
    ex = _line()
    loop = _started(ex, 1.0, control_rate=100.0)
    _drive(loop, [1.0, 1.01, 1.02])
    assert loop.stop(ExecuteErrorCode.CANCELED, "canceled", 1.025) == (
        ExecuteErrorCode.CANCELED,
        "canceled",
    )
    summary = loop.summary()
    assert not summary.success
    assert summary.error_code == ExecuteErrorCode.CANCELED and summary.error_msg == "canceled"
    assert summary.duration == pytest.approx(0.025, abs=1e-12)
    assert ex.state == ExecutionState.FAILED and ex.error.code == ExecuteErrorCode.CANCELED
    assert loop.tick(1.03) is None
    # A second stop changes nothing.
    loop.stop(ExecuteErrorCode.PREEMPTED, "preempted", 1.04)
    assert loop.summary().error_code == ExecuteErrorCode.CANCELED


def test_stop_before_the_first_tick_has_no_figures_but_fails_the_execution():
    ex = _line()
    loop = _started(ex, 1.0)
    assert loop.stop(ExecuteErrorCode.PREEMPTED, "preempted by a newer goal") == (
        ExecuteErrorCode.PREEMPTED,
        "preempted by a newer goal",
    )
    assert loop.summary() is None
    assert ex.error.code == ExecuteErrorCode.PREEMPTED
    assert loop.tick(1.0) is None


def test_a_finished_task_ends_success_with_its_figures():
    ex = _line(duration=0.5)
    loop = _started(ex, 0.0, control_rate=100.0)
    outs = _drive(loop, [k / 100 for k in range(500)])
    assert outs[-1].ended == (ExecuteErrorCode.SUCCESS, "")
    assert outs[-1].command is not None  # the last target still goes out
    summary = loop.summary()
    assert summary.success and summary.segments_completed == 1
    assert summary.final_position_error < 0.006
    loop.stop(ExecuteErrorCode.CANCELED, "too late")
    assert loop.summary().success  # a stop after the end changes nothing
    assert loop.execution.state == ExecutionState.SUCCEEDED

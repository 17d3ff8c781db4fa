"""A half-turn symmetric object read the other way round does not turn the hand half a turn."""

import numpy as np
import pytest

from dmp_core import CartesianDMP
from dmp_lfd.execution import ExecutionSegment, ExecutionSettings, TaskExecution
from dmp_lfd.execution.goals import rotation_angle
from dmp_lfd.learning.segmentation import GripperAction
from dmp_lfd.learning.synthetic_demos import minimum_jerk_path
from dmp_lfd.transforms import quaternion_multiply

DOWN = np.array([0.0, 1.0, 0.0, 0.0])  # tool z down
BAR = np.array([0.45, -0.15, 0.0])
GRASP = np.array([0.0, 0.0, 0.02])


def _yaw(angle):
    return np.array([np.cos(angle / 2), 0.0, 0.0, np.sin(angle / 2)])


def _grasp_execution(settings, demonstrated=True):
    """A grasp of the bar from above, demonstrated with the bar (and the hand) at yaw 0."""
    t, path = minimum_jerk_path(BAR + GRASP + [0, 0, 0.2], [(BAR + GRASP, 2.0)])
    dmp = CartesianDMP(n_basis=10).fit(t, path, np.tile(DOWN, (t.size, 1)))
    grasp = GripperAction.GRASP
    demo = _yaw(0) if demonstrated else None  # an inline task may carry none
    segment = ExecutionSegment(dmp, "bar", GRASP, DOWN, grasp, reference_demo_quaternion=demo)
    return TaskExecution([segment], 0.08, settings=settings)


@pytest.mark.parametrize("demonstrated", [True, False])
@pytest.mark.parametrize("half_turn, turn", [(True, 0.2), (False, np.pi - 0.2)])
def test_the_reading_that_turns_the_hand_least_is_used(half_turn, turn, demonstrated):
    settings = ExecutionSettings(half_turn_objects=("bar",) if half_turn else ())
    ex = _grasp_execution(settings, demonstrated)
    ex.update_object("bar", BAR, _yaw(np.pi + 0.2), 0.0)  # turned by 0.2 rad, read the other way
    ex.start(0.0, BAR + GRASP + [0, 0, 0.2], DOWN)
    assert rotation_angle(ex.goal[1], DOWN) == pytest.approx(
        turn, abs=1e-9
    )  # pi + 0.2 is pi - 0.2


def test_an_object_turning_past_a_quarter_turn_does_not_flip_its_goal():
    ex = _grasp_execution(ExecutionSettings(half_turn_objects=("bar",)))
    ex.update_object("bar", BAR, _yaw(1.4), 0.0)
    ex.start(0.0, BAR + GRASP + [0, 0, 0.2], DOWN)
    goals = []
    for k, angle in enumerate(np.linspace(1.4, 1.8, 9)):  # a person turns it past pi/2
        ex.update_object("bar", BAR, _yaw(angle), 0.1 * (k + 1))
        ex.step(0.1 * (k + 1), 0.1, BAR + GRASP + [0, 0, 0.2], DOWN)
        goals.append(ex.goal[1])
    turns = [rotation_angle(a, b) for a, b in zip(goals, goals[1:])]
    assert max(turns) < 0.1  # 0.05 rad a step, never a half-turn jump
    assert rotation_angle(goals[-1], quaternion_multiply(_yaw(1.8), DOWN)) < 1e-6

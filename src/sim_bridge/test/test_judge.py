"""The simulator's success judges, on poses a user can picture."""

import numpy as np

from sim_bridge.judge import can_in_cup, can_pours_into_cup, can_upright_on_table
from sim_bridge.scene import CAN, CUP

UPRIGHT = np.array([1.0, 0.0, 0.0, 0.0])  # wxyz
CUP_POSE = (np.array([0.4, 0.15, 0.0]), UPRIGHT)


def tilted_about_x(degrees):
    half = np.radians(degrees) / 2
    return np.array([np.cos(half), np.sin(half), 0.0, 0.0])


def test_a_can_standing_in_the_cup_is_in_it_and_one_beside_it_is_not():
    assert can_in_cup((np.array([0.4, 0.15, 0.01]), UPRIGHT), CUP_POSE)
    assert not can_in_cup((np.array([0.4, 0.25, 0.0]), UPRIGHT), CUP_POSE)
    assert not can_in_cup((np.array([0.4, 0.15, 0.2]), UPRIGHT), CUP_POSE)  # above the rim


def test_pouring_needs_the_mouth_over_the_opening_and_a_real_tilt():
    q = tilted_about_x(100.0)
    mouth_offset = -CAN.height * np.array([0.0, -np.sin(np.radians(100)), np.cos(np.radians(100))])
    above_rim = np.array([0.4, 0.15, CUP.height + 0.04])
    base_for_mouth_over_cup = above_rim + mouth_offset
    assert can_pours_into_cup((base_for_mouth_over_cup, q), CUP_POSE)
    # the same tilt 10 cm to the side pours onto the table
    assert not can_pours_into_cup((base_for_mouth_over_cup + [0.1, 0.0, 0.0], q), CUP_POSE)
    # held over the cup but only tilted 30 degrees: nothing pours
    assert not can_pours_into_cup((above_rim + [0, 0, 0.02], tilted_about_x(30.0)), CUP_POSE)


def test_upright_on_the_table():
    assert can_upright_on_table((np.array([0.45, -0.12, 0.0]), UPRIGHT))
    assert not can_upright_on_table((np.array([0.45, -0.12, 0.0]), tilted_about_x(90.0)))
    assert not can_upright_on_table((np.array([0.45, -0.12, 0.05]), UPRIGHT))


def test_task_judge_remembers_a_pour_and_needs_the_can_back_upright():
    import pytest

    from sim_bridge.tasks import TaskJudge, task_kind

    q = tilted_about_x(100.0)
    mouth_offset = -CAN.height * np.array([0.0, -np.sin(np.radians(100)), np.cos(np.radians(100))])
    pouring = (np.array([0.4, 0.15, CUP.height + 0.04]) + mouth_offset, q)
    back_on_table = (np.array([0.45, -0.12, 0.0]), UPRIGHT)
    judge = TaskJudge(task_kind("pouring"))
    judge.observe({"can": back_on_table, "cup": CUP_POSE})
    assert judge.verdict({"can": back_on_table, "cup": CUP_POSE})[0] is False  # never poured
    judge.observe({"can": pouring, "cup": CUP_POSE})
    judge.observe({"can": back_on_table, "cup": CUP_POSE})  # the pour is remembered
    assert judge.verdict({"can": back_on_table, "cup": CUP_POSE}) == (
        True,
        {"tilted_over_cup": True, "upright_at_end": True},
    )
    fallen = (back_on_table[0], tilted_about_x(90.0))
    assert judge.verdict({"can": fallen, "cup": CUP_POSE})[0] is False
    coke = TaskJudge(task_kind("coke_in_cup"))
    assert coke.verdict({"can": (np.array([0.4, 0.15, 0.01]), UPRIGHT), "cup": CUP_POSE}) == (
        True,
        {"can_in_cup": True},
    )
    with pytest.raises(ValueError, match="task must be one of"):
        task_kind("stacking")

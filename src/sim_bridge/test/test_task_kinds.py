"""Task kinds: their scenes stand still in the physics, their judges read the physics right, the
execution picks the half-turn reading that turns the hand least."""

import numpy as np
import pytest

pytest.importorskip("mujoco")

from dmp_lfd.execution.goals import nearest_half_turn, rotation_angle  # noqa: E402
from dmp_lfd.transforms import quaternion_multiply  # noqa: E402
from sim_bridge.scene import SceneConfig, yaw_quaternion  # noqa: E402
from sim_bridge.simulation import Simulation  # noqa: E402
from sim_bridge.tasks import TASK_KINDS, TaskJudge, task_kind  # noqa: E402


def _scene(kind):
    return SceneConfig(objects=dict(kind.objects), placements=dict(kind.placements))


@pytest.mark.parametrize("name", sorted(TASK_KINDS))
def test_every_scene_stands_still_and_is_not_yet_done(name):
    kind = task_kind(name)
    sim = Simulation("panda", scene=_scene(kind))
    start = sim.object_poses()
    sim.step(500)
    for obj, (p, q) in sim.object_poses().items():
        assert np.linalg.norm(p - start[obj][0]) < 2e-3, obj  # nothing slides or falls
        assert rotation_angle(q, start[obj][1]) < 0.02, obj
    success, facts = TaskJudge(kind).verdict(sim.object_poses())
    assert not success and facts


# name -> (object dropped, onto what, offset (x, y) in that object's frame [m], the fact)
DROPS = {
    "coke_in_cup": ("can", "cup", (0.0, 0.0), "can_in_cup"),
    "stack": ("block", "base", (0.0, 0.0), "block_on_base"),
    "box": ("can", "box", (0.04, 0.0), "can_in_box"),
    "side_grasp": ("bar", "tray", (0.0, 0.0), "bar_on_tray"),
}


@pytest.mark.parametrize("name", sorted(DROPS))
def test_judges_see_an_object_set_down_in_place_and_not_beside_it(name):
    item, target, offset, fact = DROPS[name]
    kind = task_kind(name)
    sim = Simulation("panda", scene=_scene(kind))
    p, q = sim.object_poses()[target]
    yaw = kind.placements[target][2]
    spot = (
        p + np.r_[np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]]) @ offset, 0]
    )
    top = kind.objects[target].height + 0.01
    sim.move_object(item, spot + [0, 0, top], yaw_quaternion(yaw))  # aligned, 1 cm above
    sim.step(1500)
    success, facts = TaskJudge(kind).verdict(sim.object_poses())
    assert success and facts[fact], facts
    beside = spot + [0.0, 0.0, 0.0] + 0.3 * np.array([np.sin(yaw), -np.cos(yaw), 0.0])
    sim.move_object(item, beside, yaw_quaternion(yaw))
    sim.step(500)
    success, facts = TaskJudge(kind).verdict(sim.object_poses())
    assert not success and not facts[fact], facts


def test_the_bar_turned_across_the_tray_does_not_fit():
    kind = task_kind("side_grasp")
    sim = Simulation("panda", scene=_scene(kind))
    p, _ = sim.object_poses()["tray"]
    yaw = kind.placements["tray"][2]
    sim.move_object("bar", p + [0, 0, 0.03], yaw_quaternion(yaw + np.pi / 2))
    sim.step(1500)
    assert TaskJudge(kind).verdict(sim.object_poses())[0] is False


def test_the_half_turn_reading_nearest_the_hand_is_chosen():
    down = np.array([0.0, 1.0, 0.0, 0.0])  # the goal offset: tool z down above the object
    hand = quaternion_multiply(yaw_quaternion(0.2), down)  # the hand turned by 0.2 rad
    tracked = yaw_quaternion(0.3 + np.pi)  # the object at 0.3 rad, read the other way round
    reading = nearest_half_turn(tracked, hand, down)
    assert rotation_angle(reading, yaw_quaternion(0.3)) < 1e-9  # 0.1 rad of turn, not pi + 0.1
    assert rotation_angle(nearest_half_turn(yaw_quaternion(0.3), hand, down), reading) < 1e-9
    # Without an offset the readings themselves are compared.
    nearest = nearest_half_turn(tracked, yaw_quaternion(0.0))
    assert rotation_angle(nearest, yaw_quaternion(0.3)) < 1e-9


def test_a_brick_set_down_across_the_lower_one_rests_on_it_but_is_not_aligned():
    kind = task_kind("stack")
    sim = Simulation("panda", scene=_scene(kind))
    p, _ = sim.object_poses()["base"]
    yaw = kind.placements["base"][2]
    sim.move_object("block", p + [0, 0, 0.05], yaw_quaternion(yaw + np.radians(45)))
    sim.step(1500)
    assert TaskJudge(kind).verdict(sim.object_poses()) == (
        False,
        {"block_on_base": True, "block_aligned": False},
    )

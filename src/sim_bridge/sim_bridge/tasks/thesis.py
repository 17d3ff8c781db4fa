"""The thesis's two experiments (section 4.2): the can into the cup, and pouring.

``coke_in_cup``
    grasp the can, put it near the cup, release, grasp it again, release it over the cup, go home.
``pouring``
    grasp the can, move it over the cup, roll to pour, roll back, put the can back, release, go
    home.

Grasps are from above (tool z down, fingers closing along the world y axis); the pouring roll is a
rotation about the tool's x axis (horizontal, perpendicular to the fingers' closing direction).
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from dmp_lfd.kinematics.robots import TOOL_DOWN

from .. import judge
from ..scene import THESIS_OBJECTS
from .kind import TaskKind, fact

__all__ = ["COKE_IN_CUP", "POURING"]


def _coke_in_cup(s, home: np.ndarray) -> None:
    poses = s.sim.object_poses()
    can, cup = poses["can"][0], poses["cup"][0]
    gh = s.cfg.grasp_height
    cup_spec = s.sim.scene.objects["cup"]
    # Put-down spot near the cup: 14 cm from it on the can's side.
    direction = (can[:2] - cup[:2]) / max(np.linalg.norm(can[:2] - cup[:2]), 1e-6)
    near = cup[:2] + 0.14 * direction
    s.move(s.above(can, gh + 0.12), 2.0)
    s.move(s.above(can, gh), 1.2)
    s.grasp("can")
    s.move(s.above(can, gh + 0.10), 1.0)
    s.move(s.above(near, gh + 0.10), 1.6)
    s.move(s.above(near, gh + 0.005), 1.0)
    s.release("can")
    s.move(s.above(near, gh + 0.06), 0.8)
    s.pause(0.4)
    s.move(s.above(near, gh), 0.8)
    s.grasp("can")
    drop = cup_spec.height + 0.03 + gh  # the can's bottom 3 cm above the rim
    s.move(s.above(near, drop + 0.03), 1.0)
    s.move(s.above(cup, drop), 1.6)
    s.release("can")
    s.move(s.above(cup, drop + 0.08), 0.8)
    s.move(home, 2.0)
    s.pause(0.8)


def pour(s, cup_xy, side: float, angle_deg: float = 100.0) -> None:
    """Hold the grasped can beside the cup (on the ``side`` (+-1) of its y) and roll its top over
    the cup and back, recording the rotation events."""
    pour_xy = np.asarray(cup_xy[:2], float) + np.array([0.0, 0.07 * side])
    pour_z = s.sim.scene.objects["cup"].height + 0.14
    angle = np.deg2rad(angle_deg) * side  # about +x the can's top moves towards -y*sign
    tilted = Rotation.from_euler("x", angle).as_matrix() @ TOOL_DOWN
    s.move(s.above(pour_xy, pour_z), 1.8)
    s.pause(0.5)
    t0 = s.t()
    s.move(s.above(pour_xy, pour_z), 1.5, rotation=tilted)
    s.event("rotation_start", "can", t=t0, t_end_sim=s.t(), angle=float(abs(angle)))
    s.pause(1.0)
    t0 = s.t()
    s.move(s.above(pour_xy, pour_z), 1.5)
    s.event("rotation_end", "can", t=t0, t_end_sim=s.t(), angle=float(abs(angle)))
    s.pause(0.3)


def _pouring(s, home: np.ndarray) -> None:
    poses = s.sim.object_poses()
    can, cup = poses["can"][0], poses["cup"][0]
    gh = s.cfg.grasp_height
    s.move(s.above(can, gh + 0.12), 2.0)
    s.move(s.above(can, gh), 1.2)
    s.grasp("can")
    s.move(s.above(can, gh + 0.12), 1.0)
    pour(s, cup, np.sign(can[1] - cup[1]) or -1.0)
    s.move(s.above(can, gh + 0.12), 1.8)
    s.move(s.above(can, gh + 0.005), 1.2)
    s.release("can")
    s.move(s.above(can, gh + 0.12), 0.8)
    s.move(home, 1.8)
    s.pause(0.8)


COKE_IN_CUP = TaskKind(
    name="coke_in_cup",
    summary="the can near the cup, then into it (thesis 4.2.1)",
    objects=dict(THESIS_OBJECTS),
    placements={"can": (0.45, -0.15, 0.0), "cup": (0.40, 0.15, 0.0)},
    script=_coke_in_cup,
    at_end={"can_in_cup": fact(judge.can_in_cup, "can", "cup")},
)

POURING = TaskKind(
    name="pouring",
    summary="pour from the can into the cup and put the can back (thesis 4.2.2)",
    objects=dict(THESIS_OBJECTS),
    placements={"can": (0.45, -0.12, 0.0), "cup": (0.42, 0.14, 0.0)},
    script=_pouring,
    ever={"tilted_over_cup": fact(judge.can_pours_into_cup, "can", "cup")},
    at_end={"upright_at_end": fact(judge.can_upright_on_table, "can", sizes=False)},
)

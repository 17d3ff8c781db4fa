"""Task kinds beyond the thesis: objects whose orientation matters, and three objects at once.

``stack``
    grasp a brick and set it on another brick, turned as the lower one is (judged: resting on
    it and aligned with it within 15 deg).
``box``
    put the can into an open box, released 4 cm from its centre along its long side, so the
    release point turns with the box.
``side_grasp``
    grasp a bar across its narrow side (the gripper turned with the bar) and lay it into a tray,
    along the tray's length (it fits no other way).
``sequence``
    pour from the can into the cup, then set the can down on a tray: three reference objects.

The teacher grasps from above (tool z down) with the fingers closing across the object's y axis,
turned about the vertical with the object (:func:`turned_tool`); it picks the object's yaw modulo
half a turn nearest to its own, as a person would.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from dmp_lfd.kinematics.robots import TOOL_DOWN

from .. import judge
from ..scene import BAR, BASE_BLOCK, BLOCK, BOX, CAN, CUP, TRAY
from .kind import TaskKind, fact
from .thesis import pour

__all__ = ["STACK", "BOX_TASK", "SIDE_GRASP", "SEQUENCE", "turned_tool", "yaw_of"]

#: [rad] start yaw range of an object that may stand any way.
ANY_YAW = np.pi
#: [rad] turn that comes with a push during a trial.
TURN = np.radians(30.0)


def yaw_of(quaternion_wxyz) -> float:
    """Rotation [rad] of an object about the vertical: the heading of its x axis."""
    x_axis = Rotation.from_quat(quaternion_wxyz, scalar_first=True).apply([1.0, 0.0, 0.0])
    return float(np.arctan2(x_axis[1], x_axis[0]))


def turned_tool(yaw: float) -> np.ndarray:
    """Tool orientation (3, 3) pointing down, fingers closing along an object's y axis when the
    object is turned by ``yaw`` [rad] (taken modulo half a turn into [-pi/2, pi/2))."""
    yaw = (yaw + np.pi / 2) % np.pi - np.pi / 2
    return Rotation.from_euler("z", yaw).as_matrix() @ TOOL_DOWN


def _object(s, name):
    p, q = s.sim.object_poses()[name]
    return p, yaw_of(q)


def _pick(s, name: str, grasp_height: float) -> tuple:
    """Approach ``name`` from above, turned with it, grasp it and lift it; returns its (position,
    tool rotation)."""
    p, yaw = _object(s, name)
    r = turned_tool(yaw)
    s.move(s.above(p, grasp_height + 0.12), 2.0, r)
    s.move(s.above(p, grasp_height), 1.2, r)
    s.grasp(name)
    s.move(s.above(p, grasp_height + 0.10), 1.0, r)
    return p, r


def _place(s, name: str, xy, yaw: float, height: float, release_width: float = 0.1) -> None:
    """Carry ``name`` above ``xy``, turned by ``yaw``, lower it to ``height`` (tool frame), release
    it and leave upwards."""
    r = turned_tool(yaw)
    s.move(s.above(xy, height + 0.08), 1.8, r)
    s.move(s.above(xy, height), 1.2, r)
    s.release(name, width=release_width)
    s.move(s.above(xy, height + 0.08), 0.8, r)


def _grasp_height(spec, below_top: float = 0.03) -> float:
    """Tool frame height [m] above an object's base for a grasp from above: ``below_top`` below
    its top, at most at its middle (9 cm on the can, as the thesis's teacher grasps it)."""
    return max(spec.height - below_top, spec.height / 2)


def _put(item: str, target: str, clearance: float, along: float = 0.0, below_top: float = 0.03):
    """The script that picks ``item`` (``below_top`` [m] below its top) and sets it down on or
    into ``target``, its base ``clearance`` [m] above the target's base, ``along`` [m] from the
    target's centre along its x axis, then goes home."""

    def script(s, home):
        gh = _grasp_height(s.sim.scene.objects[item], below_top)
        _pick(s, item, gh)
        p, yaw = _object(s, target)
        spot = p[:2] + along * np.array([np.cos(yaw), np.sin(yaw)])
        _place(s, item, spot, yaw, clearance + gh)
        s.move(home, 2.0)
        s.pause(0.8)

    return script


def _sequence(s, home):
    gh = _grasp_height(CAN)
    can, _ = _pick(s, "can", gh)
    cup, _ = _object(s, "cup")
    pour(s, cup, np.sign(can[1] - cup[1]) or -1.0)
    tray, yaw = _object(s, "tray")
    _place(s, "can", tray, yaw, TRAY.wall + gh + 0.005)
    s.move(home, 2.0)
    s.pause(0.8)


STACK = TaskKind(
    name="stack",
    summary="set a block on another block",
    objects={"block": BLOCK, "base": BASE_BLOCK},
    placements={"block": (0.45, -0.15, 0.2), "base": (0.42, 0.14, -0.3)},
    # Released 1 cm above the lower brick: an executed grasp sits up to 5 mm higher on the brick
    # than the teacher's, so a smaller gap presses it onto the light lower brick, which tips.
    script=_put("block", "base", BASE_BLOCK.height + 0.01, below_top=0.02),
    at_end={
        "block_on_base": fact(judge.resting_on, "block", "base"),
        "block_aligned": fact(judge.aligned, "block", "base", sizes=False),
    },
    start_yaw={"block": ANY_YAW, "base": ANY_YAW},
    turn={"block": TURN, "base": TURN},
)

BOX_TASK = TaskKind(
    name="box",
    summary="put the can into an open box, 4 cm off its centre along its length",
    objects={"can": CAN, "box": BOX},
    placements={"can": (0.45, -0.17, 0.0), "box": (0.42, 0.14, 0.3)},
    script=_put("can", "box", BOX.height + 0.03, along=0.04),
    at_end={"can_in_box": fact(judge.inside_box, "can", "box")},
    start_yaw={"box": np.radians(45.0)},
    turn={"box": TURN},
    separation=0.2,
)

SIDE_GRASP = TaskKind(
    name="side_grasp",
    summary="grasp a bar across its narrow side and lay it into a tray along its length",
    objects={"bar": BAR, "tray": TRAY},
    placements={"bar": (0.45, -0.16, 0.5), "tray": (0.42, 0.15, -0.2)},
    script=_put("bar", "tray", TRAY.wall + 0.006),
    at_end={"bar_on_tray": fact(judge.on_tray, "bar", "tray")},
    start_yaw={"bar": ANY_YAW, "tray": ANY_YAW},
    turn={"bar": TURN, "tray": TURN},
    separation=0.22,
)

SEQUENCE = TaskKind(
    name="sequence",
    summary="pour from the can into the cup, then set the can down on a tray",
    objects={"can": CAN, "cup": CUP, "tray": TRAY},
    placements={"can": (0.40, -0.20, 0.0), "cup": (0.42, 0.18, 0.0), "tray": (0.55, -0.02, 0.2)},
    script=_sequence,
    ever={"tilted_over_cup": fact(judge.can_pours_into_cup, "can", "cup")},
    at_end={"can_on_tray": fact(judge.on_tray, "can", "tray")},
    start_yaw={"tray": ANY_YAW},
    turn={"tray": TURN},
    separation=0.18,
)

"""How the simulator judges a task: the can in the cup, the can pouring into the cup.

Pure functions of object poses (position [m], quaternion **wxyz**), so the in-process trials and
the ROS demo (ground-truth poses from ``/sim/object_poses``) judge alike.
"""

from __future__ import annotations

import mujoco
import numpy as np

from .scene import CAN, CUP, ObjectSpec

__all__ = ["TaskJudge", "can_in_cup", "can_pours_into_cup", "can_upright_on_table", "up_axis"]

#: A can counts as pouring when its axis is tilted more than this from vertical [deg].
POUR_TILT_DEG = 60.0
#: ... and its mouth is within the cup's opening widened by this [m] (the stream leaves the lip).
POUR_MARGIN = 0.03


def _rotation_wxyz(q) -> np.ndarray:
    r = np.empty(9)
    mujoco.mju_quat2Mat(r, np.asarray(q, dtype=float) / np.linalg.norm(q))
    return r.reshape(3, 3)


def up_axis(quaternion_wxyz) -> np.ndarray:
    """The object's z axis in the world frame, shape (3,)."""
    return _rotation_wxyz(quaternion_wxyz)[:, 2]


def _in_cup_frame(point, cup_position, cup_quaternion) -> np.ndarray:
    return _rotation_wxyz(cup_quaternion).T @ (np.asarray(point, float) - cup_position)


def can_in_cup(can_pose, cup_pose, can: ObjectSpec = CAN, cup: ObjectSpec = CUP) -> bool:
    """Whether the can's centre is inside the cup: within its inner radius, below its rim.

    Object frames sit at the centre of the object's base (``sim_bridge.scene``).
    """
    (can_p, can_q), (cup_p, cup_q) = can_pose, cup_pose
    centre = np.asarray(can_p, float) + up_axis(can_q) * can.height / 2
    local = _in_cup_frame(centre, cup_p, cup_q)
    return bool(np.hypot(local[0], local[1]) < cup.inner_radius and 0.0 < local[2] < cup.height)


def can_pours_into_cup(can_pose, cup_pose, can: ObjectSpec = CAN, cup: ObjectSpec = CUP) -> bool:
    """Whether the can pours into the cup now: tilted past `POUR_TILT_DEG`, its mouth above the rim
    and within the cup's opening widened by `POUR_MARGIN`."""
    (can_p, can_q), (cup_p, cup_q) = can_pose, cup_pose
    up = up_axis(can_q)
    mouth = _in_cup_frame(np.asarray(can_p, float) + up * can.height, cup_p, cup_q)
    return bool(
        up[2] < np.cos(np.radians(POUR_TILT_DEG))
        and mouth[2] > cup.height
        and np.hypot(mouth[0], mouth[1]) < cup.inner_radius + POUR_MARGIN
    )


def can_upright_on_table(can_pose) -> bool:
    """Whether the can stands on the table (base within 1 cm of z = 0), tilted less than
    ~18 deg."""
    can_p, can_q = can_pose
    return bool(up_axis(can_q)[2] > 0.95 and abs(can_p[2]) < 0.01)


class TaskJudge:
    """The simulator's verdict on one run of ``task`` (``coke_in_cup`` or ``pouring``).

    Feed it the ground-truth poses (name -> (position, quaternion wxyz)) while the run goes
    (:meth:`observe`), then ask with the final poses (:meth:`verdict`). coke_in_cup: the can ends
    inside the cup. pouring: the can poured into the cup at some moment and ends upright on the
    table.
    """

    def __init__(self, task: str):
        if task not in ("coke_in_cup", "pouring"):
            raise ValueError(f"no verdict for task {task!r}")
        self.task = task
        self.poured = False

    def observe(self, poses: dict) -> None:
        if self.task == "pouring" and not self.poured:
            self.poured = can_pours_into_cup(poses["can"], poses["cup"])

    def verdict(self, final_poses: dict) -> tuple[bool, dict]:
        """(success, the judged facts by name)."""
        if self.task == "coke_in_cup":
            inside = can_in_cup(final_poses["can"], final_poses["cup"])
            return inside, {"can_in_cup": inside}
        upright = can_upright_on_table(final_poses["can"])
        return self.poured and upright, {"tilted_over_cup": self.poured, "upright_at_end": upright}

"""Synthetic demonstrations with known ground truth: the thesis's two experiments, and more.

Every motion is a chain of minimum-jerk pieces (Flash and Hogan 1985) of the end-effector position,
its roll about the tool axis, and the gripper width, with holds in between, plus optional white
sensor noise. The ground truth lists each task-critical event: the moment a gripper or roll piece
starts, and the object a segment should refer to (thesis Figs. 4.3 and 4.6).

Scene (task frame ``world``, metres): the can and the cup stand on a table, the end effector grasps
from the side with its tool z axis along +x, so a roll about tool z tilts the can (pouring).

- :func:`coke_in_cup` (thesis 4.2.2): grasp the can, put it near the cup, release, grasp it again,
  release it over the cup, go home.
- :func:`pouring` (thesis 4.2.3): grasp the can, move over the cup, roll to pour, roll back, put
  the can back (1.5 cm off), release, go home.
- :func:`touch`: approach the cup and pause there without grasping it (an accepted proximity event,
  thesis Fig. 3.7), then pick and place the can.
- :func:`joint_space_demo`: a coke-in-cup-like task in joint space for a robot model (forward
  kinematics input, the benchmark).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from dmp_lfd.learning.demonstration import Demonstration
from dmp_lfd.learning.segmentation import EventKind, GripperAction
from dmp_lfd.transforms import quaternion_multiply

__all__ = [
    "TWO_JOINT_URDF",
    "two_samples",
    "TrueEvent",
    "SyntheticDemo",
    "coke_in_cup",
    "pouring",
    "touch",
    "joint_space_demo",
    "minimum_jerk",
    "minimum_jerk_path",
    "CAN",
    "CUP",
    "GRASP_OFFSET",
    "OPEN",
    "CLOSED",
]

CAN = np.array([0.55, -0.10, 0.80])
CUP = np.array([0.55, 0.15, 0.78])
GRASP_OFFSET = np.array(
    [-0.02, 0.0, 0.02]
)  # end effector relative to the can centre when grasping
HOME = np.array([0.30, 0.0, 1.05])
OPEN, CLOSED = 0.085, 0.066
#: Tool z along world +x: rotation of 90 degrees about y (wxyz).
TOOL_BASE = np.array([np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0])


@dataclass
class TrueEvent:
    """Ground truth of one task-critical event."""

    time: float
    kind: EventKind
    gripper_action: GripperAction
    reference_object: str


@dataclass
class SyntheticDemo:
    demonstration: Demonstration
    events: list
    #: Ground-truth proximity outcomes: (object, approximate time [s], set of acceptable statuses).
    candidates: list = field(default_factory=list)


#: A two-joint arm (base -> j1 about z at 0.3 m -> j2 about y, 0.4 m on), frames ``base`` and
#: ``tool``: the smallest URDF that tests of robot descriptions and joint checks need.
TWO_JOINT_URDF = (
    """<?xml version="1.0"?>
<robot name="arm"><link name="base"/><link name="l1"/><link name="tool"/>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.3"/><axis xyz="0 0 1"/>"""
    """<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="tool"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 1 0"/>"""
    """<limit lower="-3" upper="3" effort="1" velocity="1"/></joint>
</robot>
"""
)


def two_samples(demo: Demonstration) -> Demonstration:
    """A copy of ``demo`` (with end-effector poses) cut to its first and middle sample, 0.5 s
    apart, open then closed: a grasp between two samples, too short for any segment."""
    import copy

    short = copy.deepcopy(demo)
    keep = [0, demo.n_samples // 2]
    short.positions, short.quaternions = demo.positions[keep], demo.quaternions[keep]
    short.t, short.joint_positions = np.array([0.0, 0.5]), demo.joint_positions[keep]
    short.gripper_width = np.array([OPEN, 0.0])
    return short


def minimum_jerk(u: np.ndarray) -> np.ndarray:
    """Minimum-jerk profile 10u^3 - 15u^4 + 6u^5 on u in [0, 1] (clipped)."""
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 + u * (-15.0 + 6.0 * u))


def minimum_jerk_path(start, pieces, rate: float = 100.0) -> tuple[np.ndarray, np.ndarray]:
    """A position path of minimum-jerk pieces, sampled at ``rate`` [Hz].

    Parameters
    ----------
    start : array_like, shape (3,)
        First position [m].
    pieces : sequence of (array_like (3,), float)
        Each piece's end position [m] and duration [s], in order (the end may equal the start: a
        hold).

    Returns
    -------
    t : ndarray, shape (n,)
        Time stamps [s] from 0.
    positions : ndarray, shape (n, 3)
        [m].
    """
    t, positions = [0.0], [np.asarray(start, dtype=float)]
    for end, duration in pieces:
        a, b = positions[-1], np.asarray(end, dtype=float)
        for k in range(1, int(duration * rate) + 1):
            t.append(t[-1] + 1.0 / rate)
            positions.append(a + (b - a) * minimum_jerk(k / rate / duration))
    return np.array(t), np.array(positions)


class _Builder:
    """Accumulates minimum-jerk pieces of (position, roll, width) and the event ground truth.

    The position is the end effector's [m] or, in joint space, the arm's configuration [rad].
    """

    def __init__(self, start: np.ndarray, roll: float = 0.0, width: float = OPEN):
        self.keys = [(0.0, np.array(start, float), float(roll), float(width))]
        self.events: list[TrueEvent] = []

    @property
    def now(self) -> float:
        return self.keys[-1][0]

    @property
    def pos(self) -> np.ndarray:
        return self.keys[-1][1]

    def move(self, duration, pos=None, roll=None, width=None):
        t, p, r, w = self.keys[-1]
        self.keys.append(
            (
                t + duration,
                p if pos is None else np.asarray(pos, float),
                r if roll is None else float(roll),
                w if width is None else float(width),
            )
        )
        return self

    def hold(self, duration):
        return self.move(duration)

    def grip(self, duration, width, reference):
        action = GripperAction.GRASP if width < self.keys[-1][3] else GripperAction.RELEASE
        self.events.append(TrueEvent(self.now, EventKind.GRIPPER, action, reference))
        return self.move(duration, width=width)

    def roll(self, duration, roll, reference, pos=None):
        self.events.append(TrueEvent(self.now, EventKind.ROTATION, GripperAction.NONE, reference))
        return self.move(duration, pos=pos, roll=roll)

    def stretch(self, duration: float):
        """Scale every piece and event time so that the whole lasts ``duration`` [s]."""
        factor = duration / self.now
        self.keys = [(t * factor, *values) for t, *values in self.keys]
        for event in self.events:
            event.time *= factor
        return self

    def sample(self, rate: float):
        n = int(round(self.now * rate)) + 1
        t = np.arange(n) / rate
        last = self.keys[-1]
        pos = np.tile(last[1], (n, 1))
        roll = np.full(n, last[2])
        width = np.full(n, last[3])
        for (t0, p0, r0, w0), (t1, p1, r1, w1) in zip(self.keys[:-1], self.keys[1:]):
            sel = (t >= t0) & (t < t1)
            s = minimum_jerk((t[sel] - t0) / max(t1 - t0, 1e-12))
            pos[sel] = p0 + s[:, None] * (p1 - p0)
            roll[sel] = r0 + s * (r1 - r0)
            width[sel] = w0 + s * (w1 - w0)
        return t, pos, roll, width


def _tool_quaternions(roll: np.ndarray) -> np.ndarray:
    """End-effector orientation: tool z along +x, rolled by ``roll`` [rad] about tool z (wxyz)."""
    rz = np.stack([np.cos(roll / 2), 0 * roll, 0 * roll, np.sin(roll / 2)], axis=1)
    return quaternion_multiply(TOOL_BASE[None, :], rz)


def _noisy_demo(builder: _Builder, rate: float, noise: bool, seed: int, objects) -> Demonstration:
    t, pos, roll, width = builder.sample(rate)
    quat = _tool_quaternions(roll)
    if noise:
        rng = np.random.default_rng(seed)
        pos = pos + rng.normal(0.0, 5e-4, pos.shape)  # 0.5 mm
        small = rng.normal(0.0, 1e-3, (t.size, 3)) / 2.0  # 1 mrad
        dq = np.concatenate([np.ones((t.size, 1)), small], axis=1)
        dq /= np.linalg.norm(dq, axis=1, keepdims=True)
        quat = quaternion_multiply(quat, dq)
        width = width + rng.normal(0.0, 5e-5, width.shape)  # 0.05 mm
    names = [name for name, _ in objects]
    return Demonstration(
        t=t,
        joint_names=[],
        joint_positions=np.zeros((t.size, 0)),
        gripper_width=width,
        object_names=names,
        object_positions=np.array([p for _, p in objects], dtype=float),
        object_quaternions=np.tile([1.0, 0.0, 0.0, 0.0], (len(names), 1)),
        positions=pos,
        quaternions=quat,
        frame_id="world",
        end_effector_frame="tool",
        source="synthetic",
    )


def _approach_and_grasp(b: _Builder, obj: np.ndarray, reference: str) -> None:
    grasp = obj + GRASP_OFFSET
    b.move(2.5, pos=grasp + [-0.12, 0.0, 0.06])
    b.move(1.5, pos=grasp + [-0.03, 0.0, 0.0])
    b.move(1.0, pos=grasp)  # creep in: the distance minimum is at the grasp
    b.grip(0.7, CLOSED, reference)
    b.hold(0.2)


def _release(b: _Builder, reference: str) -> None:
    """Pause, open the gripper (the release event refers to ``reference``), pause."""
    b.hold(0.3)
    b.grip(0.7, OPEN, reference)
    b.hold(0.2)


def _home_and_record(b: _Builder, rate: float, noise: bool, seed: int, extra_events=()):
    """Go home and rest; ``(demonstration, true events in time order, the END event last)``."""
    b.move(3.0, pos=HOME)
    b.hold(1.0)
    demo = _noisy_demo(b, rate, noise, seed, [("can", CAN), ("cup", CUP)])
    events = sorted(
        b.events + list(extra_events) + [TrueEvent(b.now, EventKind.END, GripperAction.NONE, "")],
        key=lambda e: e.time,
    )
    return demo, events


def coke_in_cup(rate: float = 1000.0, noise: bool = True, seed: int = 0) -> SyntheticDemo:
    """Thesis experiment I (section 4.2.2, Figs. 4.3 and 4.4), about 33 s."""
    place = CUP + [0.0, -0.11, 0.02]  # the can near the cup
    b = _Builder(HOME)
    b.hold(1.0)
    _approach_and_grasp(b, CAN, "can")
    b.move(2.0, pos=b.pos + [0.0, 0.0, 0.15])
    b.move(2.5, pos=place + GRASP_OFFSET + [0.0, 0.0, 0.12])
    b.move(1.5, pos=place + GRASP_OFFSET)
    _release(b, "cup")  # the held can is excluded: the cup
    b.move(1.5, pos=place + GRASP_OFFSET + [-0.15, 0.0, 0.06])
    b.hold(0.5)
    _approach_and_grasp(b, place, "can")  # the can at its updated position
    b.move(2.0, pos=b.pos + [0.0, 0.0, 0.14])
    b.move(2.5, pos=CUP + GRASP_OFFSET + [0.0, 0.0, 0.10])
    _release(b, "cup")
    demo, events = _home_and_record(b, rate, noise, seed)
    g = [e.time for e in b.events]
    candidates = [  # thesis Fig. 4.4c: every candidate is too close to a gripper event
        ("can", g[0], {"too_close", "manipulated"}),
        ("cup", g[1], {"too_close"}),
        ("can", g[1], {"too_close", "manipulated"}),
        ("can", g[2], {"too_close", "manipulated"}),
        ("cup", g[3], {"too_close"}),
    ]
    return SyntheticDemo(demo, events, candidates)


def pouring(rate: float = 1000.0, noise: bool = True, seed: int = 0) -> SyntheticDemo:
    """Thesis experiment II (section 4.2.3, Figs. 4.6 and 4.7), about 33 s."""
    pour = CUP + [-0.03, -0.07, 0.09]
    back = CAN + [0.015, 0.0, 0.0]  # the can goes back 1.5 cm off its start
    b = _Builder(HOME)
    b.hold(1.0)
    _approach_and_grasp(b, CAN, "can")
    b.move(2.0, pos=b.pos + [0.0, 0.0, 0.15])
    b.move(3.0, pos=pour)
    b.hold(0.4)
    b.roll(1.8, -1.6, "cup", pos=pour + [0.0, 0.0, 0.015])  # pour, rising a little
    b.hold(1.5)
    b.roll(1.8, 0.0, "cup")  # roll back
    b.move(1.5, pos=b.pos + [0.0, -0.05, 0.08])
    b.move(2.5, pos=back + GRASP_OFFSET + [0.0, 0.0, 0.10])
    b.move(1.5, pos=back + GRASP_OFFSET)
    _release(b, "cup")  # the held can is excluded (thesis Fig. 4.6a: (2))
    demo, events = _home_and_record(b, rate, noise, seed)
    g = [e.time for e in b.events]
    candidates = [  # thesis Fig. 4.7c: one too close to an event (blue), one manipulated (red)
        ("can", g[0], {"too_close", "manipulated"}),
        ("cup", g[1], {"too_close"}),
        ("can", g[3], {"manipulated"}),
    ]
    return SyntheticDemo(demo, events, candidates)


def touch(rate: float = 1000.0, noise: bool = True, seed: int = 0) -> SyntheticDemo:
    """Approach the cup, pause, leave (an accepted proximity event), then pick and place the
    can."""
    near_cup = CUP + [-0.06, 0.0, 0.05]
    b = _Builder(HOME)
    b.hold(1.0)
    b.move(3.0, pos=near_cup + [-0.04, 0.0, 0.0])
    b.move(1.0, pos=near_cup)
    t_touch = b.now
    b.move(1.0, pos=near_cup + [-0.04, 0.0, 0.01])
    _approach_and_grasp(b, CAN, "can")
    b.move(2.5, pos=CAN + GRASP_OFFSET + [0.0, -0.1, 0.1])
    b.move(1.5, pos=CAN + GRASP_OFFSET + [0.0, -0.1, 0.0])
    _release(b, "cup")  # the held can is excluded: the cup
    demo, events = _home_and_record(
        b, rate, noise, seed, [TrueEvent(t_touch, EventKind.PROXIMITY, GripperAction.NONE, "cup")]
    )
    return SyntheticDemo(demo, events, [("cup", t_touch, {"accepted"})])


def _revolute_joint_names(model) -> list:
    """Names of the one-coordinate revolute joints of a Pinocchio ``model``, in model order."""
    return [
        model.names[j]
        for j in range(1, model.njoints)
        if model.joints[j].nq == 1
        and model.joints[j].shortname().startswith(("JointModelR", "JointModelRevolute"))
    ]


def joint_space_demo(
    robot_model, duration: float = 60.0, rate: float = 1000.0, seed: int = 0, noise: bool = True
) -> SyntheticDemo:
    """A pick-and-pour task in joint space for ``robot_model`` (a :class:`RobotModel`).

    The arm moves between joint configurations (minimum jerk), the last joint rolls to pour, and
    the objects are placed where forward kinematics puts the end effector at the grasp and over
    the cup. ``duration`` stretches every piece. Joint noise 1e-4 rad. Only the revolute joints
    move (a model with gripper fingers keeps them at their neutral position).
    """
    model = robot_model.model
    names = _revolute_joint_names(model)
    nj = len(names)
    qidx = [model.joints[model.getJointId(n)].idx_q for n in names]
    rng = np.random.default_rng(seed)
    lower = np.maximum(model.lowerPositionLimit[qidx], -2.5)
    upper = np.minimum(model.upperPositionLimit[qidx], 2.5)
    mid = 0.5 * (lower + upper)
    span = 0.5 * (upper - lower)
    home = mid + 0.1 * span
    grasp = mid + 0.35 * span * np.sign(np.sin(np.arange(nj) + 1.0))
    lifted = 0.5 * (grasp + home)
    over = mid - 0.3 * span * np.sign(np.cos(np.arange(nj) + 1.0))
    poured = over.copy()
    poured[-1] += 1.5
    b = _Builder(home)  # piece durations are shares of ``duration`` (stretched below)
    b.hold(1.0)
    b.move(3.0, pos=grasp)
    b.grip(0.7, CLOSED, "can")
    b.hold(0.5)
    b.move(2.5, pos=lifted)
    b.move(3.0, pos=over)
    b.roll(1.8, None, "cup", pos=poured)  # the last joint rolls: no separate roll angle
    b.hold(1.5)
    b.roll(1.8, None, "cup", pos=over)
    b.move(3.0, pos=grasp)
    b.hold(0.5)
    b.grip(0.7, OPEN, "cup")
    b.hold(0.5)
    b.move(3.0, pos=home)
    b.hold(1.0)
    t, q, _, width = b.stretch(duration).sample(rate)
    pos_grasp, quat_grasp = robot_model.forward_kinematics(names, grasp[None, :])
    pos_over, _ = robot_model.forward_kinematics(names, over[None, :])
    can = pos_grasp[0]
    cup = pos_over[0] + [0.0, 0.0, -0.12]
    if noise:
        q = q + rng.normal(0.0, 1e-4, q.shape)
        width = width + rng.normal(0.0, 5e-5, width.shape)
    demo = Demonstration(
        t=t,
        joint_names=list(names),
        joint_positions=q,
        gripper_width=width,
        object_names=["can", "cup"],
        object_positions=np.array([can, cup]),
        object_quaternions=np.array([[1.0, 0, 0, 0], [1.0, 0, 0, 0]]),
        robot_description=robot_model.description_path,
        end_effector_frame=robot_model.end_effector_frame,
        frame_id="world",
        source="synthetic",
    )
    events = b.events + [TrueEvent(float(t[-1]), EventKind.END, GripperAction.NONE, "")]
    return SyntheticDemo(demo, events)

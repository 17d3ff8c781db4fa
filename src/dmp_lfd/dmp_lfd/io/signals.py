"""Decoded bag signals -> demonstration signals: merged joint states, gripper openings, resampling.

The inputs are the numpy arrays the batch decoders make (:mod:`dmp_lfd.io.cdr_batch`), read by
attribute, so any object with the same attributes works:

- joint-state batches: ``names`` (tuple of str, n), ``index`` (int64 (k,), the messages' positions
  in topic order), ``stamp_ns`` (int64 (k,), ``header.stamp`` [ns]), ``position`` (float64 (k, n),
  [rad] or [m]);
- times: integer nanoseconds until an origin is subtracted (:func:`seconds_from_stamps`), so
  epoch stamps keep their nanoseconds;
- quaternions: unit, scalar first (**wxyz**), as everywhere in the ROS-free core.

Gripper openings [m] come from a width topic (:func:`check_width_topic`) or from a gripper joint
(:func:`gripper_width_from_joint`) through the opening tables of the robot catalog
(:mod:`dmp_lfd.kinematics.robots`) or a linear map. This module is ROS-free.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.kinematics.robots import ROBOTS, RobotInfo, builtin_robot
from dmp_lfd.transforms import make_quaternions_continuous

__all__ = [
    "WIDTH_JOINT",
    "RANGE_TOLERANCE",
    "LARGEST_OPENING",
    "MergeReport",
    "merge_joint_states",
    "seconds_from_stamps",
    "gripper_width_from_joint",
    "check_width_topic",
    "resample_rows",
    "resample_quaternions",
]

#: Joint name of the project's gripper width topic (a one-joint ``JointState``, position in m).
WIDTH_JOINT = "gripper_width"
#: Fraction of a range accepted beyond its ends: sensor noise and calibration at the stops.
RANGE_TOLERANCE = 0.05
#: Upper bound [m] of an opening whose gripper is not in the catalog (a linear mapping, a width
#: topic): wider than the parallel grippers in use (the Robotiq 2F-140 opens 0.14 m), so a larger
#: value means a wrong scale or unit, not a wide gripper.
LARGEST_OPENING = 0.3
# Unit of each built-in gripper's coordinate, for messages.
_COORDINATE_UNIT = {"robotiq_2f140": "rad", "panda_hand": "m"}


@dataclass(frozen=True)
class MergeReport:
    """What :func:`merge_joint_states` did with the messages of one topic.

    Attributes
    ----------
    topic : str
    joints : tuple of str
        The merged joints, in output column order.
    samples : int
        Output samples.
    publishers : int
        Distinct name lists (publishers) that carry the joints.
    dropped_incomplete : int
        Messages naming a joint that came before every joint had a value (not output).
    duplicate_stamps : int
        Samples merged into a later one with the same stamp (the later values kept).
    out_of_order : int
        Samples whose stamp is earlier than the one before in topic order (sorted by stamp).
    rate_hz : float
        Median sample rate [Hz] of the output; nan with fewer than two samples.
    """

    topic: str
    joints: tuple
    samples: int
    publishers: int
    dropped_incomplete: int
    duplicate_stamps: int
    out_of_order: int
    rate_hz: float

    def __str__(self) -> str:
        notes = [
            f"{count} {what}"
            for count, what in (
                (self.dropped_incomplete, "messages before every joint had a value dropped"),
                (self.duplicate_stamps, "samples with a repeated stamp merged"),
                (self.out_of_order, "samples out of stamp order sorted"),
            )
            if count
        ]
        head = (
            f"{self.samples} samples of {len(self.joints)} joints at {self.rate_hz:.4g} Hz "
            f"from {self.publishers} publisher(s)"
        )
        return "; ".join([head] + notes)


def _publishers(batches) -> dict:
    """name list -> (index (k,), stamp_ns (k,), position (k, n)) in topic order.

    Batches with the same names are one publisher (a decoder splits a publisher's messages when
    their frame_id or velocity fields change).
    """
    groups: dict[tuple, list] = {}
    for batch in batches:
        groups.setdefault(tuple(batch.names), []).append(batch)
    out = {}
    for names, group in groups.items():
        index = np.concatenate([np.asarray(b.index, dtype=np.int64) for b in group])
        stamp = np.concatenate([np.asarray(b.stamp_ns, dtype=np.int64) for b in group])
        position = np.concatenate(
            [np.asarray(b.position, dtype=float).reshape(len(b.index), len(names)) for b in group]
        )
        order = np.argsort(index, kind="stable")
        out[names] = (index[order], stamp[order], position[order])
    return out


def _joint_owners(publishers: dict, joints: list, topic: str) -> dict:
    """joint -> (name list, column) of the one publisher of each joint.

    Raises ``DUPLICATE_JOINT_NAME`` for a joint twice in one message or in two name lists, and
    ``MISSING_JOINT`` for joints no message names.
    """
    owners: dict[str, tuple] = {}
    for names in publishers:
        for joint in joints:
            if names.count(joint) > 1:
                raise LearningError(
                    ErrorCode.DUPLICATE_JOINT_NAME,
                    f"{topic}: joint {joint!r} appears twice in one message (names {list(names)})",
                )
            if joint not in names:
                continue
            if joint in owners:
                raise LearningError(
                    ErrorCode.DUPLICATE_JOINT_NAME,
                    f"{topic}: joint {joint!r} is published by two publishers (messages naming "
                    f"{list(owners[joint][0])} and {list(names)}); keep one of them in the bag",
                )
            owners[joint] = (names, names.index(joint))
    missing = [j for j in joints if j not in owners]
    if missing:
        known = list(dict.fromkeys(n for names in publishers for n in names))
        raise LearningError(
            ErrorCode.MISSING_JOINT,
            f"{topic}: joint(s) {missing} are never published; the topic has joints {known}",
        )
    return owners


def merge_joint_states(
    batches, arm_joints, topic: str
) -> tuple[np.ndarray, np.ndarray, MergeReport]:
    """Merge ``sensor_msgs/JointState`` messages of several publishers by joint name over time.

    In topic order (by ``index``) each message updates the joints it names; every message naming
    one of ``arm_joints`` gives one sample of the latest value of each, once every one has a value
    (earlier messages are dropped). The samples are then sorted by stamp (stable) and samples with
    equal stamps merged into the last one, so the output stamps strictly increase.

    Parameters
    ----------
    batches : sequence
        Joint-state batches (``names``, ``index``, ``stamp_ns``, ``position``; see the module).
    arm_joints : sequence of str
        The joints to output, in column order.
    topic : str
        Topic name, for messages.

    Returns
    -------
    stamp_ns : ndarray of int64, shape (n,)
        Strictly increasing stamps [ns].
    q : ndarray of float64, shape (n, len(arm_joints))
        Joint positions [rad or m].
    report : MergeReport

    Raises
    ------
    LearningError
        ``MISSING_JOINT`` (the missing joints and the topic's joints named),
        ``DUPLICATE_JOINT_NAME`` (a joint twice in a message or from two publishers),
        ``NON_FINITE_VALUES`` (a NaN or infinite position).
    """
    joints = list(arm_joints)
    publishers = _publishers(batches)
    owners = _joint_owners(publishers, joints, topic)
    sources = list(dict.fromkeys(names for names, _ in owners.values()))
    index = np.concatenate([publishers[names][0] for names in sources])
    stamp = np.concatenate([publishers[names][1] for names in sources])
    order = np.argsort(index, kind="stable")
    index, stamp = index[order], stamp[order]
    q = np.empty((len(index), len(joints)))
    complete = np.ones(len(index), dtype=bool)
    for column, joint in enumerate(joints):
        names, k = owners[joint]
        own_index, _, own_position = publishers[names]
        latest = np.searchsorted(own_index, index, side="right") - 1  # last message up to here
        complete &= latest >= 0
        q[:, column] = own_position[np.maximum(latest, 0), k]
    dropped = int(np.count_nonzero(~complete))  # a prefix: once complete, always complete
    stamp, q = stamp[complete], q[complete]
    out_of_order = int(np.count_nonzero(np.diff(stamp) < 0))
    order = np.argsort(stamp, kind="stable")
    stamp, q = stamp[order], q[order]
    last_of_stamp = np.append(stamp[1:] != stamp[:-1], True)
    stamp, q = stamp[last_of_stamp], q[last_of_stamp]
    _check_finite(q, stamp, joints, topic)
    report = MergeReport(
        topic=topic,
        joints=tuple(joints),
        samples=len(stamp),
        publishers=len(sources),
        dropped_incomplete=dropped,
        duplicate_stamps=int(np.count_nonzero(~last_of_stamp)),
        out_of_order=out_of_order,
        rate_hz=1e9 / float(np.median(np.diff(stamp))) if len(stamp) > 1 else float("nan"),
    )
    return stamp, q, report


def raise_at_first_bad(bad: np.ndarray, code: ErrorCode, message: Callable[..., str]) -> None:
    """Raise ``LearningError(code, message(*index))`` for the first true element of ``bad``.

    Parameters
    ----------
    bad : ndarray of bool
        The samples (or values) that fail a check; nothing is raised when none does.
    code : ErrorCode
    message : callable
        Called with the first bad element's index (one int per axis of ``bad``, C order).
    """
    if np.any(bad):
        raise LearningError(code, message(*(int(i) for i in np.argwhere(bad)[0])))


def _check_finite(q: np.ndarray, stamp_ns: np.ndarray, joints: list, topic: str) -> None:
    bad = ~np.isfinite(q)
    raise_at_first_bad(
        bad,
        ErrorCode.NON_FINITE_VALUES,
        lambda row, column: (
            f"{topic}: joint {joints[column]!r} is {q[row, column]} at stamp "
            f"{stamp_ns[row]} ns ({np.count_nonzero(bad)} non-finite values)"
        ),
    )


def seconds_from_stamps(stamp_ns, origin_ns: int) -> np.ndarray:
    """Seconds since ``origin_ns`` of integer stamps [ns], float64 of the same shape.

    The origin is subtracted in int64 first: an epoch stamp (~1.7e18 ns) as float seconds has a
    resolution of 2.4e-7 s, the difference keeps 1 ns for spans up to 104 days (2**53 ns).
    """
    return (np.asarray(stamp_ns, dtype=np.int64) - np.int64(origin_ns)).astype(np.float64) / 1e9


def _gripper_of(mapping: str, joint: str, robot: RobotInfo | None) -> RobotInfo:
    """The catalog entry whose gripper ``mapping`` names (``auto``: whose finger joint is
    ``joint``), checked against ``robot``'s gripper."""
    models = {info.gripper_model: info for info in ROBOTS.values() if info.gripper_model}
    if mapping == "auto":
        by_joint = {}
        for info in models.values():
            by_joint[info.gripper_joint_names[0]] = info
            by_joint[info.gripper_driver_joint] = info
        if joint not in by_joint:
            raise LearningError(
                ErrorCode.INVALID_SOURCES,
                f"gripper_mapping auto: gripper_joint {joint!r} is not the finger joint of a "
                f"built-in gripper ({sorted(by_joint)}); set gripper_mapping linear with "
                "gripper_scale and gripper_offset (opening [m] = scale * joint + offset)",
            )
        info = by_joint[joint]
    elif mapping in models:
        info = models[mapping]
    else:
        raise LearningError(
            ErrorCode.INVALID_SOURCES,
            f"gripper_mapping {mapping!r} is not one of {['auto', 'linear', *models]}",
        )
    if robot is not None and robot.gripper_model and robot.gripper_model != info.gripper_model:
        raise LearningError(
            ErrorCode.INVALID_SOURCES,
            f"gripper_joint {joint!r} with gripper_mapping {mapping!r} is a {info.gripper_model} "
            f"gripper, but robot {robot.name!r} has a {robot.gripper_model}",
        )
    return info


def _check_range(values: np.ndarray, low: float, high: float, what: str, unit: str, hint: str):
    """``INVALID_GRIPPER_WIDTH`` for a value outside [low, high] widened by the tolerance."""
    tolerance = RANGE_TOLERANCE * (high - low)
    bad = ~((values >= low - tolerance) & (values <= high + tolerance))  # NaN is bad
    raise_at_first_bad(
        bad,
        ErrorCode.INVALID_GRIPPER_WIDTH,
        lambda i: (
            f"{what}: {values[i]:.6g} {unit} at sample {i} is outside the range "
            f"[{low:.6g}, {high:.6g}] {unit} (tolerance {tolerance:.3g}; {np.count_nonzero(bad)} "
            f"samples outside){hint}"
        ),
    )


def gripper_width_from_joint(
    q, mapping: str, joint: str, scale: float = 1.0, offset: float = 0.0, robot=None
) -> np.ndarray:
    """Gripper opening [m] from a gripper joint's positions.

    Parameters
    ----------
    q : array_like, shape (n,)
        Joint positions [rad for the Robotiq 2F-140, m for the Panda hand, any unit for linear].
    mapping : str
        ``"linear"``: ``scale * q + offset``; ``"robotiq_2f140"``, ``"panda_hand"``: the catalog's
        ``gripper_opening_table``, interpolated linearly (held at the ends); ``"auto"``: the
        built-in gripper whose finger joint ``joint`` is (the simulated ``gripper_finger_joint``,
        ``gripper_finger_joint1``, or the real drivers' ``finger_joint``, ``panda_finger_joint1``).
    joint : str
        The joint's name (for ``auto`` and messages).
    scale, offset : float
        The linear mapping [m per joint unit], [m].
    robot : RobotInfo or str, optional
        The catalog entry (or built-in name) of the robot: its gripper must be the mapped one,
        and its open width bounds a linear mapping.

    Returns
    -------
    ndarray of float64, shape (n,)
        Openings [m], as computed (a value within the tolerance below 0 is kept).

    Raises
    ------
    LearningError
        ``INVALID_SOURCES`` for an unknown mapping, a joint ``auto`` does not know, or a gripper
        that is not the robot's; ``INVALID_GRIPPER_WIDTH`` for a joint value outside the
        gripper's coordinate range or an opening outside [0, open width], each widened by
        :data:`RANGE_TOLERANCE` of the range.
    """
    q = np.asarray(q, dtype=float).reshape(-1)
    robot = builtin_robot(robot) if isinstance(robot, str) else robot
    if mapping == "linear":
        width = float(scale) * q + float(offset)
        open_width = robot.gripper_open_width if robot is not None else LARGEST_OPENING
        what = f"gripper_joint {joint!r} (linear: {scale:g} * q + {offset:g})"
        _check_range(width, 0.0, open_width, what + " opening", "m", "; check the scale/offset")
        return width
    info = _gripper_of(mapping, joint, robot)
    table = np.asarray(info.gripper_opening_table, dtype=float)
    unit = _COORDINATE_UNIT.get(info.gripper_model, "")
    low, high = sorted(info.gripper_coordinate_range)
    _check_range(
        q,
        float(low),
        float(high),
        f"gripper_joint {joint!r} ({info.gripper_model} coordinate)",
        unit,
        "; for a driver with another convention set gripper_mapping linear "
        "with gripper_scale and gripper_offset",
    )
    order = np.argsort(table[:, 0])
    return np.interp(q, table[order, 0], table[order, 1])


def check_width_topic(
    joint_name: str, widths, topic: str, open_width: float = LARGEST_OPENING
) -> None:
    """Refuse a gripper topic that is not an opening width [m].

    The project's width topic is a one-joint ``JointState`` named :data:`WIDTH_JOINT` (an unnamed
    joint is accepted too); any other name is a gripper joint, which needs ``gripper_joint``.

    Parameters
    ----------
    joint_name : str
        The topic's joint name.
    widths : array_like, shape (n,)
        Its positions [m].
    topic : str
    open_width : float
        Largest opening [m] of the gripper (default :data:`LARGEST_OPENING`).

    Raises
    ------
    LearningError
        ``INVALID_SOURCES`` for another joint name; ``INVALID_GRIPPER_WIDTH`` for a width outside
        [0, open_width] widened by :data:`RANGE_TOLERANCE`.
    """
    if joint_name not in ("", WIDTH_JOINT):
        raise LearningError(
            ErrorCode.INVALID_SOURCES,
            f"{topic}: topic carries joint {joint_name!r}, not an opening width: set "
            f"gripper_joint={joint_name} (and gripper_mapping)",
        )
    widths = np.asarray(widths, dtype=float).reshape(-1)
    _check_range(widths, 0.0, float(open_width), f"{topic} opening", "m", "")


def resample_rows(t_new, t, values) -> np.ndarray:
    """Linear interpolation of rows at new times, held constant outside ``[t[0], t[-1]]``.

    Parameters
    ----------
    t_new : array_like, shape (m,)
        Times [s] to sample at, any order.
    t : array_like, shape (n,)
        Non-decreasing sample times [s], n >= 1; at a repeated time the later row counts.
    values : array_like, shape (n,) or (n, d)
        Samples (any unit).

    Returns
    -------
    ndarray of float64, shape (m,) or (m, d)

    Raises
    ------
    LearningError
        ``EMPTY_DEMONSTRATION`` for no samples; ``TIME_NOT_INCREASING`` for decreasing ``t``.

    Notes
    -----
    ``numpy.interp`` per column (each call vectorised over time) rather than a hand-written
    ``searchsorted`` over all columns at once: on 10^5 sorted times it is as fast or faster for
    the 1-4 columns of widths, positions and quaternions (3.7 against 9.3 ms for one column) and
    1.7x slower only from 7 columns on.
    """
    t_new = np.asarray(t_new, dtype=float).reshape(-1)
    t = np.asarray(t, dtype=float).reshape(-1)
    values = np.asarray(values, dtype=float)
    rows = values.reshape(len(values), int(np.prod(values.shape[1:])))
    if len(t) == 0 or len(rows) != len(t):
        raise LearningError(
            ErrorCode.EMPTY_DEMONSTRATION if len(t) == 0 else ErrorCode.INCONSISTENT_LENGTHS,
            f"resampling needs samples: {len(t)} times and {len(rows)} rows",
        )
    steps = np.diff(t)
    if np.any(steps < 0):
        i = int(np.flatnonzero(steps < 0)[0])
        raise LearningError(
            ErrorCode.TIME_NOT_INCREASING, f"time goes back at sample {i + 1}: {t[i]} > {t[i + 1]}"
        )
    last_of_time = np.append(steps > 0, True)  # numpy.interp needs increasing times
    t, rows = t[last_of_time], rows[last_of_time]
    columns = np.ascontiguousarray(rows.T)
    out = np.stack([np.interp(t_new, t, column) for column in columns], axis=-1)
    return out.reshape((len(t_new),) + values.shape[1:])


def resample_quaternions(t_new, t, quaternion_wxyz) -> np.ndarray:
    """Unit quaternions (wxyz) at new times: made sign-continuous, lerped, normalised.

    Normalised linear interpolation instead of slerp: between samples 10 degrees apart it differs
    from slerp by at most 2.1e-5 rad (5.8e-4 rad at 30 degrees), and it is :func:`resample_rows`
    on the four components. Held constant outside ``[t[0], t[-1]]``.

    Parameters
    ----------
    t_new : array_like, shape (m,)
        Times [s].
    t : array_like, shape (n,)
        Non-decreasing sample times [s].
    quaternion_wxyz : array_like, shape (n, 4)
        Quaternions, scalar first; normalised here.

    Returns
    -------
    ndarray of float64, shape (m, 4)
        Unit quaternions wxyz, continuous with the first sample's sign.

    Raises
    ------
    LearningError
        ``INVALID_QUATERNION`` for a zero or non-finite quaternion, and as :func:`resample_rows`.
    """
    q = np.asarray(quaternion_wxyz, dtype=float).reshape(-1, 4)
    norm = np.linalg.norm(q, axis=1)
    raise_at_first_bad(
        ~(norm > 1e-9),
        ErrorCode.INVALID_QUATERNION,
        lambda i: f"quaternion {q[i].tolist()} at sample {i} is not a rotation",
    )
    q = make_quaternions_continuous(q / norm[:, None])
    out = resample_rows(t_new, t, q)
    return out / np.linalg.norm(out, axis=1, keepdims=True)

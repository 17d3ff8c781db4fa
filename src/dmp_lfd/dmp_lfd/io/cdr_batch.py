"""Batch decoders of rosbag2 CDR payloads into numpy arrays, with no Python object per message.

A payload is what rosbag2 stores: a 4-byte encapsulation header (``00 01`` little-endian,
``00 00`` big-endian plain CDR, OMG DDS-XTypes 1.3 section 7.6.3.1.2), then the message in CDR
(OMG CORBA 3.4 part 2, section 9.3): every primitive aligned to its size counted from the byte
after the header, a string as a uint32 length that counts its terminating NUL and the bytes, a
sequence as a uint32 count and the elements (an empty sequence adds no padding). Field order is
that of the ROS 2 Jazzy message definitions (``sensor_msgs/JointState``, ``tf2_msgs/TFMessage``,
``geometry_msgs/PoseStamped``, ``lfd_msgs/TrackedObjects``).

Consecutive messages of one publisher share their layout: the same names and array lengths give
the same payload length and the same layout bytes (counts, string lengths, string text). So the
payloads are grouped by length; the layout of a group is read once, from its first payload; block
by block (about 1 MB of joined payloads, a 2-D uint8 array), every payload is checked to have the
first one's layout bytes (compared as 8-byte words) and its numbers are copied out through strided
views. Payloads that differ form further groups; a payload alone in its layout is a group of one,
so big-endian and odd messages decode on the same path, only slower.

Hand-written because rosbags' ``deserialize_cdr`` builds Python objects for every message (20 us
a JointState, 140 us a TFMessage of 8 transforms). Measured by
``python bench/bench_cdr_batch.py`` (2 cores shared with other jobs, load average 5;
JointState: 6-joint arm and 1-joint finger messages interleaved; wall-clock medians of 5,
rosbags deserialising the same payloads one by one):

- joint_states_from_cdr, 120,000 JointState: 0.040 s (CPU 0.040 s); rosbags 2.43 s, 60x slower
- transforms_from_cdr, 60,000 TFMessage of 8 transforms: 0.119 s (CPU 0.078 s); rosbags 8.61 s, 73x
"""

from __future__ import annotations

import textwrap
from dataclasses import dataclass, fields
from typing import Callable, Sequence

import numpy as np

from dmp_lfd.errors import ErrorCode, LearningError

__all__ = [
    "JointStateBatch",
    "TransformRows",
    "PoseRows",
    "ObjectRows",
    "joint_states_from_cdr",
    "transforms_from_cdr",
    "pose_stamped_from_cdr",
    "tracked_objects_from_cdr",
    "header_stamps_ns",
]

_JOINT_STATE = "sensor_msgs/msg/JointState"
_TF_MESSAGE = "tf2_msgs/msg/TFMessage"
_POSE_STAMPED = "geometry_msgs/msg/PoseStamped"
_TRACKED_OBJECTS = "lfd_msgs/msg/TrackedObjects"
_HEADER_SIZE = 4
# Layouts tried per payload length before the rest is read one payload at a time; bounds the
# cost of input in which nearly every payload has its own layout.
_MAX_TEMPLATES = 16
# Bytes of payloads joined, compared and copied together (see _copy_matching): large enough that
# numpy's per-call cost is small, small enough to stay in cache; 256 kB to 4 MB all within noise
# of each other on the 2-core benchmark machine, 128 kB 2-3 times slower.
_BLOCK_BYTES = 1 << 20


# -- results --------------------------------------------------------------------------------------


@dataclass
class JointStateBatch:
    """``sensor_msgs/JointState`` messages with one name list, in input order.

    Normally one batch per distinct name list; a publisher that changes its ``frame_id`` or starts
    or stops sending velocity or effort gives one more batch with the same names.

    Attributes
    ----------
    names : tuple of str
        Joint names, n of them.
    index : ndarray of int64, shape (k,)
        Positions of these messages in the input list.
    stamp_ns : ndarray of int64, shape (k,)
        ``header.stamp`` as integer nanoseconds (``sec * 10**9 + nanosec``).
    frame_id : str
    position, velocity, effort : ndarray of float64, shape (k, n) or (k, 0) when empty
        Joint values [rad or m, rad/s or m/s, N m or N]; velocity and effort are (k, 0) when the
        messages leave them empty.
    """

    names: tuple[str, ...]
    index: np.ndarray
    stamp_ns: np.ndarray
    frame_id: str
    position: np.ndarray
    velocity: np.ndarray
    effort: np.ndarray


@dataclass
class TransformRows:
    """Every ``geometry_msgs/TransformStamped`` of a list of ``tf2_msgs/TFMessage``, flattened.

    Rows are in input order, and in message order within a message. Frame names lose one leading
    "/" (as tf2 does). Shapes: m rows.
    """

    message_index: np.ndarray  # int64 (m,): position of the row's message in the input list
    stamp_ns: np.ndarray  # int64 (m,): header.stamp [ns]
    parent: np.ndarray  # object (m,) of str: header.frame_id
    child: np.ndarray  # object (m,) of str: child_frame_id
    translation: np.ndarray  # float64 (m, 3) [m]
    quaternion_wxyz: np.ndarray  # float64 (m, 4), from the message's x, y, z, w


@dataclass
class PoseRows:
    """``geometry_msgs/PoseStamped`` messages, one row per message in input order (k rows)."""

    stamp_ns: np.ndarray  # int64 (k,): header.stamp [ns]
    frame_id: np.ndarray  # object (k,) of str
    position: np.ndarray  # float64 (k, 3) [m]
    quaternion_wxyz: np.ndarray  # float64 (k, 4), from the message's x, y, z, w


@dataclass
class ObjectRows:
    """``lfd_msgs/TrackedObjects`` messages, one row per object per message, in input order."""

    message_index: np.ndarray  # int64 (m,): position of the row's message in the input list
    stamp_ns: np.ndarray  # int64 (m,): the message's header.stamp [ns]
    frame_id: np.ndarray  # object (m,) of str: the message's header.frame_id
    name: np.ndarray  # object (m,) of str: the object's name
    position: np.ndarray  # float64 (m, 3) [m]
    quaternion_wxyz: np.ndarray  # float64 (m, 4), from the message's x, y, z, w


# -- reading the layout of one payload ------------------------------------------------------------


@dataclass(frozen=True)
class _Field:
    """``count`` numbers of ``dtype`` (byte order included) at byte ``offset`` of a payload."""

    offset: int
    dtype: np.dtype
    count: int


@dataclass(frozen=True)
class _Header:
    """Layout of a ``std_msgs/Header``: where the stamp is, and the frame id."""

    sec: _Field
    nanosec: _Field
    frame_id: str


class _LayoutReader:
    """Walks one payload: reads its counts and strings, records where its numbers are.

    ``layout_ranges`` are the byte ranges that fix the layout (encapsulation kind, counts, string
    lengths and text): a payload of the same length with the same bytes there has the same
    layout. Padding is not among them (its value is unspecified in CDR).
    """

    def __init__(self, payload, typename: str, index: int):
        self.payload = payload
        self.where = f"{typename} message {index}"
        if len(payload) < _HEADER_SIZE:
            self._truncated("the encapsulation header")
        if payload[0] != 0 or payload[1] not in (0, 1):
            raise LearningError(
                ErrorCode.BAG_UNREADABLE,
                f"{self.where}: encapsulation {bytes(payload[:2]).hex(' ')} is not plain CDR "
                "(00 00 big-endian or 00 01 little-endian)",
            )
        self.byteorder = "little" if payload[1] == 1 else "big"
        self.prefix = "<" if payload[1] == 1 else ">"
        self.pos = _HEADER_SIZE
        self.layout_ranges: list[tuple[int, int]] = [(0, 2)]

    def _truncated(self, what: str):
        raise LearningError(
            ErrorCode.BAG_UNREADABLE,
            f"{self.where}: the payload ({len(self.payload)} bytes) ends inside {what} "
            "(truncated, or not of this type)",
        )

    def _advance(self, size: int, alignment: int, what: str) -> int:
        start = self.pos + (-(self.pos - _HEADER_SIZE)) % alignment
        if start + size > len(self.payload):
            self._truncated(what)
        self.pos = start + size
        return start

    def _fix(self, start: int, stop: int) -> None:
        last_start, last_stop = self.layout_ranges[-1]
        if start == last_stop:
            self.layout_ranges[-1] = (last_start, stop)
        elif stop > start:
            self.layout_ranges.append((start, stop))

    def count(self, what: str) -> int:
        start = self._advance(4, 4, what)
        self._fix(start, start + 4)
        return int.from_bytes(self.payload[start : start + 4], self.byteorder)

    def string(self, what: str) -> str:
        size = self.count(what)
        start = self._advance(size, 1, what)
        self._fix(start, start + size)
        raw = bytes(self.payload[start : start + size])
        if raw and raw[-1] != 0:
            raise LearningError(
                ErrorCode.BAG_UNREADABLE, f"{self.where}: {what} does not end with a NUL byte"
            )
        try:
            return raw[:-1].decode("utf-8")
        except UnicodeDecodeError:
            raise LearningError(
                ErrorCode.BAG_UNREADABLE, f"{self.where}: {what} is not UTF-8 text"
            ) from None

    def numbers(self, code: str, count: int, what: str) -> _Field:
        dtype = np.dtype(self.prefix + code)
        start = self._advance(dtype.itemsize * count, dtype.itemsize if count else 1, what)
        return _Field(start, dtype, count)

    def sequence(self, code: str, what: str) -> _Field:
        return self.numbers(code, self.count(what), what)

    def header(self, what: str = "header") -> _Header:
        sec = self.numbers("i4", 1, f"{what}.stamp.sec")
        nanosec = self.numbers("u4", 1, f"{what}.stamp.nanosec")
        return _Header(sec, nanosec, self.string(f"{what}.frame_id"))

    def pose(self, what: str) -> tuple[_Field, _Field]:
        """Position (x, y, z) and orientation (x, y, z, w) of a ``geometry_msgs/Pose``."""
        position = self.numbers("f8", 3, f"{what}.position")
        return position, self.numbers("f8", 4, f"{what}.orientation")


# -- grouping payloads by layout ------------------------------------------------------------------

_Walk = Callable[[_LayoutReader], object]
# Allocates the output arrays of a group of k payloads of one layout: (outputs by name, moves).
_Plan = Callable[[object, int], tuple[dict, list]]


def _read_layout(walk: _Walk, payload, typename: str, index: int):
    reader = _LayoutReader(payload, typename, index)
    return walk(reader), reader.layout_ranges


def _decode_groups(data: Sequence[bytes], walk: _Walk, plan: _Plan, typename: str) -> list:
    """Decode payloads one layout group at a time.

    Parameters
    ----------
    data : sequence of bytes-like
        The payloads.
    walk : callable
        Reads the layout of one payload from a :class:`_LayoutReader`.
    plan : callable
        ``plan(layout, k)``: the output arrays (first axis k) of k payloads of that layout, and
        the moves ``(field, array)`` that fill them, each array (k, field.count).

    Returns
    -------
    list of (layout, index, outputs)
        ``index``: int64 (k,) increasing positions in ``data`` of the group's payloads;
        ``outputs``: the group's arrays, first axis k.
    """
    lengths = np.fromiter(map(len, data), dtype=np.int64, count=len(data))
    order = np.argsort(lengths, kind="stable")
    starts = np.flatnonzero(np.diff(lengths[order])) + 1
    groups = []
    for index in np.split(order, starts) if len(data) else []:
        payloads = [data[i] for i in index.tolist()]
        groups += _decode_one_length(payloads, index, walk, plan, typename)
    return groups


def _decode_one_length(payloads: list, index: np.ndarray, walk, plan, typename: str) -> list:
    """:func:`_decode_groups` for payloads of one length (``index``: their positions)."""
    groups = []
    for _ in range(_MAX_TEMPLATES):
        group, same = _decode_like_first(payloads, index, walk, plan, typename)
        groups.append(group)
        if same.all():
            return groups
        rest = np.flatnonzero(~same)
        payloads, index = [payloads[i] for i in rest.tolist()], index[rest]
    by_layout: dict[tuple, list[int]] = {}
    for position, payload in enumerate(payloads):
        _, ranges = _read_layout(walk, payload, typename, int(index[position]))
        key = (tuple(ranges), b"".join(bytes(payload[a:b]) for a, b in ranges))
        by_layout.setdefault(key, []).append(position)
    for positions in by_layout.values():
        subset = [payloads[i] for i in positions]
        groups.append(_decode_like_first(subset, index[positions], walk, plan, typename)[0])
    return groups


def _decode_like_first(payloads: list, index: np.ndarray, walk, plan, typename: str):
    """Decode the payloads with the layout of the first one; returns (group, bool (k,) which)."""
    layout, ranges = _read_layout(walk, payloads[0], typename, int(index[0]))
    outputs, moves = plan(layout, len(payloads))
    same = _copy_matching(payloads, _layout_words(ranges), moves)
    count = int(same.sum())
    return (layout, index[same], {name: out[:count] for name, out in outputs.items()}), same


def _layout_words(ranges: list[tuple[int, int]]) -> list[tuple[int, np.dtype, int]]:
    """``(offset, dtype, count)`` unsigned words that cover exactly the bytes of ``ranges``.

    Comparing 8-byte words is about 8 times faster than comparing bytes; a range whose width is
    not a multiple of the word ends with one word overlapping the previous one.
    """
    words = []
    for start, stop in ranges:
        size = next(s for s in (8, 4, 2, 1) if s <= stop - start)
        words.append((start, np.dtype(f"u{size}"), (stop - start) // size))
        if (stop - start) % size:
            words.append((stop - size, np.dtype(f"u{size}"), 1))
    return words


def _column_view(block: np.ndarray, offset: int, dtype: np.dtype, count: int) -> np.ndarray:
    """(n, count) ``dtype`` view from byte ``offset`` of every row of ``block`` (uint8 (n, L))."""
    strides = (block.strides[0], dtype.itemsize)
    return np.ndarray((block.shape[0], count), dtype, block, offset, strides)


def _copy_matching(payloads: list, words: list, moves: list) -> np.ndarray:
    """Copy the fields of the payloads whose ``words`` equal the first payload's into ``moves``.

    Block by block of payloads (about :data:`_BLOCK_BYTES`): a block is compared and copied
    while in cache, and the joined bytes of a block reuse freed memory, where joining all
    payloads at once would fault in fresh pages (measured: half the time of joining all).

    Returns
    -------
    ndarray of bool, shape (k,)
        The payloads copied; the i-th one copied went to row i of the outputs.
    """
    template = np.frombuffer(payloads[0], dtype=np.uint8)[None]
    expected = [_column_view(template, *word) for word in words]
    length = template.shape[1]
    step = max(1, _BLOCK_BYTES // length)
    same = np.empty(len(payloads), dtype=bool)
    filled = 0
    for start in range(0, len(payloads), step):
        chunk = payloads[start : start + step]
        block = np.frombuffer(b"".join(chunk), dtype=np.uint8).reshape(len(chunk), length)
        ok = np.ones(len(chunk), dtype=bool)
        for word, want in zip(words, expected):
            ok &= (_column_view(block, *word) == want).all(axis=1)
        same[start : start + len(chunk)] = ok
        if not ok.all():
            block = block[ok]
            if not len(block):
                continue
        for field, out in moves:
            if field.count:
                view = _column_view(block, field.offset, field.dtype, field.count)
                out[filled : filled + len(block)] = view
        filled += len(block)
    return same


def _stamp_plan(headers: list[_Header], k: int) -> tuple[dict, list]:
    """int64 (k, h) ``sec`` and ``nanosec`` of ``headers`` (h of them) and their moves."""
    sec = np.empty((k, len(headers)), dtype=np.int64)
    nanosec = np.empty((k, len(headers)), dtype=np.int64)
    moves = []
    for j, header in enumerate(headers):
        moves += [(header.sec, sec[:, j : j + 1]), (header.nanosec, nanosec[:, j : j + 1])]
    return {"sec": sec, "nanosec": nanosec}, moves


def _pose_plan(poses: list[tuple[_Field, _Field]], k: int) -> tuple[dict, list]:
    """float64 (k, t, 3) ``position`` and (k, t, 4) ``quaternion_wxyz`` of ``poses`` (t pairs of
    position x, y, z and orientation x, y, z, w fields) and their moves."""
    position = np.empty((k, len(poses), 3))
    quaternion = np.empty((k, len(poses), 4))
    moves = []
    for j, (xyz, orientation) in enumerate(poses):
        size = orientation.dtype.itemsize
        moves += [
            (xyz, position[:, j]),
            (_Field(orientation.offset, orientation.dtype, 3), quaternion[:, j, 1:]),
            (_Field(orientation.offset + 3 * size, orientation.dtype, 1), quaternion[:, j, :1]),
        ]
    return {"position": position, "quaternion_wxyz": quaternion}, moves


def _stamps_ns(outputs: dict) -> np.ndarray:
    """int64 (k, h) ``sec * 10**9 + nanosec`` of a :func:`_stamp_plan` (in place of ``sec``)."""
    stamps = outputs["sec"]
    stamps *= 1_000_000_000
    stamps += outputs["nanosec"]
    return stamps


def _strip_slash(frame: str) -> str:
    return frame[1:] if frame.startswith("/") else frame


def _objects(values: list[str], repeats: int) -> np.ndarray:
    """object (repeats * len(values),): ``values`` once per message of a group."""
    return np.tile(np.array(values, dtype=object), repeats)


def _stamped_pose_plan(headers: list[_Header], poses: list, k: int) -> tuple[dict, list]:
    """The outputs and moves of :func:`_stamp_plan` and :func:`_pose_plan` together."""
    outputs, moves = _stamp_plan(headers, k)
    pose_outputs, pose_moves = _pose_plan(poses, k)
    return {**outputs, **pose_outputs}, moves + pose_moves


def _pose_columns(index: np.ndarray, outputs: dict, t: int) -> dict:
    """``message_index``, ``position`` and ``quaternion_wxyz`` rows of a :func:`_pose_plan`
    group of k messages (``index``) with t poses each, message-major."""
    rows = len(index) * t
    return {
        "message_index": np.repeat(index, t),
        "position": outputs["position"].reshape(rows, 3),
        "quaternion_wxyz": outputs["quaternion_wxyz"].reshape(rows, 4),
    }


def _header_pose_columns(header: _Header, index: np.ndarray, outputs: dict, t: int) -> dict:
    """:func:`_pose_columns` with the ``stamp_ns`` and ``frame_id`` of each message's one header
    (from a :func:`_stamped_pose_plan` of that header) on each of its rows."""
    columns = _pose_columns(index, outputs, t)
    columns["stamp_ns"] = np.repeat(_stamps_ns(outputs)[:, 0], t)
    columns["frame_id"] = _objects([header.frame_id], len(index) * t)
    return columns


def _empty_column(name: str) -> np.ndarray:
    """A column of the row results with no rows: (0,) int64 indices and stamps, (0,) object
    names, (0, 3) float64 positions, (0, 4) float64 quaternions."""
    if name in ("message_index", "stamp_ns"):
        return np.empty(0, np.int64)
    if name in ("translation", "position"):
        return np.empty((0, 3))
    if name == "quaternion_wxyz":
        return np.empty((0, 4))
    return np.empty(0, object)


def _merged_rows(row_type: type, pieces: list[dict]):
    """A ``row_type`` (a row dataclass) of the row pieces of several groups, in input order.

    Pieces are joined and stably sorted by ``message_index`` (the rows of one message are in one
    piece, in order); no piece gives empty columns.
    """
    names = [field.name for field in fields(row_type)]
    if not pieces:
        return row_type(**{name: _empty_column(name) for name in names})
    if len(pieces) == 1:
        return row_type(**{name: pieces[0][name] for name in names})
    merged = {key: np.concatenate([piece[key] for piece in pieces]) for key in pieces[0]}
    order = np.argsort(merged["message_index"], kind="stable")
    return row_type(**{name: merged[name][order] for name in names})


# -- the decoders' docstrings ---------------------------------------------------------------------

_MALFORMED = "``BAG_UNREADABLE`` for a truncated or malformed payload."


def _decoder_doc(returns_type: str, returns: str, raises: str = _MALFORMED) -> Callable:
    """Complete a decoder's one-line docstring with the sections every decoder has.

    Every public decoder takes the payloads as ``data`` and raises :class:`LearningError`; only
    its summary (the decorated function's own docstring), what it returns and the error codes it
    raises differ.

    Parameters
    ----------
    returns_type : str
        The type line of the Returns section.
    returns, raises : str
        What the result is, and when which code is raised (wrapped to the line length).
    """

    def body(text: str) -> str:
        return textwrap.fill(text, 99, initial_indent=" " * 8, subsequent_indent=" " * 8)

    sections = (
        "\n\n    Parameters\n    ----------\n    data : sequence of bytes-like\n"
        + body("rosbag2 payloads (encapsulation header + CDR), e.g. every message of one topic.")
        + f"\n\n    Returns\n    -------\n    {returns_type}\n{body(returns)}"
        + f"\n\n    Raises\n    ------\n    LearningError\n{body(raises)}\n    "
    )

    def document(decoder: Callable) -> Callable:
        decoder.__doc__ = (decoder.__doc__ or "") + sections  # None under python -OO
        return decoder

    return document


# -- sensor_msgs/JointState -----------------------------------------------------------------------


@dataclass(frozen=True)
class _JointStateLayout:
    header: _Header
    names: tuple[str, ...]
    position: _Field
    velocity: _Field
    effort: _Field


def _walk_joint_state(reader: _LayoutReader) -> _JointStateLayout:
    header = reader.header()
    names = tuple(reader.string(f"name[{i}]") for i in range(reader.count("name")))
    position = reader.sequence("f8", "position")
    velocity = reader.sequence("f8", "velocity")
    layout = _JointStateLayout(header, names, position, velocity, reader.sequence("f8", "effort"))
    for what, field, allowed in (
        ("positions", position, (0, len(names))),  # empty: a velocity-only driver
        ("velocities", velocity, (0, len(names))),
        ("efforts", layout.effort, (0, len(names))),
    ):
        if field.count not in allowed:
            raise LearningError(
                ErrorCode.INCONSISTENT_LENGTHS,
                f"{reader.where}: {len(names)} joint names {list(names)} but {field.count} {what}",
            )
    return layout


def _plan_joint_state(layout: _JointStateLayout, k: int) -> tuple[dict, list]:
    outputs, moves = _stamp_plan([layout.header], k)
    for name in ("position", "velocity", "effort"):
        field = getattr(layout, name)
        outputs[name] = np.empty((k, field.count))
        moves.append((field, outputs[name]))
    return outputs, moves


@_decoder_doc(
    "list of JointStateBatch",
    "Ordered by their first message.",
    "``INCONSISTENT_LENGTHS`` when a message's position, velocity or effort is neither empty nor "
    "one per name (``sensor_msgs/JointState``: each array is empty or one per name; a batch of "
    "messages without positions has ``position`` of shape (k, 0)); " + _MALFORMED,
)
def joint_states_from_cdr(data: Sequence[bytes]) -> list[JointStateBatch]:
    """Decode ``sensor_msgs/JointState`` CDR payloads into one batch per name list."""
    parts: dict[tuple, list[JointStateBatch]] = {}
    for layout, index, out in _decode_groups(
        data, _walk_joint_state, _plan_joint_state, _JOINT_STATE
    ):
        key = (layout.names, layout.header.frame_id, layout.velocity.count, layout.effort.count)
        batch = JointStateBatch(
            layout.names,
            index,
            _stamps_ns(out)[:, 0],
            layout.header.frame_id,
            out["position"],
            out["velocity"],
            out["effort"],
        )
        parts.setdefault(key, []).append(batch)
    batches = [group[0] if len(group) == 1 else _joined_batches(group) for group in parts.values()]
    return sorted(batches, key=lambda batch: int(batch.index[0]))


def _joined_batches(batches: list[JointStateBatch]) -> JointStateBatch:
    """One batch of several with the same names, frame and array lengths, in input order."""
    index = np.concatenate([b.index for b in batches])
    order = np.argsort(index, kind="stable")

    def joined(name: str) -> np.ndarray:
        return np.concatenate([getattr(b, name) for b in batches])[order]

    first = batches[0]
    return JointStateBatch(
        first.names,
        index[order],
        joined("stamp_ns"),
        first.frame_id,
        joined("position"),
        joined("velocity"),
        joined("effort"),
    )


# -- tf2_msgs/TFMessage ---------------------------------------------------------------------------


def _walk_tf_message(reader: _LayoutReader) -> list[tuple]:
    transforms = []
    for i in range(reader.count("transforms")):
        what = f"transforms[{i}]"
        header = reader.header(f"{what}.header")
        child = reader.string(f"{what}.child_frame_id")
        translation = reader.numbers("f8", 3, f"{what}.transform.translation")
        rotation = reader.numbers("f8", 4, f"{what}.transform.rotation")
        transforms.append((header, child, (translation, rotation)))
    return transforms


def _plan_tf_message(layout: list[tuple], k: int) -> tuple[dict, list]:
    headers = [header for header, _, _ in layout]
    return _stamped_pose_plan(headers, [pose for _, _, pose in layout], k)


def _transform_piece(layout: list[tuple], index: np.ndarray, outputs: dict) -> dict:
    """Rows of one group of TF messages (each with ``len(layout)`` transforms), message-major."""
    k, t = len(index), len(layout)
    columns = _pose_columns(index, outputs, t)
    columns["translation"] = columns.pop("position")
    columns["stamp_ns"] = _stamps_ns(outputs).reshape(k * t)
    columns["parent"] = _objects([_strip_slash(header.frame_id) for header, _, _ in layout], k)
    columns["child"] = _objects([_strip_slash(child) for _, child, _ in layout], k)
    return columns


@_decoder_doc("TransformRows", "Every transform of every message, in input order.")
def transforms_from_cdr(data: Sequence[bytes]) -> TransformRows:
    """Decode ``tf2_msgs/TFMessage`` CDR payloads into one row per transform."""
    groups = _decode_groups(data, _walk_tf_message, _plan_tf_message, _TF_MESSAGE)
    return _merged_rows(TransformRows, [_transform_piece(*group) for group in groups if group[0]])


# -- geometry_msgs/PoseStamped --------------------------------------------------------------------


def _walk_pose_stamped(reader: _LayoutReader) -> tuple:
    return reader.header(), reader.pose("pose")


def _plan_pose_stamped(layout: tuple, k: int) -> tuple[dict, list]:
    header, pose = layout
    return _stamped_pose_plan([header], [pose], k)


@_decoder_doc("PoseRows", "In input order.")
def pose_stamped_from_cdr(data: Sequence[bytes]) -> PoseRows:
    """Decode ``geometry_msgs/PoseStamped`` CDR payloads into one row per message."""
    groups = _decode_groups(data, _walk_pose_stamped, _plan_pose_stamped, _POSE_STAMPED)
    pieces = [_header_pose_columns(header, index, out, 1) for (header, _), index, out in groups]
    return _merged_rows(PoseRows, pieces)


# -- lfd_msgs/TrackedObjects ----------------------------------------------------------------------


def _walk_tracked_objects(reader: _LayoutReader) -> tuple:
    header = reader.header()
    objects = []
    for i in range(reader.count("objects")):
        name = reader.string(f"objects[{i}].name")
        objects.append((name, reader.pose(f"objects[{i}].pose")))
    return header, objects


def _plan_tracked_objects(layout: tuple, k: int) -> tuple[dict, list]:
    header, objects = layout
    return _stamped_pose_plan([header], [pose for _, pose in objects], k)


def _object_piece(layout: tuple, index: np.ndarray, outputs: dict) -> dict:
    """Rows of one group of TrackedObjects messages (each with the same objects), message-major."""
    header, objects = layout
    columns = _header_pose_columns(header, index, outputs, len(objects))
    columns["name"] = _objects([name for name, _ in objects], len(index))
    return columns


@_decoder_doc(
    "ObjectRows",
    "In input order, objects in message order within a message; a message without objects gives "
    "no row.",
)
def tracked_objects_from_cdr(data: Sequence[bytes]) -> ObjectRows:
    """Decode ``lfd_msgs/TrackedObjects`` CDR payloads into one row per object per message."""
    groups = _decode_groups(data, _walk_tracked_objects, _plan_tracked_objects, _TRACKED_OBJECTS)
    return _merged_rows(ObjectRows, [_object_piece(*group) for group in groups if group[0][1]])


# -- any message that starts with a std_msgs/Header -----------------------------------------------


@_decoder_doc(
    "ndarray of int64, shape (k,)",
    "``sec * 10**9 + nanosec`` [ns] of every payload, in input order.",
    "``BAG_UNREADABLE`` for a payload shorter than the stamp or not plain CDR.",
)
def header_stamps_ns(data: Sequence[bytes]) -> np.ndarray:
    """``header.stamp`` of payloads of a type whose first field is a ``std_msgs/Header``."""
    size = _HEADER_SIZE + 8
    if not data:
        return np.empty(0, dtype=np.int64)
    heads = b"".join([payload[:size] for payload in data])
    if len(heads) != size * len(data) or heads[0::size] != bytes(len(data)):
        _first_bad_head(data, size)
    kinds = np.frombuffer(heads, dtype=np.uint8)[1::size]
    if not np.isin(kinds, (0, 1)).all():
        _first_bad_head(data, size)
    little = kinds == 1
    stamps = {}
    for name, code, offset in (("sec", "i4", 4), ("nanosec", "u4", 8)):
        le, be = (
            np.ndarray(len(data), order + code, heads, offset, (size,)).astype(np.int64)
            for order in "<>"
        )
        stamps[name] = np.where(little, le, be)
    return stamps["sec"] * 1_000_000_000 + stamps["nanosec"]


def _first_bad_head(data: Sequence[bytes], size: int) -> None:
    """Raise the error of the first payload too short for a stamp or not plain CDR."""
    for index, payload in enumerate(data):
        reader = _LayoutReader(payload, "header-stamped", index)
        reader.numbers("i4", 1, "header.stamp.sec")
        reader.numbers("u4", 1, "header.stamp.nanosec")
    raise AssertionError("no bad payload found")  # unreachable: the caller saw one

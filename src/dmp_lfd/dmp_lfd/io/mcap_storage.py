"""A reader of MCAP storage files (https://mcap.dev/spec), written from the specification.

:class:`McapFile` lists the channels of an MCAP file and returns the log times and undecoded
payloads of the topics asked for. It reads the records (opcode u8, length u64, little endian),
the Summary section that the Footer points to (Schema, Channel, Chunk Index and Statistics
records), Chunk records compressed with zstd or lz4 or not at all, and their Message Index
records. A file without a Footer (cut by a killed recorder) is scanned from its start up to the
cut, trusting the message indexes of a chunk only when a later record shows they are complete;
what is lost is reported as a warning, not an error.

MCAP records are parsed here from the specification rather than with the ``mcap`` library, for
speed. Reading the payloads of 120,000 JointState-sized messages (216 bytes) from an MCAP file
with 1 MiB zstd chunks and message indexes took 0.08-0.10 s here, against 0.96-1.25 s with
``mcap.reader.make_reader(...).iter_messages()`` and 0.32-0.37 s with
``rosbags.rosbag2.Reader(...).messages()`` (medians of 5 interleaved runs, 2 shared cores, load
average about 2). The message index records let chunks without a wanted channel go undecompressed
and give the message offsets, whose record fields numpy gathers at once; what remains is zstd
(about 35 ms) and making one bytes object per payload (about 35 ms). Without message indexes (or
past a cut) the records are scanned one by one: 0.10-0.13 s for the same file (mcap 0.56-0.71 s,
rosbags 0.14-0.17 s).
"""

from __future__ import annotations

import mmap
import struct
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterator

import numpy as np
import zstandard

from dmp_lfd.errors import LearningError
from dmp_lfd.io.bag_metadata import BagTopic, merged_topic, one_line, unreadable, zstd_decompress

__all__ = ["MCAP_MAGIC", "McapFile"]

MCAP_MAGIC = b"\x89MCAP0\r\n"

# MCAP opcodes (spec section "Records").
_OP_FOOTER, _OP_SCHEMA, _OP_CHANNEL, _OP_MESSAGE = 0x02, 0x03, 0x04, 0x05
_OP_CHUNK, _OP_MESSAGE_INDEX, _OP_CHUNK_INDEX = 0x06, 0x07, 0x08
_OP_STATISTICS, _OP_DATA_END = 0x0B, 0x0F

_RECORD = struct.Struct("<BQ")  # opcode, content length
_MESSAGE_RECORD = struct.Struct("<BQHIQ")  # ... channel_id, sequence, log_time
_MESSAGE_HEAD = 9 + 22  # record head + channel_id, sequence, log_time, publish_time
_FOOTER = struct.Struct("<BQQQI")  # opcode, length, summary_start, summary_offset_start, crc
_CHUNK_HEAD = struct.Struct("<QQQII")  # start, end, uncompressed size, crc, compression length
_U16, _U32, _U64 = struct.Struct("<H"), struct.Struct("<I"), struct.Struct("<Q")
# Bytes of a Message record gathered from its offset: opcode, length, channel_id, log_time.
_HEAD_COLUMNS = np.r_[0:11, 15:23]


def _size_text(n_bytes: int) -> str:
    return f"{n_bytes / 1e6:.1f} MB" if n_bytes >= 100_000 else f"{n_bytes / 1e3:.1f} kB"


@dataclass
class _Channel:
    topic: str
    schema_id: int
    encoding: str
    metadata: dict


@dataclass
class _Chunk:
    """A Chunk record: file offsets [offset, end) and its message indexes when trusted.

    ``index`` maps channel id -> file offset of that channel's MessageIndex record; None when the
    indexes are absent or may be incomplete, so the chunk must be decompressed and scanned.
    """

    offset: int
    end: int
    index: dict | None = None


@dataclass
class _Scan:
    """Records found by :func:`_scan_records` between two offsets of a buffer."""

    channel: list
    log_ns: list
    begin: list
    end: list
    others: list  # (opcode, record offset, record end) of the records that are not messages
    stop: int  # offset where the scan stopped
    ended: bool  # stopped at a DataEnd or Footer record


@dataclass
class _McapLayout:
    """Where the messages of an MCAP file are: from its summary section or a linear scan."""

    size: int
    complete: bool  # a footer is present
    schemas: dict = field(default_factory=dict)  # id -> type name
    channels: dict = field(default_factory=dict)  # id -> _Channel
    chunks: list = field(default_factory=list)
    loose: _Scan | None = None  # messages outside chunks
    counts: dict | None = None  # channel id -> message count (from a Statistics record)
    channels_known: bool = False  # the summary lists every channel


def _scan_records(buf, start: int, end: int) -> _Scan:
    """The Message records in ``buf[start:end]`` and where the other records are.

    Stops at a DataEnd or Footer record, at a record cut by ``end`` and at an invalid one
    (opcode 0, or a message shorter than its fixed fields: zeros past a crash).
    """
    channel, log_ns, begin, stop, others = [], [], [], [], []
    unpack_message, unpack_record = _MESSAGE_RECORD.unpack_from, _RECORD.unpack_from
    pos, ended = start, False
    while pos + 9 <= end:
        if pos + 23 <= end:
            op, length, channel_id, _, log_time = unpack_message(buf, pos)
        else:
            op, length = unpack_record(buf, pos)
            channel_id = log_time = 0
        after = pos + 9 + length
        if after > end or op == 0:
            break
        if op == _OP_MESSAGE:
            if length < 22:
                break
            channel.append(channel_id)
            log_ns.append(log_time)
            begin.append(pos + _MESSAGE_HEAD)
            stop.append(after)
        else:
            others.append((op, pos, after))
            if op in (_OP_DATA_END, _OP_FOOTER):
                pos, ended = after, True
                break
        pos = after
    return _Scan(channel, log_ns, begin, stop, others, pos, ended)


def _string(buf, pos: int) -> tuple[str, int]:
    n = _U32.unpack_from(buf, pos)[0]
    return bytes(buf[pos + 4 : pos + 4 + n]).decode("utf-8", "replace"), pos + 4 + n


def _parse_schema(buf, pos: int, schemas: dict) -> None:
    """Schema id and name only: the definition text is never parsed."""
    schemas[_U16.unpack_from(buf, pos + 9)[0]] = _string(buf, pos + 11)[0]


def _parse_channel(buf, pos: int, after: int, channels: dict) -> None:
    channel_id, schema_id = struct.unpack_from("<HH", buf, pos + 9)
    topic, p = _string(buf, pos + 13)
    encoding, p = _string(buf, p)
    map_end = p + 4 + _U32.unpack_from(buf, p)[0]
    p, metadata = p + 4, {}
    while p < min(map_end, after):
        key, p = _string(buf, p)
        metadata[key], p = _string(buf, p)
    channels[channel_id] = _Channel(topic, schema_id, encoding, metadata)


def _parse_chunk_index(buf, pos: int) -> _Chunk:
    offset, length = struct.unpack_from("<QQ", buf, pos + 9 + 16)
    map_length = _U32.unpack_from(buf, pos + 9 + 32)[0]
    pairs = bytes(buf[pos + 9 + 36 : pos + 9 + 36 + map_length])
    index = {channel_id: at for channel_id, at in struct.iter_unpack("<HQ", pairs)}
    return _Chunk(offset, offset + length, index or None)


def _parse_statistics(buf, pos: int) -> dict:
    map_length = _U32.unpack_from(buf, pos + 9 + 42)[0]
    pairs = bytes(buf[pos + 9 + 46 : pos + 9 + 46 + map_length])
    return {channel_id: count for channel_id, count in struct.iter_unpack("<HQ", pairs)}


def _footer(buf) -> tuple[int, int] | None:
    """(summary_start, summary_offset_start) of the Footer record, None without one."""
    n = len(buf)
    if n < 8 + _FOOTER.size + 8 or buf[n - 8 : n] != MCAP_MAGIC:
        return None
    op, length, summary_start, offsets_start, _ = _FOOTER.unpack_from(buf, n - 8 - _FOOTER.size)
    return (summary_start, offsets_start) if op == _OP_FOOTER and length == 20 else None


def _summary_layout(buf, footer: tuple[int, int]) -> _McapLayout | None:
    """The layout from the summary section; None when it is absent or inconsistent."""
    summary_start, offsets_start = footer
    footer_at = len(buf) - 8 - _FOOTER.size
    stop = offsets_start or footer_at
    if summary_start == 0 or not 8 <= summary_start <= stop <= footer_at:
        return None
    scan = _scan_records(buf, summary_start, stop)
    if scan.stop != stop or scan.channel:
        return None
    layout = _McapLayout(len(buf), complete=True)
    for op, pos, after in scan.others:
        if op == _OP_SCHEMA:
            _parse_schema(buf, pos, layout.schemas)
        elif op == _OP_CHANNEL:
            _parse_channel(buf, pos, after, layout.channels)
        elif op == _OP_CHUNK_INDEX:
            layout.chunks.append(_parse_chunk_index(buf, pos))
        elif op == _OP_STATISTICS:
            layout.counts = _parse_statistics(buf, pos)
    for chunk in layout.chunks:
        offsets = (chunk.index or {}).values()
        if not 8 <= chunk.offset < chunk.end <= summary_start or buf[chunk.offset] != _OP_CHUNK:
            return None
        if any(not 8 <= at < summary_start or buf[at] != _OP_MESSAGE_INDEX for at in offsets):
            return None
    layout.chunks.sort(key=lambda chunk: chunk.offset)
    layout.channels_known = bool(layout.channels) or layout.counts == {}
    return layout


def _scanned_layout(buf, end: int, layout: _McapLayout) -> _McapLayout:
    """Chunks, their message indexes, top-level channels and loose messages of ``buf[8:end]``."""
    scan = _scan_records(buf, 8, end)
    runs = []  # per chunk: its MessageIndex records, and whether another record follows them
    for op, pos, after in scan.others:
        if runs and runs[-1][2] is None and op != _OP_MESSAGE_INDEX:
            runs[-1][2] = True
        if op == _OP_CHUNK:
            layout.chunks.append(_Chunk(pos, after))
            runs.append([layout.chunks[-1], {}, None])
        elif op == _OP_MESSAGE_INDEX and runs and runs[-1][2] is None:
            runs[-1][1][_U16.unpack_from(buf, pos + 9)[0]] = pos
        elif op == _OP_SCHEMA:
            _parse_schema(buf, pos, layout.schemas)
        elif op == _OP_CHANNEL:
            _parse_channel(buf, pos, after, layout.channels)
    for chunk, index, followed in runs:
        # The indexes of the last chunk before a cut may be incomplete: do not trust them.
        chunk.index = index if index and (followed or scan.ended) else None
    if scan.stop < end and not scan.ended and buf[scan.stop] == _OP_CHUNK:
        layout.chunks.append(_Chunk(scan.stop, end))  # cut by the end of the file
    layout.loose = scan if scan.channel else None
    return layout


def _mcap_layout(buf, path) -> _McapLayout:
    if len(buf) < 8 or buf[:8] != MCAP_MAGIC:
        raise unreadable(path, "not an MCAP file (no MCAP magic at its start)")
    footer = _footer(buf)
    layout = _summary_layout(buf, footer) if footer else None
    if layout is not None and layout.chunks:
        return layout
    base = layout or _McapLayout(len(buf), complete=footer is not None)
    end = footer[0] if layout is not None else len(buf)
    return _scanned_layout(buf, end, base)


def _chunk_records(buf, chunk: _Chunk, path, decompressor) -> tuple[bytes | None, str]:
    """The uncompressed records of a chunk, or (None, why they are lost)."""
    pos = chunk.offset + 9
    if pos + _CHUNK_HEAD.size > len(buf):
        return None, "cut inside its header"
    _, _, size, _, name_length = _CHUNK_HEAD.unpack_from(buf, pos)
    pos += _CHUNK_HEAD.size
    compression = bytes(buf[pos : pos + name_length]).decode("utf-8", "replace")
    pos += name_length
    if pos + 8 > len(buf):
        return None, "cut inside its header"
    start = pos + 8
    stop = start + _U64.unpack_from(buf, pos)[0]
    if stop > chunk.end and chunk.end < len(buf):
        return None, "longer than its record"
    if compression == "":
        return bytes(buf[start : min(stop, len(buf))]), ""
    if stop > len(buf):
        return None, f"{compression} data cut by the end of the file"
    try:
        with memoryview(buf) as whole, whole[start:stop] as data:  # no copy of the file's bytes
            if compression == "zstd":
                # The size bounds the output of a frame that does not record its own.
                return decompressor.decompress(data, max_output_size=min(size, 1 << 32)), ""
            if compression == "lz4":
                import lz4.frame

                return lz4.frame.decompress(data), ""
    except Exception as error:  # zstd and lz4 raise their own types for corrupt data
        return None, f"corrupt {compression} data ({one_line(error)})"
    raise unreadable(path, f"unknown MCAP chunk compression {compression!r} at byte {pos}")


def _indexed_listing(buf, records: bytes, index: dict, wanted: dict):
    """(channel, log_ns, begin, end) of the wanted messages of a chunk, from its message indexes.

    The MessageIndex records give each message's offset in the uncompressed chunk; its record
    fields are then gathered for all messages at once. None when an index disagrees with the
    records, so the chunk is scanned instead.
    """
    offsets, channels = [], []
    for channel_id, at in index.items():
        if channel_id in wanted:
            if buf[at] != _OP_MESSAGE_INDEX:
                return None
            n = _U32.unpack_from(buf, at + 9 + 2)[0] // 16
            raw = bytes(buf[at + 15 : at + 15 + 16 * n])
            if len(raw) != 16 * n:
                return None
            pairs = np.frombuffer(raw, "<u8").reshape(n, 2)
            offsets.append(pairs[:, 1].astype(np.int64))
            channels.append(np.full(n, channel_id, np.uint16))
    if not offsets:
        return None
    order = np.argsort(np.concatenate(offsets), kind="stable")
    offsets, expected = np.concatenate(offsets)[order], np.concatenate(channels)[order]
    if offsets.size and (offsets[0] < 0 or offsets[-1] + _MESSAGE_HEAD > len(records)):
        return None
    head = np.frombuffer(records, np.uint8)[offsets[:, None] + _HEAD_COLUMNS]
    length = np.ascontiguousarray(head[:, 1:9]).view("<u8")[:, 0].astype(np.int64)
    channel = np.ascontiguousarray(head[:, 9:11]).view("<u2")[:, 0]
    log_ns = np.ascontiguousarray(head[:, 11:19]).view("<u8")[:, 0].astype(np.int64)
    end = offsets + 9 + length
    if (
        (head[:, 0] != _OP_MESSAGE).any()
        or (channel != expected).any()
        or (length < 22).any()
        or (end > len(records)).any()
    ):
        return None
    return channel, log_ns, offsets + _MESSAGE_HEAD, end


def _scanned_listing(records: bytes, layout: _McapLayout):
    """(channel, log_ns, begin, end) of every message of a chunk; registers its channels."""
    scan = _scan_records(records, 0, len(records))
    for op, pos, after in scan.others:
        if op == _OP_SCHEMA:
            _parse_schema(records, pos, layout.schemas)
        elif op == _OP_CHANNEL:
            _parse_channel(records, pos, after, layout.channels)
    return _listing_arrays(scan)


def _listing_arrays(scan: _Scan):
    return (
        np.array(scan.channel, np.uint16),
        np.array(scan.log_ns, np.uint64).astype(np.int64),
        np.array(scan.begin, np.int64),
        np.array(scan.end, np.int64),
    )


def _wanted_channels(layout: _McapLayout, topics: set) -> dict:
    return {cid: ch.topic for cid, ch in layout.channels.items() if ch.topic in topics}


def _add_listing(out: dict, source, listing, wanted: dict) -> int:
    """Slices the wanted payloads of ``listing`` out of ``source`` into ``out[topic]``.

    ``out[topic]`` is (list of log-time arrays, list of payloads); returns the payloads added.
    """
    channel, log_ns, begin, end = listing
    if channel.size and (channel == channel[0]).all():
        present = [int(channel[0])]
    else:
        present = np.unique(channel).tolist()
    by_topic: dict = {}
    for channel_id in present:
        if channel_id in wanted:
            by_topic.setdefault(wanted[channel_id], []).append(channel_id)
    count = 0
    for topic, ids in by_topic.items():
        keep = np.isin(channel, ids) if len(present) > len(ids) else slice(None)
        logs, data = out.setdefault(topic, ([], []))
        logs.append(log_ns[keep])
        data += [source[b:e] for b, e in zip(begin[keep].tolist(), end[keep].tolist())]
        count += int(log_ns[keep].size)
    return count


class McapFile:
    """One MCAP storage file (``compressed``: the whole file is zstd-compressed, ``.zstd``)."""

    kind = "mcap"

    def __init__(self, path: Path, compressed: bool):
        self.path, self.compressed = path, compressed
        self._layout: _McapLayout | None = None

    @contextmanager
    def _buffer(self) -> Iterator:
        if self.compressed:
            yield zstd_decompress(self.path.read_bytes(), self.path)
            return
        with open(self.path, "rb") as file:
            with mmap.mmap(file.fileno(), 0, access=mmap.ACCESS_READ) as mapped:
                yield mapped

    def _with_buffer(self, action):
        try:
            with self._buffer() as buf:
                if self._layout is None:
                    self._layout = _mcap_layout(buf, self.path)
                return action(buf, self._layout)
        except LearningError:
            raise
        except (OSError, struct.error, ValueError, IndexError) as error:
            raise unreadable(self.path, f"corrupt MCAP file ({one_line(error)})") from None

    def topics(self) -> dict[str, BagTopic]:
        """Topics of the channels (found in the chunks too when there is no summary)."""
        return self._with_buffer(self._topics)

    def _topics(self, buf, layout: _McapLayout) -> dict[str, BagTopic]:
        if not layout.channels_known:
            self._collect(buf, layout, set(), lambda message: None)
        topics: dict[str, BagTopic] = {}
        for channel_id, channel in layout.channels.items():
            count = -1 if layout.counts is None else layout.counts.get(channel_id, 0)
            topic = BagTopic(
                channel.topic,
                layout.schemas.get(channel.schema_id, ""),
                channel.encoding,
                count,
                channel.metadata.get("offered_qos_profiles", ""),
                channel.metadata.get("topic_type_hash", ""),
            )
            topics[channel.topic] = merged_topic(topics.get(channel.topic), topic)
        return topics

    def read(self, topics: set, warn: Callable[[str], None]) -> dict:
        """{topic: (log_ns, payloads)} in file order; warns when the file is cut."""
        return self._with_buffer(lambda buf, layout: self._collect(buf, layout, topics, warn))

    def _collect(self, buf, layout: _McapLayout, topics: set, warn) -> dict:
        out: dict = {}
        wanted = _wanted_channels(layout, topics)
        count = 0
        if layout.loose is not None:
            count += _add_listing(out, buf, _listing_arrays(layout.loose), wanted)
        decompressor, lost = zstandard.ZstdDecompressor(), []
        for chunk in layout.chunks:
            index = chunk.index
            known = index is not None and all(cid in layout.channels for cid in index)
            if known and not any(cid in wanted for cid in index):
                continue
            records, why = _chunk_records(buf, chunk, self.path, decompressor)
            if records is None:
                lost.append((chunk, why))
                continue
            listing = _indexed_listing(buf, records, index, wanted) if known else None
            if listing is None:
                listing = _scanned_listing(records, layout)
                wanted = _wanted_channels(layout, topics)
            count += _add_listing(out, records, listing, wanted)
        self._warn_damage(layout, count, lost, warn)
        return {topic: (np.concatenate(logs), data) for topic, (logs, data) in out.items()}

    def _warn_damage(self, layout: _McapLayout, count: int, lost: list, warn) -> None:
        at_cut = [why for chunk, why in lost if not layout.complete and chunk.end >= layout.size]
        for chunk, why in lost:
            if layout.complete or chunk.end < layout.size:
                warn(f"{self.path}: chunk at byte {chunk.offset} is unreadable ({why}); skipped")
        if not layout.complete:
            lost_note = f"; the chunk at the cut is lost ({at_cut[0]})" if at_cut else ""
            warn(
                f"{self.path}: truncated MCAP (no footer), read {count} messages from the first "
                f"{_size_text(layout.size)}{lost_note}; repair the file with `mcap recover`"
            )

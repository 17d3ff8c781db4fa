"""Raw rosbag2 storage: the topics of a recorded bag and their undecoded CDR payloads.

:func:`open_bag` opens what ``ros2 bag record`` writes on Jazzy -- a bag directory with
``metadata.yaml`` (rosbag2 ``rosbag2_bagfile_information``, versions 4-9) and MCAP or sqlite3
storage files, split or not, file- or message-compressed with zstd -- or a single storage file.
:meth:`RecordedBag.read` returns the log times and payloads of the topics asked for, sorted by log
time. Nothing here parses a message definition, so a bag whose schemas another reader rejects
(e.g. the ``*_Event`` types of service-event topics) still reads, and decoding is left to the
caller.

This module finds the storage files of a bag (those metadata.yaml lists, or the ``.mcap`` /
``.db3`` files of a directory without one, in natural order), tells MCAP from sqlite3 by their
first bytes, and merges what the files give. The metadata.yaml is read by
:mod:`dmp_lfd.io.bag_metadata`, MCAP files by :mod:`dmp_lfd.io.mcap_storage` (with the
measurements that made it hand-written) and sqlite3 files by :mod:`dmp_lfd.io.sqlite_storage`.

Bad input raises :class:`~dmp_lfd.errors.LearningError` with ``BAG_NOT_FOUND`` or
``BAG_UNREADABLE`` and a one-line message; damage that still leaves data (an MCAP file cut by a
killed recorder, a missing ``metadata.yaml``) gives warnings instead.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Iterable

import numpy as np
import zstandard

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.bag_metadata import (
    BagTopic,
    merged_topic,
    one_line,
    read_metadata,
    resolve_listed,
    unreadable,
    zstd_decompress,
)
from dmp_lfd.io.mcap_storage import MCAP_MAGIC, McapFile
from dmp_lfd.io.sqlite_storage import SQLITE_MAGIC, Sqlite3File

__all__ = ["BagTopic", "RawMessages", "RecordedBag", "open_bag"]

ZSTD_MAGIC = b"\x28\xb5\x2f\xfd"
STORAGE_SUFFIXES = (".mcap", ".db3", ".mcap.zstd", ".db3.zstd")


@dataclass
class RawMessages:
    """The messages of one topic: log times [ns] (int64, (k,)), sorted stably, and payloads."""

    log_ns: np.ndarray = field(default_factory=lambda: np.zeros(0, np.int64))
    data: list = field(default_factory=list)


def _file_head(path: Path, compressed: bool) -> bytes:
    try:
        with open(path, "rb") as file:
            if not compressed:
                return file.read(16)
            with zstandard.ZstdDecompressor().stream_reader(file) as reader:
                return reader.read(16)
    except zstandard.ZstdError as error:
        raise unreadable(path, f"not a zstd-compressed file ({one_line(error)})") from None
    except OSError as error:
        raise unreadable(path, f"cannot read the file ({error.strerror})") from None


def _storage_file(path: Path):
    """An :class:`McapFile` or :class:`Sqlite3File`, told apart by the file's first bytes."""
    compressed = path.name.endswith(".zstd")
    head = _file_head(path, compressed)
    if head.startswith(MCAP_MAGIC):
        return McapFile(path, compressed)
    if head.startswith(SQLITE_MAGIC):
        return Sqlite3File(path, compressed)
    what = "zstd-compressed file" if compressed else "file"
    if not head:
        raise unreadable(path, f"the {what} is empty")
    raise unreadable(path, f"the {what} is neither MCAP nor sqlite3 (starts with {head[:8]!r})")


def _natural_key(path: Path):
    return [int(part) if part.isdigit() else part for part in re.split(r"(\d+)", path.name)]


@dataclass
class _BagContents:
    storage: str
    files: list
    topics: dict
    message_compression: bool | None  # None: unknown, detect zstd frames per payload


def _from_metadata(directory: Path, warn) -> _BagContents:
    metadata = read_metadata(directory / "metadata.yaml", warn)
    files = [_storage_file(resolve_listed(directory, n, warn)) for n in metadata.file_names]
    # Some writers leave the topic list out.
    topics = metadata.topics or _from_files([f.path for f in files]).topics
    storage = metadata.storage or files[0].kind
    return _BagContents(storage, files, topics, metadata.message_compression)


def _from_files(paths: list[Path]) -> _BagContents:
    """Topics from the storage files themselves (MCAP channels, sqlite3 topics table)."""
    files = [_storage_file(p) for p in paths]
    topics: dict[str, BagTopic] = {}
    for storage_file in files:
        for name, topic in storage_file.topics().items():
            topics[name] = merged_topic(topics.get(name), topic)
    return _BagContents(files[0].kind, files, topics, None)


def _from_directory(directory: Path, warn) -> _BagContents:
    if (directory / "metadata.yaml").exists():
        return _from_metadata(directory, warn)
    try:
        entries = sorted(directory.iterdir(), key=_natural_key)
    except OSError as error:
        raise unreadable(directory, f"cannot list the directory ({error.strerror})") from None
    if not entries:
        raise LearningError(ErrorCode.BAG_NOT_FOUND, f"{directory}: empty directory, no bag")
    paths = [p for p in entries if p.is_file() and p.name.endswith(STORAGE_SUFFIXES)]
    if not paths:
        raise LearningError(
            ErrorCode.BAG_NOT_FOUND,
            f"{directory}: no bag (no metadata.yaml and no {', '.join(STORAGE_SUFFIXES)} file)",
        )
    warn(f"{directory}: no metadata.yaml; topics are taken from the storage files")
    return _from_files(paths)


def _decompress_payloads(data: list, compressed: bool | None, where) -> list:
    """Payloads of ``compression_mode: MESSAGE`` bags (each a zstd frame) decompressed.

    ``compressed`` None (no metadata) decompresses them when the first one starts with the zstd
    magic number, which a CDR payload (encapsulation header 00 0x) never does.
    """
    if not data or compressed is False or (compressed is None and data[0][:4] != ZSTD_MAGIC):
        return data
    decompressor = zstandard.ZstdDecompressor()

    def one(payload):
        try:
            return decompressor.decompress(payload)
        except zstandard.ZstdError:  # a frame without its content size, or no zstd data
            return zstd_decompress(payload, f"{where}: a message payload")

    return [one(payload) for payload in data]


def _merged(parts: list, compressed: bool | None, where) -> RawMessages:
    """One topic's (log_ns, payloads) parts, in file order, merged and sorted stably by time."""
    if not parts:
        return RawMessages()
    log_ns = np.concatenate([p[0] for p in parts]).astype(np.int64)
    data = parts[0][1] if len(parts) == 1 else [d for p in parts for d in p[1]]
    if log_ns.size > 1 and (np.diff(log_ns) < 0).any():
        order = np.argsort(log_ns, kind="stable")
        log_ns = log_ns[order]
        data = [data[i] for i in order.tolist()]
    return RawMessages(log_ns, _decompress_payloads(data, compressed, where))


class RecordedBag:
    """A recorded rosbag2 bag, opened by :func:`open_bag`.

    Attributes
    ----------
    path : Path
        The bag directory or storage file as given (the directory for its metadata.yaml).
    storage : str
        ``"mcap"`` or ``"sqlite3"``.
    topics : dict of str to BagTopic
    warnings : list of str
        Problems that left data readable (also passed to ``log``), in the order found.
    """

    def __init__(self, path: Path, contents: _BagContents, warnings: list, log):
        self.path = path
        self.storage = contents.storage
        self.topics: dict[str, BagTopic] = contents.topics
        self.warnings: list[str] = warnings
        self._files = contents.files
        self._message_compression = contents.message_compression
        self._log = log

    def _warn(self, message: str) -> None:
        if message not in self.warnings:
            self.warnings.append(message)
            if self._log is not None:
                self._log(message)

    def read(self, topics: Iterable[str] | str) -> dict[str, RawMessages]:
        """The raw messages of ``topics``, of every storage file, sorted stably by log time.

        Parameters
        ----------
        topics : iterable of str, or str
            Topic names; one without messages (or not in the bag: check :attr:`topics`) gives an
            empty :class:`RawMessages`.

        Returns
        -------
        dict of str to RawMessages
            Keyed by the names asked for. Payloads are CDR bytes, decompressed when the bag
            compresses messages.

        Raises
        ------
        LearningError
            ``BAG_UNREADABLE`` for a storage file that cannot be parsed. A truncated MCAP file
            or an unreadable chunk is not an error: it adds a warning (see :attr:`warnings`).
        """
        names = [topics] if isinstance(topics, str) else list(topics)
        parts: dict[str, list] = {name: [] for name in names}
        for storage_file in self._files:
            for name, part in storage_file.read(set(names), self._warn).items():
                parts[name].append(part)
        return {
            name: _merged(parts[name], self._message_compression, f"{self.path} {name}")
            for name in names
        }


def open_bag(path, log: Callable[[str], None] | None = None) -> RecordedBag:
    """Open a rosbag2 bag for reading raw messages.

    Parameters
    ----------
    path : path-like
        A bag directory (with or without metadata.yaml), its metadata.yaml, or a single ``.mcap``
        / ``.db3`` storage file (``.zstd``-compressed or not).
    log : callable(str), optional
        Called with each warning (they are kept in :attr:`RecordedBag.warnings` as well).

    Returns
    -------
    RecordedBag

    Raises
    ------
    LearningError
        ``BAG_NOT_FOUND`` when the path does not exist or holds no storage files;
        ``BAG_UNREADABLE`` for a corrupt metadata.yaml, an unknown storage or compression, a
        listed file that is missing, or a file that is neither MCAP nor sqlite3.
    """
    path = Path(path).expanduser()
    warnings: list[str] = []

    def warn(message: str) -> None:
        warnings.append(message)
        if log is not None:
            log(message)

    if not path.exists():
        raise LearningError(
            ErrorCode.BAG_NOT_FOUND, f"{path}: no such bag, the path does not exist"
        )
    if path.is_file() and path.name == "metadata.yaml":
        path = path.parent
    contents = _from_directory(path, warn) if path.is_dir() else _from_files([path])
    return RecordedBag(path, contents, warnings, log)

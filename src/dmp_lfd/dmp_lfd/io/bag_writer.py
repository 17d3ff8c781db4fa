"""rosbag2 bags written as ROS 2 Jazzy's ``ros2 bag record`` writes them, without ROS.

:class:`Rosbag2Writer` writes a bag directory: ``metadata.yaml`` and ``<bag>_<n>.mcap`` (the
``mcap`` library) or ``<bag>_<n>.db3`` (the standard ``sqlite3`` module) storage files, split at
``max_bag_size``. Everything ``ros2 bag record`` on Jazzy (rosbag2 0.26) puts in a bag is there,
each taken from rosbag2's own sources (ros2/rosbag2, jazzy branch); the topics' QoS profiles come
from :mod:`dmp_lfd.io.qos`, their message definitions and type hashes from
:mod:`dmp_lfd.io.message_definitions`.

- ``metadata.yaml``, version 9, keys in the order of
  ``rosbag2_storage/include/rosbag2_storage/yaml.hpp`` (``convert<BagMetadata>::encode``):
  version, storage_identifier, duration {nanoseconds}, starting_time {nanoseconds_since_epoch},
  message_count, topics_with_message_count [{topic_metadata {name, type, serialization_format,
  offered_qos_profiles, type_description_hash}, message_count}], compression_format,
  compression_mode, relative_file_paths, files [{path, starting_time, duration, message_count}],
  custom_data, ros_distro. From version 9 on (``convert<TopicMetadata>::encode``) the QoS
  profiles are a YAML sequence, not a string. starting_time is the earliest log time and duration
  the latest minus the earliest, per bag and per file (``SequentialWriter``); an empty bag keeps
  rosbag2's initial start, the largest int64. The text is styled like yaml-cpp's output
  (indented sequences, ``""``, ``~``, no final newline).
- MCAP as ``rosbag2_storage_mcap/src/mcap_storage.cpp`` writes it: profile ``ros2``, one schema
  per type (name = type, encoding ``ros2msg`` and the concatenated definition), one channel per
  topic (encoding ``cdr``) whose metadata holds ``offered_qos_profiles`` (the YAML of
  ``serialize_rclcpp_qos_vector``, version 9) and ``topic_type_hash`` (RIHS01), messages with
  sequence 0, chunks uncompressed unless asked (the plugin's default), and a ``rosbag2`` metadata
  record holding the bag metadata as ``serialized_metadata``. The ros2 profile is specified in
  foxglove/mcap ``docs/specification/profiles/ros2.md``.
- sqlite3 as ``rosbag2_storage_sqlite3/src/rosbag2_storage_sqlite3/sqlite_storage.cpp``
  (``initialize``, schema version 4): tables ``schema``, ``metadata``, ``topics`` (with
  ``offered_qos_profiles`` and ``type_description_hash``), ``message_definitions`` and
  ``messages`` with its ``timestamp_idx``; the metadata YAML is stored at every file close.

The ``mcap`` writer is used as is; the library field of the header names it, not libmcap.
"""

from __future__ import annotations

import os
import sqlite3
from dataclasses import dataclass
from pathlib import Path

from dmp_lfd.io.message_definitions import message_definition, type_description_hash
from dmp_lfd.io.qos import qos_yaml, resolve_qos, yaml_cpp_text

__all__ = ["ROS_DISTRO", "METADATA_VERSION", "Rosbag2Writer"]

ROS_DISTRO = "jazzy"
METADATA_VERSION = 9
#: rosbag2's initial starting time (``nanoseconds::max()``), kept by a bag without messages.
_NO_START = 2**63 - 1
_SQLITE_SCHEMA_VERSION = 4


# -- storage files --------------------------------------------------------------------------------


@dataclass
class _Topic:
    """What rosbag2 keeps of a topic (``TopicMetadata`` plus its message definition)."""

    name: str
    type: str
    offered_qos_profiles: list
    type_description_hash: str
    encoding: str
    definition: str
    serialization_format: str = "cdr"

    def metadata(self) -> dict:
        return {
            "name": self.name,
            "type": self.type,
            "serialization_format": self.serialization_format,
            "offered_qos_profiles": self.offered_qos_profiles,
            "type_description_hash": self.type_description_hash,
        }


class _McapFile:
    """One MCAP storage file, laid out as rosbag2_storage_mcap writes it."""

    extension = ".mcap"
    minimum_split_size = 1024  # MCAPStorage::get_minimum_split_file_size
    _chunk_size = 768 * 1024  # mcap::McapWriterOptions::chunkSize, rosbag2's default

    def __init__(self, path: Path, compression: str):
        from mcap.writer import CompressionType, Writer

        kind = {"": CompressionType.NONE, "zstd": CompressionType.ZSTD, "lz4": CompressionType.LZ4}
        self._stream = open(path, "xb")
        self._writer = Writer(
            self._stream, chunk_size=self._chunk_size, compression=kind[compression]
        )
        self._writer.start(profile="ros2")
        self._schemas: dict[str, int] = {}
        self._channels: dict[str, int] = {}

    def add_topic(self, topic: _Topic) -> None:
        if topic.type not in self._schemas:
            self._schemas[topic.type] = self._writer.register_schema(
                topic.type, topic.encoding, topic.definition.encode()
            )
        self._channels[topic.name] = self._writer.register_channel(
            topic.name,
            topic.serialization_format,
            self._schemas[topic.type],
            {
                "offered_qos_profiles": qos_yaml(topic.offered_qos_profiles),
                "topic_type_hash": topic.type_description_hash,
            },
        )

    def write(self, topic: str, log_ns: int, publish_ns: int, data: bytes) -> None:
        self._writer.add_message(self._channels[topic], log_ns, data, publish_ns, sequence=0)

    def size(self) -> int:
        return self._stream.tell()

    def close(self, metadata_yaml: str) -> None:
        self._writer.add_metadata("rosbag2", {"serialized_metadata": metadata_yaml})
        self._writer.finish()
        self._stream.close()


class _SqliteFile:
    """One sqlite3 storage file with rosbag2_storage_sqlite3's schema version 4."""

    extension = ".db3"
    minimum_split_size = 86016  # MIN_SPLIT_FILE_SIZE of sqlite_storage.cpp
    _schema = """
        CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
        CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
            metadata TEXT NOT NULL);
        CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
            serialization_format TEXT NOT NULL, offered_qos_profiles TEXT NOT NULL,
            type_description_hash TEXT NOT NULL);
        CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
            encoding TEXT NOT NULL, encoded_message_definition TEXT NOT NULL,
            type_description_hash TEXT NOT NULL);
        CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
            timestamp INTEGER NOT NULL, data BLOB NOT NULL);
        CREATE INDEX timestamp_idx ON messages (timestamp ASC);
    """

    def __init__(self, path: Path, compression: str):
        if compression:
            raise ValueError("sqlite3 storage has no chunk compression (use storage='mcap')")
        if path.exists():
            raise FileExistsError(f"{path} exists")
        self._db = sqlite3.connect(path)
        self._db.executescript(self._schema)
        self._db.execute(
            "INSERT INTO schema (schema_version, ros_distro) VALUES (?, ?)",
            (_SQLITE_SCHEMA_VERSION, ROS_DISTRO),
        )
        self._topic_ids: dict[str, int] = {}
        self._types: set = set()

    def add_topic(self, topic: _Topic) -> None:
        cursor = self._db.execute(
            "INSERT INTO topics (name, type, serialization_format, offered_qos_profiles, "
            "type_description_hash) VALUES (?, ?, ?, ?, ?)",
            (
                topic.name,
                topic.type,
                topic.serialization_format,
                qos_yaml(topic.offered_qos_profiles),
                topic.type_description_hash,
            ),
        )
        self._topic_ids[topic.name] = cursor.lastrowid
        if topic.type not in self._types:
            self._types.add(topic.type)
            self._db.execute(
                "INSERT INTO message_definitions (topic_type, encoding, "
                "encoded_message_definition, type_description_hash) VALUES (?, ?, ?, ?)",
                (topic.type, topic.encoding, topic.definition, topic.type_description_hash),
            )

    def write(self, topic: str, log_ns: int, publish_ns: int, data: bytes) -> None:
        self._db.execute(
            "INSERT INTO messages (timestamp, topic_id, data) VALUES (?, ?, ?)",
            (log_ns, self._topic_ids[topic], bytes(data)),
        )

    def size(self) -> int:
        (pages,) = self._db.execute("PRAGMA page_count").fetchone()
        (page_size,) = self._db.execute("PRAGMA page_size").fetchone()
        return pages * page_size

    def close(self, metadata_yaml: str) -> None:
        self._db.execute(
            "INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)",
            (METADATA_VERSION, metadata_yaml),
        )
        self._db.commit()
        self._db.close()


# -- the writer -----------------------------------------------------------------------------------


@dataclass
class _FileStats:
    path: str
    start: int = _NO_START
    end: int = 0
    count: int = 0

    def add(self, log_ns: int) -> None:
        self.start, self.end, self.count = (
            min(self.start, log_ns),
            max(self.end, log_ns),
            self.count + 1,
        )

    def metadata(self) -> dict:
        return {
            "path": self.path,
            "starting_time": {"nanoseconds_since_epoch": self.start},
            "duration": {"nanoseconds": max(self.end - self.start, 0) if self.count else 0},
            "message_count": self.count,
        }


class Rosbag2Writer:
    """Write a rosbag2 bag as Jazzy's ``ros2 bag record`` does (see the module docstring).

    Topics are declared with :meth:`add_topic`, then messages are given with :meth:`write`
    (typestore messages, CDR-serialised here) or :meth:`write_raw` in the order a recorder
    receives them. :meth:`close` (or leaving the ``with`` block) finishes the storage files and
    writes ``metadata.yaml``.

    Parameters
    ----------
    path : path-like
        Bag directory to create; it must not exist.
    storage : {"mcap", "sqlite3"}
        Storage plugin.
    chunk_compression : {"", "zstd", "lz4"}
        MCAP chunk compression (the storage's own, not rosbag2's file or message compression,
        so metadata.yaml keeps empty compression fields); "" as rosbag2's default.
    max_bag_size : int
        Split into a new storage file before a message once the current file holds this many
        bytes; 0 never splits. At least 1024 (MCAP) or 86016 (sqlite3), as rosbag2 requires. An
        MCAP file grows when a chunk (768 KiB uncompressed, libmcap's default) is flushed, so it
        splits at chunk boundaries, as rosbag2's MCAP plugin does.
    typestore : rosbags Typestore, optional
        Serialises messages and types topics without installed definitions (default: rosbags'
        ROS 2 Jazzy store).

    Raises
    ------
    FileExistsError
        ``path`` exists.
    ValueError
        An unknown storage or compression, or a split size below the storage's minimum.
    """

    def __init__(
        self,
        path: str | os.PathLike,
        storage: str = "mcap",
        *,
        chunk_compression: str = "",
        max_bag_size: int = 0,
        typestore=None,
    ):
        storages = {"mcap": _McapFile, "sqlite3": _SqliteFile}
        if storage not in storages:
            raise ValueError(f"storage must be one of {sorted(storages)}, got {storage!r}")
        if chunk_compression not in ("", "zstd", "lz4"):
            raise ValueError(
                f"chunk_compression must be '', 'zstd' or 'lz4', not {chunk_compression!r}"
            )
        self._storage = storages[storage]
        minimum = self._storage.minimum_split_size
        if max_bag_size and max_bag_size < minimum:
            raise ValueError(f"max_bag_size must be 0 or at least {minimum} bytes for {storage}")
        if typestore is None:
            from rosbags.typesys import Stores, get_typestore

            typestore = get_typestore(Stores.ROS2_JAZZY)
        self.path = Path(path).absolute()
        if self.path.exists():
            raise FileExistsError(f"{self.path} exists; a bag is written into a new directory")
        self.storage_identifier = storage
        self.typestore = typestore
        self._compression = chunk_compression
        self._max_bag_size = int(max_bag_size)
        self._topics: dict[str, _Topic] = {}
        self._counts: dict[str, int] = {}
        self._files: list[_FileStats] = []
        self._file = None
        self._closed = False
        self.path.mkdir(parents=True)
        self._open_file()

    def __enter__(self) -> "Rosbag2Writer":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def _open_file(self) -> None:
        name = f"{self.path.name}_{len(self._files)}{self._storage.extension}"
        self._file = self._storage(self.path / name, self._compression)
        self._files.append(_FileStats(name))
        for topic in self._topics.values():
            self._file.add_topic(topic)

    def _close_file(self) -> None:
        self._file.close(yaml_cpp_text(self.metadata))
        self._file = None

    def add_topic(self, topic: str, msgtype: str, qos=None) -> None:
        """Declare ``topic`` of type ``msgtype`` (e.g. ``sensor_msgs/msg/JointState``).

        Parameters
        ----------
        topic : str
        msgtype : str
        qos : str or dict or list, optional
            What its publishers offered: a :data:`~dmp_lfd.io.qos.QOS_PRESETS` name, a profile
            dict (:func:`~dmp_lfd.io.qos.qos_profile`) or a list of them, one per publisher as
            rosbag2 records them. Default: :func:`~dmp_lfd.io.qos.default_qos` of the topic.

        Raises
        ------
        ValueError
            The topic was declared already, or its type or QoS is unknown.
        """
        self._check_open()
        if topic in self._topics:
            raise ValueError(f"topic {topic!r} was added already")
        encoding, definition = message_definition(msgtype, self.typestore)
        self._topics[topic] = _Topic(
            topic,
            msgtype,
            resolve_qos(qos, topic, msgtype),
            type_description_hash(msgtype, self.typestore),
            encoding,
            definition,
        )
        self._counts[topic] = 0
        self._file.add_topic(self._topics[topic])

    def write(self, topic: str, log_ns: int, msg, publish_ns: int | None = None) -> None:
        """Write typestore message ``msg`` received at ``log_ns`` [ns] (published at
        ``publish_ns``, default the same)."""
        self._check_topic(topic)
        data = self.typestore.serialize_cdr(msg, self._topics[topic].type)
        self.write_raw(topic, log_ns, data, publish_ns)

    def write_raw(
        self, topic: str, log_ns: int, data: bytes, publish_ns: int | None = None
    ) -> None:
        """Write CDR bytes ``data`` received at ``log_ns`` [ns, >= 0] on ``topic``."""
        self._check_topic(topic)
        log_ns = int(log_ns)
        if log_ns < 0:
            raise ValueError(f"{topic}: log time {log_ns} ns is negative")
        stats = self._files[-1]
        if self._max_bag_size and stats.count and self._file.size() >= self._max_bag_size:
            self._close_file()
            self._open_file()
            stats = self._files[-1]
        publish = log_ns if publish_ns is None else int(publish_ns)
        self._file.write(topic, log_ns, publish, data)
        stats.add(log_ns)
        self._counts[topic] += 1

    @property
    def metadata(self) -> dict:
        """The ``rosbag2_bagfile_information`` mapping as it stands (final after :meth:`close`)."""
        counted = [f for f in self._files if f.count]
        start = min((f.start for f in counted), default=_NO_START)
        end = max((f.end for f in counted), default=0)
        return {
            "version": METADATA_VERSION,
            "storage_identifier": self.storage_identifier,
            "duration": {"nanoseconds": end - start if counted else 0},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": sum(self._counts.values()),
            "topics_with_message_count": [
                {"topic_metadata": t.metadata(), "message_count": self._counts[name]}
                for name, t in self._topics.items()
            ],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [f.path for f in self._files],
            "files": [f.metadata() for f in self._files],
            "custom_data": None,
            "ros_distro": ROS_DISTRO,
        }

    def close(self) -> None:
        """Finish the storage files and write ``metadata.yaml`` (once; later calls do nothing)."""
        if self._closed:
            return
        self._close_file()
        text = yaml_cpp_text({"rosbag2_bagfile_information": self.metadata})
        (self.path / "metadata.yaml").write_text(text)
        self._closed = True

    def _check_open(self) -> None:
        if self._closed:
            raise ValueError(f"bag {self.path} is closed")

    def _check_topic(self, topic: str) -> None:
        self._check_open()
        if topic not in self._topics:
            raise ValueError(f"topic {topic!r} was not added (add_topic first)")

"""A reader of rosbag2 sqlite3 storage files (``.db3``), through Python's :mod:`sqlite3`.

:class:`Sqlite3File` reads the two tables that rosbag2's sqlite3 storage plugin
(``rosbag2_storage_sqlite3``) writes: ``topics`` (id, name, type, serialization_format,
offered_qos_profiles and, in newer bags, type_description_hash) and ``messages`` (id, topic_id,
timestamp [ns], data: the CDR payload). A file that rosbag2 compressed whole (``.db3.zstd``) is
decompressed into an in-memory database. The file is told apart by the header string of the
SQLite file format (https://www.sqlite.org/fileformat.html), :data:`SQLITE_MAGIC`.
"""

from __future__ import annotations

import sqlite3
from contextlib import contextmanager
from pathlib import Path
from typing import Callable, Iterator

import numpy as np

from dmp_lfd.io.bag_metadata import BagTopic, merged_topic, one_line, unreadable, zstd_decompress

__all__ = ["SQLITE_MAGIC", "Sqlite3File"]

SQLITE_MAGIC = b"SQLite format 3\x00"


class Sqlite3File:
    """One sqlite3 storage file (tables ``topics`` and ``messages``), ``.zstd`` or not."""

    kind = "sqlite3"

    def __init__(self, path: Path, compressed: bool):
        self.path, self.compressed = path, compressed

    @contextmanager
    def _connect(self) -> Iterator[sqlite3.Connection]:
        data = zstd_decompress(self.path.read_bytes(), self.path) if self.compressed else None
        try:
            if data is None:
                uri = self.path.resolve().as_uri() + "?mode=ro"
                connection = sqlite3.connect(uri, uri=True)
            else:
                connection = sqlite3.connect(":memory:")
                connection.deserialize(data)
        except sqlite3.Error as error:
            raise unreadable(self.path, f"sqlite3 error: {one_line(error)}") from None
        try:
            yield connection
        except sqlite3.Error as error:
            raise unreadable(self.path, f"sqlite3 error: {one_line(error)}") from None
        finally:
            connection.close()

    def _topic_rows(self, connection) -> list[tuple]:
        """(id, name, type, format, qos, hash) of each topic; older bags lack the hash column."""
        columns = {row[1] for row in connection.execute("PRAGMA table_info(topics)")}
        if not {"id", "name", "type"} <= columns:
            raise unreadable(self.path, "no rosbag2 topics table in the sqlite3 file")
        optional = ("serialization_format", "offered_qos_profiles", "type_description_hash")
        selected = ", ".join(c if c in columns else "''" for c in optional)
        return connection.execute(f"SELECT id, name, type, {selected} FROM topics").fetchall()

    def topics(self) -> dict[str, BagTopic]:
        with self._connect() as connection:
            rows = self._topic_rows(connection)
            counts = dict(
                connection.execute("SELECT topic_id, COUNT(*) FROM messages GROUP BY topic_id")
            )
        topics: dict[str, BagTopic] = {}
        for topic_id, name, type_name, fmt, qos, type_hash in rows:
            topic = BagTopic(
                name, type_name, fmt or "", counts.get(topic_id, 0), qos or "", type_hash or ""
            )
            topics[name] = merged_topic(topics.get(name), topic)
        return topics

    def read(self, topics: set, warn: Callable[[str], None]) -> dict:
        """{topic: (log_ns, payloads)} in insertion order."""
        out = {}
        with self._connect() as connection:
            ids = {}
            for topic_id, name, *_ in self._topic_rows(connection):
                if name in topics:
                    ids.setdefault(name, []).append(topic_id)
            for name, topic_ids in ids.items():
                marks = ", ".join("?" * len(topic_ids))
                rows = connection.execute(
                    "SELECT timestamp, data FROM messages "
                    f"WHERE topic_id IN ({marks}) ORDER BY id",
                    topic_ids,
                ).fetchall()
                log_ns = np.array([row[0] for row in rows], np.int64)
                out[name] = (log_ns, [row[1] for row in rows])
        return out

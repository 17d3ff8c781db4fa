"""What a rosbag2 bag declares about itself: its topics, its metadata.yaml, its compression.

:func:`read_metadata` reads the ``metadata.yaml`` of a bag directory, the
``rosbag2_bagfile_information`` mapping that rosbag2 writes (versions 4-9; a newer version is
read by the fields of version 9, with a warning): storage identifier, compression mode and
format, the topics with their message counts, QoS profiles and type hashes, and the storage files.
:class:`BagTopic` is one topic as the metadata or a storage file describes it, shared by the
readers of every storage (:mod:`dmp_lfd.io.mcap_storage`, :mod:`dmp_lfd.io.sqlite_storage`), as
are :func:`unreadable`, the ``BAG_UNREADABLE`` error of a bag's files, and
:func:`zstd_decompress`, which undoes rosbag2's zstd compression (RFC 8878 frames) of a whole
storage file (``compression_mode: FILE``) or of each payload (``MESSAGE``).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Callable

import yaml
import zstandard

from dmp_lfd.errors import ErrorCode, LearningError

__all__ = [
    "BagMetadata",
    "BagTopic",
    "merged_topic",
    "one_line",
    "read_metadata",
    "resolve_listed",
    "unreadable",
    "zstd_decompress",
]

_YAML_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


@dataclass(frozen=True)
class BagTopic:
    """One topic of a bag as its metadata (or its storage files) describe it.

    ``message_count`` is -1 when unknown; ``offered_qos_profiles`` is YAML text or "".
    """

    name: str
    type: str
    serialization_format: str
    message_count: int
    offered_qos_profiles: str
    type_description_hash: str


def merged_topic(known: BagTopic | None, topic: BagTopic) -> BagTopic:
    """``known`` (the first entry of a topic's name) counting the messages of ``topic`` too.

    A topic recorded with two types or QoS has two entries; -1 (unknown) stays unknown.
    """
    if known is None:
        return topic
    counts = (known.message_count, topic.message_count)
    total = -1 if -1 in counts else sum(counts)
    return BagTopic(**{**known.__dict__, "message_count": total})


def unreadable(path, problem: str) -> LearningError:
    return LearningError(ErrorCode.BAG_UNREADABLE, f"{path}: {problem}")


def one_line(error: Exception) -> str:
    return " ".join(str(error).split())


def zstd_decompress(data, what) -> bytes:
    """A whole zstd stream (frames with or without a content size); ``what`` names it in errors."""
    try:
        reader = zstandard.ZstdDecompressor().decompressobj(read_across_frames=True)
        return reader.decompress(data)
    except zstandard.ZstdError as error:
        raise unreadable(what, f"not valid zstd data ({one_line(error)})") from None


def _qos_text(value) -> str:
    """QoS profiles as YAML text: version 9 stores a list, earlier versions the text itself."""
    if value is None or value == [] or value == "":
        return ""
    return value if isinstance(value, str) else yaml.safe_dump(value, sort_keys=False).strip()


def _metadata_topics(info: dict, where: Path) -> dict[str, BagTopic]:
    entries = info.get("topics_with_message_count") or []
    if not isinstance(entries, list):
        raise unreadable(where, "topics_with_message_count is not a list")
    topics: dict[str, BagTopic] = {}
    for entry in entries:
        meta = entry.get("topic_metadata") if isinstance(entry, dict) else None
        if not isinstance(meta, dict) or not isinstance(meta.get("name"), str):
            quoted = repr(entry)[:80]
            raise unreadable(where, f"topics_with_message_count entry without a name: {quoted}")
        count = entry.get("message_count", -1)
        topic = BagTopic(
            meta["name"],
            str(meta.get("type") or ""),
            str(meta.get("serialization_format") or ""),
            count if isinstance(count, int) else -1,
            _qos_text(meta.get("offered_qos_profiles")),
            str(meta.get("type_description_hash") or ""),
        )
        topics[topic.name] = merged_topic(topics.get(topic.name), topic)
    return topics


def _load_metadata(path: Path) -> dict:
    """The ``rosbag2_bagfile_information`` mapping of a metadata.yaml."""
    try:
        document = yaml.load(path.read_text(encoding="utf-8"), Loader=_YAML_LOADER)
    except (OSError, UnicodeDecodeError) as error:
        raise unreadable(path, f"cannot read it ({one_line(error)})") from None
    except yaml.YAMLError as error:
        raise unreadable(path, f"not valid YAML ({one_line(error)})") from None
    info = document.get("rosbag2_bagfile_information") if isinstance(document, dict) else None
    if not isinstance(info, dict):
        raise unreadable(path, "no rosbag2_bagfile_information mapping")
    return info


def _listed_files(info: dict, where: Path) -> list[str]:
    names = info.get("relative_file_paths") or [
        f.get("path") for f in info.get("files") or [] if isinstance(f, dict)
    ]
    if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
        raise unreadable(where, "relative_file_paths lists no storage files")
    return names


def resolve_listed(directory: Path, name: str, warn) -> Path:
    """The file a metadata.yaml lists; old bags list it under the bag's directory name."""
    for candidate in (directory / name, directory / Path(name).name):
        if candidate.is_file():
            return candidate
    # A file is compressed when the recorder closes it: a killed one leaves it uncompressed.
    base = Path(name).name
    other = directory / (base[: -len(".zstd")] if base.endswith(".zstd") else base + ".zstd")
    if other.is_file():
        warn(f"{directory}: {name} listed in metadata.yaml is missing; reading {other.name}")
        return other
    raise unreadable(directory, f"storage file {name} listed in metadata.yaml is missing")


def _message_compression(info: dict, where: Path) -> bool:
    mode = str(info.get("compression_mode") or "").lower()
    fmt = str(info.get("compression_format") or "").lower()
    if mode not in ("", "none", "file", "message"):
        raise unreadable(where, f"unknown compression_mode {info.get('compression_mode')!r}")
    if mode in ("file", "message") and fmt != "zstd":
        raise unreadable(where, f"unknown compression_format {info.get('compression_format')!r}")
    return mode == "message"


@dataclass
class BagMetadata:
    """What a metadata.yaml says, checked: ``storage`` is "mcap", "sqlite3" or "" (not given)."""

    storage: str
    message_compression: bool
    topics: dict[str, BagTopic]
    file_names: list[str]  # as listed; see resolve_listed


def read_metadata(path: Path, warn: Callable[[str], None]) -> BagMetadata:
    """The checked contents of a bag's ``metadata.yaml`` at ``path``.

    Raises
    ------
    LearningError
        ``BAG_UNREADABLE`` for a file that is not valid YAML, an unknown storage or compression,
        a topic entry without a name or no storage files listed.
    """
    info = _load_metadata(path)
    storage = str(info.get("storage_identifier") or "")
    if storage not in ("", "mcap", "sqlite3"):
        raise unreadable(path, f"unknown storage_identifier {storage!r} (not mcap or sqlite3)")
    version = info.get("version")
    if isinstance(version, int) and version > 9:
        warn(f"{path}: version {version} is newer than 9; reading the fields of version 9")
    compression = _message_compression(info, path)
    topics = _metadata_topics(info, path)
    return BagMetadata(storage, compression, topics, _listed_files(info, path))

"""Object poses of a demonstration bag, from whichever source recorded them.

:func:`object_tracks` turns the raw payloads of the object topics into one track per object,
expressed in one frame, for :func:`dmp_lfd.io.demonstration_reader.read_demonstration`:

- ``tracked_objects``: ``lfd_msgs/TrackedObjects``, in its ``header.frame_id`` (or, when
  ``base_frame`` is set, resolved into it through tf);
- ``tf``: named frames on ``/tf`` (+ ``/tf_static``), resolved through the tree into
  ``base_frame`` (default: the root of the objects' tree);
- ``pose_stamped``: one ``geometry_msgs/PoseStamped`` topic per object; a ``header.frame_id``
  other than ``base_frame`` is resolved through tf.

As tf2 does, frame names lose a leading "/" and transforms with an empty frame or from a frame to
itself are dropped. A topic whose header stamps are all 0 (an unstamped driver) is timed by the
bag's log times, with a line in the log. Quaternions are **wxyz** throughout.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io import cdr_batch
from dmp_lfd.io.sources import DemonstrationSources, named_pairs
from dmp_lfd.io.tf_tree import TfTree
from dmp_lfd.transforms import pose_compose

__all__ = ["object_tracks", "object_topics", "stamps_or_log_times"]


def object_topics(sources: DemonstrationSources) -> dict[str, str]:
    """Object name -> PoseStamped topic (a bare topic is named by its last part)."""
    return named_pairs(
        sources.object_topics, "object_topics", lambda t: t.rstrip("/").split("/")[-1]
    )


def _object_frames(sources: DemonstrationSources) -> dict[str, str]:
    frames = named_pairs(sources.object_frames, "object_frames", lambda f: f.lstrip("/"))
    return {name: frame.lstrip("/") for name, frame in frames.items()}


def stamps_or_log_times(stamp_ns, log_ns, topic: str, log) -> np.ndarray:
    """Header stamps [ns], or the log times when every stamp of the topic is 0 (unstamped)."""
    stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
    if len(stamp_ns) > 1 and not np.any(stamp_ns):
        log(f"{topic}: every header stamp is 0, timing it by the bag's log times")
        return np.asarray(log_ns, dtype=np.int64)
    return stamp_ns


def _transforms(raw, topic: str, log, static: bool):
    """The usable transforms of ``topic``: none with an empty frame or to itself; a dynamic
    topic without stamps is timed by its log times."""
    messages = raw.get(topic)
    rows = cdr_batch.transforms_from_cdr(messages.data if messages else [])
    keep = (rows.parent != "") & (rows.child != "") & (rows.parent != rows.child)
    rows = dataclasses.replace(
        rows, **{f.name: getattr(rows, f.name)[keep] for f in dataclasses.fields(rows)}
    )
    if not static and len(rows.stamp_ns):
        log_ns = np.asarray(messages.log_ns, dtype=np.int64)[rows.message_index]
        rows.stamp_ns = stamps_or_log_times(rows.stamp_ns, log_ns, topic, log)
    return rows


def _tf_tree(raw, sources, log) -> TfTree:
    return TfTree(
        static=_transforms(raw, sources.tf_static_topic, log, True),
        dynamic=_transforms(raw, sources.tf_topic, log, False),
    )


def _in_base(tree: TfTree, frame: str, base: str, stamps, p, q):
    """Poses ``(p, q)`` given in ``frame`` at ``stamps``, expressed in ``base``."""
    p_bf, q_bf = tree.pose_of(frame, base, stamps)
    p_b, q_b = pose_compose(p_bf, q_bf, p, q)
    return stamps, p_b, q_b


def _frame_of(frame_ids, topic: str, base: str, log) -> str:
    """The frame of a topic's poses; an empty ``frame_id`` is taken to be ``base``, said in the
    log."""
    frame = next((f for f in frame_ids if f), "").lstrip("/")
    if not frame and base:
        log(f"{topic}: the poses have no header.frame_id, taking them in {base}")
    return frame


def _tracked_objects(raw, sources, log):
    topic = sources.objects_topic
    messages = raw[topic]
    rows = cdr_batch.tracked_objects_from_cdr(messages.data)
    log_ns = np.asarray(messages.log_ns, dtype=np.int64)[rows.message_index]
    stamps = stamps_or_log_times(rows.stamp_ns, log_ns, topic, log)
    tracks = {}
    for name in dict.fromkeys(rows.name):
        m = rows.name == name
        tracks[name] = (stamps[m], rows.position[m], rows.quaternion_wxyz[m])
    frame = _frame_of(rows.frame_id, topic, sources.base_frame, log)
    if sources.base_frame and frame and sources.base_frame != frame:
        tree = _tf_tree(raw, sources, log)
        tracks = {n: _in_base(tree, frame, sources.base_frame, *tr) for n, tr in tracks.items()}
        frame = sources.base_frame
    return tracks, frame or sources.base_frame


def _tf_objects(raw, sources, log):
    tree = _tf_tree(raw, sources, log)
    frames = _object_frames(sources)
    base = sources.base_frame or tree.root_of(next(iter(frames.values())))
    dynamic = _transforms(raw, sources.tf_topic, lambda _line: None, False)
    tracks = {}
    for name, frame in frames.items():
        stamps = np.unique(dynamic.stamp_ns[dynamic.child == frame])
        if not len(stamps):  # a static object frame: one pose, at the first transform
            stamps = dynamic.stamp_ns[:1] if len(dynamic.stamp_ns) else np.zeros(1, np.int64)
        p, q = tree.pose_of(frame, base, stamps)
        tracks[name] = (stamps, p, q)
    return tracks, base


def _pose_stamped_objects(raw, sources, log):
    tree = None
    tracks, base = {}, sources.base_frame
    for name, topic in object_topics(sources).items():
        messages = raw[topic]
        if not len(messages.log_ns):
            raise LearningError(ErrorCode.NO_OBJECTS, f"{topic}: no poses of object {name!r}")
        rows = cdr_batch.pose_stamped_from_cdr(messages.data)
        stamps = stamps_or_log_times(rows.stamp_ns, messages.log_ns, topic, log)
        frame = _frame_of(rows.frame_id, topic, base, log)
        base = base or frame
        track = (stamps, rows.position, rows.quaternion_wxyz)
        if frame and frame != base:
            tree = tree or _tf_tree(raw, sources, log)
            track = _in_base(tree, frame, base, *track)
        tracks[name] = track
    return tracks, base


_READERS = {
    "tracked_objects": _tracked_objects,
    "tf": _tf_objects,
    "pose_stamped": _pose_stamped_objects,
}


def object_tracks(raw: dict, sources: DemonstrationSources, log) -> tuple[dict, str]:
    """The objects' tracks and the frame they are in.

    Parameters
    ----------
    raw : dict
        Topic -> :class:`~dmp_lfd.io.bag_storage.RawMessages` of the topics ``sources`` reads
        (a tf topic the bag lacks may be absent).
    sources : DemonstrationSources
    log : callable
        Called with one line per warning.

    Returns
    -------
    tracks : dict
        Object name -> (stamps int64 (k,) [ns], positions (k, 3) [m], quaternions wxyz (k, 4)).
    frame : str
        The frame of every pose ("" when the recording names none).

    Raises
    ------
    LearningError
        ``UNKNOWN_FRAME`` (a frame not in the tf tree, or not connected to the base),
        ``INVALID_SOURCES`` (a frame with two parents), ``NO_OBJECTS``.
    """
    return _READERS[sources.objects_source](raw, sources, log)

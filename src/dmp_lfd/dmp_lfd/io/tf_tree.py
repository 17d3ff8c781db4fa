"""The tf tree of a bag: poses of one frame in another at given stamps, from /tf and /tf_static.

A ``geometry_msgs/TransformStamped`` with ``header.frame_id`` ``parent`` and ``child_frame_id``
``child`` is the pose of ``child`` in ``parent`` (it maps child coordinates to parent ones), as
in tf2 (REP 105 names the frames). Each frame has at most one parent; a query composes every
edge on the path from the frame up to the common ancestor and down to the base.

- **dynamic** edges (``/tf``) are interpolated in time: translation linearly, rotation by slerp
  (``scipy.spatial.transform.Slerp``), held at the first / last sample outside them;
- **static** edges (``/tf_static``, latched: its messages may come once, stamped 0 or anything)
  are constant; a republished one keeps its last value.

Inputs are transform rows read by attribute (:class:`dmp_lfd.io.cdr_batch.TransformRows` or
anything alike): ``stamp_ns`` int64 (m,) [ns], ``parent``, ``child`` (m,) str, ``translation``
(m, 3) [m], ``quaternion_wxyz`` (m, 4). Quaternions are **wxyz** (scalar first) in and out;
scipy is called with ``scalar_first=True``. This module is ROS-free.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation, Slerp

from dmp_lfd.errors import ErrorCode, LearningError
from dmp_lfd.io.signals import raise_at_first_bad, resample_rows, seconds_from_stamps
from dmp_lfd.transforms import pose_compose, pose_inverse

__all__ = ["TfTree"]


class _Edge:
    """The pose of one child frame in its parent: constant, or samples at stamps [ns]."""

    def __init__(self, parent: str, stamp_ns, translation, quaternion_wxyz, static: bool):
        self.parent = parent
        self.static = static
        self.stamp_ns = np.asarray(stamp_ns, dtype=np.int64)
        self.translation = np.asarray(translation, dtype=float)
        rotation = Rotation.from_quat(quaternion_wxyz, scalar_first=True)  # normalises
        self.quaternion_wxyz = rotation.as_quat(scalar_first=True)
        self._slerp = None
        if len(self.stamp_ns) > 1:
            self._slerp = Slerp(seconds_from_stamps(self.stamp_ns, self.stamp_ns[0]), rotation)

    def at(self, stamp_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(translation (k, 3) [m], quaternion (k, 4) wxyz) at stamps (k,) [ns]."""
        k = len(stamp_ns)
        if self._slerp is None:
            return (
                np.broadcast_to(self.translation[-1], (k, 3)),
                np.broadcast_to(self.quaternion_wxyz[-1], (k, 4)),
            )
        clipped = np.clip(stamp_ns, self.stamp_ns[0], self.stamp_ns[-1])  # held at the ends
        t = seconds_from_stamps(clipped, self.stamp_ns[0])
        t_samples = seconds_from_stamps(self.stamp_ns, self.stamp_ns[0])
        return (
            resample_rows(t, t_samples, self.translation),
            self._slerp(t).as_quat(scalar_first=True),
        )


def _grouped_by_child(rows, what: str) -> dict:
    """child -> (parent, row indices in input order) of a set of rows."""
    child = np.asarray(rows.child, dtype=object)
    parent = np.asarray(rows.parent, dtype=object)
    groups = {}
    for name in dict.fromkeys(child):
        index = np.flatnonzero(child == name)
        parents = list(dict.fromkeys(parent[index]))
        if len(parents) > 1:
            raise LearningError(
                ErrorCode.INVALID_SOURCES,
                f"{what}: frame {name!r} has two parents, {parents[0]!r} and {parents[1]!r}; a tf "
                "tree gives each frame one parent",
            )
        groups[str(name)] = (str(parents[0]), index)
    return groups


def _edges_of(rows, static: bool, what: str) -> dict:
    """child -> its :class:`_Edge` from one set of rows.

    Static: the last row in input order (a latched topic republishes; stamps mean nothing).
    Dynamic: the rows sorted by stamp, of equal stamps the last one.
    """
    _check_rows(rows, what)
    stamp = np.asarray(rows.stamp_ns, dtype=np.int64)
    translation = np.asarray(rows.translation, dtype=float).reshape(-1, 3)
    quaternion = np.asarray(rows.quaternion_wxyz, dtype=float).reshape(-1, 4)
    edges = {}
    for child, (parent, index) in _grouped_by_child(rows, what).items():
        if static:
            keep = index[-1:]
        else:
            index = index[np.argsort(stamp[index], kind="stable")]
            keep = index[np.append(stamp[index][1:] != stamp[index][:-1], True)]
        edges[child] = _Edge(parent, stamp[keep], translation[keep], quaternion[keep], static)
    return edges


def _check_rows(rows, what: str) -> None:
    quaternion = np.asarray(rows.quaternion_wxyz, dtype=float).reshape(-1, 4)
    values = np.concatenate([quaternion, np.asarray(rows.translation, float).reshape(-1, 3)], 1)
    norm = np.linalg.norm(quaternion, axis=1)
    raise_at_first_bad(
        ~(norm > 1e-9) | ~np.all(np.isfinite(values), axis=1),
        ErrorCode.INVALID_QUATERNION,
        lambda i: (
            f"{what}: transform {rows.parent[i]!r} -> {rows.child[i]!r} at stamp "
            f"{int(rows.stamp_ns[i])} ns has translation {values[i, 4:].tolist()} and quaternion "
            f"(wxyz) {quaternion[i].tolist()}, not a rigid transform"
        ),
    )


class TfTree:
    """Frames and their transforms from the static and dynamic rows of a bag.

    Parameters
    ----------
    static : transform rows, optional
        The ``/tf_static`` rows; stamps are ignored, the last row of each frame counts.
    dynamic : transform rows, optional
        The ``/tf`` rows; rows of one frame with equal stamps keep the last one.

    Raises
    ------
    LearningError
        ``INVALID_SOURCES`` for a frame with two parents, a frame both static and dynamic, or a
        cycle; ``INVALID_QUATERNION`` for a zero quaternion or a non-finite value.
    """

    def __init__(self, static=None, dynamic=None):
        self._edges: dict[str, _Edge] = {}
        if static is not None and len(static.stamp_ns):
            self._edges.update(_edges_of(static, True, "/tf_static"))
        if dynamic is not None and len(dynamic.stamp_ns):
            for child, edge in _edges_of(dynamic, False, "/tf").items():
                if child in self._edges:
                    raise LearningError(
                        ErrorCode.INVALID_SOURCES,
                        f"frame {child!r} is both in /tf_static (parent "
                        f"{self._edges[child].parent!r}) and in /tf (parent {edge.parent!r})",
                    )
                self._edges[child] = edge
        self._frames = sorted(set(self._edges) | {e.parent for e in self._edges.values()})
        for frame in self._edges:
            self._path_to_root(frame)  # refuses cycles now, not at the first query

    @property
    def frames(self) -> list:
        """Every frame of the tree, sorted."""
        return list(self._frames)

    def _path_to_root(self, frame: str) -> list:
        """``[frame, its parent, ..., root]``."""
        if frame not in self._frames:
            shown = self._frames[:50] + (["..."] if len(self._frames) > 50 else [])
            raise LearningError(
                ErrorCode.UNKNOWN_FRAME,
                f"frame {frame!r} is not in the tf tree (/tf, /tf_static); known frames: {shown}",
            )
        path = [frame]
        while path[-1] in self._edges:
            parent = self._edges[path[-1]].parent
            if parent in path:
                raise LearningError(
                    ErrorCode.INVALID_SOURCES,
                    f"the tf transforms form a cycle: {' -> '.join(path + [parent])}",
                )
            path.append(parent)
        return path

    def root_of(self, frame: str) -> str:
        """The root (the frame without a parent) of ``frame``'s tree; ``UNKNOWN_FRAME`` if
        the tree does not have ``frame``."""
        return self._path_to_root(frame)[-1]

    def _down_from(self, path: list, stamp_ns: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Pose (k, 3), (k, 4) wxyz of ``path[0]`` in ``path[-1]``, composing the edges of
        ``path`` (a frame and its ancestors) from the top."""
        k = len(stamp_ns)
        p, q = np.zeros((k, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (k, 1))
        for child in reversed(path[:-1]):
            p, q = pose_compose(p, q, *self._edges[child].at(stamp_ns))
        return p, q

    def pose_of(self, frame: str, base: str, stamp_ns) -> tuple[np.ndarray, np.ndarray]:
        """Pose of ``frame`` expressed in ``base`` at the given stamps.

        Parameters
        ----------
        frame, base : str
            Frame names.
        stamp_ns : int or array_like of int64, shape (k,)
            Stamps [ns] (the bag's header stamps).

        Returns
        -------
        position : ndarray, shape (k, 3)
            Origin of ``frame`` in ``base`` [m].
        quaternion_wxyz : ndarray, shape (k, 4)
            Orientation of ``frame`` in ``base``, unit, scalar first.

        Raises
        ------
        LearningError
            ``UNKNOWN_FRAME`` for a frame the tree does not have (the known frames listed) or
            frames in two trees.
        """
        stamp_ns = np.atleast_1d(np.asarray(stamp_ns, dtype=np.int64)).reshape(-1)
        if frame == base:
            k = len(stamp_ns)
            return np.zeros((k, 3)), np.tile([1.0, 0.0, 0.0, 0.0], (k, 1))
        up_frame, up_base = self._path_to_root(frame), self._path_to_root(base)
        if up_frame[-1] != up_base[-1]:
            raise LearningError(
                ErrorCode.UNKNOWN_FRAME,
                f"frames {frame!r} (tree root {up_frame[-1]!r}) and {base!r} (tree root "
                f"{up_base[-1]!r}) are not connected: no chain of /tf and /tf_static transforms "
                "joins them",
            )
        in_base = set(up_base)
        ancestor = next(f for f in up_frame if f in in_base)
        p_af, q_af = self._down_from(up_frame[: up_frame.index(ancestor) + 1], stamp_ns)
        p_ab, q_ab = self._down_from(up_base[: up_base.index(ancestor) + 1], stamp_ns)
        return pose_compose(*pose_inverse(p_ab, q_ab), p_af, q_af)

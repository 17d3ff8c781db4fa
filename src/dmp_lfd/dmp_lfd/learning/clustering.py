"""Single-linkage clustering of time stamps (thesis section 3.3.2 and appendix B).

The thesis clusters, in the time dimension, the samples whose smoothed velocity lies outside a
noise band, with single-linkage hierarchical clustering (algorithm B.1) stopped at the minimum
cluster distance :math:`D_{min}`, using :math:`d(x, y) = |x - y|`. It notes the
:math:`\\Theta(n^2)` cost and proposes downsampling.

In one dimension the single-linkage dendrogram cut at :math:`D_{min}` is exactly the partition of
the sorted points at every gap larger than :math:`D_{min}`: two neighbours closer than
:math:`D_{min}` are always merged before the algorithm stops (single linkage uses the closest
pair), and a gap larger than :math:`D_{min}` between neighbours is the shortest link between
everything on its left and everything on its right, so it is never bridged. This gives the same
clusters as ``scipy.cluster.hierarchy.fcluster(linkage(x, "single"), D_min, criterion="distance")``
in :math:`O(n)` on sorted data, at full sampling rate, without downsampling.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["Cluster", "single_linkage_1d", "cluster_band_exceedances"]


@dataclass(frozen=True)
class Cluster:
    """One cluster of samples outside a noise band.

    Attributes
    ----------
    first, last : int
        Indices (into the full signal) of the first and last member sample, inclusive.
    count : int
        Number of member samples.
    duration : float
        Time the signal spent outside the band in this cluster [s]: ``count * dt`` with ``dt`` the
        nominal sample period. This is the thesis's minimum cluster *size* expressed in seconds.
    """

    first: int
    last: int
    count: int
    duration: float


def single_linkage_1d(x: np.ndarray, distance: float) -> np.ndarray:
    """Flat single-linkage clusters of 1-D points, cut at ``distance``.

    Parameters
    ----------
    x : ndarray, shape (n,)
        Points (e.g. time stamps [s]), in any order.
    distance : float
        Cut distance :math:`D_{min}` (same unit as ``x``). Neighbours farther apart than this end
        up in different clusters; closer ones (or exactly this far) in the same cluster, which is
        the semantics of scipy's ``fcluster(..., t=distance, criterion="distance")``.

    Returns
    -------
    labels : ndarray of int, shape (n,)
        Cluster label of every point, numbered 0, 1, ... in increasing order of the points.

    Raises
    ------
    ValueError
        If ``x`` is not one-dimensional or ``distance`` is negative or not finite.
    """
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"x must have shape (n,), got {x.shape}")
    if not np.isfinite(distance) or distance < 0.0:
        raise ValueError(f"distance must be finite and >= 0, got {distance}")
    if x.size == 0:
        return np.zeros(0, dtype=int)
    order = np.argsort(x, kind="stable")
    xs = x[order]
    sorted_labels = np.concatenate(([0], np.cumsum(np.diff(xs) > distance)))
    labels = np.empty(x.size, dtype=int)
    labels[order] = sorted_labels
    return labels


def cluster_band_exceedances(
    t: np.ndarray,
    signal: np.ndarray,
    threshold: float,
    distance_duration: float,
    min_duration: float,
    mask: np.ndarray | None = None,
    dt: float | None = None,
) -> tuple[list[Cluster], list[Cluster]]:
    """Cluster in time the samples whose value lies outside ``[-threshold, threshold]``.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Strictly increasing sample times [s].
    signal : ndarray, shape (n,)
        Smoothed velocity (any unit; ``threshold`` in the same unit).
    threshold : float
        Half-width of the noise band (thesis ``gripper_change_threshold`` /
        ``roll_angle_change_threshold``).
    distance_duration : float
        Minimum time between two clusters [s] (``*_change_distance_duration``).
    min_duration : float
        Minimum time outside the band of a kept cluster [s] (``*_change_min_duration``).
    mask : ndarray of bool, shape (n,), optional
        Only samples where this is true take part (thesis: rotations only while an object is held).
    dt : float, optional
        Nominal sample period [s]; default the median of ``diff(t)``.

    Returns
    -------
    kept, dropped : list of Cluster
        Clusters that last at least ``min_duration``, and those that do not, in time order.
    """
    t = np.asarray(t, dtype=float)
    signal = np.asarray(signal, dtype=float)
    if dt is None:
        dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    outside = np.abs(signal) > threshold
    if mask is not None:
        outside &= mask
    idx = np.flatnonzero(outside)
    if idx.size == 0:
        return [], []
    # idx is sorted, so t[idx] is sorted: the O(n) split at large gaps.
    breaks = np.flatnonzero(np.diff(t[idx]) > distance_duration)
    starts = np.concatenate(([0], breaks + 1))
    ends = np.concatenate((breaks, [idx.size - 1]))
    kept: list[Cluster] = []
    dropped: list[Cluster] = []
    for s, e in zip(starts, ends):
        count = int(e - s + 1)
        cluster = Cluster(first=int(idx[s]), last=int(idx[e]), count=count, duration=count * dt)
        # A small tolerance keeps a cluster of exactly min_duration at any sampling rate.
        (kept if cluster.duration >= min_duration - 1e-9 else dropped).append(cluster)
    return kept, dropped

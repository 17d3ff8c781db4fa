"""Checks of a tracked object pose before it counts."""

from __future__ import annotations

import math

import numpy as np

__all__ = ["observation_fault"]


def observation_fault(
    position, quaternion, stamp: float, now: float | None, future_tolerance: float
) -> str:
    """Why a tracked pose must be dropped, or ``""`` when it may be used.

    Parameters
    ----------
    position : array_like, shape (3,)
        [m]
    quaternion : array_like, shape (4,)
        wxyz; its norm is not checked (the trackers' quaternions are normalised on use).
    stamp : float
        [s] when the pose was observed.
    now : float or None
        [s] current time on the same clock; None skips the future check.
    future_tolerance : float
        [s] how far ``stamp`` may lie after ``now``.
    """
    if not (
        np.all(np.isfinite(position)) and np.all(np.isfinite(quaternion)) and math.isfinite(stamp)
    ):
        return "non-finite"
    if np.linalg.norm(quaternion) < 1e-6:
        return "zero quaternion"
    if now is not None and stamp > now + future_tolerance:
        return f"stamped {stamp - now:.3f} s in the future"
    return ""

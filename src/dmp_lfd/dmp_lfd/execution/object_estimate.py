"""Position estimate of a tracked object that stands still most of the time.

A camera's tracked positions jitter by millimetres (a tag tracker: 5 mm), while the objects of a
tabletop task stand still between the moments a person moves them. :class:`StillObjectEstimate`
averages the observations of the last ``window`` seconds since the object last moved, so the
noise of a still object's estimate drops by the square root of their number. It starts afresh
from an observation that lies farther than ``gate`` from it (the object moved), so a moved object
reaches the goal with the observation that shows the move, as without averaging, and during a
move the estimate lags by at most the gate.

Why not a Kalman filter: a constant-velocity model needs process noise large enough to follow a
push, and that lets the noise through. Measured by ``bench/bench_object_estimate.py`` (synthetic
3-D tracks at 30 Hz, 5 mm noise per axis, 100 ms latency, 20 % dropouts, a 10 cm push over 1 s;
median error over 200 tracks): a still object 1.6 mm (raw observations 7.7 mm, Kalman 4.6-6.7 mm
for ``q`` = 0.01-1 m^2/s^3), also 1 s after the push; during the push 11.5 mm (Kalman 9.1-10.8,
raw 11.4). The grasp needs the still object, when the hand is near it; pushes come while the hand
is away.
"""

from __future__ import annotations

from collections import deque

import numpy as np

__all__ = ["StillObjectEstimate"]


class StillObjectEstimate:
    """Mean of an object's positions observed within ``window`` since it last moved.

    Parameters
    ----------
    gate : float
        [m] an observation this far from the estimate means the object moved: the mean restarts
        from it. ``gate <= 0`` disables averaging (the estimate is the newest observation).
    window : float
        [s] observations older than this (before the newest) leave the mean, so a slow drift
        that never crosses the gate is followed within ``window``.
    """

    def __init__(self, gate: float, window: float = 1.0):
        self.gate = float(gate)
        self.window = float(window)
        self._kept: deque = deque()  # (stamp [s], position (3,)) in the mean
        self._sum = np.zeros(3)

    @property
    def position(self) -> np.ndarray:
        """Current estimate (3,) [m]; only valid after an :meth:`update`."""
        return self._sum / max(len(self._kept), 1)

    @property
    def count(self) -> int:
        """Observations in the current mean."""
        return len(self._kept)

    def update(self, position, stamp: float) -> np.ndarray:
        """Take one observation (3,) [m] made at ``stamp`` [s]; return the new estimate (3,)
        [m]."""
        p = np.asarray(position, dtype=float)
        if self._kept and (self.gate <= 0.0 or np.linalg.norm(p - self.position) > self.gate):
            self._kept.clear()  # it moved: start afresh from this observation
            self._sum = np.zeros(3)
        self._kept.append((float(stamp), p))
        self._sum += p
        while self._kept[0][0] < stamp - self.window:
            self._sum -= self._kept.popleft()[1]
        return self.position

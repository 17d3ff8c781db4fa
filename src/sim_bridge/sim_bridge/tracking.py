"""The thesis's "fake object recognition": ground-truth poses made imperfect on purpose.

Positions get Gaussian noise, observations arrive late (latency), and objects drop out at random
or stay hidden for a configured window, so that execution can be tested against imperfect
perception. Seeded, hence reproducible. Quaternions are w x y z.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass, field

import numpy as np

from dmp_lfd.settings import setting, validate

__all__ = ["TrackerConfig", "HiddenWindow", "ObjectTracker", "parse_hidden_windows"]


@dataclass(frozen=True)
class HiddenWindow:
    """An object not seen from ``start`` to ``end`` [s] (time of observation)."""

    name: str
    start: float
    end: float


def parse_hidden_windows(items) -> list:
    """Parse ``"name:start:end"`` strings (seconds) into :class:`HiddenWindow` objects.

    Raises
    ------
    ValueError
        On a malformed entry or ``end < start``.
    """
    out = []
    for item in items or []:
        if not item:
            continue
        parts = str(item).split(":")
        if len(parts) != 3:
            raise ValueError(f"hidden window must be 'name:start:end', got {item!r}")
        name, start, end = parts[0], float(parts[1]), float(parts[2])
        if end < start:
            raise ValueError(f"hidden window {item!r}: end < start")
        out.append(HiddenWindow(name, start, end))
    return out


@dataclass
class TrackerConfig:
    """Imperfections of the simulated object recognition; the numbers carry their specs
    (:mod:`dmp_lfd.settings`), parameters of ``track_object``.

    Attributes
    ----------
    objects : list of str, optional
        Names to report; empty or None = every object.
    noise_std : float
        [m] Standard deviation of the Gaussian noise on each position coordinate.
    latency : float
        [s] Delay between observation (the reported stamp) and publication.
    dropout_probability : float
        [1] Probability in [0, 1] that an object is missing from one sample (one message).
    hidden : list of HiddenWindow
        Objects hidden during time windows.
    seed : int
        [1] Seed of the noise and drop-out generator.
    """

    objects: list | None = None
    noise_std: float = setting(0.0, 0.0, 1.0)
    latency: float = setting(0.0, 0.0, 10.0)
    dropout_probability: float = setting(0.0, 0.0, 1.0)
    hidden: list = field(default_factory=list)
    seed: int = setting(0, 0, 2**31 - 1)

    def __post_init__(self):
        """Raise ``ValueError`` naming a field outside its spec
        (:func:`dmp_lfd.settings.validate`)."""
        validate(self)


class ObjectTracker:
    """Turns a stream of ground-truth poses into imperfect observations.

    Feed ground truth with :meth:`observe`; ask for what perception reports at time ``now`` with
    :meth:`sample`.
    """

    def __init__(self, config: TrackerConfig | None = None):
        self.config = config or TrackerConfig()
        self.rng = np.random.default_rng(self.config.seed)
        self._buffer: deque = deque()

    def observe(self, t: float, poses: dict) -> None:
        """Store the ground truth ``poses`` (name -> (position (3,), quaternion wxyz (4,))) at
        ``t`` [s]."""
        self._buffer.append(
            (float(t), {k: (np.array(p), np.array(q)) for k, (p, q) in poses.items()})
        )
        # Keep what a sample might still need: everything newer than now - latency, plus one.
        horizon = float(t) - self.config.latency
        while len(self._buffer) > 1 and self._buffer[1][0] <= horizon:
            self._buffer.popleft()

    def sample(self, now: float):
        """What the recognition reports at ``now`` [s].

        Returns
        -------
        tuple or None
            ``(stamp, poses)``: the observation time [s] (``<= now - latency``) and the objects
            seen then, name -> (position (3,), quaternion wxyz (4,)); None when nothing was
            observed early enough.
        """
        horizon = float(now) - self.config.latency
        chosen = None
        for t, poses in self._buffer:
            if t <= horizon + 1e-12:
                chosen = (t, poses)
            else:
                break
        if chosen is None:
            return None
        stamp, poses = chosen
        cfg = self.config
        out = {}
        for name in sorted(poses):
            if cfg.objects and name not in cfg.objects:
                continue
            # Draw every random number for every object, so one object's settings do not
            # change the others' noise sequence.
            noise = self.rng.normal(0.0, 1.0, 3) * cfg.noise_std
            dropped = self.rng.random() < cfg.dropout_probability
            if dropped or any(w.name == name and w.start <= stamp <= w.end for w in cfg.hidden):
                continue
            p, q = poses[name]
            out[name] = (p + noise, q.copy())
        return stamp, out

"""Wall-time measurement shared by the benches: repeated timings of one piece of work.

Imported as ``timing`` by the scripts next to it (``python bench/<script>.py`` puts ``bench/``
on ``sys.path``).
"""

import time

import numpy as np


def wall_times(work, repeats: int) -> list[float]:
    """Wall time [s] of each of ``repeats`` calls of ``work()`` (``time.perf_counter``)."""
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return times


def median_wall_time(work, repeats: int) -> float:
    """Median wall time [s] of ``repeats`` calls of ``work()``."""
    return float(np.median(wall_times(work, repeats)))

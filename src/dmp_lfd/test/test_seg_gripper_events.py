"""A gripper event is the onset of the cluster's dominant motion, not of a contact bump before
it."""

import numpy as np
import pytest

from dmp_lfd.learning.parameters import SegmentationParameters
from dmp_lfd.learning.segmentation import GripperAction, detect_gripper_events

RATE = 500.0  # [Hz], the teacher's joint-state rate
CLOSED, OPEN = 0.06, 0.10  # [m]


def _minimum_jerk(u):
    u = np.clip(u, 0.0, 1.0)
    return u**3 * (10.0 - 15.0 * u + 6.0 * u**2)


def _release_after_bump(bump_time, bump_height, release_time, release_duration=0.7, seed=0):
    """Width [m] over 8 s: held closed, a finger push at ``bump_time``, opening at
    ``release_time``."""
    t = np.arange(0.0, 8.0, 1.0 / RATE)
    width = CLOSED + (OPEN - CLOSED) * _minimum_jerk((t - release_time) / release_duration)
    width += bump_height * np.exp(-0.5 * ((t - bump_time) / 0.05) ** 2)
    width += np.random.default_rng(seed).normal(0.0, 1e-5, t.size)
    return t, width


@pytest.mark.parametrize("bump_height", [0.002, -0.002, 0.004])
@pytest.mark.parametrize("gap", [0.6, 1.0, 1.4])
def test_release_time_ignores_a_contact_bump_in_the_same_cluster(bump_height, gap):
    params = SegmentationParameters()
    release_time = 4.0
    t, width = _release_after_bump(release_time - gap, bump_height, release_time)
    _, vs, kept, _, events = detect_gripper_events(t, width, params)
    assert len(kept) == 1 and len(events) == 1, (kept, events)
    # The bump really is outside the band and merged into the release's cluster.
    bump = np.abs(vs[np.abs(t - (release_time - gap)) < 0.2]).max()
    assert bump > params.gripper_change_threshold
    assert t[kept[0].first] < release_time - gap + 0.2
    index, action = events[0]
    assert action == GripperAction.RELEASE
    assert t[index] <= release_time + 0.05
    assert t[index] == pytest.approx(release_time, abs=0.1)


def test_release_without_bump_is_unchanged():
    params = SegmentationParameters()
    t, width = _release_after_bump(2.0, 0.0, 4.0)
    _, _, kept, _, events = detect_gripper_events(t, width, params)
    assert len(events) == 1 and events[0][1] == GripperAction.RELEASE
    assert t[events[0][0]] == pytest.approx(4.0, abs=0.1)

"""The still-object estimate: averages camera noise away, follows a moved object."""

import numpy as np
import pytest

from dmp_lfd.execution.object_estimate import StillObjectEstimate

CAN = np.array([0.45, -0.15, 0.0])


def _track(estimate, positions, rate=30.0, start=0.0):
    return np.array([estimate.update(p, start + k / rate) for k, p in enumerate(positions)])


def test_a_still_object_is_known_better_than_one_observation():
    rng = np.random.default_rng(3)
    errors = []
    for _ in range(200):
        estimate = StillObjectEstimate(gate=0.02, window=1.0)
        observed = CAN + rng.normal(0.0, 0.005, (45, 3))  # 1.5 s at 30 Hz, 5 mm noise per axis
        errors.append(_track(estimate, observed)[-1] - CAN)
    spread = np.std(errors, axis=0)
    assert np.all(spread < 0.0015)  # about 5 mm / sqrt(31): the 1 s window's observations
    assert np.all(spread > 0.0005)  # ... and no more than those


def test_a_move_is_followed_with_the_observation_that_shows_it():
    estimate = StillObjectEstimate(gate=0.02)
    _track(estimate, [CAN] * 10)
    assert estimate.update(CAN + [0.015, 0, 0], 0.4) == pytest.approx(CAN + [0.015 / 11, 0, 0])
    moved = CAN + [0.05, 0, 0]
    assert estimate.update(moved, 0.43) == pytest.approx(moved)  # beyond the gate: it moved
    assert estimate.count == 1
    assert estimate.update(moved + [0.002, 0, 0], 0.47) == pytest.approx(moved + [0.001, 0, 0])


def test_a_slow_drift_inside_the_gate_is_followed_within_the_window():
    estimate = StillObjectEstimate(gate=0.02, window=1.0)
    drift = [CAN + [0.01 * min(k, 30) / 30, 0, 0] for k in range(90)]  # 1 cm over 1 s, then still
    track = _track(estimate, drift)
    assert np.linalg.norm(track[-1] - drift[-1]) < 1e-9  # the window holds only the still part


def test_without_a_gate_the_newest_observation_is_the_estimate():
    estimate = StillObjectEstimate(gate=0.0)
    rng = np.random.default_rng(0)
    observed = CAN + rng.normal(0.0, 0.005, (20, 3))
    np.testing.assert_array_equal(_track(estimate, observed), observed)

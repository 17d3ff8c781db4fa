"""Single linkage in 1-D is a split at large gaps: the same clusters as scipy's hierarchy."""

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.ndimage import gaussian_filter1d

from dmp_lfd.learning.clustering import cluster_band_exceedances, single_linkage_1d
from dmp_lfd.learning.segmentation import smooth


def _same_partition(a, b):
    a, b = np.asarray(a), np.asarray(b)
    pairs = set(zip(a.tolist(), b.tolist()))
    return len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))


@pytest.mark.parametrize("seed", range(40))
def test_single_linkage_matches_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 60))
    x = np.concatenate(
        [rng.uniform(0, 10, n // 2), rng.normal(rng.uniform(0, 10), 0.3, n - n // 2)]
    )
    d = float(rng.uniform(0.05, 2.0))
    ours = single_linkage_1d(x, d)
    ref = fcluster(linkage(x[:, None], method="single"), d, criterion="distance")
    assert _same_partition(ours, ref)


def test_single_linkage_labels_in_time_order():
    labels = single_linkage_1d(np.array([5.0, 0.0, 0.1, 9.0, 5.2]), 1.0)
    assert labels.tolist() == [1, 0, 0, 2, 1]


def test_single_linkage_rejects_bad_input():
    with pytest.raises(ValueError, match="distance"):
        single_linkage_1d(np.zeros(3), -1.0)
    with pytest.raises(ValueError, match="shape"):
        single_linkage_1d(np.zeros((3, 2)), 1.0)


def test_band_clusters_min_duration_and_mask():
    t = np.arange(0, 10, 0.001)
    v = np.zeros_like(t)
    v[(t > 1) & (t < 2)] = 1.0  # 1 s outside the band
    v[(t > 5) & (t < 5.05)] = -1.0  # 50 ms: too short
    kept, dropped = cluster_band_exceedances(t, v, 0.5, 1.0, 0.5)
    assert len(kept) == 1 and len(dropped) == 1
    assert abs(t[kept[0].first] - 1.0) < 0.002 and abs(kept[0].duration - 1.0) < 0.002
    mask = t > 3
    kept, dropped = cluster_band_exceedances(t, v, 0.5, 1.0, 0.01, mask=mask)
    assert len(kept) == 1 and t[kept[0].first] > 5


def test_band_clusters_rate_independent():
    for rate in (100.0, 1000.0, 2000.0):
        t = np.arange(0, 10, 1 / rate)
        v = np.where((t > 1) & (t < 2.2), 1.0, 0.0) + np.where((t > 2.9) & (t < 3.5), 1.0, 0.0)
        kept, _ = cluster_band_exceedances(t, v, 0.5, 1.0, 1.0)
        assert len(kept) == 1  # the 0.7 s gap is below the 1 s distance: one cluster
        assert abs(kept[0].duration - 1.8) < 3 / rate


@pytest.mark.parametrize("sigma", [0.005, 0.05, 0.2])
def test_smooth_equals_gaussian_filter1d(sigma):
    x = np.random.default_rng(1).normal(size=(5000, 3))
    ref = gaussian_filter1d(x, sigma / 0.001, axis=0, mode="reflect")
    assert np.max(np.abs(smooth(x, sigma, 0.001) - ref)) < 1e-12

"""Average-linkage clusters: a hand-worked example (the oracle) and scipy's
``linkage(method="average")`` + ``fcluster(criterion="distance")``, labels equal."""

import numpy as np
import pytest
from scipy.cluster.hierarchy import fcluster, linkage
from scipy.spatial.distance import squareform

from hopperid.errors import IdentificationError
from hopperid.modal.linkage import average_linkage_clusters


def distances(points: np.ndarray) -> np.ndarray:
    return np.sqrt(((points[:, None] - points[None]) ** 2).sum(-1))


def test_hand_worked_line():
    # points 0, 1, 10, 12 on a line: {0, 1} merge at 1, {10, 12} at 2; the average
    # distance between the pairs is (10 + 12 + 9 + 11) / 4 = 10.5
    D = distances(np.array([[0.0], [1.0], [10.0], [12.0]]))
    assert np.array_equal(average_linkage_clusters(D, 2.0), [1, 1, 2, 2])
    assert np.array_equal(average_linkage_clusters(D, 1.5), [1, 1, 2, 3])
    assert np.array_equal(average_linkage_clusters(D, 10.5), [1, 1, 1, 1])
    assert np.array_equal(average_linkage_clusters(D, 10.4), [1, 1, 2, 2])


@pytest.mark.parametrize("seed", range(40))
def test_equals_scipy(seed):
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 50))
    points = rng.standard_normal((n, 2))
    if seed % 2:
        points = np.round(points, 1)  # equal distances: the ties broken as scipy does
    D, cutoff = distances(points), rng.uniform(0.05, 1.5)
    expected = fcluster(linkage(squareform(D, checks=False), method="average"), t=cutoff,
                        criterion="distance")
    assert np.array_equal(average_linkage_clusters(D, cutoff), expected)


def test_one_point_and_bad_input():
    assert np.array_equal(average_linkage_clusters(np.zeros((1, 1)), 0.1), [1])
    with pytest.raises(IdentificationError, match="finite square distance matrix, got shape"):
        average_linkage_clusters(np.ones((2, 3)), 0.1)
    with pytest.raises(IdentificationError, match="finite square"):
        average_linkage_clusters(np.array([[0, np.nan], [np.nan, 0]]), 0.1)

"""k-means: recovery of separated clusters, determinism, and the degenerate cases (k >= N, duplicates, empties)."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.stages.select import kmeans as kmeans_module
from limmt.stages.select.kmeans import kmeans


def blobs(seed: int = 0, per_blob: int = 50) -> tuple[np.ndarray, np.ndarray]:
    """Three tight Gaussian blobs 10 standard deviations apart in 4-D, shuffled; (N, 4) points and true labels."""
    rng = np.random.default_rng(seed)
    means = np.array([[0, 0, 0, 0], [10, 0, 0, 0], [0, 10, 10, 0]], dtype=float)
    truth = np.repeat(np.arange(3), per_blob)
    points = means[truth] + rng.normal(scale=1.0, size=(len(truth), 4))
    order = rng.permutation(len(truth))
    return points[order], truth[order]


def same_partition(a: np.ndarray, b: np.ndarray) -> bool:
    """Equal up to renaming the labels: the pairs (a, b) pair the labels one to one."""
    pairs = set(zip(a.tolist(), b.tolist()))
    return len(pairs) == len(set(a.tolist())) == len(set(b.tolist()))


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_three_separated_blobs_are_recovered_exactly(seed):
    points, truth = blobs(seed)
    labels, centres = kmeans(points, 3, seed=seed)
    assert labels.shape == (150,) and labels.dtype == np.int64 and centres.shape == (3, 4)
    assert same_partition(labels, truth)
    for cluster in range(3):  # each centre is its cluster's mean
        np.testing.assert_allclose(centres[cluster], points[labels == cluster].mean(axis=0))


def test_equal_seed_equal_result_and_labels_are_the_nearest_centres():
    points, _ = blobs(7)
    points = np.concatenate([points, np.random.default_rng(1).uniform(-5, 15, size=(100, 4))])
    first, second = kmeans(points, 6, seed=11), kmeans(points, 6, seed=11)
    np.testing.assert_array_equal(first[0], second[0])
    np.testing.assert_array_equal(first[1], second[1])
    labels, centres = first
    nearest = ((points[:, None, :] - centres[None]) ** 2).sum(axis=2).argmin(axis=1)
    np.testing.assert_array_equal(labels, nearest)


def test_k_at_or_above_n_makes_each_point_its_own_cluster():
    points = np.random.default_rng(0).normal(size=(5, 3))
    for k in (5, 9):
        labels, centres = kmeans(points, k)
        np.testing.assert_array_equal(labels, np.arange(5))
        np.testing.assert_array_equal(centres, points)


def test_duplicate_points_clamp_k_to_the_distinct_points():
    points = np.array([[0.0, 0.0], [1.0, 1.0], [0.0, 0.0], [1.0, 1.0], [0.0, 0.0]])
    labels, centres = kmeans(points, 4)
    np.testing.assert_array_equal(labels, [0, 1, 0, 1, 0])  # numbered by first appearance
    np.testing.assert_array_equal(centres, [[0, 0], [1, 1]])
    # Fewer clusters than distinct points, with many duplicates: seeding never picks a duplicate of a centre.
    many = np.repeat(np.array([[0.0], [5.0], [9.0]]), [40, 3, 2], axis=0)
    labels, centres = kmeans(many, 3, seed=5)
    assert sorted(centres[:, 0].tolist()) == [0.0, 5.0, 9.0]
    assert same_partition(labels, np.repeat([0, 1, 2], [40, 3, 2]))


def test_an_emptied_cluster_is_reseeded_at_the_farthest_point(monkeypatch):
    # Seed two centres on top of each other: the second gets no points and must move to the far point.
    points = np.array([[0.0], [0.1], [0.2], [10.0]])
    monkeypatch.setattr(kmeans_module, "_plus_plus", lambda pts, k, rng: np.array([[0.1], [0.1]]))
    labels, centres = kmeans(points, 2)
    assert same_partition(labels, np.array([0, 0, 0, 1]))
    assert sorted(centres[:, 0].tolist()) == pytest.approx([0.1, 10.0])


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="k >= 1"):
        kmeans(np.zeros((3, 2)), 0)
    with pytest.raises(ValueError, match=r"\(N, D\)"):
        kmeans(np.zeros(3), 2)
    with pytest.raises(ValueError, match="finite"):
        kmeans(np.array([[0.0], [np.nan]]), 1)

"""Plain k-means (k-means++ seeding, Lloyd iterations) in numpy: deterministic for a seed, vectorised over points.

Used to cluster clips before slicing or sampling within clusters (paper §4.4 and the cluster-then-sample baseline),
where a few dozen clusters over up to a million short descriptors are needed and scikit-learn is not a dependency.
"""

from __future__ import annotations

import numpy as np

BLOCK_ROWS = 65536
"""Points per block when computing distances to the centres: bounds the (rows, k) distance matrix in memory."""


def kmeans(points: np.ndarray, k: int, *, seed: int = 0, iterations: int = 100) -> tuple[np.ndarray, np.ndarray]:
    """Cluster ``points`` into ``k`` clusters by squared Euclidean distance.

    Seeding is k-means++ drawn from ``numpy.random.default_rng(seed)``; then Lloyd iterations (assign every point
    to its nearest centre, move every centre to its cluster's mean) until no label changes or ``iterations`` rounds
    are done. A cluster that empties is reseeded at the point farthest from its centre. Ties go to the lower-numbered
    centre and clusters are numbered in order of first appearance in ``points``, so equal inputs and seed give equal
    output.

    There are k' = min(k, distinct points) clusters, all non-empty (one fewer for each cluster still empty after
    the last round, which takes ``iterations`` too small for the data): with ``k`` at or above the number of
    points, each distinct point is its own cluster, so all-distinct points get labels 0..N-1.

    Args:
        points: (N, D) finite floats.
        k: number of clusters wanted, at least 1.
        seed: seed of the k-means++ draws.
        iterations: most Lloyd rounds, at least 0.

    Returns:
        labels: (N,) int64 in [0, k'), the cluster of each point; each point's nearest centre.
        centres: (k', D) float64, the centre (mean, once converged) of each cluster.
    """
    points = np.asarray(points, dtype=np.float64)
    if points.ndim != 2:
        raise ValueError(f"kmeans: points must be (N, D), got shape {points.shape}")
    if k < 1 or iterations < 0:
        raise ValueError(f"kmeans: need k >= 1 and iterations >= 0, got k={k}, iterations={iterations}")
    if not np.isfinite(points).all():
        raise ValueError("kmeans: points must be finite")
    if not len(points):
        return np.zeros(0, dtype=np.int64), np.zeros((0, points.shape[1]))
    centres = _plus_plus(points, min(k, len(points)), np.random.default_rng(seed))
    labels, distance = _nearest(points, centres)
    for _ in range(iterations):
        centres = _means(points, labels, distance, centres)
        new_labels, distance = _nearest(points, centres)
        if np.array_equal(new_labels, labels):
            break
        labels = new_labels
    return _by_first_appearance(labels, centres)


def _plus_plus(points: np.ndarray, k: int, rng: np.random.Generator) -> np.ndarray:
    """k-means++ seeding: the first centre uniformly, each next one with probability ∝ squared distance to the
    nearest centre so far; stops early when every point coincides with a centre (fewer distinct points than k).
    (k', D)."""
    chosen = [int(rng.integers(len(points)))]
    # Exact differences, not the expanded form: a duplicate of a centre must get probability exactly 0.
    closest = ((points - points[chosen[0]]) ** 2).sum(axis=1)
    while len(chosen) < k:
        total = closest.sum()
        if not total > 0:
            break
        index = int(rng.choice(len(points), p=closest / total))
        chosen.append(index)
        closest = np.minimum(closest, ((points - points[index]) ** 2).sum(axis=1))
    return points[chosen].copy()


def _means(points: np.ndarray, labels: np.ndarray, distance: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """The mean of each cluster, (k, D); an empty cluster moves to the point farthest from its centre (the worst
    fitted one), taking the farthest points in order when several are empty."""
    counts = np.bincount(labels, minlength=len(centres))
    filled = np.flatnonzero(counts)
    # Sum each cluster's points in one pass: sort the points by cluster, add up each run.
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])[filled]
    new = np.empty_like(centres)
    new[filled] = np.add.reduceat(points[np.argsort(labels, kind="stable")], starts, axis=0) / counts[filled, None]
    empty = np.flatnonzero(counts == 0)
    if empty.size:
        new[empty] = points[np.argsort(-distance, kind="stable")[: empty.size]]
    return new


def _nearest(points: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """For each point, its nearest centre (lowest index on ties) and the squared distance to it: (N,), (N,)."""
    labels = np.empty(len(points), dtype=np.int64)
    distance = np.empty(len(points))
    for lo in range(0, len(points), BLOCK_ROWS):
        block = _squared_distances(points[lo : lo + BLOCK_ROWS], centres)
        labels[lo : lo + BLOCK_ROWS] = block.argmin(axis=1)
        distance[lo : lo + BLOCK_ROWS] = block.min(axis=1)
    return labels, distance


def _squared_distances(points: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """(n, k) squared distances, from ‖x‖² − 2x·c + ‖c‖² (one matrix product), clipped at 0 against rounding."""
    squared = (points**2).sum(axis=1)[:, None] - 2.0 * points @ centres.T + (centres**2).sum(axis=1)[None, :]
    return np.maximum(squared, 0.0)


def _by_first_appearance(labels: np.ndarray, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Renumber the clusters in order of their first point, dropping empty ones: (N,) labels, (k', D) centres."""
    used, first = np.unique(labels, return_index=True)
    order = used[np.argsort(first)]
    rename = np.empty(len(centres), dtype=np.int64)
    rename[order] = np.arange(len(order))
    return rename[labels], centres[order]

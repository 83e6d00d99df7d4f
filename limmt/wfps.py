"""Global Weighted Farthest Point Sampling (paper §3.3, Algorithm 1).

Start from the most complex clip; then, K − 1 times, take the candidate that maximises ``α·D̂ + (1 − α)·Ĉ``, where
``D̂`` is its Euclidean distance to the nearest selected clip divided by the largest such distance among the
remaining candidates, and ``Ĉ`` its complexity rank-normalised to [0, 1]. α = 1 is plain FPS from the same anchor;
α = 0 the top-K by complexity. Ties go to the lowest index.

Distances are float64. Each step costs one matrix-vector product over the candidates (‖x − y‖² = ‖x‖² + ‖y‖² −
2·x·y, clamped at 0) and a few vector passes, so N = 100,000 at 10 % runs in seconds (``benchmarks/select.py``
compares it with the direct ``‖x − y‖`` per step).
"""

from __future__ import annotations

import numpy as np


def rank_normalize(values: np.ndarray) -> np.ndarray:
    """(n,) values mapped to [0, 1] by rank (ties share their mean rank); all 1 for one value, all equal ones."""
    values = np.asarray(values, dtype=np.float64)
    n = values.size
    if n < 2:
        return np.ones(n)
    order = np.argsort(values, kind="stable")
    ranks = np.empty(n)
    ranks[order] = np.arange(n, dtype=np.float64)
    _, inverse, counts = np.unique(values, return_inverse=True, return_counts=True)
    mean_rank = np.bincount(inverse, weights=ranks) / counts
    spread = mean_rank.max() - mean_rank.min()
    return (mean_rank[inverse] - mean_rank.min()) / spread if spread > 0 else np.ones(n)


def weighted_fps(embeddings: np.ndarray, complexity: np.ndarray, count: int, alpha: float = 0.99) -> np.ndarray:
    """The ``count`` rows of an (n, D) embedding that Algorithm 1 selects, in the order it selects them.

    Args:
        embeddings: (n, D) points, any float dtype (computed in float64).
        complexity: (n,) complexity of each point (only its ranks matter).
        count: K, 1 ≤ K ≤ n.
        alpha: weight of the distance term, in [0, 1].

    Returns:
        (K,) int64 distinct row indices; the first is the most complex row.
    """
    points = np.asarray(embeddings, dtype=np.float64)
    n = points.shape[0]
    if not 1 <= count <= n:
        raise ValueError(f"count must lie in [1, {n}], got {count}")
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must lie in [0, 1], got {alpha}")
    bias = (1.0 - alpha) * rank_normalize(complexity)
    # Half squared distances, ‖x‖²/2 + ‖y‖²/2 − x·y: one matrix-vector product a step, and D̂ does not care about the
    # factor. The points are stored dimension-major, so the product streams through memory once.
    columns = np.ascontiguousarray(points.T)
    half_norms = 0.5 * np.einsum("ij,ij->i", points, points)
    nearest = np.full(n, np.inf)  # half squared distance to the nearest selected point
    distance = np.zeros(n)  # its square root, kept up to date only where it changes
    chosen = np.empty(count, dtype=np.int64)
    pick = int(np.argmax(np.asarray(complexity, dtype=np.float64)))
    half, score = np.empty(n), np.empty(n)
    for step in range(count):
        chosen[step], bias[pick] = pick, -np.inf
        if step + 1 == count:
            break
        np.dot(points[pick], columns, out=half)
        np.subtract(half_norms, half, out=half)
        half += half_norms[pick]
        half[pick] = 0.0  # exactly, whatever the rounding
        # After the first steps a new pick is nearest to few points: update those alone.
        closer = np.flatnonzero(half < nearest)
        updated = np.maximum(half[closer], 0.0)  # rounding can take a distance a hair below 0
        nearest[closer] = updated
        distance[closer] = np.sqrt(updated)
        largest = distance.max()
        if largest > 0:
            np.multiply(distance, alpha / largest, out=score)
        else:  # every remaining point coincides with a selected one: complexity alone decides
            score.fill(0.0)
        score += bias
        pick = int(np.argmax(score))
    return chosen


def weighted_fps_direct(embeddings: np.ndarray, complexity: np.ndarray, count: int,
                        alpha: float = 0.99) -> np.ndarray:
    """The same selection as :func:`weighted_fps`, written the straightforward way (``‖x − y‖`` of every point
    each step): the reference the benchmark and the tests hold the fast one to."""
    points = np.asarray(embeddings, dtype=np.float64)
    bias = (1.0 - alpha) * rank_normalize(complexity)
    nearest = np.full(points.shape[0], np.inf)
    chosen = [int(np.argmax(np.asarray(complexity, dtype=np.float64)))]
    for _ in range(count - 1):
        nearest = np.minimum(nearest, np.linalg.norm(points - points[chosen[-1]], axis=1))
        remaining = np.setdiff1d(np.arange(points.shape[0]), chosen)
        largest = nearest[remaining].max()
        normalised = nearest[remaining] / largest if largest > 0 else np.zeros(remaining.size)
        chosen.append(int(remaining[np.argmax(alpha * normalised + bias[remaining])]))
    return np.array(chosen, dtype=np.int64)

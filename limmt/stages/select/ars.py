"""Adaptive Ratio Selection (paper Appendix "Adaptive Ratio Selection"): a subset ratio from embedding statistics
alone. ``d_eff`` is the number of principal components explaining ``variance`` (95 %) of the embeddings' variance,
``EDR = d_eff / D`` and ``r* = c · EDR²`` with c ≈ 0.5."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

SMALL_SAMPLE = 50
"""Candidates below which ARS, a PCA of their embeddings and FPS over them are degenerate: n points span at most
n - 1 principal components, so d_eff is small whatever the motions are, and farthest points among a handful are
simply all of them."""


def small_sample(n: int) -> str | None:
    """The warning that figures over ``n`` candidates carry (None from :data:`SMALL_SAMPLE` on): one sentence, the
    same in ``limmt select``, ``limmt analyze ars`` and the report."""
    if n >= SMALL_SAMPLE:
        return None
    return (f"small sample (n = {n} < {SMALL_SAMPLE} candidates): d_eff, the principal components and farthest point "
            f"sampling are degenerate on so few and say little about the motions")


@dataclass(frozen=True)
class AdaptiveRatio:
    """What ARS found.

    Attributes:
        n: embeddings it looked at (the candidates).
        d_eff: principal components explaining the variance share.
        dimension: D.
        edr: d_eff / D.
        ratio: c · EDR².
        count: the clips that ratio selects, ``round(ratio · n)``, at least 1.
    """

    n: int
    d_eff: int
    dimension: int
    edr: float
    ratio: float
    count: int


def explained_variance(embeddings: np.ndarray, standardize: bool = True) -> np.ndarray:
    """The cumulative share of an (n, D) embedding's variance that its first 1, 2, ... principal components explain,
    (min(n, D),); all zeros when it has no variance. ``standardize`` first gives every dimension unit variance (a
    PAE's amplitudes are in latent units, its frequencies in Hz)."""
    values = np.asarray(embeddings, dtype=np.float64)
    centred = values - values.mean(axis=0)
    if standardize:
        spread = centred.std(axis=0)
        centred = centred / np.where(spread > 1e-12, spread, 1.0)
    powers = np.linalg.svd(centred, compute_uv=False) ** 2 if len(values) > 1 else np.zeros(1)
    total = powers.sum()
    return np.cumsum(powers) / total if total > 0 else np.zeros_like(powers)


def effective_dimension(embeddings: np.ndarray, variance: float = 0.95, standardize: bool = True) -> int:
    """Principal components of an (n, D) embedding needed to explain the share ``variance`` of its variance
    (1 when it has none); ``standardize`` as for :func:`explained_variance`."""
    curve = explained_variance(embeddings, standardize)
    if not curve.any():
        return 1
    return int(np.searchsorted(curve, variance - 1e-12) + 1)


def adaptive_ratio(embeddings: np.ndarray, *, c: float = 0.5, variance: float = 0.95,
                   standardize: bool = True) -> AdaptiveRatio:
    """ARS over (n, D) candidate embeddings."""
    n, dimension = np.asarray(embeddings).shape
    d_eff = effective_dimension(embeddings, variance, standardize)
    edr = d_eff / dimension
    ratio = min(1.0, c * edr**2)
    return AdaptiveRatio(n, d_eff, dimension, edr, ratio, max(1, round(ratio * n)))

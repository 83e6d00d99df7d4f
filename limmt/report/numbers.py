"""The few figures the report derives itself, for display only (counts come from the stages): quantiles, the
group a drop reason belongs to, the principal plane of an embedding, distances to a selection, and a stable sample
of points to draw."""

from __future__ import annotations

import re
from typing import Any

import numpy as np

from limmt.stages.select.ars import AdaptiveRatio, small_sample

MAX_POINTS = 20_000
"""Scatter plots draw at most this many candidates (a seeded sample), so a million-clip corpus plots quickly."""
_DISTANCE_BLOCK = 1 << 22
"""Entries of one (candidates, chosen) block of squared distances: bounds the memory of the nearest-distance pass."""


def quantiles(values: np.ndarray) -> dict[str, float | None]:
    """min, p10, p50, p90, max of the finite values (None each when there are none)."""
    finite = np.asarray(values, dtype=np.float64)
    finite = finite[np.isfinite(finite)]
    keys = ("min", "p10", "p50", "p90", "max")
    if not finite.size:
        return dict.fromkeys(keys)
    return dict(zip(keys, np.percentile(finite, [0, 10, 50, 90, 100]).tolist(), strict=True))


def reason_group(kind: str, reason: str) -> str:
    """What decided a dropped clip of ``kind`` (``below threshold``, ``invalid``, ``failed`` or ``dropped``), read
    from its reason for display: for a clip below the threshold the first name after the colon (the physics scorer
    lists its terms by loss, largest first: ``S_phy 79.8 < 90: floating 0.833 (-20.2), ...``); otherwise the names
    of the constraints it failed (each names itself before its first number; several are joined by +)."""
    if kind == "failed":
        return "scoring raised an error"
    if kind == "below threshold":
        decided = re.search(r":\s*([^\s,:]+)", reason)
        return decided.group(1) if decided else "(no reason recorded)"
    names = [re.split(r"[\d:]", problem, maxsplit=1)[0].strip() for problem in reason.split("; ")]
    return " + ".join(name for name in names if name) or "(no reason recorded)"


def ars_numbers(ars: AdaptiveRatio) -> dict[str, Any]:
    """The ARS figures as the report shows them, with the small-sample warning (None when there are candidates
    enough) beside them, so that no page prints a d_eff of a handful of clips without it."""
    return {"n": ars.n, "d_eff": ars.d_eff, "dimension": ars.dimension, "edr": ars.edr, "ratio": ars.ratio,
            "count": ars.count, "small_sample": small_sample(ars.n)}


def count_share(count: int, total: int) -> str:
    return f"{count:,} ({count / max(total, 1):.0%})"


def principal_plane(points: np.ndarray) -> np.ndarray:
    """(n, 2) coordinates of the points on their first two principal components (zeros where D < 2)."""
    centred = points - points.mean(axis=0)
    _, _, vt = np.linalg.svd(centred, full_matrices=False)
    coords = np.zeros((len(points), 2))
    coords[:, : min(2, vt.shape[0])] = centred @ vt[:2].T
    return coords


def nearest_distance(points: np.ndarray, chosen: np.ndarray, *, among_themselves: bool = False) -> np.ndarray:
    """(n,) Euclidean distance from each point to the nearest of the (k, D) ``chosen``, from ‖x‖² − 2x·c + ‖c‖² in
    blocks of rows that bound the (rows, k) matrix. With ``among_themselves`` (``points`` are ``chosen``), each
    point's distance to itself is left out: the distance to the nearest other one (inf for a lone point)."""
    if not len(chosen):
        return np.full(len(points), np.inf)
    rows = max(1, _DISTANCE_BLOCK // len(chosen))
    squared_chosen = (chosen**2).sum(axis=1)
    nearest = np.empty(len(points))
    for lo in range(0, len(points), rows):
        block = points[lo : lo + rows]
        squared = (block**2).sum(axis=1)[:, None] - 2.0 * block @ chosen.T + squared_chosen[None, :]
        if among_themselves:
            squared[np.arange(len(block)), np.arange(lo, lo + len(block))] = np.inf
        nearest[lo : lo + rows] = np.sqrt(np.maximum(squared.min(axis=1), 0.0))
    return nearest


def sample(n: int, most: int = MAX_POINTS) -> np.ndarray:
    """Sorted positions of at most ``most`` of ``n`` points, the same ones every time."""
    if n <= most:
        return np.arange(n)
    return np.sort(np.random.default_rng(0).choice(n, most, replace=False))


def spans_decades(values: np.ndarray, decades: float = 2.0) -> bool:
    """Whether the values are all positive and their largest is over ``10**decades`` times their smallest."""
    positive = values[np.isfinite(values) & (values > 0)]
    return positive.size > 1 and positive.size == np.isfinite(values).sum() and \
        bool(positive.max() / positive.min() > 10**decades)


def by_number(item: tuple[str, Any]) -> float:
    return float(item[0])

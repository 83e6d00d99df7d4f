"""Global Weighted Farthest Point Sampling (paper §3.3, Algorithm 1).

Start from the most complex clip; then, K − 1 times, take the candidate that maximises ``α·D̂ + (1 − α)·Ĉ``, where
``D̂`` is its Euclidean distance to the nearest selected clip divided by the largest such distance among the
remaining candidates, and ``Ĉ`` its complexity rank-normalised to [0, 1]. α = 1 is plain FPS from the same anchor;
α = 0 the top-K by complexity. Ties go to the lowest index.

:func:`weighted_fps_direct` is the algorithm as written: every step, ``‖x − p‖`` from the newest pick ``p`` to every
point. :func:`weighted_fps` selects the same clips, ties included: every distance it keeps is computed by the same
float64 expression (``np.linalg.norm(a − b, axis=1)`` on C-ordered rows), every score by the same
``α·(d / largest) + bias``, and points are only ever left out where a bound proves they cannot change the outcome.
It touches far fewer points a step:

* Only a point whose score can reach ``max(α, top remaining bias)`` can be picked (the farthest point scores at least
  α, the most complex at least its bias), and the largest distance must be exact, so the *candidates* are the points
  that may be the farthest or reach that score while the largest distance stays above a floor a little under it
  (:meth:`_Selection._passes`). Only they are scored.
* The *active* points, which pass the same test for a lower floor, have their distances kept exact every step by one
  float64 matrix-vector product over their own cache-sized copy of the (centred) points: it bounds ``‖x − p‖²`` with
  a proven rounding margin, and only the few points it cannot rule out get the exact norm.
* The rest are left behind. A distance only shrinks, so a stale one bounds the true one from above, and a point that
  fails the test on it fails it on the true one. When the largest distance falls below the floors, they come down,
  and the points whose stale distance passes the new active floor are brought up to date: first against the latest
  picks in their own cell (a Voronoi cell of the first picks), then against the picks they have not seen, newest
  first, each stopping as soon as it fails the test. Only those that never do become active.

All distances stay float64; the products only choose which exact norms to compute, with a margin of
``64·(D + 8)·eps·(‖x‖² + ‖p‖²)`` (centred) on the squared distances, far above their rounding error. The cost
depends on the data: on 16-dimensional normal points a step costs a few hundred points' worth of work rather than n.
``benchmarks/selection.py`` times both forms.
"""

from __future__ import annotations

import numpy as np

_EPS = float(np.finfo(np.float64).eps)
_TOL = 1.0 - 1e-9  # relative slack of the candidate test, far above the rounding of the scores it bounds
_CANDIDATE_MARGIN = 0.02  # candidates: the floor sits this fraction under the largest distance
_ACTIVE_MARGIN = 0.06  # active points: at most this fraction under it
_CELLS = 64  # cells (Voronoi cells of the first picks) that a stale point is first checked against
_CELL_PICKS = 32  # the latest picks of its cell it is checked against
_BLAS_WORK = 1 << 18  # multiply-adds per matrix product: OpenBLAS keeps a product this small on one thread
_SYNC_PICKS = 64  # picks between the checks that let a stale point stop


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
        embeddings: (n, D) finite points, any float dtype (computed in float64).
        complexity: (n,) complexity of each point (only its ranks matter).
        count: K, 1 ≤ K ≤ n.
        alpha: weight of the distance term, in [0, 1].

    Returns:
        (K,) int64 distinct row indices; the first is the most complex row. The same as
        :func:`weighted_fps_direct`'s.
    """
    points = np.ascontiguousarray(embeddings, dtype=np.float64)
    n = points.shape[0]
    if not 1 <= count <= n:
        raise ValueError(f"count must lie in [1, {n}], got {count}")
    if not 0.0 <= alpha <= 1.0:
        raise ValueError(f"alpha must lie in [0, 1], got {alpha}")
    if not np.isfinite(points).all():
        raise ValueError("embeddings must be finite")
    complexity = np.asarray(complexity, dtype=np.float64)
    bias = (1.0 - alpha) * rank_normalize(complexity)
    return _Selection(points.reshape(n, -1), bias, float(alpha), count).run(int(np.argmax(complexity)))


def weighted_fps_direct(embeddings: np.ndarray, complexity: np.ndarray, count: int,
                        alpha: float = 0.99) -> np.ndarray:
    """The same selection as :func:`weighted_fps`, written the straightforward way (``‖x − y‖`` of every point
    each step): the reference the benchmark and the tests hold the fast one to."""
    points = np.ascontiguousarray(embeddings, dtype=np.float64)  # the norm's summation order follows the layout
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


class _Selection:
    """One run of :func:`weighted_fps` (the module docstring describes the scheme).

    ``nearest[i]`` is the minimum of exact distances from point i to a set of picks that holds ``chosen[:synced[i]]``
    (so an upper bound on its distance, exact once ``synced[i]`` is the number of picks). The active points live in
    ``self.active`` (a :class:`_Working`, sorted by index), exact over all picks; the candidates ``self.cand`` are
    positions in it (so sorted by index too).

    The products work on centred coordinates ``q`` with a column of ones: ``side[s]·q[x]`` is ``q_p·q_x − (1 − c)·
    ‖q_p‖²/2`` for the s-th pick p, which exceeds ``((1 − c)·‖q_x‖² − d²)/2`` whenever ``‖x − p‖ < d`` may hold
    (c: the rounding margin).
    """

    def __init__(self, points: np.ndarray, bias: np.ndarray, alpha: float, count: int) -> None:
        n, dims = points.shape
        self.points, self.bias, self.alpha, self.count = points, bias, alpha, count
        self.chosen = np.empty(count, dtype=np.int64)
        self.remaining = np.ones(n, dtype=bool)
        self.by_bias = np.argsort(-bias, kind="stable")  # for the top remaining bias
        self.top = 0
        self.margin = 64.0 * (dims + 8) * _EPS
        centred = points - points.mean(axis=0)
        self.q = np.empty((n, dims + 1))
        self.q[:, :dims], self.q[:, dims] = centred, 1.0
        self.qn = np.einsum("ij,ij->i", centred, centred)
        self.side = np.empty((count, dims + 1))  # the picks' side of the products, in the order they were made
        self.nearest = np.empty(n)
        self.synced = np.zeros(n, dtype=np.int64)
        self.cell: np.ndarray | None = None
        self.history: list[tuple[int, float]] = []  # (picks made, largest distance) at each rebuild
        self.finished = False

    # -- the test ------------------------------------------------------------------------------------------------
    def _passes(self, distance: np.ndarray, bias: np.ndarray, floor: float) -> np.ndarray:
        """Whether a point with this distance (or any smaller one) and bias may matter while the largest distance
        stays ≥ ``floor``: it may be the farthest, or its score α·d/largest + bias may reach ``self.beta``, a lower
        bound on the best. The slack ``_TOL`` covers the rounding of both the test and the scores."""
        return (distance >= floor * _TOL) | (self.alpha * distance + bias * floor >= self.beta * floor * _TOL)

    def _top_bias(self) -> float:
        while not self.remaining[self.by_bias[self.top]]:
            self.top += 1
        return float(self.bias[self.by_bias[self.top]])

    def _record(self, step: int, pick: int) -> None:
        self.chosen[step] = pick
        self.remaining[pick], self.bias[pick] = False, -np.inf
        self.side[step, :-1] = self.q[pick, :-1]
        self.side[step, -1] = -0.5 * (1.0 - self.margin) * self.qn[pick]

    # -- the loop --------------------------------------------------------------------------------------------------
    def run(self, first: int) -> np.ndarray:
        chosen, alpha = self.chosen, self.alpha
        self._record(0, first)
        if self.count == 1:
            return chosen
        self.nearest[:] = np.linalg.norm(self.points - self.points[first], axis=1)
        self.synced[:] = 1
        self.active = _Working(self, np.empty(0, dtype=np.int64))
        self._rebuild(1)
        for step in range(1, self.count):
            if self.finished:  # every remaining distance is 0: complexity alone decides, as in the direct form
                rest = np.flatnonzero(self.remaining)
                chosen[step:] = rest[np.argsort(-self.bias[rest], kind="stable")][: self.count - step]
                break
            scores = alpha * (self.cand_d / self.largest) + self.cand_bias
            j = int(np.argmax(scores))  # the first best: the lowest index
            at = int(self.cand[j])
            pick = int(self.active.rows[at])
            self._record(step, pick)
            if step + 1 == self.count:
                break
            active = self.active
            self.cand_bias[j] = active.bias[at] = -np.inf
            active.d[at], active.limit[at] = 0.0, np.inf  # its own distance, exactly; it cannot shrink
            self._approach(active, step)
            self.cand_d = active.d[self.cand]
            self.largest = self.cand_d.max()
            if self.largest < self.cand_floor or self.largest == 0 or max(alpha, self._top_bias()) < self.beta:
                # The candidates no longer cover every point that may be picked: widen them from the active points,
                # or, when those no longer cover them either, rebuild both.
                widest = float(active.d.max())
                if widest < self.act_floor or widest == 0 or max(alpha, self._top_bias()) < self.beta:
                    self._rebuild(step + 1)
                else:
                    self._select(widest)
        return chosen

    def _approach(self, work: _Working, step: int) -> None:
        """Lower the distances in ``work`` to those from the pick ``chosen[step]`` where it is nearer: one product
        bounds them all, the exact norm settles the few it cannot rule out."""
        np.dot(self.side[step], work.q, out=work.product)
        np.greater(work.product, work.limit, out=work.closer)
        hit = work.closer.nonzero()[0]
        if hit.size:
            rows = work.rows[hit]
            exact = np.linalg.norm(self.points[rows] - self.points[self.chosen[step]], axis=1)
            shrunk = np.minimum(work.d[hit], exact)
            work.d[hit] = shrunk
            work.limit[hit] = 0.5 * ((1.0 - self.margin) * self.qn[rows] - shrunk * shrunk)

    # -- refreshing the sets ---------------------------------------------------------------------------------------
    def _rebuild(self, made: int) -> None:
        """New floors from the largest distance, the stale points that may pass them brought up to date, and the
        active and candidate sets drawn again. ``made``: the number of picks so far."""
        nearest, synced, remaining, bias = self.nearest, self.synced, self.remaining, self.bias
        nearest[self.active.rows], synced[self.active.rows] = self.active.d, made
        fresh = synced == made
        largest = float(np.max(nearest[fresh & remaining], initial=0.0))
        # A lower bound on the best score: the farthest point scores at least α, the most complex its bias.
        self.beta = max(self.alpha, self._top_bias() - _CANDIDATE_MARGIN * (1.0 - self.alpha))
        margin = self._margin(made, largest)
        floor = largest * (1.0 - margin)
        stale = np.flatnonzero(remaining & ~fresh)
        band = stale[self._passes(nearest[stale], bias[stale], floor)]
        if band.size and made >= _CELLS:
            band = self._certify(band, made, floor)
        if band.size:
            self._sync(band, made, floor)
            caught = band[synced[band] == made]
            if caught.size:
                largest = max(largest, float(nearest[caught].max()))
        if largest == 0:  # the floor was 0, so every remaining point is up to date, and at distance 0
            self.finished = True
            return
        # The points still stale failed the test for the floor just used, so cannot matter while the largest
        # distance stays above this one, no lower.
        self.act_floor = floor = largest * (1.0 - margin)
        live = np.flatnonzero(remaining & (synced == made))
        self.active = _Working(self, live[self._passes(nearest[live], bias[live], floor)])
        self._select(largest)

    def _margin(self, made: int, largest: float) -> float:
        """How far under the largest distance the active floor goes: ``_ACTIVE_MARGIN``, or less when the decay of
        the largest distance so far (as a power of the number of picks) says it will not fall that far by the end.
        Only the speed depends on it."""
        margin = _ACTIVE_MARGIN
        if self.history and largest > 0:
            before, was = self.history[-1]
            if was > largest and made > before:
                power = np.log(was / largest) / np.log(made / before)
                margin = min(margin, 1.5 * (1.0 - (made / self.count) ** power) + 0.01)
        self.history.append((made, largest))
        return margin

    def _select(self, largest: float) -> None:
        """The candidates among the active points, for the (exact) largest distance ``largest`` > 0."""
        active = self.active
        self.largest = largest
        self.cand_floor = floor = max(self.act_floor, largest * (1.0 - _CANDIDATE_MARGIN))
        self.cand = np.flatnonzero(self._passes(active.d, active.bias, floor))
        self.cand_d, self.cand_bias = active.d[self.cand], active.bias[self.cand]

    def _certify(self, band: np.ndarray, made: int, floor: float) -> np.ndarray:
        """Lower ``nearest`` of the points ``band`` with the latest ``_CELL_PICKS`` picks in each one's cell (a pick
        near a point mostly shares its cell); returns those that still pass the test for ``floor``, sorted."""
        q, qn, nearest, margin = self.q, self.qn, self.nearest, self.margin
        if self.cell is None:
            self.cell = self._nearest_of(self.chosen[:_CELLS])
        cells = self.cell[band]
        order = np.argsort(cells, kind="stable")
        band, cells = band[order], cells[order]
        starts = np.flatnonzero(np.r_[True, cells[1:] != cells[:-1]])
        made_cells = self.cell[self.chosen[:made]]
        by_cell = np.argsort(made_cells, kind="stable")  # the picks of each cell, in the order they were made
        bounds = np.searchsorted(made_cells[by_cell], np.arange(_CELLS + 1))
        for begin, end in zip(starts, np.r_[starts[1:], band.size]):
            c = int(cells[begin])
            steps = by_cell[max(bounds[c], bounds[c + 1] - _CELL_PICKS):bounds[c + 1]]
            side, picks = self.side[steps], self.chosen[steps]
            spread = 2.0 * float(qn[picks].max())
            per = max(1, _BLAS_WORK // side.size)
            for lo in range(begin, end, per):
                part = band[lo:min(end, lo + per)]
                product = side @ q[part].T  # (picks, points)
                best = product.max(axis=0)
                distance = nearest[part]
                hit = np.flatnonzero(best > 0.5 * ((1.0 - margin) * qn[part] - distance * distance))
                if hit.size:
                    # The pick nearest in exact arithmetic has a product within the rounding margin of the best.
                    near = product[:, hit] >= best[hit] - margin * (qn[part[hit]] + spread)
                    col, row = np.nonzero(near.T)  # by point
                    exact = np.linalg.norm(self.points[part[hit[col]]] - self.points[picks[row]], axis=1)
                    first = np.flatnonzero(np.r_[True, col[1:] != col[:-1]])
                    target = part[hit[col[first]]]
                    nearest[target] = np.minimum(nearest[target], np.minimum.reduceat(exact, first))
        return np.sort(band[self._passes(nearest[band], self.bias[band], floor)])

    def _nearest_of(self, centres: np.ndarray) -> np.ndarray:
        """(n,) for each point the position in ``centres`` (rows) of its nearest, near enough: only the speed
        depends on it."""
        side = self.q[centres, :-1]
        half = 0.5 * self.qn[centres]
        per = max(1, _BLAS_WORK // side.size)
        cell = np.empty(self.q.shape[0], dtype=np.int64)
        for lo in range(0, cell.size, per):
            cell[lo:lo + per] = np.argmax(self.q[lo:lo + per, :-1] @ side.T - half, axis=1)
        return cell

    def _sync(self, band: np.ndarray, made: int, floor: float) -> None:
        """Lower ``nearest`` of the points ``band`` with the picks each has not seen, newest first (the picks near a
        point that lags are mostly recent ones), one matrix-vector product a pick over their working copy. Every
        ``_SYNC_PICKS`` picks, a point that now fails the test for ``floor`` may stop (its ``nearest`` is lower and
        still exact over ``chosen[:synced]``); one that has seen every pick is exact (``synced`` = ``made``)."""
        nearest, synced = self.nearest, self.synced
        work = _Working(self, band)
        step, oldest = made, int(work.since.min())
        while work.rows.size:
            step -= 1
            self._approach(work, step)
            if (made - step) % _SYNC_PICKS and step > oldest:
                continue
            done = work.since >= step
            stop = done | ~self._passes(work.d, work.bias, floor)
            # Going on with a point that could stop only costs time: shrink the copy once a quarter can go.
            if 4 * np.count_nonzero(stop) >= stop.size:
                nearest[work.rows[stop]] = work.d[stop]
                synced[work.rows[done]] = made
                work.keep(~stop)
                if work.rows.size:
                    oldest = int(work.since.min())


class _Working:
    """Points kept up to date pick by pick: their indices, centred coordinates (dimension-major, contiguous, for the
    products), distances, the limits the products must exceed, biases, and the picks their distances had seen."""

    def __init__(self, selection: _Selection, rows: np.ndarray) -> None:
        self.rows = rows
        self.since = selection.synced[rows]
        self.q = np.ascontiguousarray(selection.q[rows].T)
        self.d = selection.nearest[rows]
        self.limit = 0.5 * ((1.0 - selection.margin) * selection.qn[rows] - self.d * self.d)
        self.bias = selection.bias[rows]
        self._buffers()

    def _buffers(self) -> None:
        self.product = np.empty(self.rows.size)
        self.closer = np.empty(self.rows.size, dtype=bool)

    def keep(self, which: np.ndarray) -> None:
        self.rows, self.since, self.d = self.rows[which], self.since[which], self.d[which]
        self.limit, self.bias = self.limit[which], self.bias[which]
        self.q = np.ascontiguousarray(self.q[:, which])
        self._buffers()

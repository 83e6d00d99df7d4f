"""Weight calibration of the physical score (paper §4.5) and the physical-score slicing of §4.4, as far as they go
without training policies.

The paper calibrates in three steps:

1. **Sensitivity.** For each penalty term alone, keep the best 90 % of the clips by that term, train a policy, and
   compare it with one trained on all clips. A term whose filtering helps is *toxic* (floating, foot sliding), one
   whose filtering hurts is *friendly* (velocity, self-collision: violent motions are worth learning from), one with
   little effect is *neutral* (penetration, jerk). :func:`sensitivity_subsets` makes those subsets as selections;
   training them is a tracker's job, and :data:`ROLES` holds the paper's outcome.
2. **Boundary.** ``Boundary_i``, "the maximum acceptable value" of term i. The paper does not say how it was read off;
   here it is a percentile (95th by default) of the term over the clips that passed the hard constraints, or over
   every window of those clips (``per="window"``, below).
3. **Weight.** ``w_i = factor(role_i) / Boundary_i``, so a clip at a toxic term's boundary loses 10 points, enough on
   its own to fall below ``S_phy = 90`` (the appendix's argument for that threshold).

The paper states ``w_i = 10 / Boundary_i``, but its table (Value = Boundary) follows that for the toxic terms only:
floating 24.19 = 10 / 0.4133 and foot sliding 1.70 = 10 / 5.8716. Jerk 0.28 ≈ 1 / 3.60, velocity 44.22 ≈ 1 / 0.0226
and self-collision 0.17 ≈ 1 / 5.83 follow ``1 / Boundary``, a tenth of the penalty, which is the "lighter" weight
its text asks for; so :data:`ROLE_FACTORS` gives toxic terms 10 and the others 1. Penetration, 216.62 ≈ 10.8 / 0.050,
fits neither rule and is the table's one exception; calibration gives it ``1 / Boundary`` like the other neutral
term, and the shipped default stays the table's value.

A term's stored column is a clip-wide value (mostly a mean over the frames), and over a long clip a mean dilutes a
bad stretch: 20 s of hovering in a 261 s walk barely moves the clip's floating. ``per="window"`` takes each term's
distribution over the windows the physics scorer also scores (4 s every 1 s by default, :meth:`PhysicsScorer.windows`)
instead, pooled over every valid clip, by replaying those clips; a boundary then says how much of an artifact one
window may hold.

§4.4 sorts the clips by ``S_phy`` within clusters of similar motion (so each slice keeps the corpus's mix of
motions) and trains one policy per 10 % rank slice; :func:`score_slices` makes the slices, and
:func:`clip_descriptors` with :func:`limmt.stages.select.kmeans.kmeans` gives clusters when no motion embedding
exists yet.

:func:`calibrate_store` does all of it for ``limmt analyze calibrate``: the calibration, and the sensitivity subsets
and slices written as selections.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.jsonable import jsonable
from limmt.stages.score.physics import COLUMN_PREFIX, PhysicsScorer, registered_terms
from limmt.stages.select.kmeans import kmeans

ROLES: dict[str, str] = {
    "floating": "toxic",
    "foot_sliding": "toxic",
    "penetration": "neutral",
    "jerk": "neutral",
    "velocity": "friendly",
    "self_collision": "friendly",
}
"""Each term's role from the paper's sensitivity analysis (Table "Calibrated Weights"); other terms are neutral."""

ROLE_FACTORS: dict[str, float] = {"toxic": 10.0, "neutral": 1.0, "friendly": 1.0}
"""S_phy points a clip loses at a term's boundary, by role: ``w = factor / boundary`` (see the module docstring)."""

PERCENTILES = (50, 75, 90, 95, 99)
"""The percentiles reported per term, besides the one used as the boundary."""

VERSION = "1"
"""Version of the ``calibrate`` producer stamped on the selections written here."""

NOISE_SHARE = 1e-6
"""Term values under this share of the term's largest value count as zero."""

KEEP_SHARE = 0.9
"""Share of the valid clips each sensitivity subset keeps (the paper's "top 90 % by each metric")."""

PER = ("clip", "window")
"""What a term's distribution is taken over: the valid clips (their stored values) or every window of them."""


@dataclass(frozen=True)
class TermCalibration:
    """One penalty term's distribution over the valid clips (or their windows) and the weight calibrated from it.

    Attributes:
        name: the term, as in ``scores/physics/<name>``.
        unit: the term's unit ("" when no loaded plugin registers the term).
        role: toxic, neutral or friendly.
        count: valid clips (per window: windows of valid clips) with a finite value of the term.
        nonzero_share: share (0-1) of those with a value other than 0.
        percentiles: ``{"p50": ..., "p75": ..., "p90": ..., "p95": ..., "p99": ...}`` in the term's unit (NaN when
            ``count`` is 0, as are ``max`` and ``boundary``).
        max: the largest value, in the term's unit.
        boundary: the calibration percentile of the term, in its unit.
        factor: S_phy points lost at the boundary (the role's factor).
        weight: ``factor / boundary`` in points per unit, or None when the boundary is not positive.
        default_weight: the term's shipped default weight (None when the term is not registered).
        note: why there is no weight, else "".
    """

    name: str
    unit: str
    role: str
    count: int
    nonzero_share: float
    percentiles: dict[str, float]
    max: float
    boundary: float
    factor: float
    weight: float | None
    default_weight: float | None
    note: str


@dataclass(frozen=True)
class Calibration:
    """The calibration of every physics penalty term of one store.

    Attributes:
        store: the store's path.
        clips: clips in the store.
        valid: clips that were scored and passed the hard constraints.
        per: ``clip``: the population calibrated on is the valid clips (their stored term values); ``window``: every
            window of every valid clip.
        windows: windows in the population per window; None per clip.
        percentile: the percentile taken as each term's boundary.
        terms: the per-term results, by term name (sorted).
    """

    store: str
    clips: int
    valid: int
    per: Literal["clip", "window"]
    windows: int | None
    percentile: float
    terms: dict[str, TermCalibration]

    def population(self) -> str:
        """What the distributions were taken over, e.g. ``1,234 valid clips`` or ``56,789 windows of 1,234 valid
        clips``."""
        clips = f"{self.valid:,} valid clips"
        return clips if self.windows is None else f"{self.windows:,} windows of {clips}"

    def weights_block(self) -> str:
        """A spec fragment to paste: ``score: {type: physics, terms: {<term>: {weight: w}}}`` as block YAML, each
        term commented with how its weight came about. A term without a calibrated weight keeps its default."""
        factors = sorted({(term.role, term.factor) for term in self.terms.values()})
        lines = [
            f"# physics weights calibrated from {self.population()} of {self.store}:",
            f"# weight = factor / p{self.percentile:g} of the term, factor "
            + ", ".join(f"{role} {factor:g}" for role, factor in factors),
            "score:",
            "  type: physics",
            "  terms:",
        ]
        for term in self.terms.values():
            unit = f" {term.unit}" if term.unit else ""
            if term.weight is not None:
                lines.append(f"    {term.name}: {{weight: {_calibrated(term.weight)}}}  # {term.role}: "
                             f"{term.factor:g} / {term.boundary:.4g}{unit}")
            elif term.default_weight is not None:
                lines.append(f"    {term.name}: {{weight: {_exact(term.default_weight)}}}  # default: {term.note}")
            else:  # not a registered term: a spec could not set it anyway
                lines.append(f"    # {term.name}: no weight ({term.note}; no loaded plugin registers the term)")
        return "\n".join(lines) + "\n"

    def to_dict(self) -> dict[str, Any]:
        """Everything as JSON-ready values (NaN as None), for ``--json``."""
        return jsonable(dataclasses.asdict(self))


def calibrate(corpus: Corpus, *, percentile: float = 95.0, roles: Mapping[str, str] | None = None,
              factors: Mapping[str, float] | None = None,
              column_roles: Mapping[str, str] = PhysicsScorer.roles, per: Literal["clip", "window"] = "clip",
              scorer: PhysicsScorer | None = None,
              on_clip: Callable[[int, int], None] | None = None) -> Calibration:
    """Calibrate each physics penalty term's weight from its distribution over the valid scored clips, or over
    every window of them.

    Per clip, a term's population is its stored column over the valid clips. Per window, it is the term's value over
    every window of every valid clip, pooled, from replaying each valid clip with ``scorer``
    (:meth:`PhysicsScorer.windows`). Windows of one clip overlap (4 s every 1 s by default), so the pool weighs each
    frame up to length/stride (4) times, roughly uniformly except near a clip's ends, whose frames are in fewer
    windows; and a clip weighs by its duration, where per clip every clip weighs the same.

    Args:
        corpus: a store scored by the physics scorer (``limmt score``).
        percentile: the percentile (0-100] of each term taken as its boundary.
        roles: term → role, overriding :data:`ROLES` for the terms given.
        factors: role → points lost at the boundary, overriding :data:`ROLE_FACTORS` for the roles given.
        column_roles: the scorer's column roles; its ``valid`` column (else ``keep``) says which clips count.
        per: ``clip`` or ``window``, what each term's distribution is taken over (see :data:`PER`).
        scorer: per window, the physics scorer whose windows and terms to replay with, best the one the store was
            scored with (:func:`limmt.stages.score.scorer.stored_scorer`); default: the paper's settings for the
            store's robot. Unused per clip.
        on_clip: per window, called as ``on_clip(valid clips replayed, valid clips)`` before the first and after each.

    Raises:
        LimmtError: the store has no physics scores, no clip passed the hard constraints, ``per`` is neither choice,
            or a role or factor is unusable.
    """
    if not 0 < percentile <= 100:
        raise LimmtError(f"percentile must lie in (0, 100], got {percentile:g}")
    if per not in PER:
        raise UnknownChoiceError("per", per, PER)
    roles = {**ROLES, **(roles or {})}
    factors = {**ROLE_FACTORS, **(factors or {})}
    for role, factor in factors.items():
        if not factor > 0:
            raise LimmtError(f"role {role!r}: its factor must be positive, got {factor:g}")
    terms, valid = _scores(corpus, column_roles)
    if not valid.any():
        raise LimmtError(f"{corpus.path}: no scored clip passed the hard constraints; nothing to calibrate on")
    windows = None
    if per == "window":
        population, windows = _window_values(corpus, np.flatnonzero(valid),
                                             scorer or PhysicsScorer(robot=corpus.robot), on_clip)
    else:
        population = {name: values[valid] for name, values in terms.items()}
    known = registered_terms()
    rows = {}
    for name, values in population.items():
        role = roles.get(name, "neutral")
        if role not in factors:
            raise UnknownChoiceError(f"role of term {name!r}", role, factors)
        term_class = known.get(name)
        default = term_class.Config.model_fields["weight"].default if term_class is not None else None
        rows[name] = _term_row(name, values[np.isfinite(values)], percentile, role, factors[role],
                               term_class.unit if term_class is not None else "", default, per)
    return Calibration(str(corpus.path), corpus.n_clips, int(valid.sum()), per=per, windows=windows,
                       percentile=float(percentile), terms=rows)


def sensitivity_subsets(corpus: Corpus, *, keep_share: float = KEEP_SHARE,
                        column_roles: Mapping[str, str] = PhysicsScorer.roles) -> dict[str, np.ndarray]:
    """For each term alone, the valid clips with its lowest values: the paper's "top 90 % by each metric" subsets.

    Of the n valid clips with a finite value of the term, the ``round(keep_share · n)`` lowest are kept, ties going
    to the lower clip index.

    Returns:
        ``calib-<term>-best<keep_share·100>`` (e.g. ``calib-floating-best90``) → sorted clip indices, (M,) int64.
    """
    if not 0 < keep_share <= 1:
        raise LimmtError(f"keep_share must lie in (0, 1], got {keep_share:g}")
    terms, valid = _scores(corpus, column_roles)
    subsets = {}
    for name, values in terms.items():
        candidates = np.flatnonzero(valid & np.isfinite(values))
        # A stable sort of indices already in ascending order breaks ties by clip index.
        ranked = candidates[np.argsort(values[candidates], kind="stable")]
        subsets[f"calib-{name}-best{keep_share * 100:g}"] = np.sort(ranked[: round(keep_share * len(candidates))])
    return subsets


def score_slices(corpus: Corpus, clusters: np.ndarray, *, bins: int = 10,
                 column_roles: Mapping[str, str] = PhysicsScorer.roles) -> dict[str, np.ndarray]:
    """The §4.4 slices: rank each cluster's scored clips by S_phy, best first, cut every ranking into ``bins``
    equal rank bins, and gather bin b of every cluster into slice b.

    A cluster of n clips puts the clip of rank r (0 = highest S_phy, ties to the lower clip index) into bin
    ``floor(r · bins / n)``, so its bins differ in size by at most one and each slice holds about 1/bins of every
    cluster. Clips without a finite S_phy (never scored, or scoring failed) are in no slice; every other clip is in
    exactly one.

    Args:
        corpus: a scored store.
        clusters: (N,) integer cluster label of every clip, e.g. from :func:`limmt.stages.select.kmeans.kmeans`.
        bins: number of slices.
        column_roles: the scorer's column roles; clips are ranked by its ``score`` column (S_phy for physics).

    Returns:
        ``sphy-slice-00-10``, ``sphy-slice-10-20``, ..., ``sphy-slice-90-100`` (for 10 bins; 00-10 holds the highest
        scores) → sorted clip indices, (M,) int64.
    """
    clusters = np.asarray(clusters)
    if clusters.shape != (corpus.n_clips,) or clusters.dtype.kind not in "iu":
        raise LimmtError(f"clusters must be ({corpus.n_clips},) integers, one label per clip; got {clusters.shape} "
                         f"{clusters.dtype}")
    if bins < 1:
        raise LimmtError(f"bins must be at least 1, got {bins}")
    if "score" not in column_roles:
        raise LimmtError(f"the scorer declares no 'score' column to slice by (its roles: {', '.join(column_roles)})")
    s_phy = _require(corpus, column_roles["score"], np.nan)
    scored = np.flatnonzero(np.isfinite(s_phy))
    groups = clusters[scored]
    order = np.lexsort((scored, -s_phy[scored], groups))  # by cluster, then S_phy descending, then clip index
    ranked, ranked_groups = scored[order], groups[order]
    _, starts, sizes = np.unique(ranked_groups, return_index=True, return_counts=True)
    cluster = np.repeat(np.arange(len(starts)), sizes)
    rank = np.arange(len(ranked)) - starts[cluster]
    slice_of = rank * bins // sizes[cluster]
    return {f"sphy-slice-{_percent(100 * b / bins)}-{_percent(100 * (b + 1) / bins)}": np.sort(ranked[slice_of == b])
            for b in range(bins)}


def clip_descriptors(corpus: Corpus) -> np.ndarray:
    """A cheap motion descriptor per clip, to cluster by when no motion embedding exists yet.

    Per clip: the mean and standard deviation over frames of each joint position (rad) and of each joint speed
    (|finite difference| × the clip's fps, rad/s; 0 for a one-frame clip); then every dimension is standardised
    over the corpus (zero mean, unit standard deviation; a dimension that is constant over the corpus is 0).

    Returns:
        (N, 4·ndof) float64: ``[mean q, std q, mean |q̇|, std |q̇|]`` per clip, standardised.
    """
    ndof = corpus.frames.shape[1] - 7
    rows = np.zeros((corpus.n_clips, 4 * ndof))
    for i, clip in enumerate(corpus.iter_clips()):
        joints = clip.qpos[:, 7:].astype(np.float64)
        speed = np.abs(np.diff(joints, axis=0)) * clip.fps
        rows[i, : 2 * ndof] = np.concatenate([joints.mean(axis=0), joints.std(axis=0)])
        if len(speed):
            rows[i, 2 * ndof :] = np.concatenate([speed.mean(axis=0), speed.std(axis=0)])
    if not len(rows):
        return rows
    mean, std = rows.mean(axis=0), rows.std(axis=0)
    # A constant dimension has a std of rounding noise, not 0; dividing by it would blow the noise up.
    return (rows - mean) / np.where(std > 1e-9, std, 1.0)


def write_selections(corpus: Corpus, subsets: Mapping[str, np.ndarray], config: dict[str, Any]) -> None:
    """Store ``subsets`` (name → clip indices) as named selections made by the ``calibrate`` producer, with
    ``config`` (what made them, e.g. ``{"keep_share": 0.9}``) recorded in its stamp."""
    producer = Producer(name="calibrate", version=VERSION, config=config)
    with corpus.hold():
        for name, indices in subsets.items():
            corpus.write_selection(name, indices, producer)


@dataclass(frozen=True)
class CalibrationRun:
    """What :func:`calibrate_store` did: the calibration, and the selections it wrote (name to clip count; empty
    when it wrote none)."""

    calibration: Calibration
    selections: dict[str, int]

    def to_dict(self) -> dict[str, Any]:
        """The calibration's :meth:`~Calibration.to_dict`, its ``weights_block`` and the ``selections`` written, as
        ``limmt analyze calibrate --json`` prints them."""
        return {**self.calibration.to_dict(), "weights_block": self.calibration.weights_block(),
                "selections": self.selections}


def calibrate_store(corpus: Corpus, *, percentile: float = 95.0, roles: Mapping[str, str] | None = None,
                    column_roles: Mapping[str, str] = PhysicsScorer.roles, per: Literal["clip", "window"] = "clip",
                    scorer: PhysicsScorer | None = None, on_clip: Callable[[int, int], None] | None = None,
                    selections: bool = True, clusters: int = 20,
                    cluster_column: str | None = None) -> CalibrationRun:
    """Calibrate the physics weights of ``corpus`` (:func:`calibrate`) and, with ``selections`` (the store open for
    writing), write the sensitivity subsets (:func:`sensitivity_subsets`) and the S_phy slices within clusters of
    similar motion (:func:`score_slices`) as selections made by the ``calibrate`` producer.

    Args:
        percentile, roles, column_roles, per, scorer, on_clip: as for :func:`calibrate`; ``column_roles`` also for
            the subsets and slices, which are per clip whatever ``per``.
        clusters: how many k-means clusters to slice within (at most one per clip).
        cluster_column: an (N,) or (N, D) column to cluster by, e.g. ``embeddings/pae``; None: the joint position and
            speed statistics of :func:`clip_descriptors`.

    Raises:
        LimmtError: as :func:`calibrate` does, or for a ``cluster_column`` the store does not have.
    """
    calibration = calibrate(corpus, percentile=percentile, roles=roles, column_roles=column_roles, per=per,
                            scorer=scorer, on_clip=on_clip)
    if not selections:
        return CalibrationRun(calibration, {})
    features = corpus.read_column(cluster_column) if cluster_column else clip_descriptors(corpus)
    if features.ndim == 1:
        features = features[:, None]
    labels, _ = kmeans(np.asarray(features, dtype=np.float64), min(clusters, corpus.n_clips))
    subsets = {**sensitivity_subsets(corpus, keep_share=KEEP_SHARE, column_roles=column_roles),
               **score_slices(corpus, labels, column_roles=column_roles)}
    write_selections(corpus, subsets, {"percentile": percentile, "keep_share": KEEP_SHARE, "clusters": clusters,
                                       "clusters_from": cluster_column or "joint statistics"})
    return CalibrationRun(calibration, {name: int(indices.size) for name, indices in subsets.items()})


# --------------------------------------------------------------------------------------------------- helpers


def _scores(corpus: Corpus, column_roles: Mapping[str, str]) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every physics term column, by term name, (N,) float64 each, and the (N,) bool ``valid`` mask (the scorer's
    ``valid`` column, else its ``keep``)."""
    not_terms = set(column_roles.values())
    names = [info.path[len(COLUMN_PREFIX):] for info in corpus.columns()
             if info.path.startswith(COLUMN_PREFIX) and len(info.shape) == 1 and info.dtype.startswith("float")
             and info.path not in not_terms]
    names = [name for name in names if "/" not in name]
    if not names:
        raise LimmtError(f"{corpus.path} has no physics scores (scores/physics/<term>); run `limmt score "
                         f"{corpus.path}` first")
    terms = {name: _require(corpus, COLUMN_PREFIX + name, np.nan).astype(np.float64) for name in names}
    return terms, _require(corpus, column_roles.get("valid", column_roles["keep"]), False).astype(bool)


def _window_values(corpus: Corpus, clips: np.ndarray, scorer: PhysicsScorer,
                   on_clip: Callable[[int, int], None] | None) -> tuple[dict[str, np.ndarray], int]:
    """Every term of ``scorer`` over every window of the clips ``clips`` ((M,) indices), pooled: term name (sorted)
    → (n,) float64 in the term's unit, and the number of windows n."""
    pooled: dict[str, list[np.ndarray]] = {term.name: [] for term in scorer.terms}
    count = 0
    if on_clip is not None:
        on_clip(0, len(clips))
    for done, clip in enumerate(corpus.iter_clips(clips), start=1):
        windows = scorer.windows(clip)
        for name, values in windows.values.items():
            pooled[name].append(values)
        count += len(windows.starts)
        if on_clip is not None:
            on_clip(done, len(clips))
    return {name: np.concatenate(pooled[name]).astype(np.float64) for name in sorted(pooled)}, count


def _require(corpus: Corpus, path: str, fill: float | bool) -> np.ndarray:
    """Column ``path`` as (N,); clips appended after it was written get ``fill`` (they are not scored yet)."""
    try:
        values = corpus.read_column(path)
    except LimmtError:
        raise LimmtError(f"{corpus.path} has no column {path}; run `limmt score {corpus.path}` first") from None
    if len(values) < corpus.n_clips:
        values = np.concatenate([values, np.full(corpus.n_clips - len(values), fill, dtype=values.dtype)])
    return values


def _term_row(name: str, values: np.ndarray, percentile: float, role: str, factor: float, unit: str,
              default: float | None, per: str) -> TermCalibration:
    """The distribution and calibrated weight of one term from its (n,) finite values over the valid clips, or their
    windows (``per``: clip or window, as the notes say)."""
    if not len(values):
        nan = math.nan
        return TermCalibration(name, unit, role, 0, nan, {f"p{p}": nan for p in PERCENTILES}, nan, nan, factor, None,
                               default, f"no valid {per} has a value: keep the default weight")
    # Values a millionth of the largest are rounding noise of a clean clip (a sole 1e-8 m into the floor), not a
    # small artifact: they count as zero, or a percentile of them would make an absurd weight.
    noise = NOISE_SHARE * float(np.abs(values).max())
    nonzero = float(np.count_nonzero(np.abs(values) > noise) / len(values))
    boundary = float(np.percentile(values, percentile))
    weight: float | None = None
    note = ""
    if boundary > noise:
        weight = factor / boundary
    else:  # most clips are free of this artifact, so the percentile cannot tell what an acceptable amount is
        note = f"zero on {100 * (1 - nonzero):.1f} % of {per}s: keep the default weight"
    return TermCalibration(name, unit, role, len(values), nonzero,
                           {f"p{p}": float(np.percentile(values, p)) for p in PERCENTILES}, float(values.max()),
                           boundary, factor, weight, default, note)


def _calibrated(weight: float) -> str:
    """A calibrated weight to 4 significant digits (a percentile is no more precise), always with a decimal point
    so YAML reads it as a float."""
    return np.format_float_positional(weight, precision=4, fractional=False, trim="0")


def _exact(weight: float) -> str:
    """A default weight exactly as shipped, with a decimal point."""
    return np.format_float_positional(weight, trim="0")


def _percent(value: float) -> str:
    """A slice edge in percent: two digits when whole (``00``, ``10``, ``100``), else up to 4 significant."""
    return f"{value:02.0f}" if value == round(value) else f"{value:.4g}"

"""The sampler interface (Stage III): choose a subset of the candidate clips from their embeddings, complexity and
score.

Candidates (``candidates``) are the clips Stage I kept (the scorer's ``keep`` column: GQS), or every valid clip (its
``valid`` column, every clip when it has none: the filter ablated), or every clip (``all``: no Stage I, as the
raw-data baselines); of those, only the clips of one split (``split``, train by default, so that a held-out test clip
is never chosen) that an exclusion list does not name (``exclude``, :mod:`limmt.stages.select.exclusion`). A sampler
declares what it ``uses`` of the embedding, the complexity (computed here, see :mod:`limmt.stages.select.complexity`)
and the scorer's ``score``, and gets only those. How many to choose is ``count``, or ``ratio`` of the candidates, or
``ratio: auto`` (Adaptive Ratio Selection, :mod:`limmt.stages.select.ars`). A plugin registers a ``Sampler``
subclass from a ``register_samplers`` hook; :func:`select_clips` runs it and writes ``selections/<name>``, and
:func:`selection_summary` compares the chosen clips with the candidates.
"""

from __future__ import annotations

import dataclasses
from abc import ABC, abstractmethod
from collections import Counter
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from limmt.errors import LimmtError, PluginError
from limmt.formats.producer import Producer
from limmt.plugins.registry import Registry
from limmt.stages.select.ars import AdaptiveRatio, adaptive_ratio, small_sample
from limmt.stages.select.complexity import COMPLEXITY_COLUMN, DEFAULT_ACCELERATION_WEIGHT, corpus_complexity
from limmt.stages.select.exclusion import Exclusion, ExclusionMatch, match_exclusion

if TYPE_CHECKING:  # the store is only handed in; importing Zarr would slow down reading a spec
    from limmt.formats.corpus import Corpus

DEFAULT_RATIO = 0.1
INPUTS = ("embedding", "complexity", "score")
"""What a sampler can use of a candidate."""
SUMMARY_PERCENTILES = {"p10": 10, "p50": 50, "p90": 90}
"""The percentiles of complexity and score that :func:`selection_summary` gives of the chosen clips and of the
candidates."""


class SamplerConfig(BaseModel):
    """Settings every sampler has."""

    model_config = ConfigDict(extra="forbid")

    embedding: str | None = Field(None, description="the embedder whose column embeddings/<embedding> to use "
                                                     "(default: the spec's embedder; on the command line, the "
                                                     "store's only embedding)")
    ratio: float | Literal["auto"] | None = Field(
        None, description="share of the candidates to choose (0-1], or auto (Adaptive Ratio Selection); default 0.1 "
                          "when count is not given either")
    count: int | None = Field(None, ge=1, description="how many clips to choose, instead of a ratio")
    candidates: Literal["kept", "valid", "all"] = Field(
        "kept", description="choose among: kept, the clips Stage I kept (GQS); valid, those that passed its hard "
                            "constraints (the filter ablated); all, every clip (no Stage I needed)")
    split: str | None = Field("train", description="choose only clips of this split (clips/split), so that no "
                                                   "held-out clip is chosen; null: any split")
    exclude: Exclusion | None = Field(
        None, description="clips not to choose, {names_file: FILE}: a text file (one name per line, # comments), a "
                          "YAML list (.yaml/.yml) or a pickle (.pkl/.pickle: a list or set of names, or a dict keyed "
                          "by them, as PHC's AMASS list) of sequence names, matched to a clip's name, file stem or "
                          "trailing file path (CMU/01/01_01_poses), case, extension, _poses and PHC's 0- aside")
    complexity_lambda: float = Field(DEFAULT_ACCELERATION_WEIGHT, ge=0,
                                     description="s²: weight λ of ‖q̈‖² in the complexity mean_t(‖q̇‖² + λ‖q̈‖²)")
    standardize: bool = Field(True, description="give every embedding dimension unit variance over the candidates "
                                                "first (PAE amplitudes are in latent units, frequencies in Hz)")
    ars_c: float = Field(0.5, gt=0, description="c of ratio: auto, r* = c·EDR²")
    ars_variance: float = Field(0.95, gt=0, le=1, description="variance share whose components make d_eff")

    @model_validator(mode="after")
    def _one_size(self) -> SamplerConfig:
        if self.ratio is not None and self.count is not None:
            raise ValueError("give ratio or count, not both")
        if isinstance(self.ratio, float) and not 0 < self.ratio <= 1:
            raise ValueError(f"ratio must lie in (0, 1] or be auto, got {self.ratio:g}")
        return self


@dataclass(frozen=True)
class Candidates:
    """What a sampler chooses from: n clips, with what it ``uses`` of them (None for the rest).

    Attributes:
        clips: (n,) sorted clip indices into the store.
        embeddings: (n, D) float64, standardised when the config says so.
        complexity: (n,) float64 motion complexity, rad²/s².
        score: (n,) float64, the scorer's ``score`` column (S_phy for physics), larger is better.
        exclusion: how the config's exclusion list met the store (None without one).
    """

    clips: np.ndarray
    embeddings: np.ndarray | None = None
    complexity: np.ndarray | None = None
    score: np.ndarray | None = None
    exclusion: ExclusionMatch | None = None


class Sampler(ABC):
    """Chooses clips. Subclasses set ``name``, ``version``, ``description`` and a ``Config`` subclassing
    ``SamplerConfig``."""

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    description: ClassVar[str] = ""
    Config: ClassVar[type[SamplerConfig]] = SamplerConfig
    sized: ClassVar[bool] = True
    """False for a sampler that takes every candidate whatever the ratio (``all``)."""
    uses: ClassVar[frozenset[str]] = frozenset({"embedding", "complexity"})
    """What :meth:`choose` reads of the candidates (of ``INPUTS``); the rest are not computed and stay None."""

    @classmethod
    def check_contract(cls) -> None:
        """Called when the sampler is registered: ``uses`` names only known inputs."""
        unknown = set(cls.uses) - set(INPUTS)
        if unknown:
            raise PluginError(f"sampler {cls.name!r} uses unknown inputs {sorted(unknown)}; the inputs are: "
                              f"{', '.join(INPUTS)}")

    def needs(self) -> frozenset[str]:
        """What this sampler, with its config, needs computed (see :func:`inputs_needed`)."""
        return inputs_needed(type(self), self.config)

    def __init__(self, config: SamplerConfig | None = None) -> None:
        self.config = config if config is not None else self.Config()

    @abstractmethod
    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        """``count`` distinct positions into the candidates (any order)."""


def inputs_needed(sampler: type, config: BaseModel) -> frozenset[str]:
    """What a sampler class with ``config`` needs computed: its ``uses`` (all inputs for a class that declares none),
    and the embedding when ``ratio: auto`` sizes the selection (ARS reads it)."""
    uses = frozenset(getattr(sampler, "uses", INPUTS))
    return uses | ({"embedding"} if getattr(config, "ratio", None) == "auto" else frozenset())


def make_sampler(registry: Registry, settings: BaseModel | dict[str, Any] | None = None) -> Sampler:
    """The sampler of ``registry`` a spec's ``select`` entry names, with its settings (default: ``wfps``)."""
    return registry.build("samplers", settings, "wfps")


def embeddings_in(corpus: Corpus) -> list[str]:
    """The names of the embeddings the store holds (``embeddings/<name>`` columns)."""
    return [info.path.removeprefix("embeddings/") for info in corpus.columns() if info.path.startswith("embeddings/")]


def embedding_name(corpus: Corpus, config: SamplerConfig) -> str:
    """The embedding ``config`` names, or else the store's only one; an error listing them when it has several."""
    if config.embedding is not None:
        return config.embedding
    held = embeddings_in(corpus)
    if len(held) == 1:
        return held[0]
    if not held:
        raise LimmtError(f"{corpus.path} holds no embedding; run `limmt embed {corpus.path}` first")
    raise LimmtError(f"{corpus.path} holds several embeddings; choose one of: {', '.join(held)} (--embedding)")


def candidate_mask_column(roles: dict[str, str], config: SamplerConfig) -> str | None:
    """The scorer column whose true rows are the candidates before the split and the exclusion list: its ``keep``
    for ``kept``, its ``valid`` for ``valid`` (None: every clip, for ``all`` or a scorer without one)."""
    if config.candidates == "kept":
        return roles["keep"]
    return roles.get("valid") if config.candidates == "valid" else None


def candidate_pool(roles: dict[str, str], config: SamplerConfig) -> str:
    """Which clips the candidates are drawn from, in the scorer's terms: ``kept``, ``valid`` or ``all`` (``valid``
    is ``all`` for a scorer that declares no ``valid`` column)."""
    return "all" if candidate_mask_column(roles, config) is None else config.candidates


def candidate_clips(corpus: Corpus, config: SamplerConfig,
                    roles: dict[str, str]) -> tuple[np.ndarray, ExclusionMatch | None]:
    """The (n,) sorted clip indices ``config`` allows: those of its pool (see :func:`candidate_pool`) in its split
    and not named by its exclusion list, with how that list met the store; an error saying what removed every clip
    when none is left."""
    mask_column = candidate_mask_column(roles, config)
    allowed = (np.asarray(corpus.read_clip_column(mask_column, f"run `limmt score {corpus.path}` first"), dtype=bool)
               if mask_column is not None else np.ones(corpus.n_clips, dtype=bool))
    # How many each restriction leaves, for the error when none is left.
    steps = [f"{int(allowed.sum())} {candidate_pool(roles, config)} clips"]
    splits = corpus.clip_column("split")
    hint = ""
    if config.split is not None:
        pooled = bool(allowed.any())
        allowed &= splits == config.split
        steps.append(f"{int(allowed.sum())} of them in split {config.split!r}")
        if pooled and not allowed.any():
            hint = "; set 'split' to one of those splits, or to null for any split"
    exclusion = None
    if config.exclude is not None:
        exclusion = match_exclusion(corpus, config.exclude)
        allowed &= ~exclusion.excluded
        steps.append(f"{int(allowed.sum())} of them not named in {exclusion.names_file}")
    clips = np.flatnonzero(allowed)
    if not clips.size:
        by_split = ", ".join(f"{split} {n}" for split, n in sorted(Counter(splits.tolist()).items())) or "none"
        raise LimmtError(f"{corpus.path}: no clip is a candidate: {'; '.join(steps)} (the store's clips by split: "
                         f"{by_split}){hint}")
    return clips, exclusion


def candidates_of(corpus: Corpus, config: SamplerConfig, roles: dict[str, str],
                  needs: frozenset[str] = frozenset(INPUTS), *, cache: bool = False) -> Candidates:
    """The candidates ``config`` asks for (:func:`candidate_clips`), with what ``needs`` names of them, reading the
    scorer's results through its column ``roles``; errors that say what to run when an input is missing. With
    ``cache`` (a writable store), computed complexity is stored for the next sampler."""
    score = f"run `limmt score {corpus.path}` first"
    clips, exclusion = candidate_clips(corpus, config, roles)
    embeddings = complexity = scores = None
    if "embedding" in needs:
        name = embedding_name(corpus, config)
        held = embeddings_in(corpus)
        embed_hint = (f"choose one of the embeddings there: {', '.join(held)}" if held
                      else f"run `limmt embed {corpus.path}` first")
        embeddings = corpus.read_clip_column(f"embeddings/{name}", embed_hint)[clips].astype(np.float64)
        bad = np.flatnonzero(~np.isfinite(embeddings).all(axis=1))
        if bad.size:
            names = ", ".join(corpus.clip_column("name")[clips[bad[:5]]].tolist())
            raise LimmtError(f"embeddings/{name} has non-finite rows for {bad.size} candidates ({names}); "
                             f"run `limmt embed {corpus.path} --retrain`")
        if config.standardize:
            spread = embeddings.std(axis=0)
            embeddings = (embeddings - embeddings.mean(axis=0)) / np.where(spread > 1e-12, spread, 1.0)
    if "complexity" in needs:
        complexity = corpus_complexity(corpus, config.complexity_lambda, cache=cache)[clips]
    if "score" in needs:
        if "score" not in roles:
            raise LimmtError(f"the sampler ranks by the scorer's score, but the scorer declares no 'score' column "
                             f"(its roles: {', '.join(roles)})")
        scores = corpus.read_clip_column(roles["score"], score)[clips].astype(np.float64)
    return Candidates(clips, embeddings, complexity, scores, exclusion)


def candidates_ars(candidates: Candidates, config: SamplerConfig) -> AdaptiveRatio:
    """Adaptive Ratio Selection over the (n, D) embeddings of ``candidates`` (read with ``needs`` holding
    ``embedding``), with the c and variance share of ``config``; the embeddings are standardised already when
    ``config`` says so, so ARS does not standardise them again."""
    return adaptive_ratio(candidates.embeddings, c=config.ars_c, variance=config.ars_variance, standardize=False)


def corpus_ars(corpus: Corpus, config: SamplerConfig, roles: dict[str, str]) -> AdaptiveRatio:
    """Adaptive Ratio Selection over the candidates ``config`` asks for (read through the scorer's column
    ``roles``): d_eff, EDR = d_eff / D, the ratio r* = c·EDR² and the count it selects. Reads the embeddings alone;
    neither complexity nor score is computed."""
    return candidates_ars(candidates_of(corpus, config, roles, needs=frozenset({"embedding"})), config)


def selection_size(candidates: Candidates, config: SamplerConfig) -> tuple[int, AdaptiveRatio | None]:
    """How many to choose, and the ARS result when ``ratio: auto`` decided it."""
    n = candidates.clips.size
    if config.ratio == "auto":
        ars = candidates_ars(candidates, config)
        return ars.count, ars
    if config.count is not None:
        if config.count > n:
            raise LimmtError(f"count {config.count} is larger than the {n} candidates; ask for at most {n}, or a "
                             f"ratio")
        return config.count, None
    ratio = DEFAULT_RATIO if config.ratio is None else config.ratio
    return max(1, round(ratio * n)), None


@dataclass(frozen=True)
class SelectionRun:
    """What :func:`select_clips` did: the selection's name, the sampler, the candidates and the chosen clips (both
    sorted indices into the store), the ARS figures when ``ratio: auto`` sized it, and how the exclusion list met the
    store (None without one)."""

    name: str
    sampler: str
    candidates: np.ndarray
    clips: np.ndarray
    ars: AdaptiveRatio | None
    exclusion: ExclusionMatch | None = None


def select_clips(corpus: Corpus, sampler: Sampler, name: str, roles: dict[str, str]) -> SelectionRun:
    """Run ``sampler`` on ``corpus``, its candidates chosen by the scorer's column ``roles``, and write
    ``selections/<name>`` with the sampler, its config and the producers of the columns it read."""
    config = sampler.config
    needs = sampler.needs()
    candidates = candidates_of(corpus, config, roles, needs, cache=True)
    count, ars = selection_size(candidates, config)
    if not sampler.sized:
        count = candidates.clips.size
    positions = np.asarray(sampler.choose(candidates, count), dtype=np.int64)
    if positions.size != count or np.unique(positions).size != count:
        raise LimmtError(f"sampler {sampler.name!r} returned {positions.size} positions ({np.unique(positions).size} "
                         f"distinct) instead of {count} distinct ones")
    clips = np.sort(candidates.clips[positions])
    corpus.refresh()
    producers = {info.path: info.producer.get("config_hash") for info in corpus.columns()}
    inputs = [path for path in (candidate_mask_column(roles, config),
                                COMPLEXITY_COLUMN if "complexity" in needs else None,
                                roles["score"] if "score" in needs else None,
                                f"embeddings/{embedding_name(corpus, config)}" if "embedding" in needs else None)
              if path is not None and path in producers]
    resolved = {**config.model_dump(mode="json"),
                "embedding": embedding_name(corpus, config) if "embedding" in needs else config.embedding}
    producer = Producer(name=sampler.name, version=sampler.version,
                        config={**resolved, "inputs": {path: producers[path] for path in inputs}, "count": count})
    corpus.write_selection(name, clips, producer)
    return SelectionRun(name, sampler.name, candidates.clips, clips, ars, candidates.exclusion)


def selection_summary(corpus: Corpus, run: SelectionRun, config: SamplerConfig,
                      roles: dict[str, str]) -> dict[str, Any]:
    """How the clips ``run`` chose compare to its candidates, as JSON-ready values (what ``limmt select`` prints):

    - ``selection``, ``sampler``, ``candidates`` and ``chosen`` (counts), ``ars`` (the ARS figures, or None);
    - ``small_sample``: the warning of :func:`~limmt.stages.select.ars.small_sample` when there are too few
      candidates for ARS and the sampler's spread to mean much, else None;
    - ``pool`` (``kept``, ``valid`` or ``all``, see :func:`candidate_pool`) and ``split`` (None: any) the candidates
      were drawn from, and ``exclusion`` (None without a list): its ``names_file``, ``digest``, ``entries`` (distinct
      names), ``excluded`` (clips of the store it names), ``unmatched`` (entries naming no clip) and
      ``unmatched_first`` (the first 10 of those, normalised, sorted);
    - ``by_source``, and ``by_behaviour`` when the store has a ``labels/behaviour`` column: per value (sorted),
      ``{"chosen": n, "candidates": n}``;
    - ``complexity`` (rad²/s², with the λ of ``config``), and ``score`` when the scorer's ``roles`` name one and
      the store holds it (a selection among ``all`` clips needs no Stage I): per
      group ``chosen`` and ``candidates``, the percentiles of :data:`SUMMARY_PERCENTILES` (``p10``, ``p50``, ``p90``).
    """
    columns = {info.path for info in corpus.columns()}
    candidates = run.candidates
    summary: dict[str, Any] = {"selection": run.name, "sampler": run.sampler, "candidates": int(candidates.size),
                               "chosen": int(run.clips.size), "ars": dataclasses.asdict(run.ars) if run.ars else None,
                               "small_sample": small_sample(int(candidates.size)),
                               "pool": candidate_pool(roles, config), "split": config.split,
                               "exclusion": _exclusion_summary(run.exclusion)}
    groups = {"source": corpus.clip_column("source")}
    if "labels/behaviour" in columns:
        groups["behaviour"] = corpus.read_column("labels/behaviour")
    for label, values in groups.items():
        chosen, pool = Counter(values[run.clips].tolist()), Counter(values[candidates].tolist())
        summary[f"by_{label}"] = {key: {"chosen": chosen.get(key, 0), "candidates": pool[key]} for key in sorted(pool)}
    figures = {"complexity": corpus_complexity(corpus, config.complexity_lambda)}
    if "score" in roles and roles["score"] in columns:
        figures["score"] = corpus.read_clip_column(roles["score"], f"run `limmt score {corpus.path}` first")
    for label, values in figures.items():
        summary[label] = {group: _percentiles(values[rows]) for group, rows in (("chosen", run.clips),
                                                                                ("candidates", candidates))}
    return summary


def _exclusion_summary(match: ExclusionMatch | None) -> dict[str, Any] | None:
    """The ``exclusion`` part of :func:`selection_summary`."""
    if match is None:
        return None
    return {"names_file": str(match.names_file), "digest": match.digest, "entries": match.entries,
            "excluded": int(match.excluded.sum()), "unmatched": len(match.unmatched),
            "unmatched_first": list(match.unmatched[:10])}


def _percentiles(values: np.ndarray) -> dict[str, float]:
    """The :data:`SUMMARY_PERCENTILES` of (n,) values, in their unit."""
    return dict(zip(SUMMARY_PERCENTILES, map(float, np.percentile(values, list(SUMMARY_PERCENTILES.values())))))

"""The sampler interface (Stage III): choose a subset of the candidate clips from their embeddings, complexity and
physical score.

Candidates are the clips Stage I kept (``scores/physics/keep``), or, for the ablation without the physics filter,
every valid clip (``physics_filter: false``). How many to choose is ``count``, or ``ratio`` of the candidates, or
``ratio: auto`` (Adaptive Ratio Selection, :mod:`limmt.ars`). A plugin registers a ``Sampler`` subclass from a
``register_samplers`` hook; :func:`select_clips` runs it and writes ``selections/<name>``.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass
from typing import Any, ClassVar, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, model_validator

from limmt.ars import AdaptiveRatio, adaptive_ratio
from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.plugins import get_registry

KEEP, VALID, S_PHY, COMPLEXITY = ("scores/physics/keep", "scores/physics/valid", "scores/physics/s_phy",
                                  "scores/complexity")
DEFAULT_RATIO = 0.1


class SamplerConfig(BaseModel):
    """Settings every sampler has."""

    model_config = ConfigDict(extra="forbid")

    embedding: str = Field("pae", description="the embedder whose column embeddings/<embedding> to use")
    ratio: float | Literal["auto"] | None = Field(
        None, description="share of the candidates to choose (0-1], or auto (Adaptive Ratio Selection); default 0.1 "
                          "when count is not given either")
    count: int | None = Field(None, ge=1, description="how many clips to choose, instead of a ratio")
    physics_filter: bool = Field(True, description="choose among the clips Stage I kept; false (an ablation): among "
                                                   "every valid clip")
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
    """What a sampler chooses from: n clips.

    Attributes:
        clips: (n,) sorted clip indices into the store.
        embeddings: (n, D) float64, standardised when the config says so.
        complexity: (n,) ``scores/complexity``.
        s_phy: (n,) ``scores/physics/s_phy``.
    """

    clips: np.ndarray
    embeddings: np.ndarray
    complexity: np.ndarray
    s_phy: np.ndarray


class Sampler(ABC):
    """Chooses clips. Subclasses set ``name``, ``version``, ``description`` and a ``Config`` subclassing
    ``SamplerConfig``."""

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    description: ClassVar[str] = ""
    Config: ClassVar[type[SamplerConfig]] = SamplerConfig
    sized: ClassVar[bool] = True
    """False for a sampler that takes every candidate whatever the ratio (``all``)."""

    def __init__(self, config: SamplerConfig | None = None) -> None:
        self.config = config if config is not None else self.Config()

    @abstractmethod
    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        """``count`` distinct positions into the candidates (any order)."""


def make_sampler(settings: BaseModel | dict[str, Any] | None = None) -> Sampler:
    """The sampler a spec's ``select`` entry names, with its settings (default: ``wfps``)."""
    return get_registry().build("samplers", settings, "wfps")


def _column(corpus: Corpus, path: str, hint: str) -> np.ndarray:
    if path not in {info.path for info in corpus.columns()}:
        raise LimmtError(f"{corpus.path} has no {path} column; {hint}")
    values = corpus.read_column(path)
    if values.shape[0] != corpus.n_clips:
        raise LimmtError(f"{corpus.path}: {path} covers {values.shape[0]} of {corpus.n_clips} clips; {hint}")
    return values


def candidates_of(corpus: Corpus, config: SamplerConfig) -> Candidates:
    """The candidates ``config`` asks for, with their inputs; errors that say what to run when one is missing."""
    score = f"run `limmt score {corpus.path}` first"
    embedded = [info.path.removeprefix("embeddings/") for info in corpus.columns()
                if info.path.startswith("embeddings/")]
    embed_hint = (f"choose one of the embeddings there: {', '.join(embedded)}" if embedded
                  else f"run `limmt embed {corpus.path}` first")
    mask = _column(corpus, KEEP if config.physics_filter else VALID, score)
    clips = np.flatnonzero(mask)
    if not clips.size:
        raise LimmtError(f"{corpus.path}: no clip is a candidate ({'kept' if config.physics_filter else 'valid'})")
    embeddings = _column(corpus, f"embeddings/{config.embedding}", embed_hint)[clips].astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(embeddings).all(axis=1))
    if bad.size:
        names = ", ".join(corpus.clip_column("name")[clips[bad[:5]]].tolist())
        raise LimmtError(f"embeddings/{config.embedding} has non-finite rows for {bad.size} candidates ({names}); "
                         f"run `limmt embed {corpus.path} --retrain`")
    if config.standardize:
        spread = embeddings.std(axis=0)
        embeddings = (embeddings - embeddings.mean(axis=0)) / np.where(spread > 1e-12, spread, 1.0)
    return Candidates(clips, embeddings, _column(corpus, COMPLEXITY, score)[clips].astype(np.float64),
                      _column(corpus, S_PHY, score)[clips].astype(np.float64))


def selection_size(candidates: Candidates, config: SamplerConfig) -> tuple[int, AdaptiveRatio | None]:
    """How many to choose, and the ARS result when ``ratio: auto`` decided it."""
    n = candidates.clips.size
    if config.ratio == "auto":
        ars = adaptive_ratio(candidates.embeddings, c=config.ars_c, variance=config.ars_variance,
                             standardize=False)  # standardised already when asked for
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
    sorted indices into the store), and the ARS figures when ``ratio: auto`` sized it."""

    name: str
    sampler: str
    candidates: np.ndarray
    clips: np.ndarray
    ars: AdaptiveRatio | None


def select_clips(corpus: Corpus, sampler: Sampler, name: str) -> SelectionRun:
    """Run ``sampler`` on ``corpus`` and write ``selections/<name>`` with the sampler, its config and the producers
    of the columns it read."""
    config = sampler.config
    candidates = candidates_of(corpus, config)
    count, ars = selection_size(candidates, config)
    if not sampler.sized:
        count = candidates.clips.size
    positions = np.asarray(sampler.choose(candidates, count), dtype=np.int64)
    if positions.size != count or np.unique(positions).size != count:
        raise LimmtError(f"sampler {sampler.name!r} returned {positions.size} positions ({np.unique(positions).size} "
                         f"distinct) instead of {count} distinct ones")
    clips = np.sort(candidates.clips[positions])
    producers = {info.path: info.producer.get("config_hash") for info in corpus.columns()}
    inputs = [KEEP if config.physics_filter else VALID, COMPLEXITY, S_PHY, f"embeddings/{config.embedding}"]
    producer = Producer(name=sampler.name, version=sampler.version,
                        config={**config.model_dump(mode="json"), "inputs": {path: producers[path] for path in inputs},
                                "count": count})
    corpus.write_selection(name, clips, producer)
    return SelectionRun(name, sampler.name, candidates.clips, clips, ars)

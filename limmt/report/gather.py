"""What the report reads, as plain data: Stage I through the scorer's declared contract (its column ``roles`` and its
``summary``), Stage III through the sampler interface (``candidates_of``, the complexity of
:mod:`limmt.stages.select.complexity`, ARS), the selections and labels through the corpus API, and the tracking
results through the run record. Nothing here writes to the store.

A section whose inputs are missing raises :class:`Skip`, whose message names the command that produces them.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import ValidationError

from limmt.errors import LimmtError
from limmt.formats.corpus import ColumnInfo, Corpus, SelectionInfo
from limmt.report.cache import FigureCache
from limmt.report.numbers import ars_numbers
from limmt.stages.score.scorer import Scorer
from limmt.stages.select.ars import AdaptiveRatio, explained_variance
from limmt.stages.select.complexity import corpus_complexity
from limmt.stages.select.sampler import (
    Candidates,
    SamplerConfig,
    candidate_pool,
    candidates_ars,
    candidates_of,
    embeddings_in,
)

LABELS = ("behaviour", "artifact")
"""The ``labels/<name>`` columns whose composition the report shows, when the store has them."""
FULL_SCORE = 100.0
"""The score of a clip that loses nothing, where the scorer weighs terms (the summary's rows have a ``weight``):
each term then costs ``weight · value`` points of it (S_phy = 100 − Σ w_i·L_i), so a term alone drops a clip at
``(FULL_SCORE − threshold) / weight``."""
COLOURS = ("#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf", "#bcbd22")
"""The colours of the selections, in the order the store lists them."""
_VIEW_KEYS = ("embedding", "candidates", "split", "exclude", "standardize", "complexity_lambda", "ars_c",
              "ars_variance")
"""The settings of a selection's sampler that decide its candidates as it saw them, and ARS over them."""


class Skip(Exception):
    """A section's inputs are missing; the message says which command produces them."""


@dataclass(frozen=True)
class Term:
    """One row of the scorer summary's ``terms``, with the values of the column it names (None where the store or
    the row has none)."""

    row: dict[str, Any]
    values: np.ndarray | None

    @property
    def name(self) -> str:
        return str(self.row["term"])

    @property
    def unit(self) -> str:
        return str(self.row.get("unit") or "")

    @property
    def weight(self) -> float | None:
        weight = self.row.get("weight")
        return None if weight is None else float(weight)

    def drops_alone_at(self, threshold: float | None) -> float | None:
        """The value whose loss alone takes a clip below ``threshold`` (see ``FULL_SCORE``)."""
        if threshold is None or not self.weight or self.weight <= 0:
            return None
        return (FULL_SCORE - threshold) / self.weight


@dataclass(frozen=True)
class StageOne:
    """What the scorer found, per clip through its roles and in total through its summary."""

    scorer: str
    roles: dict[str, str]
    counts: dict[str, int]
    """The summary's counts (``clips``, ``kept``, ``dropped`` and what else the scorer counts)."""
    threshold: float | None
    terms: list[Term]
    worst: list[dict[str, Any]]
    keep: np.ndarray
    valid: np.ndarray | None
    score: np.ndarray | None
    reason: list[str] | None
    hard_limits: dict[str, float]
    """Per term, the value past which it makes a clip invalid (a hard constraint), where there is one."""
    worst_window_score: np.ndarray | None
    """(N,) the score of each clip's worst window, on the score's scale (None without the role)."""
    worst_window_start: np.ndarray | None
    """(N,) s: where each clip's worst window begins (None without the role)."""
    window_s: float | None
    """s: the length of those windows, from the summary (None where it gives none)."""

    @property
    def score_key(self) -> str | None:
        """The name of the score in the summary: its column's last part (``s_phy`` for physics)."""
        return self.roles["score"].rsplit("/", 1)[-1] if "score" in self.roles else None

    @property
    def score_label(self) -> str:
        """The score's name on the page (``S_phy`` for physics)."""
        key = self.score_key or "score"
        return key[:1].upper() + key[1:]

    @property
    def failed(self) -> np.ndarray:
        """(N,) the clips whose scoring raised: a failed clip's row has NaN numbers (``Scorer.failure``)."""
        if self.score is None:
            return np.zeros(self.keep.size, dtype=bool)
        return ~np.isfinite(self.score)

    def outcomes(self) -> np.ndarray:
        """(N,) what became of each clip: ``kept``, ``below threshold`` (valid, not kept), ``invalid`` (failed the
        hard constraints), ``failed`` (scoring raised), or ``dropped`` where the roles cannot tell which."""
        outcome = np.full(self.keep.size, "dropped", dtype=object)
        if self.valid is not None:
            outcome[~self.valid] = "invalid"
            if self.threshold is not None:
                outcome[self.valid] = "below threshold"
        outcome[self.failed] = "failed"
        outcome[self.keep] = "kept"
        return outcome


@dataclass(frozen=True)
class View:
    """The candidates one or more selections were chosen from, as their sampler saw them, with ARS over them."""

    config: SamplerConfig
    """Its sampler's settings, with the embedding named."""
    pool: str
    """Which clips the candidates are drawn from: ``kept``, ``valid`` or ``all``; of those, the config's split
    and the clips its exclusion list does not name."""
    candidates: Candidates
    ars: AdaptiveRatio
    explained: np.ndarray
    """Cumulative explained variance of the first 1, 2, ... principal components."""

    @property
    def among(self) -> str:
        """The candidates in words, e.g. ``kept train clips`` or ``all clips not in phc.pkl``."""
        split = f" {self.config.split}" if self.config.split is not None else ""
        exclude = self.config.exclude
        return f"{self.pool}{split} clips" + (f" not in {exclude.names_file.name}" if exclude is not None else "")

    @property
    def label(self) -> str:
        return f"embeddings/{self.config.embedding} over the {self.among}"


@dataclass(frozen=True)
class Chosen:
    """A selection a sampler made, with its place among its candidates."""

    name: str
    colour: str
    view: View
    clips: np.ndarray
    positions: np.ndarray
    """Positions of the chosen clips among the view's candidates (those still candidates)."""
    entry: dict[str, Any]
    """Its part of the summary, filled in by the sections."""


def by_sampler(info: SelectionInfo) -> bool:
    """Whether a sampler made the selection (``limmt select``): its producer config names the embedding it read."""
    return "embedding" in info.producer.get("config", {})


class Gathered:
    """The inputs of one report, each read once, when a section first asks for it, and the figures it drew before
    (``figures``: the sections draw through it; with no cache given, every figure is drawn)."""

    def __init__(self, corpus: Corpus, scorer: Scorer, lock: dict[str, Any] | None,
                 figures: FigureCache | None = None) -> None:
        self.corpus = corpus
        self.scorer = scorer
        self.roles = dict(scorer.roles)
        self.lock = lock
        self.figures = figures if figures is not None else FigureCache(None)
        self.columns: dict[str, ColumnInfo] = {info.path: info for info in corpus.columns()}
        self.names = corpus.clip_column("name")
        self._complexity: dict[float, np.ndarray] = {}

    @cached_property
    def stage_one(self) -> StageOne:
        """The scorer's columns and its summary of them."""
        scorer, corpus = self.scorer, self.corpus
        if self.roles["keep"] not in self.columns:
            raise Skip(f"No Stage I scores: run `limmt score {corpus.path}`.")
        wanted = [*scorer.columns(), *(path for path in self.roles.values() if path not in scorer.columns())]
        missing = [path for path in wanted if path not in self.columns
                   or self.columns[path].shape[:1] != (corpus.n_clips,)]
        if missing:
            raise Skip(f"The {scorer.name} scores are incomplete ({', '.join(missing)} missing or short): run "
                       f"`limmt score {corpus.path}` again.")
        values = {path: corpus.read_column(path) for path in wanted}
        summary = scorer.summary(values, self.names)
        terms = [Term(row, np.asarray(values[row["column"]], dtype=np.float64) if row.get("column") in values
                      else None) for row in summary.get("terms", [])]
        threshold, window_s = summary.get("threshold"), summary.get("window_s")

        def role(name: str, kind: type) -> Any:
            return np.asarray(values[self.roles[name]], dtype=kind) if name in self.roles else None

        reason = values[self.roles["reason"]].tolist() if "reason" in self.roles else None
        return StageOne(scorer.name, self.roles, dict(summary["counts"]),
                        None if threshold is None else float(threshold), terms, list(summary.get("worst", [])),
                        role("keep", bool), role("valid", bool), role("score", np.float64),
                        None if reason is None else [str(text) for text in reason], _hard_limits(terms),
                        role("worst_window_score", np.float64), role("worst_window_start", np.float64),
                        None if window_s is None else float(window_s))

    def complexity(self, acceleration_weight: float) -> np.ndarray:
        """(N,) Stage III's complexity of every clip with this λ: the stored column when it was computed so, else
        computed from the clips (the store is not written)."""
        if acceleration_weight not in self._complexity:
            self._complexity[acceleration_weight] = corpus_complexity(self.corpus, acceleration_weight, cache=False)
        return self._complexity[acceleration_weight]

    @cached_property
    def chosen(self) -> list[Chosen]:
        """The selections a sampler made (their producer config names an embedding), with their candidates."""
        _ = self.stage_one  # without Stage I there are no candidates: say so first
        made = [info for info in self.corpus.selections() if by_sampler(info)]
        if not made:
            raise Skip(f"No selections made by a sampler: run `limmt select {self.corpus.path}`.")
        views: dict[str, View] = {}
        chosen = []
        for number, info in enumerate(made):
            config = info.producer["config"]
            view_config = self._view_config(config)
            key = view_config.model_dump_json()
            if key not in views:
                views[key] = self.view(view_config)
            view = views[key]
            clips = self.corpus.read_selection(info.name)
            inside = np.isin(clips, view.candidates.clips)
            stale = [path for path, digest in config.get("inputs", {}).items()
                     if path not in self.columns or self.columns[path].producer.get("config_hash") != digest]
            if view_config.exclude is not None and view_config.exclude.digest != config["exclude"]["digest"]:
                stale.append(str(view_config.exclude.names_file))  # the list was edited since
            entry = {"name": info.name, "sampler": info.producer["name"], "size": int(clips.size),
                     "candidates": int(view.candidates.clips.size), "embedding": view_config.embedding,
                     "pool": view.pool, "split": view_config.split, "ratio": config.get("ratio"),
                     "count": config.get("count"), "alpha": config.get("alpha"),
                     "ars": ars_numbers(view.ars) if config.get("ratio") == "auto"
                     else None, "stale_inputs": stale, "outside_candidates": int((~inside).sum())}
            chosen.append(Chosen(info.name, COLOURS[number % len(COLOURS)], view, clips,
                                 np.searchsorted(view.candidates.clips, clips[inside]), entry))
        return chosen

    @cached_property
    def views(self) -> list[View]:
        """The candidate sets to plot: those of the sampler-made selections, else one per embedding column."""
        try:
            return list({id(item.view): item.view for item in self.chosen}.values())
        except Skip:
            _ = self.stage_one  # the candidates need Stage I
            embeddings = embeddings_in(self.corpus)
            if not embeddings:
                raise Skip(f"No embeddings: run `limmt embed {self.corpus.path}`.") from None
            return [self.view(SamplerConfig(embedding=name)) for name in embeddings]

    def _view_config(self, config: dict[str, Any]) -> SamplerConfig:
        """The settings of a selection's sampler that decide its candidates, with its embedding named: the one it
        read, or for a sampler that read none, the store's first."""
        # Present keys only: a null split means any split, while a missing one (an older selection) means the default.
        settings = {key: config[key] for key in _VIEW_KEYS if key in config}
        if settings.get("exclude") is not None:  # the list as it is now: its digest is compared by the caller
            settings["exclude"] = {"names_file": settings["exclude"]["names_file"]}
        if settings.get("embedding") is None:
            held = embeddings_in(self.corpus)
            if not held:
                raise Skip(f"No embeddings: run `limmt embed {self.corpus.path}`.")
            settings["embedding"] = held[0]
        try:
            return SamplerConfig(**settings)
        except ValidationError as error:  # e.g. its exclusion list is gone
            reasons = "; ".join(problem["msg"] for problem in error.errors())
            raise Skip(f"Cannot rebuild the candidates of a selection: {reasons}.") from None

    def view(self, config: SamplerConfig) -> View:
        """The candidates ``config`` asks for, read through the scorer's roles, with their complexity and (where
        the scorer has one) score, and ARS over their embedding."""
        needs = frozenset({"embedding", "score"} if "score" in self.roles else {"embedding"})
        try:
            candidates = candidates_of(self.corpus, config, self.roles, needs, cache=False)
        except LimmtError as error:  # its message says what to run
            raise Skip(str(error)) from None
        candidates = dataclasses.replace(candidates,
                                         complexity=self.complexity(config.complexity_lambda)[candidates.clips])
        # The sampler standardised the candidates already when its config says so; nothing here does it again.
        return View(config, candidate_pool(self.roles, config), candidates, candidates_ars(candidates, config),
                    explained_variance(candidates.embeddings, standardize=False))

    @cached_property
    def groupings(self) -> dict[str, np.ndarray]:
        """Per clip, its source and each of its ``LABELS`` the store has."""
        groupings = {"source": self.corpus.clip_column("source")}
        for label in LABELS:
            if f"labels/{label}" in self.columns:
                groupings[label] = self.corpus.read_column(f"labels/{label}")
        return groupings

    def label(self, name: str) -> np.ndarray | None:
        """The ``labels/<name>`` column, where the store has it."""
        return self.corpus.read_column(f"labels/{name}") if f"labels/{name}" in self.columns else None

    def tracking_results(self) -> dict[str, dict[str, Any]]:
        """The ``track`` stage's results of the run record (``track/<selection>/metrics.json``), by selection."""
        return tracking_results(self.lock)


def tracking_results(lock: dict[str, Any] | None) -> dict[str, dict[str, Any]]:
    """The results file of every ``track`` step a run record lists as done, by the selection it tracked."""
    steps = {name: record for name, record in (lock or {}).get("stages", {}).items()
             if record.get("stage") == "track" and record.get("status") == "done"}
    folder = Path((lock or {}).get("run_dir", "."))
    return {name.removeprefix("track."): json.loads((folder / record["outputs"]["file"]).read_text())
            for name, record in steps.items()}


def _hard_limits(terms: list[Term]) -> dict[str, float]:
    """Per term, the value past which it makes a clip invalid, where the scorer's summary row gives one (``limit``)."""
    return {term.name: float(term.row["limit"]) for term in terms if term.row.get("limit") is not None}

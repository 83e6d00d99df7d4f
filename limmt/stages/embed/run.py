"""Running an embedder over a corpus (Stage II): train on the clips Stage I kept, or reuse a saved model, then embed
every clip into ``embeddings/<embedder>`` (N, D).

The model is saved to one file, by default beside the store (``<store>.models/<embedder>-<hash><suffix>``, the hash
covering the embedder's version, its settings and the ids of the clips it trained on), so a second run, or one after
the corpus grew by clips Stage I dropped, loads it instead of training again. The column's producer records the
model file's SHA-256.
"""

from __future__ import annotations

import dataclasses
import hashlib
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer, config_hash
from limmt.formats.splits import TRAIN, split_mask
from limmt.stages.embed.embedder import Embedder, FitProgress
from limmt.stages.score.scorer import role_column
from limmt.stages.select.ars import effective_dimension

EMBED_BATCH = 64
"""Clips embedded at once."""

EmbedProgress = Callable[[int, int], None]
"""Called with the clips embedded so far and the clips in all."""


@dataclass(frozen=True)
class EmbedRun:
    """What a run did.

    Attributes:
        embedder: the embedder's name.
        column: the column written, ``embeddings/<embedder>``.
        clips: clips embedded (every clip of the corpus).
        trained_on: clips the model was trained on (those Stage I kept).
        model: the model file.
        model_sha256: its SHA-256, as the column's producer records it.
        trained: whether this run trained the model (else it loaded it).
        fit: the figures the embedder reported for its training (e.g. the final loss).
        fit_seconds: wall time of training or loading.
        embed_seconds: wall time of embedding.
    """

    embedder: str
    column: str
    clips: int
    trained_on: int
    model: str
    model_sha256: str
    trained: bool
    fit: dict[str, Any]
    fit_seconds: float
    embed_seconds: float


def training_clips(corpus: Corpus, roles: dict[str, str], split: str | None = TRAIN) -> np.ndarray:
    """Indices of the clips Stage I kept (the scorer's ``keep`` column, by its column ``roles``) of ``split`` (None:
    every split), so the embedder never sees a held-out test clip; an error that says what to run when there are
    none to train on."""
    keep = role_column(corpus, roles, "keep", f"Stage II trains on the clips Stage I keeps; run `limmt score "
                                              f"{corpus.path}` first")
    train = np.flatnonzero(keep & split_mask(corpus, split))
    if not train.size:
        where = "" if split is None else f" of the {split!r} split"
        raise LimmtError(f"{corpus.path}: Stage I kept no clip{where}, so there is nothing to train an embedder on")
    return train


def default_model_path(corpus: Corpus, embedder: Embedder, train: np.ndarray) -> Path:
    """Where the model of ``embedder`` trained on clips ``train`` of ``corpus`` lives by default."""
    ids = hashlib.sha256("\n".join(corpus.clip_column("clip_id")[train].tolist()).encode()).hexdigest()
    key = config_hash({"version": embedder.version, "config": embedder.config.model_dump(mode="json"), "clips": ids})
    store = Path(corpus.path)
    return store.with_name(store.name + ".models") / f"{embedder.name}-{key}{embedder.suffix}"


def file_sha256(path: Path) -> str:
    digest = hashlib.sha256()
    with open(path, "rb") as file:
        for block in iter(lambda: file.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


def embed_corpus(corpus: Corpus, embedder: Embedder, roles: dict[str, str], *, model: Path | None = None,
                 retrain: bool = False, split: str | None = TRAIN, on_fit_progress: FitProgress | None = None,
                 on_embed_progress: EmbedProgress | None = None) -> EmbedRun:
    """Train ``embedder`` on the kept clips of a writable ``corpus`` (or load ``model``, or the default model file,
    when it exists and ``retrain`` is false), embed every clip and write ``embeddings/<embedder>``.

    Args:
        roles: the scorer's column roles; the model trains on the clips its ``keep`` column keeps.
        split: the split those clips come from (None: every split); every clip is embedded whatever its split.
        model: the model file to load, or to write after training (default: :func:`default_model_path`).
        retrain: train even when the model file exists (and overwrite it).
    """
    train = training_clips(corpus, roles, split)
    path = Path(model) if model is not None else default_model_path(corpus, embedder, train)
    started = time.perf_counter()
    trained = retrain or not path.exists()
    if trained:
        fit = embedder.fit(corpus, train, on_fit_progress)
        path.parent.mkdir(parents=True, exist_ok=True)
        embedder.save(path)
    else:
        fit = embedder.load(path)
    fit_seconds = time.perf_counter() - started
    digest = file_sha256(path)

    started = time.perf_counter()
    out = np.empty((corpus.n_clips, embedder.dimension))
    batch, first = [], 0
    for clip in corpus.iter_clips():
        batch.append(clip)
        if len(batch) == EMBED_BATCH:
            out[first : first + len(batch)] = embedder.embed(batch)
            first, batch = first + len(batch), []
            if on_embed_progress is not None:
                on_embed_progress(first, corpus.n_clips)
    if batch:
        out[first:] = embedder.embed(batch)
    if on_embed_progress is not None:
        on_embed_progress(corpus.n_clips, corpus.n_clips)
    bad = np.flatnonzero(~np.isfinite(out).all(axis=1))
    if bad.size:
        names = ", ".join(corpus.clip_column("name")[bad[:5]].tolist())
        raise LimmtError(f"{embedder.name} gave non-finite embeddings for {bad.size} clips ({names}); nothing was "
                         f"written")
    embed_seconds = time.perf_counter() - started

    column = f"embeddings/{embedder.name}"
    producer = Producer(name=embedder.name, version=embedder.version,
                        config={**embedder.config.model_dump(mode="json"), "model_sha256": digest,
                                "trained_on": int(train.size), "split": split})
    with corpus.hold():
        corpus.write_columns({column: out}, producer)
        corpus.add_provenance("embed", {"embedder": embedder.name, "model": str(path), "model_sha256": digest,
                                        "trained": trained, "trained_on": int(train.size)})
    return EmbedRun(embedder.name, column, corpus.n_clips, int(train.size), str(path), digest, trained, fit,
                    fit_seconds, embed_seconds)


def embedding_statistics(values: np.ndarray) -> dict[str, Any]:
    """What to know of an (N, D) embedding at a glance: ``clips`` (N), ``dimension`` (D), the smallest and largest
    standard deviation of a dimension over the clips (``std_per_dimension_min``/``_max``, in the embedding's units:
    latent units for PAE amplitudes, Hz for its frequencies), and ``components_for_95_percent``, how many principal
    directions carry 95 % of its variance once each dimension is standardised."""
    spread = values.std(axis=0)
    return {"clips": int(values.shape[0]), "dimension": int(values.shape[1]),
            "std_per_dimension_min": float(spread.min()), "std_per_dimension_max": float(spread.max()),
            "components_for_95_percent": effective_dimension(values)}


def embed_summary(corpus: Corpus, run: EmbedRun) -> dict[str, Any]:
    """What ``limmt embed`` prints of ``run`` over ``corpus``, JSON-ready: ``run`` (the :class:`EmbedRun`'s fields)
    and ``embedding`` (:func:`embedding_statistics` of the column it wrote)."""
    return {"run": dataclasses.asdict(run), "embedding": embedding_statistics(corpus.read_column(run.column))}

"""Running an embedder over a corpus: it trains on the kept clips, saves and reuses its model, and embeds every
clip with provenance. The cheap ``stats`` embedder stands in for any embedder here."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.synthetic import write_corpus
from limmt.pipeline.executor import InlineExecutor
from limmt.plugins import get_registry
from limmt.plugins.builtin.embedders import StatsEmbedder
from limmt.stages.embed.embedder import make_embedder
from limmt.stages.embed.run import (
    default_model_path,
    embed_corpus,
    embed_summary,
    embedding_statistics,
    file_sha256,
    training_clips,
)
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.score.run import score_corpus

REGISTRY = get_registry()
ROLES = PhysicsScorer.roles


@pytest.fixture
def scored(tmp_path: Path) -> Corpus:
    corpus = write_corpus(tmp_path / "synth.zarr", 40, 4)
    score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    return corpus


def test_training_needs_stage_one(tmp_path):
    corpus = write_corpus(tmp_path / "raw.zarr", 5, 0)
    with pytest.raises(LimmtError, match="run `limmt score .*raw.zarr` first"):
        training_clips(corpus, ROLES)


def test_embedding_trains_on_kept_clips_and_embeds_all(scored):
    embedder = make_embedder(REGISTRY, {"type": "stats"})
    run = embed_corpus(scored, embedder, ROLES)
    keep = scored.read_column("scores/physics/keep")
    assert run.trained and run.trained_on == keep.sum() < scored.n_clips and run.clips == scored.n_clips
    values = scored.read_column("embeddings/stats")
    assert values.shape == (scored.n_clips, 16) and np.isfinite(values).all()
    info = {c.path: c for c in scored.columns()}["embeddings/stats"]
    assert info.producer["name"] == "stats"
    assert info.producer["config"]["model_sha256"] == file_sha256(Path(run.model)) == run.model_sha256
    assert Path(run.model) == default_model_path(scored, embedder, np.flatnonzero(keep))
    # Standardised and projected on the kept clips' principal axes: those clips are centred.
    np.testing.assert_allclose(values[keep].mean(axis=0), 0.0, atol=1e-9)


def test_a_second_run_loads_the_model_and_gives_the_same_embeddings(scored):
    first = embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats"}), ROLES)
    before = scored.read_column("embeddings/stats")
    second = embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats"}), ROLES)
    assert not second.trained and second.model == first.model
    np.testing.assert_array_equal(scored.read_column("embeddings/stats"), before)
    third = embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats"}), ROLES, retrain=True)
    assert third.trained and third.model_sha256 == first.model_sha256  # the same training, byte for byte


def test_other_settings_get_their_own_model_and_a_foreign_file_is_refused(scored, tmp_path):
    small = embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats", "dimension": 4}), ROLES)
    assert scored.read_column("embeddings/stats").shape == (scored.n_clips, 4)
    big = embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats"}), ROLES)
    assert big.model != small.model
    with pytest.raises(LimmtError, match="other settings"):
        embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats"}), ROLES, model=Path(small.model))
    garbage = tmp_path / "garbage.npz"
    garbage.write_bytes(b"not a model")
    with pytest.raises(LimmtError, match="garbage.npz is not a model of the stats embedder"):
        StatsEmbedder().load(garbage)


def test_clips_of_any_length_and_rate_embed(scored):
    from limmt.testing import make_clip

    embedder = make_embedder(REGISTRY, {"type": "stats"})
    embed_corpus(scored, embedder, ROLES)
    rows = embedder.embed([make_clip(frames=1), make_clip(frames=7, fps=50.0), make_clip(frames=400, fps=120.0)])
    assert rows.shape == (3, 16) and np.isfinite(rows).all()


def test_embedding_statistics_give_size_spread_and_the_components_for_95_percent():
    rng = np.random.default_rng(0)
    values = np.concatenate([rng.normal(size=(200, 3)) * [1.0, 2.0, 4.0], np.zeros((200, 2))], axis=1)
    values[:, 3] = values[:, 0]  # a copy adds a dimension but no direction
    stats = embedding_statistics(values)
    assert (stats["clips"], stats["dimension"], stats["components_for_95_percent"]) == (200, 5, 3)
    assert stats["std_per_dimension_min"] == 0.0
    assert stats["std_per_dimension_max"] == pytest.approx(values[:, 2].std())


def test_the_embed_summary_is_the_run_and_the_statistics_of_its_column(scored):
    run = embed_corpus(scored, make_embedder(REGISTRY, {"type": "stats", "dimension": 4}), ROLES)
    summary = embed_summary(scored, run)
    assert summary["run"]["column"] == "embeddings/stats" and summary["run"]["trained_on"] == run.trained_on
    assert summary["embedding"] == embedding_statistics(scored.read_column("embeddings/stats"))
    assert summary["embedding"]["dimension"] == 4


def test_the_embedder_never_trains_on_held_out_clips(scored):
    from limmt.formats.splits import split_corpus

    split_corpus(Corpus.open(scored.path, writable=True), 0.25, by="clip", seed=1)
    corpus = Corpus.open(scored.path, writable=True)
    keep, split = corpus.read_column("scores/physics/keep"), corpus.clip_column("split")
    train = training_clips(corpus, ROLES)
    assert np.array_equal(train, np.flatnonzero(keep & (split == "train"))) and (split[train] == "train").all()
    assert training_clips(corpus, ROLES, None).size == keep.sum() > train.size
    run = embed_corpus(corpus, make_embedder(REGISTRY, {"type": "stats"}), ROLES)
    assert run.trained_on == train.size and run.clips == corpus.n_clips
    info = {c.path: c for c in Corpus.open(corpus.path).columns()}["embeddings/stats"]
    assert info.producer["config"]["split"] == "train"
    with pytest.raises(LimmtError, match="no 'valid' clips"):
        training_clips(corpus, ROLES, "valid")

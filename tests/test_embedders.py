"""The built-in embedders through the embedder interface: the PAE adapter (windows, global means, saved models)
and the stats baseline."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.embedder import make_embedder
from limmt.embedding import embed_corpus
from limmt.errors import LimmtError
from limmt.executor import InlineExecutor
from limmt.formats.corpus import Corpus
from limmt.motion_features import motion_features, windows
from limmt.plugins.builtin.embedders import PaeEmbedder, PaeSettings
from limmt.plugins.builtin.physics import PhysicsScorer
from limmt.plugins.manager import build_plugin_manager
from limmt.scoring import score_corpus
from limmt.synthetic import write_corpus
from limmt.testing import make_clip

SMALL = {"type": "pae", "epochs": 1, "rate_hz": 10.0, "window_s": 2.0, "kernel_s": 1.0, "channels": 4}


@pytest.fixture(scope="module")
def scored(tmp_path_factory: pytest.TempPathFactory) -> Corpus:
    corpus = write_corpus(tmp_path_factory.mktemp("pae") / "synth.zarr", 24, 5)
    score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    return corpus


def test_both_are_registered_and_pae_is_the_default():
    registry = build_plugin_manager(load_entrypoints=False).registry
    assert registry.names("embedders") == ["pae", "stats"]
    assert isinstance(make_embedder(), PaeEmbedder)
    assert make_embedder().dimension == 16 and PaeSettings().window_s == 4.0 and PaeSettings().channels == 8


def test_a_clips_embedding_is_the_mean_of_its_windows_amplitudes_and_frequencies(scored):
    embedder = make_embedder(SMALL)
    run = embed_corpus(scored, embedder)
    assert run.trained and run.fit["windows"] > 0 and np.isfinite(run.fit["final_loss"])
    values = scored.read_column("embeddings/pae")
    assert values.shape == (scored.n_clips, 8)
    clip = scored.read_clip(3)
    config = embedder.config
    cut = windows(motion_features(clip.qpos, clip.fps, config.rate_hz, min_frames=config.frames), config.frames,
                  config.stride)
    amplitude, frequency = embedder._model.encode(cut)
    np.testing.assert_allclose(values[3], np.concatenate([amplitude.mean(axis=0), frequency.mean(axis=0)]),
                               rtol=1e-6)
    assert (values[:, 4:] >= 0).all() and (values[:, 4:] <= config.rate_hz / 2).all()  # frequencies, in Hz


def test_short_and_odd_rate_clips_embed_to_finite_values(scored):
    embedder = make_embedder(SMALL)
    embed_corpus(scored, embedder)
    rows = embedder.embed([make_clip(frames=1), make_clip(frames=5, fps=50.0), make_clip(frames=600, fps=120.0)])
    assert rows.shape == (3, 8) and np.isfinite(rows).all()


def test_a_model_reloads_and_one_of_other_settings_is_refused(scored, tmp_path):
    model = tmp_path / "pae.pt"
    first = embed_corpus(scored, make_embedder(SMALL), model=model)
    before = scored.read_column("embeddings/pae")
    again = embed_corpus(scored, make_embedder(SMALL), model=model)
    assert first.trained and not again.trained and again.model_sha256 == first.model_sha256
    np.testing.assert_allclose(scored.read_column("embeddings/pae"), before, atol=1e-6)
    with pytest.raises(LimmtError, match="other settings .*channels 4"):
        embed_corpus(scored, make_embedder({**SMALL, "channels": 3}), model=model)


def test_the_same_seed_trains_the_same_model(scored, tmp_path):
    a = embed_corpus(scored, make_embedder(SMALL), model=tmp_path / "a.pt")
    b = embed_corpus(scored, make_embedder(SMALL), model=tmp_path / "b.pt")
    assert Path(a.model).read_bytes() == Path(b.model).read_bytes()

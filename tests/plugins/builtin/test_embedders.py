"""The built-in embedders through the embedder interface: the PAE adapter (windows, global means, saved models)
and the stats baseline."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.synthetic import write_corpus
from limmt.pipeline.executor import InlineExecutor
from limmt.plugins import get_registry
from limmt.plugins.builtin.embedders import PaeEmbedder, PaeSettings
from limmt.plugins.manager import build_plugin_manager
from limmt.stages.embed.embedder import make_embedder
from limmt.stages.embed.features import motion_features, windows
from limmt.stages.embed.run import embed_corpus
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.score.run import score_corpus
from limmt.testing import make_clip

REGISTRY = get_registry()
ROLES = PhysicsScorer.roles

SMALL = {"type": "pae", "epochs": 1, "rate_hz": 10.0, "window_s": 2.0, "kernel_s": 1.0, "channels": 4}


@pytest.fixture(scope="module")
def scored(tmp_path_factory: pytest.TempPathFactory) -> Corpus:
    corpus = write_corpus(tmp_path_factory.mktemp("pae") / "synth.zarr", 24, 5)
    score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    return corpus


def test_both_are_registered_and_pae_is_the_default():
    registry = build_plugin_manager(load_entrypoints=False).registry
    assert registry.names("embedders") == ["pae", "stats"]
    assert isinstance(make_embedder(REGISTRY), PaeEmbedder)
    assert make_embedder(REGISTRY).dimension == 16 and PaeSettings().window_s == 4.0 and PaeSettings().channels == 8


def test_a_clips_embedding_is_the_mean_of_its_windows_amplitudes_and_frequencies(scored):
    embedder = make_embedder(REGISTRY, SMALL)
    run = embed_corpus(scored, embedder, ROLES)
    assert run.trained and run.fit["windows_trained_on"] > 0 and np.isfinite(run.fit["final_loss"])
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
    embedder = make_embedder(REGISTRY, SMALL)
    embed_corpus(scored, embedder, ROLES)
    rows = embedder.embed([make_clip(frames=1), make_clip(frames=5, fps=50.0), make_clip(frames=600, fps=120.0)])
    assert rows.shape == (3, 8) and np.isfinite(rows).all()


def test_a_model_reloads_and_one_of_other_settings_is_refused(scored, tmp_path):
    model = tmp_path / "pae.pt"
    first = embed_corpus(scored, make_embedder(REGISTRY, SMALL), ROLES, model=model)
    before = scored.read_column("embeddings/pae")
    again = embed_corpus(scored, make_embedder(REGISTRY, SMALL), ROLES, model=model)
    assert first.trained and not again.trained and again.model_sha256 == first.model_sha256
    np.testing.assert_allclose(scored.read_column("embeddings/pae"), before, atol=1e-6)
    with pytest.raises(LimmtError, match="other settings .*channels 4"):
        embed_corpus(scored, make_embedder(REGISTRY, {**SMALL, "channels": 3}), ROLES, model=model)


def test_the_same_seed_trains_the_same_model(scored, tmp_path):
    a = embed_corpus(scored, make_embedder(REGISTRY, SMALL), ROLES, model=tmp_path / "a.pt")
    b = embed_corpus(scored, make_embedder(REGISTRY, SMALL), ROLES, model=tmp_path / "b.pt")
    assert Path(a.model).read_bytes() == Path(b.model).read_bytes()


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    ranks = [np.argsort(np.argsort(x)).astype(float) for x in (a, b)]
    return float(np.corrcoef(*ranks)[0, 1])


def swinging_clip(frequency: float, amplitude: float, phase: np.ndarray, seconds: float = 8.0, fps: float = 30.0,
                  name: str = "swing"):
    """Every joint on a sinusoid of one frequency (Hz), its swing ``amplitude`` times a quarter of its range, each
    joint at its own phase (cycles); the root stands still."""
    from limmt.formats.clip import Clip
    from limmt.robot.spec import load_robot

    robot = load_robot()
    t = np.arange(int(seconds * fps))[:, None] / fps
    limits = robot.position_limits
    middle, quarter = limits.mean(axis=1), np.diff(limits, axis=1)[:, 0] / 4
    qpos = np.zeros((t.size, robot.nq))
    qpos[:, 2], qpos[:, 3] = 0.8, 1.0
    qpos[:, 7:] = middle + amplitude * quarter * np.sin(2 * np.pi * (frequency * t + phase))
    return Clip(name=name, fps=fps, qpos=qpos, source="test")


@pytest.fixture(scope="module")
def swings(tmp_path_factory: pytest.TempPathFactory) -> tuple[PaeEmbedder, np.ndarray, np.ndarray, np.ndarray]:
    """A PAE with the default settings trained on 80 clips of whole-body sinusoids of known frequency and amplitude,
    their embeddings and the truths."""
    from limmt.formats.producer import Producer
    from limmt.testing import make_corpus

    rng = np.random.default_rng(11)
    frequency, amplitude = rng.uniform(0.5, 3.0, 80), rng.uniform(0.2, 1.0, 80)
    clips = [swinging_clip(f, a, rng.uniform(0, 1, 29), name=f"swing_{i}")
             for i, (f, a) in enumerate(zip(frequency, amplitude))]
    corpus = make_corpus(tmp_path_factory.mktemp("swings") / "swings.zarr", clips)
    corpus = Corpus.open(corpus.path, writable=True)
    corpus.write_column("scores/physics/keep", np.ones(corpus.n_clips, dtype=bool), Producer(name="test", version="1"))
    embedder = make_embedder(REGISTRY)
    embed_corpus(corpus, embedder, ROLES)
    return embedder, corpus.read_column("embeddings/pae"), frequency, amplitude


def test_the_pae_ranks_clips_by_their_true_frequency_and_amplitude(swings, capsys):
    embedder, values, frequency, amplitude = swings
    k = embedder.config.channels
    strongest = int(values[:, :k].mean(axis=0).argmax())
    by_frequency = spearman(values[:, k + strongest], frequency)
    by_amplitude = spearman(values[:, :k].sum(axis=1), amplitude)
    with capsys.disabled():
        print(f"\n  PAE over 80 swinging clips: Spearman of the strongest channel's F with the true frequency "
              f"{by_frequency:.3f}; of the summed A with the true amplitude {by_amplitude:.3f}")
    assert by_frequency >= 0.9 and by_amplitude >= 0.9


def test_a_clip_shifted_in_time_embeds_nearer_than_another_motion(swings, capsys):
    embedder, values, _, _ = swings
    mean, scale = values.mean(axis=0), values.std(axis=0)
    rng = np.random.default_rng(12)
    held = 0
    triplets = 100
    for number in range(triplets):
        f, a = rng.uniform(0.5, 3.0), rng.uniform(0.2, 1.0)
        phase = rng.uniform(0, 1, 29)
        if number % 2:  # another frequency, at least 0.4 Hz away
            other_f, other_a = (f + rng.uniform(0.4, 1.0)) if f < 2.0 else (f - rng.uniform(0.4, 1.0)), a
        else:  # another amplitude, at least 1.5 times larger or smaller
            other_f, other_a = f, a * 1.8 if a < 0.5 else a / 1.8
        shift = rng.uniform(0.1, 0.9)  # of a period
        rows = embedder.embed([swinging_clip(f, a, phase), swinging_clip(f, a, phase + shift),
                               swinging_clip(other_f, other_a, phase)])
        anchor, shifted, other = (rows - mean) / scale
        near = np.linalg.norm(anchor - shifted)
        held += near < min(np.linalg.norm(anchor - other), np.linalg.norm(shifted - other))
    with capsys.disabled():
        print(f"\n  time-shifted copies nearer than another frequency or amplitude: {held}/{triplets}")
    assert held / triplets >= 0.95

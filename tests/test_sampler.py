"""Stage III's common part: candidates, selection size (ratio, count, ARS), the written selection and the errors
that say what to run."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.sampler import SamplerConfig, candidates_of, make_sampler, select_clips, selection_size
from limmt.testing import make_clip, make_corpus

N = 50


@pytest.fixture
def corpus(tmp_path: Path) -> Corpus:
    """A store with hand-written Stage I and II columns: 40 kept clips of 50, 45 valid, a 4-D embedding."""
    store = make_corpus(tmp_path / "c.zarr", [make_clip(frames=20, seed=i) for i in range(N)])
    store = Corpus.open(store.path, writable=True)
    rng = np.random.default_rng(0)
    made = Producer(name="test", version="1")
    keep, valid = np.arange(N) < 40, np.arange(N) < 45
    store.write_columns({"scores/physics/keep": keep, "scores/physics/valid": valid,
                         "scores/physics/s_phy": rng.uniform(90, 100, N), "scores/complexity": rng.gamma(2.0, size=N),
                         "embeddings/pae": rng.normal(size=(N, 4)) * [10.0, 1.0, 1.0, 0.1]}, made)
    return store


def test_candidates_are_the_kept_clips_standardised(corpus):
    candidates = candidates_of(corpus, SamplerConfig())
    assert candidates.clips.tolist() == list(range(40))
    np.testing.assert_allclose(candidates.embeddings.std(axis=0), 1.0)
    raw = candidates_of(corpus, SamplerConfig(standardize=False))
    np.testing.assert_array_equal(raw.embeddings, corpus.read_column("embeddings/pae")[:40])
    assert candidates_of(corpus, SamplerConfig(physics_filter=False)).clips.size == 45  # the ablation: valid clips


def test_selection_size(corpus):
    candidates = candidates_of(corpus, SamplerConfig())
    assert selection_size(candidates, SamplerConfig())[0] == 4  # 10 % by default
    assert selection_size(candidates, SamplerConfig(ratio=0.25))[0] == 10
    assert selection_size(candidates, SamplerConfig(count=7))[0] == 7
    count, ars = selection_size(candidates, SamplerConfig(ratio="auto"))
    assert ars is not None and ars.n == 40 and ars.dimension == 4 and count == ars.count
    with pytest.raises(LimmtError, match="count 41 is larger than the 40 candidates"):
        selection_size(candidates, SamplerConfig(count=41))
    with pytest.raises(ValueError, match="ratio or count, not both"):
        SamplerConfig(ratio=0.1, count=3)
    with pytest.raises(ValueError, match=r"ratio must lie in \(0, 1\]"):
        SamplerConfig(ratio=1.5)


def test_a_selection_is_written_with_its_inputs(corpus):
    run = select_clips(corpus, make_sampler({"type": "wfps", "count": 5}), "main")
    stored = corpus.read_selection("main")
    assert stored.tolist() == run.clips.tolist() and len(stored) == 5 and set(stored) <= set(range(40))
    producer = {s.name: s for s in corpus.selections()}["main"].producer
    assert producer["name"] == "wfps" and producer["config"]["count"] == 5
    assert set(producer["config"]["inputs"]) == {"scores/physics/keep", "scores/complexity", "scores/physics/s_phy",
                                                 "embeddings/pae"}


def test_errors_say_what_to_run(tmp_path, corpus):
    bare = make_corpus(tmp_path / "bare.zarr", [make_clip(frames=20, seed=i) for i in range(3)])
    with pytest.raises(LimmtError, match="no scores/physics/keep column; run `limmt score"):
        candidates_of(bare, SamplerConfig())
    with pytest.raises(LimmtError, match="no embeddings/stats column; choose one of the embeddings there: pae"):
        candidates_of(corpus, SamplerConfig(embedding="stats"))
    broken = corpus.read_column("embeddings/pae")
    broken[3] = np.nan
    corpus.write_column("embeddings/pae", broken, Producer(name="test", version="1"))
    with pytest.raises(LimmtError, match="non-finite rows for 1 candidates .*--retrain"):
        candidates_of(corpus, SamplerConfig())

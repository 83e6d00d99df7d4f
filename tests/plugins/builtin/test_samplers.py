"""The built-in samplers: each one's rule, and what WFPS covers of a corpus against a random subset."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.plugins import get_registry
from limmt.plugins.manager import build_plugin_manager
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.select.sampler import Candidates, make_sampler
from limmt.stages.select.wfps import weighted_fps

REGISTRY = get_registry()
ROLES = PhysicsScorer.roles


@pytest.fixture
def candidates() -> Candidates:
    rng = np.random.default_rng(1)
    n = 300
    centres = rng.normal(size=(6, 8)) * 5
    labels = rng.choice(6, n, p=[0.4, 0.3, 0.15, 0.1, 0.04, 0.01])
    return Candidates(np.arange(0, 2 * n, 2), centres[labels] + rng.normal(size=(n, 8)), rng.gamma(2.0, size=n),
                      rng.uniform(80, 100, n))


def test_every_sampler_is_registered():
    registry = build_plugin_manager(load_entrypoints=False).registry
    assert set(registry.names("samplers")) == {"wfps", "fps", "complexity", "random", "cluster-wfps", "physics-top",
                                               "all"}


def test_each_rule(candidates):
    wfps = make_sampler(REGISTRY, {"type": "wfps", "alpha": 0.9}).choose(candidates, 30)
    np.testing.assert_array_equal(wfps, weighted_fps(candidates.embeddings, candidates.complexity, 30, 0.9))
    fps = make_sampler(REGISTRY, {"type": "fps"}).choose(candidates, 30)
    np.testing.assert_array_equal(fps, weighted_fps(candidates.embeddings, candidates.complexity, 30, 1.0))
    top = make_sampler(REGISTRY, {"type": "complexity"}).choose(candidates, 30)
    assert set(top) == set(np.argsort(-candidates.complexity)[:30])
    best = make_sampler(REGISTRY, {"type": "physics-top"}).choose(candidates, 30)
    assert candidates.score[best].min() >= np.sort(candidates.score)[-30]
    first = make_sampler(REGISTRY, {"type": "random", "seed": 4}).choose(candidates, 30)
    again = make_sampler(REGISTRY, {"type": "random", "seed": 4}).choose(candidates, 30)
    assert len(set(first)) == 30 and (first == again).all()
    assert set(first) != set(make_sampler(REGISTRY, {"type": "random", "seed": 5}).choose(candidates, 30))
    assert make_sampler(REGISTRY, {"type": "all"}).choose(candidates, 30).tolist() == list(range(300))


def test_cluster_wfps_gives_each_cluster_its_share(candidates):
    from limmt.stages.select.kmeans import kmeans

    chosen = make_sampler(REGISTRY, {"type": "cluster-wfps", "clusters": 6}).choose(candidates, 40)
    assert len(set(chosen.tolist())) == 40
    labels, _ = kmeans(candidates.embeddings, 6, seed=0)
    sizes, picked = np.bincount(labels), np.bincount(labels[chosen], minlength=labels.max() + 1)
    assert (np.abs(picked - 40 * sizes / sizes.sum()) < 1.0).all()  # proportional, rounded by largest remainders


def test_wfps_covers_a_skewed_corpus_where_random_subsets_miss(tmp_path, capsys):
    """Synthetic clips of the seven behaviours in skewed numbers, through Stage I and the default PAE: WFPS at 10 %
    takes every behaviour; random 10 % subsets miss the rare ones in many seeds."""
    from limmt.formats.corpus import Corpus
    from limmt.formats.synthetic import Synthesizer
    from limmt.pipeline.executor import InlineExecutor
    from limmt.stages.embed.embedder import make_embedder
    from limmt.stages.embed.run import embed_corpus
    from limmt.stages.score.run import score_corpus
    from limmt.stages.select.sampler import select_clips
    from limmt.testing import make_corpus

    counts = {"walk": 110, "stand": 90, "step": 70, "squat": 60, "turn": 50, "jump": 8, "dance": 6}
    synthesizer = Synthesizer()
    clips, behaviours = [], []
    for behaviour, count in counts.items():
        for index in range(count):
            clips.append(synthesizer.clip(7, len(clips), behaviour=behaviour, artifact="none").clip)
            behaviours.append(behaviour)
    corpus = Corpus.open(make_corpus(tmp_path / "skewed.zarr", clips).path, writable=True)
    score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    embed_corpus(corpus, make_embedder(REGISTRY), ROLES)
    labels = np.array(behaviours)
    kept = np.flatnonzero(corpus.read_column("scores/physics/keep"))
    present = set(labels[kept])
    wfps = select_clips(corpus, make_sampler(REGISTRY, {"type": "wfps"}), "wfps", ROLES)
    covered = set(labels[wfps.clips])
    seeds = 20
    missing = [len(present - set(labels[select_clips(corpus, make_sampler(REGISTRY, {"type": "random", "seed": s}),
                                                     f"random-{s}", ROLES).clips])) for s in range(seeds)]
    with capsys.disabled():
        print(f"\n  skewed corpus ({len(kept)} kept, behaviours {dict(counts)}): wfps 10 % covers "
              f"{len(covered)}/{len(present)} behaviours; random 10 % misses one or more in "
              f"{sum(m > 0 for m in missing)}/{seeds} seeds (mean {np.mean(missing):.2f} missed)")
    assert covered == present
    assert sum(m > 0 for m in missing) >= seeds // 4

"""The built-in samplers: the paper's Global Weighted FPS (Algorithm 1) and the baselines of its ablations (§4.3,
Appendix "Global vs. Clustered Selection")."""

from __future__ import annotations

import numpy as np
from pydantic import Field

import limmt
from limmt.plugins.hookspecs import Register
from limmt.stages.select.kmeans import kmeans
from limmt.stages.select.sampler import Candidates, Sampler, SamplerConfig
from limmt.stages.select.wfps import weighted_fps


class WfpsConfig(SamplerConfig):
    alpha: float = Field(0.99, ge=0, le=1, description="weight of the distance term; 1 − alpha weighs complexity")


class Wfps(Sampler):
    """Global Weighted FPS: from the most complex clip, repeatedly the candidate maximising α·D̂ + (1 − α)·Ĉ."""

    name = "wfps"
    description = "Global Weighted FPS over the embeddings, biased to complex clips (paper Algorithm 1)"
    Config = WfpsConfig

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        return weighted_fps(candidates.embeddings, candidates.complexity, count, self.config.alpha)


class Fps(Sampler):
    """Plain farthest point sampling from the same anchor (α = 1)."""

    name = "fps"
    description = "farthest point sampling from the most complex clip (alpha = 1)"

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        return weighted_fps(candidates.embeddings, candidates.complexity, count, 1.0)


class Complexity(Sampler):
    """The most complex clips (α = 0); ties to the lowest index."""

    name = "complexity"
    description = "the top-K clips by complexity (alpha = 0)"
    uses = frozenset({"complexity"})

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        return np.argsort(-candidates.complexity, kind="stable")[:count]


class PhysicsTop(Sampler):
    """The clips with the highest score (S_phy for the physics scorer); ties to the lowest index."""

    name = "physics-top"
    description = "the top-K clips by the scorer's score (S_phy)"
    uses = frozenset({"score"})

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        return np.argsort(-candidates.score, kind="stable")[:count]


class RandomConfig(SamplerConfig):
    seed: int = Field(0, ge=0, description="the same seed, the same selection")


class RandomSampler(Sampler):
    """A uniformly random subset."""

    name = "random"
    description = "a seeded uniformly random subset"
    Config = RandomConfig
    uses = frozenset()

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        return np.random.default_rng(self.config.seed).choice(candidates.clips.size, count, replace=False)


class AllKept(Sampler):
    """Every candidate, whatever the ratio: with the kept clips, the physics filter alone (GQS 100 %); with
    ``candidates: all``, the full data; with an exclusion list, that list's filter (PHC's)."""

    name = "all"
    description = "every candidate (kept: the physics filter alone; candidates: all: the full data)"
    sized = False
    uses = frozenset()

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        return np.arange(candidates.clips.size)


class ClusterWfpsConfig(WfpsConfig):
    clusters: int = Field(20, ge=1, description="k-means clusters over the embeddings")
    seed: int = Field(0, ge=0, description="seeds k-means")


class ClusterWfps(Sampler):
    """k-means on the embeddings, then WFPS inside each cluster with a quota proportional to its size (largest
    remainders get the leftover picks, ties to the lower cluster)."""

    name = "cluster-wfps"
    description = "k-means clusters, then WFPS in each with a quota proportional to its size"
    Config = ClusterWfpsConfig

    def choose(self, candidates: Candidates, count: int) -> np.ndarray:
        config = self.config
        labels, _ = kmeans(candidates.embeddings, min(config.clusters, candidates.clips.size), seed=config.seed)
        sizes = np.bincount(labels)
        exact = count * sizes / sizes.sum()
        quota = np.floor(exact).astype(np.int64)
        leftover = count - quota.sum()
        quota[np.argsort(-(exact - quota), kind="stable")[:leftover]] += 1
        chosen = []
        for cluster in np.flatnonzero(quota):
            members = np.flatnonzero(labels == cluster)
            picks = weighted_fps(candidates.embeddings[members], candidates.complexity[members],
                                 int(min(quota[cluster], members.size)), config.alpha)
            chosen.append(members[picks])
        return np.concatenate(chosen)


@limmt.hookimpl
def register_samplers(register: Register) -> None:
    for sampler in (Wfps, Fps, Complexity, RandomSampler, ClusterWfps, PhysicsTop, AllKept):
        register(sampler)

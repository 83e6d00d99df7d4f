"""The scorer interface: producers, failure rows, building the scorer a spec's score block names, and the scorer as
it scored a store."""

from __future__ import annotations

import math

import numpy as np
import pytest

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.pipeline.spec import parse_spec
from limmt.plugins import get_registry
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.score.scorer import make_scorer, stored_scorer
from limmt.testing import make_clip, make_corpus

REGISTRY = get_registry()


def test_the_default_scorer_is_physics_with_the_papers_settings():
    scorer = make_scorer(REGISTRY)
    assert isinstance(scorer, PhysicsScorer)
    assert scorer.producer.config_hash == PhysicsScorer().producer.config_hash


def test_a_spec_block_and_the_defaults_spelled_out_give_one_config_hash():
    spec = parse_spec("corpus: {store: s}\nscore: {type: physics, threshold: 90}\n")
    default = make_scorer(REGISTRY).producer.config_hash
    assert make_scorer(REGISTRY, spec.score).producer.config_hash == default
    assert make_scorer(REGISTRY, {"type": "physics", "threshold": 80}).producer.config_hash != default


def test_an_unknown_scorer_lists_the_choices():
    with pytest.raises(UnknownChoiceError, match="unknown scorer 'phys'.*physics"):
        make_scorer(REGISTRY, {"type": "phys"})


def test_the_default_failure_row_blanks_every_column():
    scorer = make_scorer(REGISTRY)
    row = scorer.failure("boom")
    assert row.keys() == scorer.columns().keys()
    for path, kind in scorer.columns().items():
        value = row[path]
        assert (math.isnan(value) if kind is float else value is False if kind is bool else "boom" in value), path


def test_the_stored_scorer_has_the_config_that_scored_the_store_or_else_its_defaults(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=20, seed=i) for i in range(3)])
    with pytest.raises(LimmtError, match="the physics scorer has not scored it; run `limmt score"):
        stored_scorer(REGISTRY, corpus)
    default = stored_scorer(REGISTRY, corpus, "physics", or_defaults=True)  # a store before Stage I
    assert isinstance(default, PhysicsScorer) and default.producer == make_scorer(REGISTRY).producer
    with pytest.raises(UnknownChoiceError, match="unknown scorer 'phys'"):
        stored_scorer(REGISTRY, corpus, "phys", or_defaults=True)
    strict = make_scorer(REGISTRY, {"type": "physics", "threshold": 80})
    corpus.write_columns({path: np.zeros(3, dtype=bool) if kind is bool else np.zeros(3) if kind is float
                          else np.full(3, "") for path, kind in strict.columns().items()}, strict.producer)
    for or_defaults in (False, True):
        scorer = stored_scorer(REGISTRY, corpus, or_defaults=or_defaults)
        assert scorer.config.threshold == 80 and scorer.producer.config_hash == strict.producer.config_hash

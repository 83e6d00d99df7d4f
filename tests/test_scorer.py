"""The scorer interface: producers, failure rows, and building the scorer a spec's score block names."""

from __future__ import annotations

import math

import pytest

from limmt.errors import UnknownChoiceError
from limmt.plugins.builtin.physics import PhysicsScorer
from limmt.scorer import make_scorer
from limmt.spec import parse_spec


def test_the_default_scorer_is_physics_with_the_papers_settings():
    scorer = make_scorer()
    assert isinstance(scorer, PhysicsScorer)
    assert scorer.producer.config_hash == PhysicsScorer().producer.config_hash


def test_a_spec_block_and_the_defaults_spelled_out_give_one_config_hash():
    spec = parse_spec("corpus: {store: s}\nscore: {type: physics, threshold: 90}\n")
    assert make_scorer(spec.score).producer.config_hash == make_scorer().producer.config_hash
    assert make_scorer({"type": "physics", "threshold": 80}).producer.config_hash != make_scorer().producer.config_hash


def test_an_unknown_scorer_lists_the_choices():
    with pytest.raises(UnknownChoiceError, match="unknown scorer 'phys'.*physics"):
        make_scorer({"type": "phys"})


def test_the_default_failure_row_blanks_every_column():
    scorer = make_scorer()
    row = scorer.failure("boom")
    assert row.keys() == scorer.columns().keys()
    for path, kind in scorer.columns().items():
        value = row[path]
        assert (math.isnan(value) if kind is float else value is False if kind is bool else "boom" in value), path

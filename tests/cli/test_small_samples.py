"""Figures over too few candidates say so: ARS (d_eff), the PCA and FPS on fewer than ``SMALL_SAMPLE`` candidates
carry one warning, the same sentence in ``limmt select``, ``limmt analyze ars`` and the report's numbers."""

from __future__ import annotations

import json

import numpy as np
from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.producer import Producer
from limmt.plugins import get_registry
from limmt.report.numbers import ars_numbers
from limmt.stages.score.scorer import scorer_roles
from limmt.stages.select.ars import SMALL_SAMPLE, adaptive_ratio, small_sample
from limmt.testing import make_clip, make_corpus


def scored_store(path, clips: int):
    """``clips`` clips, every one kept by the physics scorer's columns, with a 16-D embedding of full rank."""
    corpus = make_corpus(path, [make_clip(frames=20, seed=i) for i in range(clips)])
    roles = scorer_roles(get_registry())
    rng = np.random.default_rng(0)
    corpus.write_columns({roles["keep"]: np.ones(clips, bool), roles["valid"]: np.ones(clips, bool),
                          roles["score"]: rng.uniform(90, 100, clips),
                          "embeddings/stats": rng.normal(size=(clips, 16))}, Producer(name="test", version="1"))
    return corpus.path


def run(*args: object) -> object:
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_the_warning_starts_below_the_threshold():
    assert small_sample(SMALL_SAMPLE) is None and small_sample(1000) is None
    assert small_sample(SMALL_SAMPLE - 1).startswith(f"small sample (n = {SMALL_SAMPLE - 1} < {SMALL_SAMPLE} "
                                                     f"candidates): d_eff, the principal components and farthest")
    few = adaptive_ratio(np.random.default_rng(1).normal(size=(8, 16)))
    assert few.d_eff < 8 and ars_numbers(few)["small_sample"] == small_sample(8)
    assert ars_numbers(adaptive_ratio(np.random.default_rng(1).normal(size=(60, 16))))["small_sample"] is None


def test_select_and_analyze_ars_say_a_small_sample_is_degenerate(tmp_path):
    store = scored_store(tmp_path / "few.zarr", 12)
    warning = small_sample(12)
    chosen = run("select", store, "--sampler", "fps", "--count", 3)
    assert chosen.exit_code == 0, chosen.output
    assert f"warning: {warning}" in " ".join(chosen.stderr.split())  # however the console wraps it
    report = json.loads(run("select", store, "--sampler", "fps", "--count", 3, "--json").stdout)["fps"]
    assert report["small_sample"] == warning
    ars = run("analyze", "ars", store)
    assert ars.exit_code == 0 and f"warning: {warning}" in " ".join(ars.stderr.split())
    assert json.loads(run("analyze", "ars", store, "--json").stdout)["small_sample"] == warning
    enough = scored_store(tmp_path / "enough.zarr", SMALL_SAMPLE)
    quiet = run("select", enough, "--sampler", "fps", "--count", 3)
    assert quiet.exit_code == 0 and "small sample" not in quiet.stderr
    assert json.loads(run("analyze", "ars", enough, "--json").stdout)["small_sample"] is None

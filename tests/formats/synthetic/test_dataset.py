"""The synthetic dataset: deterministic per (seed, index), named and labelled, artifacts spread evenly, and written
as a labelled store by the CLI."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.formats.synthetic import BEHAVIOURS, has_artifact, synthesize


def test_same_seed_same_clips_and_clip_i_does_not_depend_on_the_count() -> None:
    first = list(synthesize(6, seed=3))
    again = list(synthesize(9, seed=3))[:6]
    other = list(synthesize(6, seed=4))
    for a, b in zip(first, again):
        assert a.clip.qpos.tobytes() == b.clip.qpos.tobytes()
        assert (a.behaviour, a.artifact, a.magnitude) == (b.behaviour, b.artifact, b.magnitude)
        assert a.clip.name == b.clip.name
    assert all(a.clip.qpos.tobytes() != b.clip.qpos.tobytes() for a, b in zip(first, other))


def test_clips_are_named_sourced_and_labelled() -> None:
    for item in synthesize(8, seed=0):
        assert item.clip.source == "synthetic"
        assert item.clip.name == f"synth_{int(item.clip.name.split('_')[1]):06d}_{item.behaviour}"
        assert item.behaviour in BEHAVIOURS
        assert (item.artifact == "none") == (item.magnitude == 0.0)


def test_artifact_share_is_met_for_any_prefix() -> None:
    for share in (0.0, 0.3, 0.5, 1.0):
        for n in (10, 101, 1000):
            count = sum(has_artifact(i, share) for i in range(n))
            assert abs(count - n * share) <= 1


def test_cli_writes_a_labelled_store(tmp_path: Path) -> None:
    store = tmp_path / "synth.zarr"
    runner = CliRunner()
    result = runner.invoke(cli, ["corpus", "synth", "--clips", "40", "--seed", "1", "--out", str(store),
                                 "--artifact-share", "0.25"])
    assert result.exit_code == 0, result.output
    info = runner.invoke(cli, ["corpus", "info", str(store), "--json"])
    columns = {c["path"] for c in json.loads(info.output)["columns"]}
    assert {"labels/artifact", "labels/artifact_magnitude", "labels/behaviour"} <= columns
    corpus = Corpus.open(store)
    artifacts = corpus.read_column("labels/artifact")
    assert corpus.n_clips == 40 and (artifacts != "none").sum() == 10
    assert set(Counter(corpus.read_column("labels/behaviour").tolist())) <= set(BEHAVIOURS)
    magnitude = corpus.read_column("labels/artifact_magnitude")
    assert ((magnitude == 0) == (artifacts == "none")).all()
    assert {c.producer["name"] for c in corpus.columns()} == {"synthetic"}

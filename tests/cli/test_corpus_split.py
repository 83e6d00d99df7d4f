"""`limmt corpus split`: a held-out test split written into a store, and the errors around it."""

from __future__ import annotations

import json

from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.formats.synthetic import write_corpus


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_corpus_split_holds_out_a_share_and_keeps_it_unless_forced(tmp_path):
    store = tmp_path / "c.zarr"
    write_corpus(store, 40, 0)
    result = run("corpus", "split", store, "--test", 0.2, "--by", "clip", "--seed", 4, "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    split = Corpus.open(store).clip_column("split")
    assert summary["clips"] == {"train": int((split == "train").sum()), "test": int((split == "test").sum())}
    assert summary["clips"]["test"] == 8 and summary["groups"] == 40
    again = run("corpus", "split", store, "--test", 0.3)
    assert again.exit_code == 2 and "already holds a split (8 test clips" in again.stderr
    forced = run("corpus", "split", store, "--test", 0.3, "--by", "clip", "--force")
    assert forced.exit_code == 0 and "12 test (30.0%)" in forced.stderr
    bad = run("corpus", "split", store, "--test", 1.5)
    assert bad.exit_code == 2 and "--test" in bad.stderr

"""``limmt corpus subset`` and ``limmt corpus merge``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.synthetic import write_corpus
from limmt.formats.where import clips_where
from tests.formats.test_human_corpus import make_human, make_human_corpus


def run(*args: object):
    return CliRunner().invoke(cli, [str(a) for a in args])


def synthetic(path: Path) -> Corpus:
    corpus = write_corpus(path, clips=12, seed=2)
    corpus.write_selection("best", [0, 3, 8], Producer(name="picker", version="1"))
    return corpus


def test_subset_where_then_merge_with_the_rest_gives_the_store_back(tmp_path: Path) -> None:
    store = synthetic(tmp_path / "s.zarr")
    expr = 'labels/artifact == "none" and length > 120'
    result = run("corpus", "subset", store.path, "--where", expr, "--out", tmp_path / "a.zarr", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    chosen = clips_where(store, expr)
    assert 0 < chosen.size < store.n_clips
    assert (summary["clips"], summary["of_clips"], summary["where"]) == (chosen.size, 12, expr)
    assert summary["frames"] == int(store.clip_column("length")[chosen].sum())
    assert summary["columns"] == ["labels/artifact", "labels/artifact_magnitude", "labels/behaviour"]
    subset = Corpus.open(tmp_path / "a.zarr")
    np.testing.assert_array_equal(subset.clip_column("clip_id"), store.clip_column("clip_id")[chosen])
    rest = run("corpus", "subset", store.path, "--where", f"not ({expr})", "--out", tmp_path / "b.zarr")
    assert rest.exit_code == 0 and rest.stdout == "", rest.output
    assert "of 12 clips" in rest.stderr and "b.zarr" in rest.stderr

    merged = run("corpus", "merge", tmp_path / "a.zarr", tmp_path / "b.zarr", store.path, "--out",
                 tmp_path / "m.zarr", "--json")
    assert merged.exit_code == 0, merged.output
    summary = json.loads(merged.stdout)
    assert (summary["clips"], summary["skipped"]) == (12, 12)
    assert [entry["skipped"] for entry in summary["inputs"]] == [0, 0, 12]
    assert summary["dropped_selections"][str(store.path)] == ["best"]
    back = Corpus.open(tmp_path / "m.zarr")
    assert sorted(back.clip_column("clip_id").tolist()) == sorted(store.clip_column("clip_id").tolist())
    assert "sound" in run("corpus", "validate", tmp_path / "m.zarr").stderr


def test_subset_by_selection_keeps_it_renumbered(tmp_path: Path) -> None:
    store = synthetic(tmp_path / "s.zarr")
    result = run("corpus", "subset", store.path, "--selection", "best", "--out", tmp_path / "a.zarr", "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["selections"] == ["best"]
    subset = Corpus.open(tmp_path / "a.zarr")
    np.testing.assert_array_equal(subset.read_selection("best"), [0, 1, 2])
    np.testing.assert_array_equal(subset.clip_column("name"), store.clip_column("name")[[0, 3, 8]])


def test_subset_errors(tmp_path: Path) -> None:
    store = synthetic(tmp_path / "s.zarr")
    out = tmp_path / "a.zarr"
    unknown = run("corpus", "subset", store.path, "--selection", "worst", "--out", out)
    assert unknown.exit_code == 2 and "has no selection 'worst'; selections: best" in unknown.stderr
    for options in ([], ["--selection", "best", "--where", "True"]):
        both = run("corpus", "subset", store.path, *options, "--out", out)
        assert both.exit_code == 2 and "exactly one of --selection NAME and --where EXPR" in both.stderr
    unsafe = run("corpus", "subset", store.path, "--where", '__import__("os").system("touch x")', "--out", out)
    assert unsafe.exit_code == 2 and "a function call is not allowed" in unsafe.stderr
    none = run("corpus", "subset", store.path, "--where", 'source == "nowhere"', "--out", out)
    assert none.exit_code == 2 and "holds for none of the 12 clips" in none.stderr
    assert not out.exists()
    taken = run("corpus", "subset", store.path, "--where", "True", "--out", store.path)
    assert taken.exit_code == 2 and "already exists" in taken.stderr


def test_merge_refuses_stores_of_another_kind(tmp_path: Path) -> None:
    store = synthetic(tmp_path / "s.zarr")
    make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0)])
    result = run("corpus", "merge", store.path, tmp_path / "h.zarr", "--out", tmp_path / "m.zarr")
    assert result.exit_code == 2
    assert f"cannot merge {tmp_path / 'h.zarr'}: it holds human motion" in result.stderr
    assert not (tmp_path / "m.zarr").exists()

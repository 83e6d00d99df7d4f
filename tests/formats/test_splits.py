"""limmt.formats.splits: holding out whole groups of clips as the test split."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from limmt.errors import CorpusError, LimmtError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.segments import segment_corpus
from limmt.formats.splits import assign_split, group_keys, split_corpus, split_counts, split_mask
from limmt.testing import make_clip, make_corpus


def files_corpus(path, files: int = 20, per_file: int = 3) -> Corpus:
    clips = [make_clip(frames=30 + i, seed=i, name=f"f{i // per_file}_{i % per_file}") for i in range(files * per_file)]
    clips = [dataclasses.replace(clip, file=f"take{i // per_file}.csv") for i, clip in enumerate(clips)]
    return make_corpus(path, clips)


def test_a_fifth_held_out_by_file_keeps_each_file_on_one_side(tmp_path):
    corpus = files_corpus(tmp_path / "c.zarr")
    done = split_corpus(Corpus.open(corpus.path, writable=True), 0.2, seed=3)
    corpus = Corpus.open(corpus.path)
    split, files = corpus.clip_column("split"), corpus.clip_column("file")
    assert 0.15 <= (split == "test").mean() <= 0.25
    assert all(len(set(split[files == name].tolist())) == 1 for name in set(files.tolist()))
    assert done.counts == split_counts(corpus) and done.groups == 20 and done.test_groups == 4
    assert split_mask(corpus, "test").sum() == done.counts["test"]
    again = split_corpus(Corpus.open(corpus.path, writable=True), 0.2, seed=3, force=True)
    assert again.counts == done.counts  # the same seed holds out the same groups


def test_an_existing_split_is_kept_unless_forced(tmp_path):
    corpus = files_corpus(tmp_path / "c.zarr", files=5)
    split_corpus(Corpus.open(corpus.path, writable=True), 0.2)
    with pytest.raises(CorpusError, match="already holds a split .*--force"):
        split_corpus(Corpus.open(corpus.path, writable=True), 0.3)


def test_groups_are_held_out_whole_and_near_the_share():
    keys = np.array(["a"] * 50 + ["b"] * 10 + ["c"] * 10 + ["d"] * 30)
    values, held, groups = assign_split(keys, 0.2, seed=0)
    assert groups == 4 and all(len(set(values[keys == key].tolist())) == 1 for key in "abcd")
    assert (values == "test").sum() in (10, 20, 30)  # never the 50-clip group, which overshoots
    with pytest.raises(LimmtError, match="1 group"):
        assign_split(np.array(["a", "a"]), 0.2, seed=0)
    with pytest.raises(LimmtError, match="0, 1"):
        assign_split(keys, 1.0, seed=0)


def test_segments_of_one_clip_stay_together_by_clip(tmp_path):
    parent = make_corpus(tmp_path / "p.zarr", [make_clip(frames=300, seed=i, name=f"c{i}") for i in range(10)])
    segments = segment_corpus(parent, tmp_path / "s.zarr", 60)
    keys = group_keys(segments, "clip")
    assert np.array_equal(keys, segments.clip_column("parent"))
    split_corpus(segments, 0.3, by="clip", seed=1)
    split = Corpus.open(segments.path).clip_column("split")
    parents = segments.clip_column("parent")
    assert all(len(set(split[parents == p].tolist())) == 1 for p in set(parents.tolist()))
    with pytest.raises(UnknownChoiceError, match="choose one of: clip, file, source"):
        group_keys(segments, "subject")


def test_split_mask_says_what_splits_there_are(tmp_path):
    corpus = files_corpus(tmp_path / "c.zarr", files=3)
    with pytest.raises(LimmtError, match=r"no 'test' clips \(clips per split: train 9\).*limmt corpus split"):
        split_mask(corpus, "test")
    assert split_mask(corpus, None).all()

"""Reading a corpus store: clips by index, id or name (or by name and file), many clips in any order, and the
per-clip scalar columns."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.human.skeletons import LAFAN1
from limmt.testing import make_clip, make_corpus, make_human_motion


def test_read_many_in_any_order_matches_single_reads(tmp_path):
    clips = [make_clip(frames=30, seed=i) for i in range(8)]
    corpus = make_corpus(tmp_path / "c.zarr", clips)
    order = [5, 0, 7, 1, 2, 3]
    for index, clip in zip(order, corpus.read_clips(order)):
        np.testing.assert_array_equal(clip.qpos, clips[index].qpos)
    assert [c.name for c in corpus.iter_clips()] == [c.name for c in clips]
    with pytest.raises(LimmtError, match="out of range"):
        corpus.read_clips([8])


def test_clips_are_found_by_index_id_or_name(tmp_path):
    clips = [make_clip(seed=0, name="3"), make_clip(seed=1, name="walk")]
    corpus = make_corpus(tmp_path / "c.zarr", clips)
    assert corpus.index_of("walk") == 1 and corpus.index_of(clips[1].content_id) == 1
    assert corpus.index_of("3") == 0  # a name wins over the index it spells
    assert corpus.index_of("1") == 1 and corpus.index_of(-1) == 1
    with pytest.raises(LimmtError, match="out of range"):
        corpus.index_of("7")
    with pytest.raises(LimmtError, match="no clip with id or name 'run'"):
        corpus.index_of("run")


def test_a_clip_is_found_by_name_and_file(tmp_path):
    clips = [dataclasses.replace(make_clip(seed=0, name="walk"), file="a.csv"),
             dataclasses.replace(make_clip(seed=1, name="walk"), file="b.csv"),
             dataclasses.replace(make_clip(seed=2, name="run"), file="b.csv")]
    corpus = make_corpus(tmp_path / "c.zarr", clips)
    assert corpus.find_clip("walk", "b.csv") == 1 and corpus.find_clip("run", "b.csv") == 2
    assert corpus.find_clip("run", "a.csv") is None and corpus.find_clip("jump", "") is None


def test_scalar_columns_are_the_clip_table_and_each_derived_column_with_a_value_per_clip(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(seed=i, frames=30 + i) for i in range(3)])
    corpus.write_columns({"scores/x/value": np.array([1.5, 2.0, 3.0]), "embeddings/e": np.zeros((3, 4))},
                         Producer(name="test", version="1"))
    columns = corpus.scalar_columns()
    assert list(columns) == ["clip_id", "name", "source", "fps", "length", "scores/x/value"]  # no (N, D) column
    assert columns["length"].tolist() == [30, 31, 32] and columns["scores/x/value"].tolist() == [1.5, 2.0, 3.0]
    assert [values.tolist() for values in corpus.scalar_columns(limit=2).values()][1] == ["clip_0", "clip_1"]
    assert all(values.size == 0 for values in corpus.scalar_columns(limit=0).values())
    assert corpus.scalar_columns(limit=7)["clip_id"].size == 3
    with corpus.writer() as writer:  # a column written before this clip does not cover it: left out
        writer.append(make_clip(seed=9))
    assert list(corpus.scalar_columns()) == ["clip_id", "name", "source", "fps", "length"]


def test_a_human_stores_scalar_columns_add_height_and_gender(tmp_path):
    corpus = Corpus.create_human(tmp_path / "h.zarr", LAFAN1)
    with corpus.writer() as writer:
        writer.append(make_human_motion(seed=0))
    columns = corpus.scalar_columns()
    assert list(columns) == ["clip_id", "name", "source", "fps", "length", "height", "gender"]
    assert np.isnan(columns["height"][0]) and columns["gender"].tolist() == [""]


def test_a_clip_column_must_cover_every_clip(tmp_path):
    corpus = Corpus.open(make_corpus(tmp_path / "c.zarr", [make_clip(frames=10, seed=i) for i in range(3)]).path,
                         writable=True)
    with pytest.raises(LimmtError, match=r"has no scores/x/v column; run it first"):
        corpus.read_clip_column("scores/x/v", "run it first")
    corpus.write_column("scores/x/v", np.arange(3.0), Producer(name="t", version="1"))
    np.testing.assert_array_equal(corpus.read_clip_column("scores/x/v", "run it first"), [0.0, 1.0, 2.0])
    with corpus.writer() as writer:
        writer.append(make_clip(frames=10, seed=9))
    with pytest.raises(LimmtError, match=r"scores/x/v covers 3 of 4 clips; run it again"):
        Corpus.open(corpus.path).read_clip_column("scores/x/v", "run it again")

"""The Corpus facade: creating and opening stores, format checks, the summary, and the names it re-exports."""

from __future__ import annotations

import numpy as np
import pytest
import zarr

from limmt.errors import CorpusError, CorpusVersionError
from limmt.formats import corpus as corpus_module
from limmt.formats import layout, metadata, writer
from limmt.formats.corpus import Corpus
from limmt.robot.spec import load_robot
from limmt.testing import make_clip, make_corpus


def test_create_append_and_read_back(tmp_path):
    clips = [make_clip(frames=40 + i, fps=30 if i % 2 else 50, seed=i) for i in range(6)]
    corpus = make_corpus(tmp_path / "c.zarr", clips)
    reopened = Corpus.open(tmp_path / "c.zarr")
    assert reopened.n_clips == 6 and reopened.n_frames == sum(c.length for c in clips)
    for i, clip in enumerate(clips):
        back = reopened.read_clip(i)
        np.testing.assert_array_equal(back.qpos, clip.qpos)
        assert (back.name, back.fps, back.source) == (clip.name, clip.fps, clip.source)
    assert reopened.read_clip(clips[2].name).name == clips[2].name
    assert reopened.read_clip(clips[3].content_id).name == clips[3].name
    assert corpus.attrs["format"] == "limmt-corpus" and corpus.format_version == metadata.FORMAT_VERSION == "1.2"
    assert corpus.attrs["robot"]["joint_names"] == list(load_robot().joint_names)


def test_newer_major_version_is_refused_and_older_minor_is_read(tmp_path):
    make_corpus(tmp_path / "c.zarr", [make_clip(seed=0)])
    root = zarr.open_group(tmp_path / "c.zarr", mode="r+")
    root.attrs["format_version"] = "2.0"
    with pytest.raises(CorpusVersionError, match="format 2.0, newer than this limmt .* upgrade limmt"):
        Corpus.open(tmp_path / "c.zarr")
    root.attrs["format_version"] = "1.7"
    with pytest.warns(UserWarning, match="newer than 1.2"):
        assert Corpus.open(tmp_path / "c.zarr").n_clips == 1


def test_refuses_what_is_not_a_corpus(tmp_path):
    with pytest.raises(CorpusError, match="does not exist"):
        Corpus.open(tmp_path / "missing.zarr")
    zarr.open_group(tmp_path / "other.zarr", mode="w").attrs["format"] = "something"
    with pytest.raises(CorpusError, match="not a limmt corpus"):
        Corpus.open(tmp_path / "other.zarr")
    make_corpus(tmp_path / "c.zarr", [])
    with pytest.raises(CorpusError, match="already exists"):
        Corpus.create(tmp_path / "c.zarr", load_robot())
    with pytest.raises(CorpusError, match="read-only"):
        Corpus.open(tmp_path / "c.zarr").writer()


def test_summary_counts_fps_and_sources(limmt_tiny_corpus):
    summary = limmt_tiny_corpus.summary()
    assert summary["clips"] == 5 and summary["frames"] == sum(45 + 15 * i for i in range(5))
    assert summary["fps"] == {"30": 2, "50": 3} and summary["sources"] == {"alpha": 3, "beta": 2}
    expected = sum((45 + 15 * i) / (30 if i % 2 else 50) for i in range(5))
    assert summary["duration_s"] == pytest.approx(expected)


def test_the_facade_re_exports_what_callers_import_from_it():
    for name in ("BETAS", "CLIP_CHUNK", "CLIP_COLUMNS", "FRAME_ARRAYS", "FRAME_CHUNK", "FRAMES_PER_SHARD",
                 "HUMAN_COLUMNS", "HUMAN_JOINT_WIDTH", "STRING", "clip_columns", "skeleton_problems"):
        assert getattr(corpus_module, name) is getattr(layout, name), name
    assert corpus_module.ColumnInfo is metadata.ColumnInfo and corpus_module.SelectionInfo is metadata.SelectionInfo
    assert corpus_module.CorpusWriter is writer.CorpusWriter
    assert all(hasattr(corpus_module, name) for name in corpus_module.__all__)


def test_the_state_changes_with_new_clips_and_with_a_store_made_again(tmp_path):
    import shutil

    path = tmp_path / "c.zarr"
    clips = [make_clip(frames=40, seed=i) for i in range(2)]
    first = make_corpus(path, clips[:1]).state
    with Corpus.open(path, writable=True).writer() as appending:
        appending.append(clips[1])
    grown = Corpus.open(path).state
    shutil.rmtree(path)
    again = make_corpus(path, clips[:1]).state  # the same clip, the same counts: another store all the same
    assert len({first, grown, again}) == 3
    view = Corpus.create_view(tmp_path / "v.zarr", Corpus.open(path))
    assert view.state != again and view.n_clips == 1

"""Writing a corpus store: appends and their commits, abort, derived columns and selections."""

from __future__ import annotations

import json

import numpy as np
import pytest
import zarr

from limmt.errors import LimmtError
from limmt.formats import layout
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.robot.spec import load_robot
from limmt.testing import make_clip, make_corpus

PRODUCER = Producer(name="test", version="1", config={"k": 1})


def test_appending_keeps_earlier_clips_byte_identical(tmp_path):
    first = [make_clip(frames=50, seed=i) for i in range(3)]
    corpus = make_corpus(tmp_path / "c.zarr", first)
    before = corpus.frames[:]
    ids_before = corpus.clip_column("clip_id").tolist()
    with Corpus.open(tmp_path / "c.zarr", writable=True).writer() as writer:
        assert writer.append(make_clip(frames=70, seed=10))
        assert not writer.append(first[1])  # the same motion again is not stored twice
    after = Corpus.open(tmp_path / "c.zarr")
    assert after.n_clips == 4 and after.clip_column("clip_id").tolist()[:3] == ids_before
    np.testing.assert_array_equal(after.frames[: before.shape[0]], before)
    assert [p["action"] for p in after.provenance] == ["create", "append", "append"]


def test_writes_spanning_shards_commit_as_they_go(tmp_path, monkeypatch):
    monkeypatch.setattr(layout, "FRAME_CHUNK", 50)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 100)
    corpus = Corpus.create(tmp_path / "c.zarr", load_robot())
    clips = [make_clip(frames=45, seed=i) for i in range(7)]
    with pytest.raises(KeyboardInterrupt), corpus.writer() as writer:
        for i, clip in enumerate(clips):
            writer.append(clip)
            if i == 4:
                # Two shard boundaries (100, 200) were crossed: clips ending by frame 200 are committed already.
                assert Corpus.open(tmp_path / "c.zarr").n_clips == 4
                raise KeyboardInterrupt
    # An interrupted writer keeps every clip it was handed.
    back = Corpus.open(tmp_path / "c.zarr")
    assert back.n_clips == 5 and back.n_frames == 225
    np.testing.assert_array_equal(back.read_clip(4).qpos, clips[4].qpos)


def test_abort_restores_the_store(tmp_path, monkeypatch):
    monkeypatch.setattr(layout, "FRAME_CHUNK", 32)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 64)
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=50, seed=0)])
    with corpus.writer() as writer:
        for i in range(1, 5):
            writer.append(make_clip(frames=50, seed=i))
        writer.abort()
    back = Corpus.open(tmp_path / "c.zarr")
    assert back.n_clips == 1 and back.n_frames == 50
    assert back.frames.shape[0] == 50 and back._root["clips/name"].shape[0] == 1


def test_uncommitted_rows_past_the_counts_are_invisible_and_overwritten(tmp_path):
    make_corpus(tmp_path / "c.zarr", [make_clip(frames=20, seed=0)])
    # Simulate a writer that died after writing frames and clip rows but before moving the counts.
    root = zarr.open_group(tmp_path / "c.zarr", mode="r+")
    root["frames/qpos"].resize((60, 36))
    root["frames/qpos"][20:] = np.nan
    for name in layout.CLIP_COLUMNS:
        root[f"clips/{name}"].resize((2,))
    assert Corpus.open(tmp_path / "c.zarr").n_clips == 1
    with Corpus.open(tmp_path / "c.zarr", writable=True).writer() as writer:
        writer.append(make_clip(frames=10, seed=1))
    back = Corpus.open(tmp_path / "c.zarr")
    assert back.frames.shape[0] == 30 and np.isfinite(back.read_clip(1).qpos).all()


def test_a_clip_of_another_robot_width_is_refused(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [])
    clip = make_clip(seed=0)
    narrow = type(clip)(name="narrow", fps=30, qpos=clip.qpos[:, :30])
    with corpus.writer() as writer, pytest.raises(LimmtError, match="30 qpos columns"):
        writer.append(narrow)


def test_columns_and_selections_carry_their_producer(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(seed=i) for i in range(4)])
    corpus.write_column("scores/test/s_phy", np.array([95.0, 80.0, 99.0, 91.0]), PRODUCER)
    corpus.write_column("embeddings/test", np.ones((4, 16), np.float32), PRODUCER)
    corpus.write_column("labels/artifact", ["none", "floating", "none", "jerk"], PRODUCER)
    corpus.write_selection("top", [2, 0, 2], PRODUCER)
    back = Corpus.open(tmp_path / "c.zarr")
    assert [c.path for c in back.columns()] == ["embeddings/test", "labels/artifact", "scores/test/s_phy"]
    assert back.columns()[2].producer["config_hash"] == PRODUCER.config_hash
    np.testing.assert_array_equal(back.read_column("scores/test/s_phy"), [95, 80, 99, 91])
    assert back.read_column("labels/artifact").tolist() == ["none", "floating", "none", "jerk"]
    np.testing.assert_array_equal(back.read_selection("top"), [0, 2])
    summary = back.summary()
    assert [s["name"] for s in summary["selections"]] == ["top"] and len(summary["columns"]) == 3
    json.dumps(summary)  # every value is JSON-ready


def test_bad_columns_and_selections_are_refused(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(seed=i) for i in range(3)])
    with pytest.raises(LimmtError, match="one row per clip"):
        corpus.write_column("scores/x", np.zeros(5), PRODUCER)
    with pytest.raises(LimmtError, match="belong to the corpus itself"):
        corpus.write_column("clips/name", np.zeros(3), PRODUCER)
    with pytest.raises(LimmtError, match="group/name"):
        corpus.write_column("flat", np.zeros(3), PRODUCER)
    with pytest.raises(LimmtError, match=r"\[0, 3\)"):
        corpus.write_selection("bad", [1, 3], PRODUCER)
    with pytest.raises(LimmtError, match="selections: \\(none\\)"):
        corpus.read_selection("nope")

"""limmt.formats.merge: the clips of several stores in one new store, each motion once."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import zarr

from limmt.errors import CorpusError
from limmt.formats import layout
from limmt.formats.corpus import Corpus
from limmt.formats.layout import clip_columns
from limmt.formats.merge import merge_corpora
from limmt.formats.producer import Producer
from limmt.formats.segments import fixed_segments, write_segments
from limmt.formats.subset import subset_corpus
from limmt.formats.synthetic import write_corpus
from limmt.formats.validate import validate_corpus
from limmt.testing import make_clip, make_corpus
from tests.formats.test_human_corpus import make_human, make_human_corpus

SCORER = Producer(name="scorer", version="2.0", config={"threshold": 90})


@pytest.fixture(autouse=True)
def small_shards(monkeypatch: pytest.MonkeyPatch) -> None:
    """Stores made in these tests get 32-frame chunks in 128-frame shards, so a copy crosses several of both."""
    monkeypatch.setattr(layout, "FRAME_CHUNK", 32)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 128)


@pytest.fixture
def store(tmp_path: Path) -> Corpus:
    corpus = write_corpus(tmp_path / "s.zarr", clips=10, seed=3)
    corpus.write_columns({"scores/scorer/s": np.linspace(80, 99, 10), "scores/scorer/keep": np.arange(10) % 4 != 0},
                         SCORER)
    corpus.write_column("embeddings/toy", np.arange(30, dtype=np.float32).reshape(10, 3), Producer(name="toy",
                                                                                                   version="1"))
    corpus.write_selection("chosen", [1, 4, 7], SCORER)
    return corpus


def assert_same_store(merged: Corpus, original: Corpus) -> None:
    """Every clip column, the frames bit for bit, and every derived column with its producer."""
    assert (merged.kind, merged.n_clips, merged.n_frames) == (original.kind, original.n_clips, original.n_frames)
    for name in clip_columns(original.kind, segments=original.is_segments):
        np.testing.assert_array_equal(merged.clip_column(name), original.clip_column(name), err_msg=name)
    assert merged.read_frames(0, merged.n_frames).tobytes() == original.read_frames(0, original.n_frames).tobytes()
    assert [(c.path, c.shape, c.dtype, c.producer) for c in merged.columns()] == [
        (c.path, c.shape, c.dtype, c.producer) for c in original.columns()]
    for column in original.columns():
        np.testing.assert_array_equal(merged.read_column(column.path), original.read_column(column.path))
    assert merged.attrs["stats"]["sources"] == original.attrs["stats"]["sources"]
    assert merged.attrs["stats"]["duration_s"] == pytest.approx(original.attrs["stats"]["duration_s"])
    assert validate_corpus(merged) == []


def test_the_two_halves_of_a_store_merge_back_into_it(store: Corpus, tmp_path: Path) -> None:
    first = subset_corpus(store, np.arange(5), tmp_path / "first.zarr")
    second = subset_corpus(store, np.arange(5, 10), tmp_path / "second.zarr")
    result = merge_corpora([first, second], tmp_path / "merged.zarr", provenance={"by": "test"})
    assert_same_store(result.corpus, store)
    assert (result.kept, result.skipped, result.dropped_columns) == ((5, 5), (0, 0), {})
    assert result.columns == ("embeddings/toy", "labels/artifact", "labels/artifact_magnitude", "labels/behaviour",
                              "scores/scorer/keep", "scores/scorer/s")
    # Selections are dropped: each half has its share of `chosen`, and neither union is said to be one.
    assert result.corpus.selections() == []
    assert result.dropped_selections == {str(first.path): ["chosen"], str(second.path): ["chosen"]}
    record = result.corpus.provenance[-1]
    assert record["action"] == "merge" and record["by"] == "test"
    assert [entry["store"] for entry in record["of"]] == [str(first.path), str(second.path)]
    json = result.to_json()
    assert (json["clips"], json["skipped"], json["frames"]) == (10, 0, store.n_frames)


def test_a_clip_an_earlier_input_gave_is_skipped(store: Corpus, tmp_path: Path) -> None:
    itself = merge_corpora([store, store], tmp_path / "twice.zarr")
    assert (itself.kept, itself.skipped) == ((10, 0), (0, 10))
    assert_same_store(itself.corpus, store)
    overlapping = [subset_corpus(store, np.arange(0, 7), tmp_path / "a.zarr"),
                   subset_corpus(store, np.arange(3, 10), tmp_path / "b.zarr")]
    result = merge_corpora(overlapping, tmp_path / "ab.zarr")
    assert (result.kept, result.skipped) == ((7, 3), (0, 4))
    assert_same_store(result.corpus, store)
    reversed_order = merge_corpora(overlapping[::-1], tmp_path / "ba.zarr").corpus
    np.testing.assert_array_equal(reversed_order.clip_column("clip_id"),
                                  store.clip_column("clip_id")[[3, 4, 5, 6, 7, 8, 9, 0, 1, 2]])


def test_a_column_with_another_producer_or_missing_anywhere_is_dropped(store: Corpus, tmp_path: Path) -> None:
    first = subset_corpus(store, np.arange(5), tmp_path / "first.zarr")
    second = subset_corpus(store, np.arange(5, 10), tmp_path / "second.zarr")
    second.write_column("scores/scorer/s", second.read_column("scores/scorer/s"),
                        Producer(name="scorer", version="2.0", config={"threshold": 95}))
    second.write_column("embeddings/toy", np.zeros((5, 4), dtype=np.float32), Producer(name="toy", version="1"))
    first.write_column("labels/only_here", np.ones(5), Producer(name="x", version="1"))
    result = merge_corpora([first, second], tmp_path / "merged.zarr")
    hash_90, hash_95 = (Producer(name="scorer", version="2.0", config={"threshold": t}).config_hash for t in (90, 95))
    assert result.dropped_columns == {
        "embeddings/toy": f"rows differ: float32 (3,) in {first.path}, float32 (4,) in {second.path}",
        "labels/only_here": f"not in {second.path}",
        "scores/scorer/s": f"producers differ: scorer 2.0 (config {hash_90}) in {first.path}, scorer 2.0 "
                           f"(config {hash_95}) in {second.path}",
    }
    assert [c.path for c in result.corpus.columns()] == list(result.columns) == [
        "labels/artifact", "labels/artifact_magnitude", "labels/behaviour", "scores/scorer/keep"]
    np.testing.assert_array_equal(result.corpus.read_column("scores/scorer/keep"),
                                  store.read_column("scores/scorer/keep"))
    assert result.corpus.provenance[-1]["dropped_columns"] == result.dropped_columns


def test_stores_of_another_kind_or_robot_are_refused_by_name(store: Corpus, tmp_path: Path) -> None:
    human = make_human_corpus(tmp_path / "h.zarr", [make_human(seed=0)])
    with pytest.raises(CorpusError, match=rf"cannot merge {human.path}: it holds human motion on skeleton 'toy' \(4 "
                                          rf"joints\), but {store.path} holds robot clips of 'g1' \(29 joints\)"):
        merge_corpora([store, human], tmp_path / "out.zarr")
    other = make_corpus(tmp_path / "other.zarr", [make_clip(seed=1)])
    zarr.open_group(other.path, mode="r+", zarr_format=3).attrs.update(
        robot={"name": "g1_copy", "joint_names": store.joint_names})
    with pytest.raises(CorpusError, match=rf"cannot merge {other.path}: it holds robot clips of 'g1_copy'"):
        merge_corpora([store, Corpus.open(other.path)], tmp_path / "out.zarr")
    with pytest.raises(CorpusError, match="s.zarr already exists"):
        merge_corpora([store], store.path)
    assert not (tmp_path / "out.zarr").exists()


def test_human_stores_merge_with_their_heights_genders_and_betas(tmp_path: Path) -> None:
    motions = [make_human(frames=30 + 13 * i, seed=i, height=None if i == 1 else 1.6,
                          gender=("male", "female", "")[i % 3]) for i in range(5)]
    human = make_human_corpus(tmp_path / "h.zarr", motions)
    halves = [subset_corpus(human, np.array(rows), tmp_path / f"{i}.zarr")
              for i, rows in enumerate([[0, 1], [2, 3, 4]])]
    result = merge_corpora(halves, tmp_path / "merged.zarr")
    assert_same_store(result.corpus, human)
    assert result.corpus.attrs["skeleton"] == human.attrs["skeleton"]


def test_segments_of_one_store_merge_into_a_segment_store_of_it(tmp_path: Path) -> None:
    parent = write_corpus(tmp_path / "parent.zarr", clips=3, seed=0, artifact_share=0.0)
    segments = write_segments(parent, tmp_path / "seg.zarr", fixed_segments(parent, 60), action="segment")
    odd, even = (subset_corpus(segments, np.arange(k, segments.n_clips, 2), tmp_path / f"{k}.zarr") for k in (1, 0))
    merged = merge_corpora([odd, even], tmp_path / "merged.zarr").corpus
    assert merged.is_segments and (tmp_path / "merged.zarr" / "frames").is_symlink()
    order = np.concatenate([np.arange(1, segments.n_clips, 2), np.arange(0, segments.n_clips, 2)])
    for name in clip_columns("robot", segments=True):
        np.testing.assert_array_equal(merged.clip_column(name), segments.clip_column(name)[order], err_msg=name)
    assert validate_corpus(merged) == []
    with pytest.raises(CorpusError, match=rf"cannot merge {parent.path} \(robot clips of 'g1' \(29 joints\)\) with "
                                          rf"{odd.path} .*segments of .*parent.zarr\): segment stores merge only"):
        merge_corpora([odd, parent], tmp_path / "mixed.zarr")

"""limmt.formats.subset: some of a store's clips as a new store, with their columns and selections."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import CorpusError, LimmtError
from limmt.formats import layout
from limmt.formats.corpus import Corpus
from limmt.formats.layout import clip_columns
from limmt.formats.producer import Producer
from limmt.formats.segments import fixed_segments, write_segments
from limmt.formats.subset import subset_corpus
from limmt.formats.synthetic import write_corpus
from limmt.formats.validate import validate_corpus
from limmt.testing import make_clip, make_corpus
from tests.formats.test_human_corpus import make_human, make_human_corpus

SCORER = Producer(name="scorer", version="2.0", config={"threshold": 90})


def clip_frames(corpus: Corpus, index: int) -> np.ndarray:
    start = int(corpus.clip_column("start")[index])
    return corpus.read_frames(start, start + int(corpus.clip_column("length")[index]))


def assert_same_clips(subset: Corpus, parent: Corpus, chosen: np.ndarray) -> None:
    """``subset``'s clips are ``parent``'s clips ``chosen``: every clip column but start, and the frames, bit for
    bit."""
    assert subset.n_clips == chosen.size
    for name in clip_columns(parent.kind, segments=parent.is_segments):
        if name != "start" or parent.is_segments:
            np.testing.assert_array_equal(subset.clip_column(name), parent.clip_column(name)[chosen], err_msg=name)
    for row, index in enumerate(chosen.tolist()):
        assert clip_frames(subset, row).tobytes() == clip_frames(parent, index).tobytes()


@pytest.fixture
def small_shards(monkeypatch: pytest.MonkeyPatch) -> None:
    """Stores made in the test get 32-frame chunks in 128-frame shards, so a copy crosses several of both."""
    monkeypatch.setattr(layout, "FRAME_CHUNK", 32)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 128)


@pytest.fixture
def store(tmp_path: Path, small_shards: None) -> Corpus:
    corpus = make_corpus(tmp_path / "s.zarr", [make_clip(frames=20 + 7 * i, seed=i, source="ab"[i % 2])
                                               for i in range(12)])
    corpus.write_columns({"scores/scorer/s": np.arange(12.0) * 1.5,
                          "scores/scorer/keep": np.arange(12) % 3 != 0}, SCORER)
    corpus.write_column("embeddings/toy", np.arange(24, dtype=np.float32).reshape(12, 2), Producer(name="toy",
                                                                                                   version="1"))
    corpus.write_selection("chosen", [1, 4, 7, 10], SCORER)
    corpus.write_selection("early", [0, 2], Producer(name="picker", version="1"))
    return corpus


def test_a_subset_holds_the_chosen_clips_in_the_stores_order_bit_for_bit(store: Corpus, tmp_path: Path) -> None:
    subset = subset_corpus(store, np.array([10, 3, 4, 4, 7, 11]), tmp_path / "sub.zarr", provenance={"by": "test"})
    chosen = np.array([3, 4, 7, 10, 11])
    assert_same_clips(subset, store, chosen)
    lengths = store.clip_column("length")[chosen]
    np.testing.assert_array_equal(subset.clip_column("start"), np.concatenate([[0], np.cumsum(lengths)[:-1]]))
    assert subset.n_frames == int(lengths.sum()) == subset.frames.shape[0]
    assert not subset.attrs.get("view_of") and not (tmp_path / "sub.zarr" / "frames").is_symlink()
    assert subset.attrs["store_id"] != store.attrs["store_id"]
    assert subset.attrs["stats"]["sources"] == {"a": 2, "b": 3}
    assert validate_corpus(subset) == []
    record = subset.provenance[-1]
    assert (record["action"], record["of"], record["clips"], record["by"]) == ("subset", str(store.path), 5, "test")
    assert subset.provenance[:-1] == store.provenance


def test_derived_columns_are_sliced_and_selections_renumbered(store: Corpus, tmp_path: Path) -> None:
    subset = subset_corpus(store, np.array([3, 4, 7, 10, 11]), tmp_path / "sub.zarr")
    for info in store.columns():
        mine = {c.path: c for c in subset.columns()}[info.path]
        assert mine.producer == info.producer and mine.dtype == info.dtype
        np.testing.assert_array_equal(subset.read_column(info.path), store.read_column(info.path)[[3, 4, 7, 10, 11]])
    # chosen [1, 4, 7, 10] -> its clips 4, 7, 10 are the subset's 1, 2, 3; early [0, 2] has none of them
    assert [s.name for s in subset.selections()] == ["chosen"]
    np.testing.assert_array_equal(subset.read_selection("chosen"), [1, 2, 3])
    assert subset.selections()[0].producer == store.selections()[0].producer == SCORER.model_dump()
    assert subset.provenance[-1]["dropped_selections"] == ["early"]
    assert validate_corpus(subset) == []


def test_a_column_computed_before_clips_were_added_is_dropped(store: Corpus, tmp_path: Path) -> None:
    store = Corpus.open(store.path, writable=True)
    with store.writer() as writer:
        writer.append(make_clip(frames=30, seed=99))
    subset = subset_corpus(store, np.arange(store.n_clips), tmp_path / "sub.zarr")
    assert subset.columns() == [] and validate_corpus(subset) == []
    assert subset.provenance[-1]["dropped_columns"] == {
        path: "covers 12 of 13 clips" for path in ("embeddings/toy", "scores/scorer/keep", "scores/scorer/s")}
    assert_same_clips(subset, store, np.arange(13))


def test_refusals_name_the_store(store: Corpus, tmp_path: Path) -> None:
    (tmp_path / "taken.zarr").mkdir()
    with pytest.raises(CorpusError, match="taken.zarr already exists"):
        subset_corpus(store, np.array([0]), tmp_path / "taken.zarr")
    with pytest.raises(LimmtError, match=r"s.zarr: clip indices must lie in \[0, 12\), got 3..12"):
        subset_corpus(store, np.array([3, 12]), tmp_path / "out.zarr")
    with pytest.raises(LimmtError, match="takes clip indices"):
        subset_corpus(store, np.array([0.5]), tmp_path / "out.zarr")
    assert not (tmp_path / "out.zarr").exists()


def test_a_failure_midway_leaves_no_store(store: Corpus, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    reads = []

    def failing(lo: int, hi: int) -> np.ndarray:
        reads.append(lo)
        if len(reads) > 2:
            raise OSError("disk gone")
        return Corpus.read_frames(store, lo, hi)

    monkeypatch.setattr(store, "read_frames", failing)
    with pytest.raises(OSError, match="disk gone"):
        subset_corpus(store, np.arange(12), tmp_path / "out.zarr")
    assert len(reads) == 3
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.zarr"]  # no store, no partial one, no lock


def test_what_an_interrupted_subset_left_is_replaced(store: Corpus, tmp_path: Path) -> None:
    old = subset_corpus(store, np.array([0, 1]), tmp_path / "old.zarr")
    leftover = old.path.rename(tmp_path / "out.zarr.incomplete")
    subset = subset_corpus(store, np.array([5]), tmp_path / "out.zarr")
    assert subset.n_clips == 1 and not leftover.exists()
    (tmp_path / "next.zarr.incomplete").mkdir()
    with pytest.raises(CorpusError, match="next.zarr.incomplete exists and is not an unfinished corpus store"):
        subset_corpus(store, np.array([5]), tmp_path / "next.zarr")
    assert not (tmp_path / "next.zarr").exists()


def test_an_empty_subset_is_an_empty_store(store: Corpus, tmp_path: Path) -> None:
    subset = subset_corpus(store, np.array([], dtype=np.int64), tmp_path / "none.zarr")
    assert (subset.n_clips, subset.n_frames, subset.selections()) == (0, 0, [])
    assert [c.shape for c in subset.columns()] == [(0, 2), (0,), (0,)]
    assert validate_corpus(subset) == []


def test_a_human_subset_keeps_height_gender_and_betas(tmp_path: Path, small_shards: None) -> None:
    motions = [make_human(frames=30 + 11 * i, seed=i, height=1.5 + 0.1 * i if i != 2 else None,
                          gender=("male", "female", "")[i % 3]) for i in range(6)]
    human = make_human_corpus(tmp_path / "h.zarr", motions)
    subset = subset_corpus(human, np.array([1, 2, 5]), tmp_path / "sub.zarr")
    assert subset.kind == "human" and subset.attrs["skeleton"] == human.attrs["skeleton"]
    assert_same_clips(subset, human, np.array([1, 2, 5]))
    assert np.isnan(subset.clip_column("height")[1]) and subset.clip_column("betas").shape == (3, 16)
    back = subset.read_human(2)
    np.testing.assert_array_equal(back.positions, motions[5].positions.astype(np.float32))
    assert validate_corpus(subset) == []


def test_a_segment_stores_subset_is_a_segment_store_of_the_same_frames(tmp_path: Path) -> None:
    parent = write_corpus(tmp_path / "parent.zarr", clips=3, seed=0, artifact_share=0.0)
    segments = write_segments(parent, tmp_path / "seg.zarr", fixed_segments(parent, 60), action="segment")
    segments.write_column("scores/x/v", np.arange(segments.n_clips, dtype=np.float64), Producer(name="x", version="1"))
    chosen = np.arange(1, segments.n_clips, 2)
    subset = subset_corpus(segments, chosen, tmp_path / "sub.zarr")
    assert subset.is_segments and subset.attrs["segments_of"] == segments.attrs["segments_of"]
    assert (tmp_path / "sub.zarr" / "frames").resolve() == (tmp_path / "parent.zarr" / "frames").resolve()
    assert_same_clips(subset, segments, chosen)  # parent, parent_start and start included
    np.testing.assert_array_equal(subset.read_column("scores/x/v"), chosen.astype(np.float64))
    assert validate_corpus(subset) == []


def test_a_subset_of_a_mirror_store_keeps_its_flags_and_pairs(tmp_path: Path) -> None:
    from limmt.formats.mirror import mirror_corpus

    parent = make_corpus(tmp_path / "p.zarr", [make_clip(frames=20, seed=i, name=f"c{i}") for i in range(4)])
    mirrored = mirror_corpus(parent, tmp_path / "m.zarr")
    pairs = np.array([0, 1, 4, 5])  # two originals and their mirrored copies
    subset = subset_corpus(mirrored, pairs, tmp_path / "s.zarr")
    assert subset.is_mirrored and subset.clip_column("mirrored").tolist() == [False, False, True, True]
    assert subset.clip_column("parent").tolist() == mirrored.clip_column("parent")[pairs].tolist()
    assert validate_corpus(subset) == []

"""limmt.formats.mirror: a store of a robot store's clips and their mirrored copies."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest
import zarr

from limmt.errors import CorpusError
from limmt.formats import layout
from limmt.formats.corpus import Corpus
from limmt.formats.mirror import MIRROR_SUFFIX, incomplete_path, mirror_corpus
from limmt.formats.segments import fixed_segments, write_segments
from limmt.formats.validate import validate_corpus
from limmt.robot.mirror import mirror_qpos
from limmt.robot.spec import load_robot
from limmt.testing import make_clip, make_corpus, make_human_motion

ROBOT = load_robot()
LEFT_WRIST = ("left_wrist_roll_joint", "left_wrist_pitch_joint", "left_wrist_yaw_joint")
RIGHT_WRIST = ("right_wrist_roll_joint", "right_wrist_pitch_joint", "right_wrist_yaw_joint")
LABELS = ("clip_id", "name", "source", "split", "file", "fps", "start", "length", "missing_joints")


@pytest.fixture
def parent(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Corpus:
    """Seven clips of 40 to 160 frames (700) in shards of 512 frames (so the mirror is written in three blocks),
    some in the test split, one with its left wrist missing."""
    monkeypatch.setattr(layout, "FRAME_CHUNK", 64)
    monkeypatch.setattr(layout, "FRAMES_PER_SHARD", 512)
    clips = [dataclasses.replace(make_clip(frames=40 + 20 * i, fps=30.0 if i % 3 else 50.0, seed=i,
                                           source="alpha" if i < 4 else "beta"),
                                 split="test" if i in (2, 5) else "train", file=f"/data/take_{i}.csv")
             for i in range(7)]
    clips[3] = dataclasses.replace(clips[3], missing_joints=LEFT_WRIST)
    return make_corpus(tmp_path / "parent.zarr", clips)


def test_the_mirror_store_holds_the_originals_bit_for_bit_then_their_mirrored_copies(parent: Corpus,
                                                                                     tmp_path: Path) -> None:
    done: list[int] = []
    store = mirror_corpus(parent, tmp_path / "mirror.zarr", provenance={"command": "test"}, on_clip=done.append)
    n = parent.n_clips
    assert store.n_clips == 2 * n and store.n_frames == 2 * parent.n_frames
    assert done == list(range(1, 2 * n + 1))
    assert store.is_mirrored and not parent.is_mirrored
    assert store.attrs["mirror_of"] == str((tmp_path / "parent.zarr").resolve())
    for name in LABELS:
        np.testing.assert_array_equal(store.clip_column(name)[:n], parent.clip_column(name))
    np.testing.assert_array_equal(store.read_frames(0, parent.n_frames).view(np.uint32),
                                  parent.read_frames(0, parent.n_frames).view(np.uint32))
    ids, parents = store.clip_column("clip_id"), store.clip_column("parent")
    assert store.clip_column("mirrored").tolist() == [False] * n + [True] * n
    np.testing.assert_array_equal(parents[:n], ids[:n])  # an original is its own parent
    np.testing.assert_array_equal(parents[n:], ids[:n])
    assert len(set(ids.tolist())) == 2 * n
    for label in ("split", "source", "file", "fps", "length"):
        np.testing.assert_array_equal(store.clip_column(label)[n:], parent.clip_column(label))
    assert store.clip_column("name")[n:].tolist() == [f"{name}{MIRROR_SUFFIX}"
                                                     for name in parent.clip_column("name").tolist()]
    for original, copy in zip(parent.iter_clips(), store.iter_clips(range(n, 2 * n)), strict=True):
        np.testing.assert_array_equal(copy.qpos, mirror_qpos(original.qpos, ROBOT))
    assert store.read_clip(n + 3).missing_joints == RIGHT_WRIST
    assert store.read_clip(3).missing_joints == LEFT_WRIST
    assert store.attrs["stats"]["sources"] == {"alpha": 8, "beta": 6}
    assert [record["action"] for record in store.provenance] == [
        *(record["action"] for record in parent.provenance), "mirror"]
    assert store.provenance[-1]["mirrored"] == n and store.provenance[-1]["command"] == "test"
    assert validate_corpus(store) == []
    assert list(store.scalar_columns(2))[-2:] == ["mirrored", "parent"]
    assert not incomplete_path(tmp_path / "mirror.zarr").exists()


def test_mirroring_refuses_an_existing_out_a_human_store_and_a_mirror_store(parent: Corpus, tmp_path: Path) -> None:
    (tmp_path / "taken.zarr").mkdir()
    with pytest.raises(CorpusError, match=r"taken\.zarr already exists; remove it or choose another --out"):
        mirror_corpus(parent, tmp_path / "taken.zarr")
    human = Corpus.create_human(tmp_path / "human.zarr", make_human_motion().skeleton)
    with pytest.raises(CorpusError, match=r"human\.zarr holds human motion; mirroring takes a robot store"):
        mirror_corpus(human, tmp_path / "out.zarr")
    store = mirror_corpus(parent, tmp_path / "mirror.zarr")
    with pytest.raises(CorpusError, match=r"mirror\.zarr already holds mirrored copies"):
        mirror_corpus(store, tmp_path / "again.zarr")
    assert not (tmp_path / "out.zarr").exists() and not (tmp_path / "again.zarr").exists()


def test_an_interrupted_mirror_leaves_no_store_at_out_and_the_next_run_finishes(parent: Corpus,
                                                                                tmp_path: Path) -> None:
    out = tmp_path / "mirror.zarr"

    def interrupt(done: int) -> None:
        if done == parent.n_clips + 2:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        mirror_corpus(parent, out, on_clip=interrupt)
    assert not out.exists() and incomplete_path(out).exists()
    store = mirror_corpus(parent, out)
    assert store.n_clips == 2 * parent.n_clips and validate_corpus(store) == []
    assert not incomplete_path(out).exists()


def test_something_else_at_the_incomplete_path_is_not_removed(parent: Corpus, tmp_path: Path) -> None:
    make_corpus(tmp_path / "mirror.zarr.incomplete", [make_clip()])
    with pytest.raises(CorpusError, match=r"mirror\.zarr\.incomplete exists and is not an unfinished mirror store"):
        mirror_corpus(parent, tmp_path / "mirror.zarr")
    assert Corpus.open(tmp_path / "mirror.zarr.incomplete").n_clips == 1


def test_clips_appended_later_are_originals_and_segments_keep_the_flag(parent: Corpus, tmp_path: Path) -> None:
    store = mirror_corpus(parent, tmp_path / "mirror.zarr")
    with store.writer() as writer:
        assert writer.append(make_clip(seed=99, name="later"))
    assert store.clip_column("mirrored")[-1] == np.False_
    assert store.clip_column("parent")[-1] == store.clip_column("clip_id")[-1]
    assert validate_corpus(store) == []
    with parent.writer() as writer, pytest.raises(CorpusError, match="the store is no mirror store"):
        writer.append(make_clip(seed=98), mirror_of="0123456789abcdef")
    segments = write_segments(store, tmp_path / "seg.zarr", fixed_segments(store, 30), action="segment")
    assert segments.is_mirrored and segments.is_segments
    flags, parents = segments.clip_column("mirrored"), segments.clip_column("parent")
    by_id = dict(zip(store.clip_column("clip_id").tolist(), store.clip_column("mirrored").tolist(), strict=True))
    assert flags.tolist() == [by_id[p] for p in parents.tolist()] and flags.any() and not flags.all()
    assert validate_corpus(segments) == []


def test_validate_finds_a_mirrored_copy_without_its_original(parent: Corpus, tmp_path: Path) -> None:
    store = mirror_corpus(parent, tmp_path / "mirror.zarr")
    n = parent.n_clips
    column = zarr.open_group(tmp_path / "mirror.zarr", mode="r+")["clips/parent"]
    column[n] = "0000000000000000"
    column[n + 1] = store.clip_column("clip_id")[n + 2]
    column[1] = store.clip_column("clip_id")[0]
    split = zarr.open_group(tmp_path / "mirror.zarr", mode="r+")["clips/split"]
    split[n + 2] = "valid"
    problems = validate_corpus(Corpus.open(tmp_path / "mirror.zarr"))
    names = store.clip_column("name")
    assert problems == [
        f"clip 1 ({names[1]}): an original whose parent is {store.clip_column('clip_id')[0]}, not its own clip_id",
        f"clip {n} ({names[n]}): a mirrored copy that names no clip of the store as its parent",
        f"clip {n + 1} ({names[n + 1]}): a mirrored copy that is the mirrored copy of another mirrored copy",
        f"clip {n + 2} ({names[n + 2]}): a mirrored copy that has another split than its original (a mirror must "
        f"stay on its original's side of the split)",
    ]

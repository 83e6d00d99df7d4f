"""limmt.formats.segments: stretches of a store's clips as a store of their own, sharing its frames."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import CorpusError, LimmtError
from limmt.formats.clip import motion_id
from limmt.formats.corpus import Corpus
from limmt.formats.segments import Segment, fixed_segments, write_segments
from limmt.formats.synthetic import write_corpus
from limmt.formats.validate import validate_corpus


@pytest.fixture
def parent(tmp_path: Path) -> Corpus:
    return write_corpus(tmp_path / "parent.zarr", clips=4, seed=0, artifact_share=0.0)


def test_fixed_segments_step_by_frames_minus_overlap_and_keep_long_enough_tails(parent: Corpus) -> None:
    lengths = parent.clip_column("length").tolist()
    pieces = fixed_segments(parent, 100, overlap=20)
    for clip, length in enumerate(lengths):
        mine = [p for p in pieces if p.clip == clip]
        assert [p.start for p in mine] == list(range(0, len(mine) * 80, 80))
        assert all(p.stop - p.start == 100 for p in mine[:-1]) and mine[-1].stop <= length
        assert all(p.stop - p.start >= 50 for p in mine)
    assert fixed_segments(parent, 10_000, min_frames=1) == [Segment(c, 0, n) for c, n in enumerate(lengths)]
    with pytest.raises(LimmtError, match="overlap must be at least 0 and below frames=100, got 100"):
        fixed_segments(parent, 100, overlap=100)


def test_segments_share_the_parents_frames_and_name_their_parent(parent: Corpus, tmp_path: Path) -> None:
    pieces = fixed_segments(parent, 90)
    store = write_segments(parent, tmp_path / "seg.zarr", pieces, action="segment", details={"frames": 90})
    assert (tmp_path / "seg.zarr" / "frames").is_symlink()
    assert store.n_clips == len(pieces) and store.kind == "robot"
    ids, parents = store.clip_column("clip_id"), store.clip_column("parent")
    for row, piece in enumerate(pieces):
        start = int(parent.clip_column("start")[piece.clip])
        expected = parent.read_frames(start + piece.start, start + piece.stop)
        got = store.read_frames(int(store.clip_column("start")[row]),
                                int(store.clip_column("start")[row] + store.clip_column("length")[row]))
        np.testing.assert_array_equal(got, expected)
        assert ids[row] == motion_id(float(store.clip_column("fps")[row]), expected)
        assert parents[row] == parent.clip_column("clip_id")[piece.clip]
        assert int(store.clip_column("parent_start")[row]) == piece.start
    first, second = pieces[0], pieces[1]
    assert store.clip_column("name")[1] == f"{parent.clip_column('name')[second.clip]}[{second.start}:{second.stop}]"
    assert first.start == 0
    assert validate_corpus(store) == []
    assert store.attrs["stats"]["duration_s"] == pytest.approx(sum(p.stop - p.start for p in pieces) / 30.0)
    with pytest.raises(CorpusError, match="shares its frames; add clips to that store instead"):
        store.writer()
    with pytest.raises(CorpusError, match="already exists"):
        write_segments(parent, tmp_path / "seg.zarr", pieces, action="segment")
    with pytest.raises(CorpusError, match="segment that store"):
        write_segments(store, tmp_path / "again.zarr", pieces[:1], action="segment")
    with pytest.raises(LimmtError, match="lies outside clip 0"):
        write_segments(parent, tmp_path / "bad.zarr", [Segment(0, 0, 10**6)], action="segment")


def test_a_hover_inside_a_long_walk_drops_the_segments_that_hold_it(shared_data: Path, tmp_path: Path) -> None:
    """Unitree's 261 s walk with 20 s lifted 15 cm, cut into the paper's 576-frame clips: the segments that hold at
    least half a window of the hover are dropped under ``keep_rule: window``, at least 90 % of the others kept."""
    from limmt.formats.unitree_csv import UnitreeCsv
    from limmt.robot.spec import load_robot
    from limmt.stages.score.physics import PhysicsConfig, PhysicsScorer

    robot = load_robot()
    [walk] = UnitreeCsv().read(shared_data / "lafan1_g1_csv" / "walk1_subject1.csv", robot)
    walk.qpos[3000:3600, 2] += 0.15
    parent = Corpus.create(tmp_path / "walk.zarr", robot)
    with parent.writer() as writer:
        writer.append(walk)
    store = write_segments(parent, tmp_path / "seg.zarr", fixed_segments(parent, 576), action="segment")
    scorer = PhysicsScorer(PhysicsConfig(keep_rule="window"))
    kept = [scorer.score(clip)["scores/physics/keep"] for clip in store.iter_clips()]
    starts = store.clip_column("parent_start")
    hover = np.array([min(a + 576, 3600) - max(a, 3000) for a in starts.tolist()])
    holding = hover >= 60  # half a 4 s window at 30 fps
    assert holding.sum() >= 2 and not any(np.array(kept)[holding])
    assert np.mean(np.array(kept)[hover <= 0]) >= 0.9

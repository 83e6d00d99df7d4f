"""limmt.stages.score.trim: the good stretches of clips, cut where the scorer's windows fail."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.stages.score.trim import good_stretches, trim_corpus
from tests.poses import ROBOT, standing


def test_good_stretches_are_what_no_failing_window_covers() -> None:
    starts = np.arange(0, 17, 2)  # windows of 4 frames every 2 over 20 frames
    s_phy = np.where(np.isin(starts, [6, 8]), 50.0, 99.0)  # windows 6-10 and 8-12 fail
    assert good_stretches(20, starts, s_phy, 4, 90.0, 1) == [(0, 6), (12, 20)]
    assert good_stretches(20, starts, s_phy, 4, 90.0, 7) == [(12, 20)]
    assert good_stretches(20, starts, np.full(starts.size, 99.0), 4, 90.0, 1) == [(0, 20)]


def test_a_hover_is_cut_out_and_both_sides_of_it_kept(tmp_path: Path) -> None:
    qpos = standing(900)
    qpos[400:520, 2] += 0.3  # 4 s of hovering in the middle of 30 s
    corpus = Corpus.create(tmp_path / "c.zarr", ROBOT)
    with corpus.writer() as writer:
        writer.append(Clip(name="hover", fps=30.0, qpos=qpos, source="test"))
        writer.append(Clip(name="still", fps=30.0, qpos=standing(300), source="test"))
    trimmed = trim_corpus(corpus, tmp_path / "trimmed.zarr")
    names = trimmed.clip_column("name").tolist()
    starts, lengths = trimmed.clip_column("parent_start"), trimmed.clip_column("length")
    assert names[-1] == "still[0:300]" and len(names) == 3  # the clean clip whole, the other in two
    before, after = (int(starts[0]), int(starts[0] + lengths[0])), (int(starts[1]), int(starts[1] + lengths[1]))
    assert before[0] == 0 and 300 <= before[1] <= 400  # up to the hover, less the windows that held part of it
    assert 520 <= after[0] <= 620 and after[1] == 900
    assert list(trimmed.clip_column("parent")[:2]) == [corpus.clip_column("clip_id")[0]] * 2


def test_trim_of_a_hover_inside_a_real_walk_keeps_both_sides(shared_data: Path, tmp_path: Path) -> None:
    from limmt.formats.unitree_csv import UnitreeCsv

    [walk] = UnitreeCsv().read(shared_data / "lafan1_g1_csv" / "walk1_subject1.csv", ROBOT)
    walk.qpos[3000:3600, 2] += 0.15
    corpus = Corpus.create(tmp_path / "walk.zarr", ROBOT)
    with corpus.writer() as writer:
        writer.append(walk)
    trimmed = trim_corpus(corpus, tmp_path / "trimmed.zarr")
    spans = [(int(a), int(a + n)) for a, n in zip(trimmed.clip_column("parent_start"), trimmed.clip_column("length"),
                                                  strict=True)]
    assert any(b <= 3000 and b > 2500 for _, b in spans) and any(a >= 3600 and a < 4100 for a, _ in spans)
    assert not any(a < 3550 and b > 3050 for a, b in spans)

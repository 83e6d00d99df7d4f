"""Running a scorer over a corpus: columns and provenance, reuse, resume after an interruption, failing clips, and
the same columns from the inline, pool and Dask executors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.synthetic import write_corpus
from limmt.pipeline.executor import DaskExecutor, InlineExecutor, LocalExecutor
from limmt.stages.score.physics import COLUMN_PREFIX, PhysicsConfig, PhysicsScorer
from limmt.stages.score.run import checkpoint_path, score_corpus, score_summary
from limmt.testing import make_clip

CLIPS = 24


@pytest.fixture
def corpus(tmp_path: Path) -> Corpus:
    return write_corpus(tmp_path / "synth.zarr", CLIPS, 3)


def columns_of(corpus: Corpus, scorer: PhysicsScorer) -> dict[str, np.ndarray]:
    return {path: corpus.read_column(path) for path in scorer.columns()}


def assert_same_columns(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> None:
    assert a.keys() == b.keys()
    for path in a:
        if a[path].dtype.kind == "f":
            np.testing.assert_array_equal(a[path], b[path], err_msg=path)  # bit for bit, NaN equal to NaN
        else:
            assert a[path].tolist() == b[path].tolist(), path


def test_scoring_writes_every_column_with_its_producer(corpus):
    scorer = PhysicsScorer()
    run = score_corpus(corpus, scorer, InlineExecutor())
    assert (run.clips, run.scored, run.reused, run.failed) == (CLIPS, CLIPS, 0, 0)
    assert run.frames == corpus.n_frames
    infos = {info.path: info for info in corpus.columns()}
    for path in scorer.columns():
        assert infos[path].shape == (CLIPS,)
        assert infos[path].producer["name"] == "physics"
        assert infos[path].producer["config_hash"] == scorer.producer.config_hash
    assert corpus.provenance[-1]["action"] == "score"
    assert not checkpoint_path(corpus.path, "physics").exists()
    keep = corpus.read_column(COLUMN_PREFIX + "keep")
    reason = corpus.read_column(COLUMN_PREFIX + "reason")
    assert all((text == "") == kept for text, kept in zip(reason.tolist(), keep.tolist()))


def test_a_second_run_reuses_and_a_changed_config_rescores(corpus):
    score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    again = score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    assert (again.scored, again.reused) == (0, CLIPS)
    changed = score_corpus(corpus, PhysicsScorer(PhysicsConfig(threshold=95.0)), InlineExecutor())
    assert changed.scored == CLIPS
    forced = score_corpus(corpus, PhysicsScorer(PhysicsConfig(threshold=95.0)), InlineExecutor(), force=True)
    assert forced.scored == CLIPS


def test_clips_appended_later_are_the_only_ones_scored(corpus):
    scorer = PhysicsScorer()
    score_corpus(corpus, scorer, InlineExecutor())
    before = columns_of(corpus, scorer)
    with corpus.writer() as writer:
        writer.append(make_clip(frames=45, seed=7))
    run = score_corpus(corpus, scorer, InlineExecutor())
    assert (run.scored, run.reused) == (1, CLIPS)
    after = columns_of(corpus, scorer)
    assert_same_columns({p: v[:CLIPS] for p, v in after.items()}, before)


class Interrupt(Exception):
    pass


def test_an_interrupted_run_resumes_where_it_stopped(corpus, tmp_path):
    scorer = PhysicsScorer()
    clean = write_corpus(tmp_path / "clean.zarr", CLIPS, 3)
    score_corpus(clean, scorer, InlineExecutor())

    def stop_after_some(clips: int, frames: int, total_clips: int, total_frames: int) -> None:
        if clips >= 10:
            raise Interrupt

    with pytest.raises(Interrupt):
        score_corpus(corpus, scorer, InlineExecutor(), frames_per_task=500, on_progress=stop_after_some)
    assert checkpoint_path(corpus.path, "physics").exists()
    assert not any(info.path.startswith("scores/") for info in corpus.columns())  # nothing half-written
    run = score_corpus(corpus, scorer, InlineExecutor(), resume=True)
    assert run.reused >= 10 and run.scored == CLIPS - run.reused
    assert_same_columns(columns_of(corpus, scorer), columns_of(clean, scorer))
    assert not checkpoint_path(corpus.path, "physics").exists()


def test_resuming_with_other_settings_is_refused(corpus):
    def stop(clips: int, *_: int) -> None:
        if clips:
            raise Interrupt

    with pytest.raises(Interrupt):
        score_corpus(corpus, PhysicsScorer(), InlineExecutor(), frames_per_task=500, on_progress=stop)
    with pytest.raises(LimmtError, match="other settings.*without --resume"):
        score_corpus(corpus, PhysicsScorer(PhysicsConfig(threshold=80.0)), InlineExecutor(), resume=True)
    run = score_corpus(corpus, PhysicsScorer(PhysicsConfig(threshold=80.0)), InlineExecutor())  # starts over
    assert run.scored == CLIPS


class Fussy(PhysicsScorer):
    """Raises on clips whose name says so."""

    def score(self, clip: Clip) -> dict:
        if "bad" in clip.name:
            raise ValueError("this clip is bad")
        return super().score(clip)


def test_a_clip_whose_scoring_raises_is_invalid_and_the_run_goes_on(tmp_path):
    corpus = Corpus.create(tmp_path / "c.zarr", PhysicsScorer().robot)
    with corpus.writer() as writer:
        for seed, name in enumerate(("good_0", "bad_1", "good_2")):
            writer.append(make_clip(frames=40, seed=seed, name=name))
    run = score_corpus(corpus, Fussy(), InlineExecutor())
    assert run.failed == 1 and run.scored == 3
    reason = corpus.read_column(COLUMN_PREFIX + "reason").tolist()
    assert reason[1] == "error: ValueError: this clip is bad"
    assert corpus.read_column(COLUMN_PREFIX + "valid").tolist() == [True, False, True]
    assert np.isnan(corpus.read_column(COLUMN_PREFIX + "s_phy")[1])


def test_pool_and_dask_give_the_inline_columns_bit_for_bit(corpus, tmp_path):
    distributed = pytest.importorskip("distributed")
    scorer = PhysicsScorer()
    score_corpus(corpus, scorer, InlineExecutor(), frames_per_task=700)
    inline = columns_of(corpus, scorer)
    with LocalExecutor(workers=2) as pool:
        score_corpus(corpus, scorer, pool, force=True, frames_per_task=700)
    assert_same_columns(columns_of(corpus, scorer), inline)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with DaskExecutor(cluster.scheduler_address) as dask:
            run = score_corpus(corpus, scorer, dask, force=True, frames_per_task=700)
    assert run.scored == CLIPS
    assert_same_columns(columns_of(corpus, scorer), inline)


def test_the_score_summary_is_the_run_and_the_scorers_summary_of_its_columns(corpus):
    scorer = PhysicsScorer()
    run = score_corpus(corpus, scorer, InlineExecutor())
    summary = score_summary(corpus, scorer, run)
    assert summary["run"] == {"scorer": "physics", "clips": CLIPS, "scored": CLIPS, "reused": 0, "failed": 0,
                              "frames": corpus.n_frames, "seconds": round(run.seconds, 2), "workers": 1}
    expected = scorer.summary(columns_of(corpus, scorer), corpus.clip_column("name"))
    assert {key: value for key, value in summary.items() if key != "run"} == expected
    assert summary["counts"]["clips"] == CLIPS and summary["counts"]["kept"] == corpus.read_column(
        COLUMN_PREFIX + "keep").sum()

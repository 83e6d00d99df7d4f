"""The physics scorer: hard constraints, S_phy from the weighted terms, its settings, and what it keeps of the
synthetic corpus and of real retargets."""

from __future__ import annotations

import math

import numpy as np
import pytest

import limmt
from limmt.formats.clip import Clip
from limmt.formats.synthetic import write_corpus
from limmt.stages.score.penalty import PenaltyTerm, TermConfig
from limmt.stages.score.physics import COLUMN_PREFIX, PhysicsConfig, PhysicsScorer
from tests.poses import ROBOT, joint_column, lying_on_back, standing

PAPER_WEIGHTS = {"floating": 24.19, "foot_sliding": 1.70, "penetration": 216.62, "jerk": 0.28, "velocity": 44.22,
                 "self_collision": 0.17}


@pytest.fixture(scope="module")
def scorer() -> PhysicsScorer:
    return PhysicsScorer()


def clip_of(qpos: np.ndarray, fps: float = 30.0) -> Clip:
    return Clip(name="test", fps=fps, qpos=qpos, source="test")


def row(scorer: PhysicsScorer, qpos: np.ndarray, fps: float = 30.0) -> dict:
    return {path.removeprefix(COLUMN_PREFIX): value for path, value in scorer.score(clip_of(qpos, fps)).items()}


def test_defaults_are_the_papers():
    config = PhysicsConfig()
    assert (config.threshold, config.min_duration_s, config.velocity_margin) == (90.0, 0.5, 0.05)
    assert {name: terms["weight"] for name, terms in config.terms.items()} == PAPER_WEIGHTS
    assert config.terms["foot_sliding"]["contact_height"] == 0.05  # the paper's 5 cm
    assert config.terms["floating"]["window_s"] == 0.5


def test_a_still_standing_clip_is_kept_with_a_full_score(scorer):
    result = row(scorer, standing(60))
    assert result["valid"] and result["keep"] and result["reason"] == ""
    assert result["s_phy"] == pytest.approx(100.0, abs=0.01)
    assert set(result) == {*PAPER_WEIGHTS, "s_phy", "worst_window_s_phy", "worst_window_start_s", "valid", "keep",
                           "reason"}
    assert result["worst_window_s_phy"] == pytest.approx(100.0, abs=0.01)
    assert PhysicsScorer.roles == {"keep": COLUMN_PREFIX + "keep", "valid": COLUMN_PREFIX + "valid",
                                   "score": COLUMN_PREFIX + "s_phy", "reason": COLUMN_PREFIX + "reason",
                                   "worst_window_score": COLUMN_PREFIX + "worst_window_s_phy",
                                   "worst_window_start": COLUMN_PREFIX + "worst_window_start_s"}


def test_s_phy_is_100_minus_the_weighted_terms(scorer):
    qpos = standing(120)
    qpos[:, 2] -= 0.02  # sunk 2 cm for the whole clip: penetration 0.02 m
    result = row(scorer, qpos)
    assert result["penetration"] == pytest.approx(0.02, abs=1e-4)
    expected = 100 - sum(PAPER_WEIGHTS[name] * result[name] for name in PAPER_WEIGHTS)
    assert result["s_phy"] == pytest.approx(expected)
    assert result["s_phy"] == pytest.approx(100 - 216.62 * 0.02, abs=0.05)
    assert result["keep"]  # 4.3 points: a neutral term at 2 cm


def test_hovering_for_most_of_a_clip_is_dropped_with_the_reason(scorer):
    qpos = standing(120)
    qpos[10:110, 2] += 0.3
    result = row(scorer, qpos)
    assert result["floating"] == pytest.approx(100 / 120)
    assert result["valid"] and not result["keep"]
    assert result["reason"].startswith("S_phy 79.8 < 90: floating 0.833 (-20.2)")


def test_lying_on_the_back_with_the_legs_raised_is_kept(scorer):
    """8 s on the back, legs raised and waving, the back on the floor (the soles-only floating of the paper scored it
    1.0 and dropped it at S_phy 75)."""
    result = row(scorer, lying_on_back(240))
    assert result["floating"] <= 0.02 and result["penetration"] < 0.001
    assert result["keep"], result["reason"]


def test_windows_cover_every_frame_and_the_last_is_flush_with_the_end(scorer):
    assert scorer.window_starts(30 * 10, 30.0).tolist() == [0, 30, 60, 90, 120, 150, 180]
    assert scorer.window_starts(30 * 10 + 7, 30.0).tolist() == [0, 30, 60, 90, 120, 150, 180, 187]
    assert scorer.window_starts(50, 30.0).tolist() == [0]  # shorter than a window: the clip is its window


def test_the_worst_window_is_the_bad_stretch_and_decides_under_the_window_rule(scorer):
    """A 2 s hover in the middle of 20 s of standing: the clip mean dilutes it, the worst window does not."""
    qpos = standing(600)
    qpos[300:360, 2] += 0.3
    result = row(scorer, qpos)
    assert result["floating"] == pytest.approx(60 / 600) and result["keep"]
    assert result["worst_window_s_phy"] == pytest.approx(100 - 24.19 * 60 / 120, abs=0.01)
    assert 7.0 <= result["worst_window_start_s"] <= 10.0  # a window that holds all 2 s of it
    strict = PhysicsScorer(PhysicsConfig(keep_rule="window"))
    dropped = row(strict, qpos)
    assert not dropped["keep"] and dropped["valid"]
    start = dropped["worst_window_start_s"]
    assert dropped["reason"] == f"window {start:.1f}-{start + 4:.1f} s: S_phy 87.9 < 90: floating 0.5 (-12.1)"
    assert row(strict, standing(600))["keep"]


def test_hard_constraints_make_a_clip_invalid(scorer):
    short = row(scorer, standing(12))  # 0.4 s
    assert not short["valid"] and not short["keep"] and short["reason"] == "too short: 0.40 s < 0.5 s"
    assert short["s_phy"] == pytest.approx(100.0, abs=0.01)  # the score is still there to look at
    column = joint_column("left_knee_joint")
    limit = ROBOT.velocity_limits[column - 7]
    bent = standing(60)
    bent[:, column] = 0.1
    bent[20:, column] += (limit + 1.0) / 30.0 * np.minimum(np.arange(40), 3)  # 3 frames 1 rad/s over the limit
    result = row(scorer, bent)
    assert result["velocity"] > 0.05
    assert not result["valid"] and result["reason"].startswith("velocity violation")


def test_settings_change_the_score(scorer):
    qpos = standing(120)
    qpos[:, 2] -= 0.02
    lighter = PhysicsScorer(PhysicsConfig(terms={"penetration": {"weight": 100.0}}, threshold=99.0))
    result = row(lighter, qpos)
    assert result["s_phy"] == pytest.approx(100 - 100.0 * result["penetration"], abs=1e-6)
    assert not result["keep"]  # under the raised threshold
    assert lighter.config.terms["floating"]["weight"] == 24.19  # terms not given keep their defaults
    assert lighter.producer.config_hash != scorer.producer.config_hash


def test_bad_settings_name_the_choices():
    with pytest.raises(ValueError, match="unknown penalty term 'floatin'.*floating"):
        PhysicsConfig(terms={"floatin": {"weight": 1.0}})
    with pytest.raises(ValueError, match=r"terms\.floating\.windw_s\n  Extra inputs"):
        PhysicsConfig(terms={"floating": {"windw_s": 1.0}})
    with pytest.raises(ValueError, match=r"terms\.jerk\.weight\n  Input should be greater than or equal to 0"):
        PhysicsConfig(terms={"jerk": {"weight": -1.0}})


class Rise(PenaltyTerm):
    """A third-party term: mean height of the pelvis over its first height, m."""

    name = "rise"
    unit = "1"

    class Config(TermConfig):
        weight: float = 50.0

    def __call__(self, replay, robot):  # noqa: ANN001, ANN201
        return float(np.abs(replay.body_pos[:, 0, 2] - replay.body_pos[0, 0, 2]).mean())


class RisePlugin:
    @limmt.hookimpl
    def register_penalties(self, register):  # noqa: ANN001, ANN201
        register(Rise)


def test_a_plugins_seventh_term_is_scored_and_weighed(limmt_plugin_manager):
    limmt_plugin_manager.register(RisePlugin(), name="rise-plugin")
    scorer = PhysicsScorer()
    assert COLUMN_PREFIX + "rise" in scorer.columns()
    qpos = standing(60)
    qpos[30:, 2] += 0.04  # the pelvis rises 4 cm half way: both feet 4 cm up, under the 5 cm floating height
    result = row(scorer, qpos)
    assert result["rise"] == pytest.approx(0.02, abs=1e-6)
    others = sum(PAPER_WEIGHTS[name] * result[name] for name in PAPER_WEIGHTS)
    assert result["s_phy"] == pytest.approx(100 - 50.0 * result["rise"] - others)


def test_a_failing_clip_gets_the_failure_row(scorer):
    failed = scorer.failure("ValueError: broken")
    assert failed[COLUMN_PREFIX + "reason"] == "error: ValueError: broken"
    assert failed[COLUMN_PREFIX + "keep"] is False and math.isnan(failed[COLUMN_PREFIX + "s_phy"])


def test_real_g1_retargets_are_kept_with_a_margin(shared_data, scorer, capsys):
    from limmt.formats.beyondmimic_npz import BeyondMimicNpz
    from limmt.formats.unitree_csv import UnitreeCsv

    clips = [clip for path in sorted((shared_data / "lafan1_g1_csv").glob("*.csv"))
             for clip in UnitreeCsv().read(path, ROBOT)]
    clips += BeyondMimicNpz().read(next((shared_data / "holosoma").glob("*.npz")), ROBOT)
    with capsys.disabled():
        print()
        for clip in clips:
            result = row(scorer, clip.qpos, clip.fps)
            terms = ", ".join(f"{name} {result[name]:.4g}" for name in PAPER_WEIGHTS)
            print(f"  {clip.name}: S_phy {result['s_phy']:.2f} ({terms})")
            assert result["keep"] and result["s_phy"] > 95.0, clip.name


def test_the_synthetic_corpus_drops_artifacts_and_keeps_clean_clips(tmp_path, capsys):
    from limmt.pipeline.executor import InlineExecutor
    from limmt.stages.score.run import score_corpus

    corpus = write_corpus(tmp_path / "synth.zarr", 1000, 1)
    score_corpus(corpus, PhysicsScorer(), InlineExecutor())
    artifact = corpus.read_column("labels/artifact")
    keep = corpus.read_column(COLUMN_PREFIX + "keep")
    clean = artifact == "none"
    dropped, kept = float((~keep[~clean]).mean()), float(keep[clean].mean())
    with capsys.disabled():
        print(f"\n  synth 1000 seed 1: {dropped:.1%} of {(~clean).sum()} clips with an artifact dropped, "
              f"{kept:.1%} of {clean.sum()} clean clips kept")
    assert dropped >= 0.95 and kept >= 0.95


def test_a_bad_stretch_of_a_long_real_clip_drops_it_under_the_window_rule(shared_data):
    """Unitree's 261 s walk with 20 s lifted 15 cm, or 30 s sunk 8 cm: the clip's mean keeps both (the paper's rule),
    the worst window sees the stretch, and ``keep_rule: window`` drops them while the walk itself stays."""
    from limmt.formats.unitree_csv import UnitreeCsv

    [walk] = UnitreeCsv().read(shared_data / "lafan1_g1_csv" / "walk1_subject1.csv", ROBOT)
    qpos = walk.qpos.astype(np.float64)
    hover, sink = qpos.copy(), qpos.copy()
    hover[3000:3600, 2] += 0.15
    sink[4500:5400, 2] -= 0.08
    paper, strict = PhysicsScorer(), PhysicsScorer(PhysicsConfig(keep_rule="window"))
    assert row(strict, qpos)["keep"]
    for name, bad, (first, last) in (("hover", hover, (100.0, 120.0)), ("sink", sink, (150.0, 180.0))):
        clip_rule, window_rule = row(paper, bad), row(strict, bad)
        assert clip_rule["keep"] and clip_rule["s_phy"] >= 90, name
        assert window_rule["worst_window_s_phy"] < 90 and not window_rule["keep"], name
        assert first - 4 <= window_rule["worst_window_start_s"] <= last, name
        assert window_rule["reason"].startswith("window "), name

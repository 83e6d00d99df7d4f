"""limmt.stages.track.metrics: termination rules, per-clip metrics, aggregates over clips and seeds, the paper-layout
table; on constructed rollouts whose answers are known."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.robot.spec import load_robot
from limmt.stages.track.metrics import (
    TERMINATION_RULES,
    Aggregate,
    Stat,
    aggregate,
    clip_metrics,
    evaluate_rollouts,
    failure_frame,
    metrics_table,
    over_seeds,
    termination_rule,
)
from limmt.stages.track.tracker import Rollout

BODIES = load_robot().key_bodies


def rollout(frames: int = 100, *, tracked: int | None = None, joint: float = 0.0, body: float = 0.0,
            local: float | None = None, height: float = 0.0, failed_at: int | None = None,
            bodies: tuple[str, ...] = BODIES, name: str = "clip") -> Rollout:
    """A rollout with constant errors: ``joint`` rad, ``body`` m global, ``local`` m root-relative (``body`` when not
    given), ``height`` m; edit the arrays for steps."""
    tracked = frames if tracked is None else tracked
    shape = (tracked, len(bodies))
    return Rollout(clip=name, frames=frames, bodies=bodies, joint_error=np.full(tracked, joint),
                   body_error=np.full(shape, body), body_error_local=np.full(shape, body if local is None else local),
                   height_error=np.full(shape, height), failed_at=failed_at)


def column(name: str) -> int:
    return BODIES.index(name)


def test_phc_fails_where_the_mean_deviation_steps_past_half_a_metre() -> None:
    stepped = rollout(body=0.1)
    stepped.body_error[40:] = 0.6
    metrics = clip_metrics(stepped)
    assert (metrics.failed, metrics.failure_frame, metrics.tracked) == (True, 40, 40)
    assert metrics.completion == pytest.approx(0.4)
    assert metrics.mpkpe_global == pytest.approx(100.0)  # the frames before the failure only

    below = rollout(body=0.1)
    below.body_error[40:] = 0.4
    metrics = clip_metrics(below)
    assert (metrics.failed, metrics.failure_frame, metrics.tracked, metrics.completion) == (False, None, 100, 1.0)


def test_phc_reads_the_mean_over_key_bodies() -> None:
    one_far = rollout(body=0.0)
    one_far.body_error[:, 0] = 2.0  # 2 m on one of 14 bodies: a mean of 0.14 m
    assert failure_frame(one_far, "phc") is None
    assert failure_frame(one_far, termination_rule("phc", threshold=0.1)) == 0


def test_mpjpe_of_a_constant_joint_offset() -> None:
    assert clip_metrics(rollout(joint=0.1)).mpjpe == pytest.approx(0.1)


def test_mpkpe_in_millimetres() -> None:
    metrics = clip_metrics(rollout(body=0.02, local=0.005))
    assert metrics.mpkpe_global == pytest.approx(20.0)
    assert metrics.mpkpe_local == pytest.approx(5.0)


def test_beyondmimic_anchor_height() -> None:
    over = rollout()
    over.height_error[10:, column("torso_link")] = 0.26
    assert failure_frame(over, "beyondmimic") == 10
    at = rollout()
    at.height_error[:, column("torso_link")] = 0.25
    assert failure_frame(at, "beyondmimic") is None


@pytest.mark.parametrize("body", ["left_ankle_roll_link", "right_ankle_roll_link", "left_wrist_yaw_link",
                                  "right_wrist_yaw_link"])
def test_beyondmimic_end_effector_heights(body: str) -> None:
    over = rollout()
    over.height_error[5:, column(body)] = 0.3
    assert failure_frame(over, "beyondmimic") == 5


def test_beyondmimic_ignores_other_bodies_and_planar_error() -> None:
    other = rollout(body=0.4)  # 0.4 m off in the plane everywhere, heights right
    other.height_error[:, column("left_knee_link")] = 1.0
    assert failure_frame(other, "beyondmimic") is None


def test_beyondmimic_refuses_a_rollout_without_its_bodies() -> None:
    bodies = tuple(b for b in BODIES if b != "left_wrist_yaw_link")
    with pytest.raises(LimmtError, match="left_wrist_yaw_link"):
        failure_frame(rollout(bodies=bodies), "beyondmimic")


def test_twist2_takes_the_largest_root_relative_error() -> None:
    over = rollout(local=0.0)
    over.body_error_local[20:, column("right_wrist_yaw_link")] = 0.71
    assert failure_frame(over, "twist2") == 20
    assert failure_frame(over, "phc") is None  # the same rollout, judged by the mean global error
    under = rollout(local=0.69)
    assert failure_frame(under, "twist2") is None


def test_the_trackers_own_termination_and_a_short_rollout_fail() -> None:
    ended = rollout(failed_at=30, body=0.01)
    assert clip_metrics(ended).failure_frame == 30
    short = rollout(frames=100, tracked=50)
    metrics = clip_metrics(short)
    assert (metrics.failed, metrics.failure_frame, metrics.tracked) == (True, 50, 50)
    early = rollout(frames=100, tracked=50, body=0.1)
    early.body_error[20:] = 0.7
    assert failure_frame(early) == 20  # whichever comes first


def test_a_rollout_failing_at_its_first_frame_has_no_errors() -> None:
    metrics = clip_metrics(rollout(frames=10, tracked=0))
    assert metrics.failure_frame == 0 and math.isnan(metrics.mpjpe) and math.isnan(metrics.mpkpe_global)


def test_unknown_rule_lists_the_rules() -> None:
    with pytest.raises(UnknownChoiceError) as error:
        clip_metrics(rollout(), "deepmimic")
    assert "beyondmimic, phc, twist2" in str(error.value)
    assert sorted(TERMINATION_RULES) == ["beyondmimic", "phc", "twist2"]


def test_inconsistent_rollout_is_refused() -> None:
    bad = rollout()
    bad.body_error = bad.body_error[:, :3]
    with pytest.raises(ValueError, match="body_error"):
        clip_metrics(bad)


def test_aggregate_pools_frames() -> None:
    failing = rollout(100, joint=0.3, body=0.04, name="c")
    failing.body_error[40:] = 0.9
    metrics = evaluate_rollouts([rollout(100, joint=0.1, body=0.01, name="a"),
                                 rollout(50, joint=0.2, body=0.02, name="b"), failing])
    result = aggregate(metrics)
    assert (result.clips, result.successes, result.rule) == (3, 2, "phc")
    assert result.success_rate == pytest.approx(2 / 3)
    assert result.mpjpe_success == pytest.approx((0.1 * 100 + 0.2 * 50) / 150)
    assert result.mpkpe_global_success == pytest.approx((10 * 100 + 20 * 50) / 150)
    assert result.mpjpe_all == pytest.approx((0.1 * 100 + 0.2 * 50 + 0.3 * 40) / 190)
    assert result.mpkpe_local_all == pytest.approx((10 * 100 + 20 * 50 + 40 * 40) / 190)


def test_aggregate_without_successes() -> None:
    result = aggregate([clip_metrics(rollout(body=0.6))])
    assert result.success_rate == 0.0 and math.isnan(result.mpjpe_success) and math.isnan(result.mpjpe_all)


def test_aggregate_refuses_mixed_rules_and_nothing() -> None:
    with pytest.raises(ValueError, match="different termination rules"):
        aggregate([clip_metrics(rollout(), "phc"), clip_metrics(rollout(), "twist2")])
    with pytest.raises(ValueError):
        aggregate([])


def seed(success_rate: float, mpjpe: float, mpkpe: float) -> Aggregate:
    return Aggregate(rule="phc", clips=20, successes=round(20 * success_rate), success_rate=success_rate,
                     mpjpe_success=mpjpe, mpkpe_global_success=mpkpe, mpkpe_local_success=mpkpe / 2,
                     mpjpe_all=mpjpe + 0.01, mpkpe_global_all=mpkpe + 1, mpkpe_local_all=mpkpe / 2 + 1)


def test_over_seeds_mean_and_sample_std() -> None:
    summary = over_seeds([seed(0.9, 0.10, 30.0), seed(0.95, 0.11, 32.0), seed(1.0, 0.12, 34.0)])
    assert summary["success_rate"].mean == pytest.approx(0.95)
    assert summary["success_rate"].std == pytest.approx(0.05)  # sample std: sqrt((0.05² + 0 + 0.05²) / 2)
    assert summary["mpkpe_global_success"].mean == pytest.approx(32.0)
    assert summary["mpkpe_global_success"].std == pytest.approx(2.0)
    assert over_seeds([seed(0.9, 0.1, 30.0)])["mpjpe_success"] == Stat(0.1, None)


def test_table_in_the_papers_layout() -> None:
    table = metrics_table({"random 3%": [seed(0.9, 0.10, 30.0), seed(0.95, 0.11, 32.0), seed(1.0, 0.12, 34.0)],
                           "gqs 10%": [seed(0.96, 0.107, 30.15)] * 2})
    assert table.columns == ("Selection", "SR ↑", "MPJPE (rad) ↓", "MPKPE (mm) ↓")
    text = table.markdown()
    assert "| random 3% | 0.950 ± 0.050 | 0.110 ± 0.010 | 32.00 ± 2.00 |" in text
    assert "| gqs 10% | 0.960 ± 0.000 | 0.107 ± 0.000 | 30.15 ± 0.00 |" in text
    assert "successful rollouts" in text and "global" in text and "2/3 seeds" in text
    data = json.loads(json.dumps(table.to_dict()))
    assert data["rows"][0]["mpkpe"] == {"mean": pytest.approx(32.0), "std": pytest.approx(2.0)}
    assert data["rows"][1]["seeds"] == 2


def test_table_over_all_rollouts_and_local_mpkpe_one_seed() -> None:
    table = metrics_table({"full": [seed(0.9, 0.10, 30.0)]}, over="all", mpkpe="local", label="Method")
    text = table.markdown()
    assert text.splitlines()[0] == "| Method | SR ↑ | MPJPE (rad) ↓ | MPKPE (mm) ↓ |"
    assert "| full | 0.900 | 0.110 | 16.00 |" in text
    assert "all rollouts" in text and "root-relative" in text and "one seed" in text
    with pytest.raises(ValueError):
        metrics_table({"full": [seed(0.9, 0.1, 30.0)]}, over="some")  # type: ignore[arg-type]

from __future__ import annotations

import json

import limmt_tracker_example
import numpy as np
import pytest

from limmt.plugin_api import PhysicsScorer, get_registry, make_tracker, parse_spec
from limmt.testing import invoke, make_clip


@pytest.fixture
def registered(limmt_plugin_manager):
    limmt_plugin_manager.register(limmt_tracker_example, name="tracker-example")
    return limmt_plugin_manager


def test_the_plugin_registers_a_tracker_and_a_penalty_term(registered):
    registry = get_registry()
    assert registry.get("trackers", "nearest-pose").obj is limmt_tracker_example.NearestPose
    assert registry.get("penalties", "arm_reach").obj is limmt_tracker_example.ArmReach


def test_nearest_pose_errors_depend_on_the_training_set(registered, tmp_path):
    tracker = make_tracker(get_registry(), {"type": "nearest-pose"})
    train = [make_clip(frames=60, seed=seed) for seed in range(3)]
    test = [make_clip(frames=40, seed=10)]
    (same,) = tracker.evaluate(tracker.train(train[:1], tmp_path / "a"), train[:1], tmp_path / "a")
    assert same.joint_error.max() == 0.0 and same.body_error.max() < 1e-6  # every test pose was a training pose
    (small,) = tracker.evaluate(tracker.train(train[:1], tmp_path / "b"), test, tmp_path / "b")
    (large,) = tracker.evaluate(tracker.train(train, tmp_path / "c"), test, tmp_path / "c")
    assert small.tracked == small.frames == 40 and small.body_error.shape == (40, len(small.bodies))
    # More training poses can only bring each frame's nearest pose closer.
    assert np.all(large.joint_error <= small.joint_error) and large.joint_error.mean() < small.joint_error.mean()
    assert small.body_error.mean() > 0 and np.allclose(small.body_error, small.body_error_local)  # the root is kept
    np.testing.assert_array_equal(small.qpos[:, :7], test[0].qpos[:, :7])


def test_limmt_track_runs_it(registered, limmt_tiny_corpus):
    # The tiny corpus has no test split: evaluated on its training clips, as a check of the plugin, not of tracking.
    result = invoke(["track", limmt_tiny_corpus.path, "--tracker", "nearest-pose", "--set", "stride=3",
                     "--allow-overlap", "--json"])
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["tracker"] == "nearest-pose" and report["test_clips"] == 5
    assert 0 < report["seeds"][0]["aggregate"]["mpjpe_all"] < 0.1  # poses of every third frame, tested on all


def test_arm_reach_is_recorded_without_changing_the_score(registered):
    clip = make_clip(frames=60, seed=4)
    row = PhysicsScorer().score(clip)
    assert row["scores/physics/arm_reach"] >= 0
    weighted = PhysicsScorer(PhysicsScorer.Config(terms={"arm_reach": {"weight": 100.0, "radius": 0.05}})).score(clip)
    assert weighted["scores/physics/arm_reach"] > 0
    assert weighted["scores/physics/s_phy"] == pytest.approx(
        row["scores/physics/s_phy"] - 100.0 * weighted["scores/physics/arm_reach"])


def test_a_spec_uses_them(registered):
    spec = parse_spec("corpus: {store: c.zarr}\n"
                      "score: {type: physics, terms: {arm_reach: {weight: 2.0, radius: 0.5}}}\n"
                      "track: {type: nearest-pose, stride: 2}\n")
    assert spec.track.stride == 2 and spec.score.terms["arm_reach"]["weight"] == 2.0

"""Motion features: what they hold, in the heading frame, at the embedding rate, and their windows."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.stages.embed.features import feature_count, frames_at, motion_features, window_count, window_starts, windows
from limmt.timeseries import resample
from tests.poses import ROBOT, joint_column, standing

N = ROBOT.ndof


def walking(heading: float, frames: int = 90, fps: float = 30.0, speed: float = 1.0, turn: float = 0.0) -> np.ndarray:
    """The standing pose walking forward (along its own x-axis) at ``speed`` m/s, turning at ``turn`` rad/s."""
    qpos = standing(frames)
    t = np.arange(frames) / fps
    yaw = heading + turn * t
    qpos[:, 3], qpos[:, 6] = np.cos(yaw / 2), np.sin(yaw / 2)
    step = np.stack([np.cos(yaw), np.sin(yaw)], axis=1) * speed / fps
    qpos[:, :2] = np.concatenate([np.zeros((1, 2)), np.cumsum(step[:-1], axis=0)])
    return qpos


def test_the_features_in_order():
    qpos = walking(0.0)
    column = joint_column("left_knee_joint") - 7
    qpos[:, 7 + column] = 0.2 + 0.5 * np.arange(90) / 30.0  # 0.5 rad/s
    features = motion_features(qpos, 30.0, 30.0)
    assert features.shape == (90, feature_count(N)) == (90, 64) and features.dtype == np.float32
    np.testing.assert_allclose(features[:, :N], qpos[:, 7:], atol=1e-6)
    np.testing.assert_allclose(features[5:-5, N + column], 0.5, atol=1e-5)


@pytest.mark.parametrize("heading", [0.0, 1.0, -2.5, 3.1])
def test_root_velocities_are_in_the_heading_frame(heading):
    features = motion_features(walking(heading, turn=0.5), 30.0, 30.0)
    linear, angular = features[5:-5, 2 * N : 2 * N + 3], features[5:-5, 2 * N + 3 :]
    # Forward at 1 m/s whichever way the clip faces; the turn shows as a yaw rate only.
    np.testing.assert_allclose(linear[:, 0], 1.0, atol=0.01)
    np.testing.assert_allclose(linear[:, 1:], 0.0, atol=0.02)
    np.testing.assert_allclose(angular, np.tile([0.0, 0.0, 0.5], (len(angular), 1)), atol=1e-3)


def test_a_clip_at_another_rate_gives_the_same_features():
    def swinging(fps: float, frames: int) -> np.ndarray:
        qpos = walking(0.7, frames=frames, fps=fps)
        qpos[:, joint_column("left_elbow_joint")] = 0.5 + 0.3 * np.sin(2 * np.pi * 0.8 * np.arange(frames) / fps)
        return qpos

    at_30 = motion_features(swinging(30.0, 91), 30.0, 30.0)
    at_60 = motion_features(swinging(60.0, 181), 60.0, 30.0)
    assert at_60.shape == at_30.shape
    np.testing.assert_allclose(at_60[2:-2], at_30[2:-2], atol=2e-3)


def test_a_short_clip_is_padded_with_its_end_poses_at_rest():
    qpos = walking(0.0, frames=20)
    features = motion_features(qpos, 30.0, 30.0, min_frames=61)
    assert features.shape[0] == 61
    np.testing.assert_allclose(features[:15, :N], np.tile(qpos[0, 7:], (15, 1)), atol=1e-6)  # 41 missing: 20 + 21
    assert np.abs(features[:10, 2 * N]).max() < 1e-6 and np.abs(features[-10:, 2 * N]).max() < 1e-6  # at rest
    assert features[30, 2 * N] == pytest.approx(1.0, abs=0.01)  # still walking in the middle


def test_windows_cover_the_clip_to_its_end():
    assert window_starts(121, 121, 15).tolist() == [0]
    assert window_starts(50, 121, 15).tolist() == [0]
    assert window_starts(150, 121, 15).tolist() == [0, 15, 29]
    for frames in range(1, 300, 7):
        assert window_count(frames, 61, 8) == len(window_starts(frames, 61, 8))
    track = np.arange(150, dtype=np.float32)[:, None] * np.ones((1, 3), dtype=np.float32)
    cut = windows(track, 121, 15)
    assert cut.shape == (3, 3, 121)
    assert cut[2, 0, -1] == 149 and cut[1, 1, 0] == 15


def test_frames_at_matches_resample():
    for fps, rate in ((30.0, 30.0), (50.0, 30.0), (120.0, 30.0), (30.0, 15.0), (29.97, 30.0)):
        for frames in (1, 2, 3, 10, 137):
            assert frames_at(frames, fps, rate) == resample(np.zeros((frames, 1)), fps, rate).shape[0], (fps, frames)

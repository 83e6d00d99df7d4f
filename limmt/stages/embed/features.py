"""Per-frame motion features, as Stage II's embedders read them (paper §3.2).

A frame's features are, in this order: the joint positions (rad), the joint velocities (rad/s), the root's linear
velocity (m/s) and the root's angular velocity (rad/s), both in the root's heading frame (the world frame turned by
the root's yaw), so a motion's features do not depend on where on the floor it happens or which way it faces.
C = 2·n + 6 features for n joints (64 for the G1). Clips are first resampled to the embedding rate.
"""

from __future__ import annotations

import math

import numpy as np

from limmt import quaternion
from limmt.robot.spec import ROOT_DIM
from limmt.timeseries import finite_differences, resample


def feature_count(joints: int) -> int:
    """C for a robot of ``joints`` joints."""
    return 2 * joints + 6


def _heading_frame(vectors: np.ndarray, heading: np.ndarray) -> np.ndarray:
    """(T, 3) world vectors turned by minus the (T,) heading about z."""
    c, s = np.cos(heading), np.sin(heading)
    x, y, z = vectors.T
    return np.stack([c * x + s * y, -s * x + c * y, z], axis=1)


def motion_features(qpos: np.ndarray, fps: float, rate: float, *, min_frames: int = 0) -> np.ndarray:
    """The (T', C) float32 features of a (T, 7+n) qpos track recorded at ``fps``, resampled to ``rate``.

    A track shorter than ``min_frames`` at ``rate`` (a clip shorter than one window) is padded by holding its first
    and last poses, half the missing frames on each side, before the velocities are taken: it reads as one window of
    a motion that starts and ends at rest.
    """
    track = resample(np.asarray(qpos, dtype=np.float64), fps, rate)
    if track.shape[0] < min_frames:
        missing = min_frames - track.shape[0]
        track = np.pad(track, ((missing // 2, missing - missing // 2), (0, 0)), mode="edge")
    root_quat = track[:, 3:7] / np.linalg.norm(track[:, 3:7], axis=1, keepdims=True)  # resampling bends |q| a little
    joints = track[:, ROOT_DIM:]
    joint_vel, _ = finite_differences(joints, rate)
    linear, _ = finite_differences(track[:, :3], rate)
    quat_rate, _ = finite_differences(root_quat, rate)
    angular = 2.0 * quaternion.multiply(quat_rate, quaternion.conjugate(root_quat))[:, 1:]  # ω = 2·q̇⊗q*, world
    heading = quaternion.yaw(root_quat)
    return np.concatenate([joints, joint_vel, _heading_frame(linear, heading), _heading_frame(angular, heading)],
                          axis=1).astype(np.float32)


def window_starts(frames: int, length: int, stride: int) -> np.ndarray:
    """First frames of the windows of ``length`` frames, ``stride`` apart, that cover a track of ``frames`` frames:
    from frame 0, plus one flush with the end when the stride does not land there; a single window at 0 for a track
    no longer than a window."""
    if frames <= length:
        return np.zeros(1, dtype=np.int64)
    starts = np.arange(0, frames - length + 1, stride)
    if starts[-1] != frames - length:
        starts = np.append(starts, frames - length)
    return starts


def window_count(frames: int, length: int, stride: int) -> int:
    """How many windows :func:`window_starts` gives, without making them."""
    if frames <= length:
        return 1
    full = (frames - length) // stride + 1
    return full + ((frames - length) % stride != 0)


def windows(features: np.ndarray, length: int, stride: int, starts: np.ndarray | None = None) -> np.ndarray:
    """(W, C, length) windows of a (T, C) feature track (T ≥ length), at ``starts`` (default: every window of
    :func:`window_starts`)."""
    if starts is None:
        starts = window_starts(features.shape[0], length, stride)
    index = starts[:, None] + np.arange(length)
    return np.ascontiguousarray(features[index].transpose(0, 2, 1))


def frames_at(duration_frames: int, fps: float, rate: float) -> int:
    """Frames a track of ``duration_frames`` at ``fps`` has once resampled to ``rate`` (as :func:`resample` makes
    them)."""
    if duration_frames < 2 or rate == fps:
        return duration_frames
    return int(math.floor((duration_frames - 1) / fps * rate + 1e-9)) + 1

"""Motion complexity C = mean_t(‖q̇‖² + λ‖q̈‖²) on trajectories with known derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.formats.clip import Clip
from limmt.stages.select.complexity import corpus_complexity, motion_complexity
from limmt.testing import make_corpus
from tests.poses import joint_column, standing


def robot_clip_of(qpos: np.ndarray, fps: float) -> Clip:
    return Clip(name="c", fps=fps, qpos=qpos.astype(np.float32))
from limmt.timeseries import finite_differences


def test_constant_speed_has_no_acceleration_term():
    t = np.arange(100)[:, None] / 50.0
    vel, acc = finite_differences(t * np.array([[1.0, -2.0]]), 50.0)
    assert motion_complexity(vel, acc, 0.5) == pytest.approx(1.0 + 4.0)


def test_a_sine_gives_its_mean_energies():
    fps, omega, amplitude = 200.0, 2 * np.pi, 0.3
    t = np.arange(int(4 * fps))[:, None] / fps  # four whole periods
    vel = amplitude * omega * np.cos(omega * t)
    acc = -amplitude * omega**2 * np.sin(omega * t)
    expected = (amplitude * omega) ** 2 / 2 + 0.01 * (amplitude * omega**2) ** 2 / 2
    assert motion_complexity(vel, acc, 0.01) == pytest.approx(expected, rel=1e-3)


def test_an_empty_clip_is_zero():
    assert motion_complexity(np.zeros((0, 3)), np.zeros((0, 3)), 1.0) == 0.0


def test_a_corpus_clip_with_one_joint_at_constant_speed(tmp_path):
    """Stage III's complexity of stored clips, from their joint tracks alone: a joint turning at 1.5 rad/s and no
    acceleration gives C = 1.5² rad²/s², whatever λ."""
    qpos = standing(90)
    qpos[:, joint_column("left_hip_yaw_joint")] = -1.0 + 1.5 * np.arange(90) / 30.0
    corpus = make_corpus(tmp_path / "c.zarr", [robot_clip_of(qpos, 30.0), robot_clip_of(standing(30), 30.0)])
    np.testing.assert_allclose(corpus_complexity(corpus, 0.01), [1.5**2, 0.0], rtol=1e-6, atol=1e-12)
    np.testing.assert_allclose(corpus_complexity(corpus, 5.0), [1.5**2, 0.0], rtol=1e-6, atol=1e-12)

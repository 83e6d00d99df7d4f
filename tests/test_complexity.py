"""Motion complexity C = mean_t(‖q̇‖² + λ‖q̈‖²) on trajectories with known derivatives."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.complexity import motion_complexity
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

"""Derivatives and resampling of tracks, on signals with known answers."""

from __future__ import annotations

import numpy as np

from limmt.timeseries import finite_differences, resample


def test_finite_differences_of_a_sine():
    fps = 100.0
    t = np.arange(400)[:, None] / fps
    omega = 2 * np.pi * 1.5
    vel, acc = finite_differences(np.sin(omega * t), fps)
    inner = slice(5, -5)
    np.testing.assert_allclose(vel[inner], omega * np.cos(omega * t[inner]), atol=0.01 * omega)
    np.testing.assert_allclose(acc[inner], -omega**2 * np.sin(omega * t[inner]), atol=0.02 * omega**2)


def test_resample_is_exact_on_cubics():
    t = np.arange(11) / 10.0  # 11 frames at 10 fps
    track = np.stack([1 - 2 * t + t**3, 0.5 * t**2], axis=1)
    out = resample(track, 10.0, 7.0)
    t_out = np.arange(8) / 7.0
    np.testing.assert_allclose(out, np.stack([1 - 2 * t_out + t_out**3, 0.5 * t_out**2], axis=1), atol=1e-12)
    assert resample(track, 10.0, 10.0) is track
    np.testing.assert_allclose(resample(track[:3], 10.0, 20.0)[1], (track[0] + track[1]) / 2)  # short: linear

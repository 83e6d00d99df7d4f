"""Tracks sampled in time: (T, n) arrays at a frame rate. Derivatives and resampling, vectorised over the track."""

from __future__ import annotations

import math

import numpy as np


def finite_differences(values: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives of a (T, n) track sampled at ``fps`` (np.gradient: central differences
    inside, one-sided at the ends; zeros for a single frame)."""
    if values.shape[0] < 2:
        zeros = np.zeros_like(values, dtype=np.float64)
        return zeros, zeros
    dt = 1.0 / fps
    first = np.gradient(values.astype(np.float64), dt, axis=0)
    return first, np.gradient(first, dt, axis=0)


def resample(track: np.ndarray, fps: float, rate: float) -> np.ndarray:
    """A (T, n) track sampled at ``fps``, interpolated at ``rate`` from its first frame to its last (the track itself
    when the rates agree).

    Four-point Lagrange interpolation, exact for polynomials up to the third degree, so resampling leaves the jerk of
    a cubic trajectory as it was; linear interpolation for tracks of fewer than four frames.
    """
    frames = track.shape[0]
    if rate == fps or frames < 2:
        return track
    before, after, share = linear_samples(frames, fps, rate)
    if frames < 4:
        return track[before] * (1.0 - share[:, None]) + track[after] * share[:, None]
    position = before + share  # fractional frame indices
    # Neighbours i-1 .. i+2 of each position, shifted inward at the ends (the weights then extrapolate, still exactly).
    first = np.clip(position.astype(np.int64), 1, frames - 3) - 1
    u = (position - first - 1.0)[:, None]
    weights = (-u * (u - 1) * (u - 2) / 6, (u + 1) * (u - 1) * (u - 2) / 2, -(u + 1) * u * (u - 2) / 2,
               (u + 1) * u * (u - 1) / 6)
    return sum(w * track[first + k] for k, w in enumerate(weights))


def linear_samples(frames: int, fps: float, rate: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Where a track of ``frames`` frames at ``fps`` is sampled at times 0, 1/rate, 2/rate, ... up to its last frame:
    per sample the frame before, the frame after (the same at the end) and the share of the way between them, for
    linear interpolation ``before·(1 − share) + after·share``. Each (T',)."""
    # The slack keeps a last frame that falls exactly on a sample time despite rounding (e.g. 31 frames 30 -> 50 fps).
    count = math.floor((frames - 1) * rate / fps + 1e-9) + 1
    position = np.arange(count) * (fps / rate)  # fractional source frame of each sample
    before = np.minimum(position.astype(np.int64), frames - 1)
    return before, np.minimum(before + 1, frames - 1), position - before

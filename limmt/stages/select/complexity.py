"""Motion complexity (paper §3.3): Stage III's bias toward dynamically rich clips, computed from the joint tracks
when a sampler needs it and cached as the ``scores/complexity`` column, whatever scorer ran Stage I."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from limmt.formats.producer import Producer
from limmt.robot.spec import ROOT_DIM
from limmt.timeseries import finite_differences

if TYPE_CHECKING:  # the store is only handed in; importing Zarr would slow down reading a spec
    from limmt.formats.corpus import Corpus

COMPLEXITY_COLUMN = "scores/complexity"
DEFAULT_ACCELERATION_WEIGHT = 0.01
"""λ, s²: the paper's weight of ‖q̈‖² against ‖q̇‖²."""


def motion_complexity(joint_vel: np.ndarray, joint_acc: np.ndarray, acceleration_weight: float) -> float:
    """``C = mean_t(‖q̇_t‖² + λ‖q̈_t‖²)`` of one clip.

    Args:
        joint_vel: (T, n) joint velocities, rad/s.
        joint_acc: (T, n) joint accelerations, rad/s².
        acceleration_weight: λ, s² (it brings ‖q̈‖², rad²/s⁴, to the unit of ‖q̇‖², rad²/s²).

    Returns:
        C in rad²/s²; 0 for an empty clip.
    """
    if joint_vel.shape[0] == 0:
        return 0.0
    energy = np.einsum("tj,tj->t", joint_vel, joint_vel) + acceleration_weight * np.einsum("tj,tj->t", joint_acc,
                                                                                           joint_acc)
    return float(energy.mean())


def complexity_producer(acceleration_weight: float) -> Producer:
    """The stamp of a ``scores/complexity`` column computed with ``acceleration_weight``."""
    return Producer(name="complexity", version="1", config={"acceleration_weight": acceleration_weight})


def corpus_complexity(corpus: Corpus, acceleration_weight: float = DEFAULT_ACCELERATION_WEIGHT, *,
                      cache: bool = False) -> np.ndarray:
    """(N,) float64 complexity of every clip, rad²/s²: the joint tracks' central differences at each clip's fps.

    The stored ``scores/complexity`` column is used when it was computed with this λ; otherwise every clip is read
    once and, with ``cache`` (the store open for writing), the column is written for the next sampler."""
    producer = complexity_producer(acceleration_weight)
    stored = next((info for info in corpus.columns() if info.path == COMPLEXITY_COLUMN), None)
    if (stored is not None and stored.producer.get("config_hash") == producer.config_hash
            and stored.shape[:1] == (corpus.n_clips,)):
        return corpus.read_column(COMPLEXITY_COLUMN).astype(np.float64)
    values = np.array([motion_complexity(*finite_differences(clip.qpos[:, ROOT_DIM:], clip.fps), acceleration_weight)
                       for clip in corpus.iter_clips()], dtype=np.float64)
    if cache:
        corpus.write_column(COMPLEXITY_COLUMN, values, producer)
    return values

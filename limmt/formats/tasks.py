"""Clips in tasks for parallel workers: runs of neighbouring clips of about a given number of frames, so that each
worker reads its task's frames from the store in one go."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def split_tasks(lengths: Sequence[int] | np.ndarray, frames_per_task: int) -> list[np.ndarray]:
    """Group clip indices ``0 .. N-1``, in order, into tasks of about ``frames_per_task`` frames each.

    Neighbouring clips stay together, so a worker reads each task's frames in one go; a clip longer than
    ``frames_per_task`` is a task of its own.
    """
    if frames_per_task < 1:
        raise ValueError(f"frames_per_task must be at least 1, got {frames_per_task}")
    tasks: list[np.ndarray] = []
    first, frames = 0, 0
    for i, length in enumerate(np.asarray(lengths, dtype=np.int64).tolist()):
        if frames and frames + length > frames_per_task:
            tasks.append(np.arange(first, i))
            first, frames = i, 0
        frames += length
    if frames or first < len(lengths):
        tasks.append(np.arange(first, len(lengths)))
    return [task for task in tasks if task.size]

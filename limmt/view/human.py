"""Human motion in the player of ``limmt view``: the skeleton the page draws bones by, and a human clip's joints
put on a robot clip's timeline so that ``--beside`` plays the two frame by frame together."""

from __future__ import annotations

from typing import Any

import numpy as np

from limmt.human.motion import Skeleton


def skeleton_info(skeleton: Skeleton) -> dict[str, Any]:
    """The skeleton as the page takes it: its ``name``, its ``joints`` (J names) and their ``parents`` (J indices,
    -1 for the root): a bone joins each joint to its parent."""
    return {"name": skeleton.name, "joints": list(skeleton.joints),
            "parents": [int(parent) for parent in skeleton.parents]}


def on_timeline(positions: np.ndarray, fps: float, rate: float, frames: int) -> np.ndarray:
    """(frames, J, 3) joint positions at the times 0, 1/rate, ..., (frames - 1)/rate of a clip at ``rate`` fps,
    from (T, J, 3) ``positions`` at ``fps``: linearly interpolated between the two nearest frames (as
    ``limmt retarget`` resamples its targets), the last frame held past the clip's end."""
    count = positions.shape[0]
    position = np.minimum(np.arange(frames) * (fps / rate), count - 1)  # fractional source frame of each time
    before = position.astype(np.int64)
    after = np.minimum(before + 1, count - 1)
    share = (position - before)[:, None, None]
    return positions[before] * (1 - share) + positions[after] * share

"""Floor-contact measures over a replay, shared by the retargeter's quality figures and Stage I's penalty terms."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # a replay is handed in; importing MuJoCo here would load it for `limmt --help`
    from limmt.robot.replay import Replay


PLANTED_HEIGHT = 0.05
"""m: a sole point lower than this can be planted (the paper's 5 cm)."""
PLANTED_VERTICAL_SPEED = 0.1
"""m/s: a sole point rising or landing faster is not planted."""


def planted_slips(replay: Replay, contact_height: float = PLANTED_HEIGHT,
                  max_vertical_speed: float = PLANTED_VERTICAL_SPEED) -> tuple[np.ndarray, np.ndarray]:
    """Per frame and foot, the horizontal slip speed of the foot's slowest planted point (m/s) and whether it has
    one, both (T, F); see :func:`planted_slip`. Velocities are central differences over the whole replay. Computed
    once per replay and settings (``Replay.memo``): foot sliding's clip value and its windows both read them."""

    def compute() -> tuple[np.ndarray, np.ndarray]:
        velocity = np.gradient(replay.sole_pos, 1.0 / replay.fps, axis=0)  # (T, F, S, 3) m/s
        planted = (replay.sole_bottom < contact_height) & (np.abs(velocity[..., 2]) < max_vertical_speed)
        slip = np.where(planted, np.hypot(velocity[..., 0], velocity[..., 1]), np.inf).min(axis=2)  # (T, F)
        return slip, planted.any(axis=2)

    return replay.memo(("planted_slips", contact_height, max_vertical_speed), compute)


def planted_slip(replay: Replay, contact_height: float = PLANTED_HEIGHT,
                 max_vertical_speed: float = PLANTED_VERTICAL_SPEED) -> float:
    """The median horizontal slip speed of planted feet, m/s; 0 when no foot is ever planted.

    A sole point (a sole sphere's bottom) is planted while it is below ``contact_height`` and moves vertically slower
    than ``max_vertical_speed``. A foot's slip in a frame is the horizontal speed of its slowest planted point, so a
    foot rolling from heel to toe keeps one point still and does not slip; the median runs over the (frame, foot)
    pairs with a planted point.
    """
    if replay.length < 2:
        return 0.0
    slip, standing = planted_slips(replay, contact_height, max_vertical_speed)
    return float(np.median(slip[standing])) if standing.any() else 0.0


def mean_floor_penetration(replay: Replay) -> float:
    """The mean over frames of how deep the deepest robot point is below the floor, m (0 for frames above it)."""
    return float(replay.floor_penetration.mean())

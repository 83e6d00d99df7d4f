"""Motion complexity (paper §3.3, Stage III's bias toward dynamically rich clips)."""

from __future__ import annotations

import numpy as np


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

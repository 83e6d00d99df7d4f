"""Poses the replay and penalty tests build clips from."""

from __future__ import annotations

import numpy as np

from limmt.robot.model import load_mujoco
from limmt.robot.spec import load_robot

ROBOT = load_robot()
STAND_HEIGHT = float(load_mujoco().key("stand").qpos[2])
"""Pelvis height at which the zero pose stands on its soles (the model's ``stand`` keyframe)."""


def joint_column(name: str) -> int:
    """The qpos column of a joint."""
    return 7 + ROBOT.joint_names.index(name)


def standing(frames: int) -> np.ndarray:
    """(frames, nq) qpos of the zero pose standing still on the floor."""
    qpos = np.zeros((frames, ROBOT.nq))
    qpos[:, 2] = STAND_HEIGHT
    qpos[:, 3] = 1.0
    return qpos


def cross_forearms(qpos: np.ndarray) -> np.ndarray:
    """``qpos`` with both arms folded in front of the chest so that the hands cross into each other."""
    crossed = qpos.copy()
    for side, sign in (("left", 1), ("right", -1)):
        for name, value in (("shoulder_pitch", -0.77), ("shoulder_roll", -0.196 * sign),
                            ("shoulder_yaw", -0.185 * sign), ("elbow", 1.766)):
            crossed[:, joint_column(f"{side}_{name}_joint")] = value
    return crossed

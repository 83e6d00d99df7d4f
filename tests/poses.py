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


def lying_on_back(frames: int, fps: float = 30.0, *, lift: float = 0.0) -> np.ndarray:
    """(frames, nq) qpos of the G1 lying on its back, head towards -x, legs raised 0.9 rad and waving ±0.3 rad at
    1 Hz (each leg a half cycle apart), its back resting on the floor (the lowest point 5 mm above it), ``lift`` m
    higher if given."""
    from limmt.robot.replay import Replayer

    t = np.arange(frames) / fps
    qpos = np.zeros((frames, ROBOT.nq))
    qpos[:, 3:7] = [np.cos(-np.pi / 4), 0.0, np.sin(-np.pi / 4), 0.0]  # -90 degrees about y: the chest faces up
    for side, phase in (("left", 0.0), ("right", np.pi)):
        qpos[:, joint_column(f"{side}_hip_pitch_joint")] = -0.9 + 0.3 * np.sin(2 * np.pi * t + phase)
    lowest = Replayer(ROBOT).replay(qpos, fps).lowest_point
    qpos[:, 2] += 0.005 - lowest + lift
    return qpos

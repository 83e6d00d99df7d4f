"""Fixtures and helpers shared by the tests of the synthetic dataset's modules."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.formats.synthetic import Synthesizer
from limmt.robot.replay import Replay, Replayer


@pytest.fixture(scope="module")
def synthesizer() -> Synthesizer:
    return Synthesizer(30.0)


@pytest.fixture(scope="module")
def replayer() -> Replayer:
    return Replayer()


def stance_foot_speed(replay: Replay) -> np.ndarray:
    """(T,) horizontal speed of the lower foot, m/s."""
    speed = np.linalg.norm(np.gradient(replay.foot_pos[:, :, :2], 1 / replay.fps, axis=0), axis=2)
    return speed[np.arange(replay.length), replay.sole_height.argmin(axis=1)]

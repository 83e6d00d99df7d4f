"""Shared checks for the format tests."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from limmt.formats.base import MotionFormat
from limmt.formats.clip import Clip
from limmt.robot.spec import load_robot


def assert_round_trip(fmt: MotionFormat, clip: Clip, tmp_path: Path, **options: Any) -> Clip:
    """Write ``clip`` in ``fmt`` (with write ``options``), read it back, and check the qpos is identical to float32
    precision."""
    robot = load_robot()
    path = tmp_path / f"round_trip{fmt.suffixes[0]}"
    fmt.write(clip, path, robot, fmt.write_options(options))
    (back,) = fmt.read(path, robot)
    np.testing.assert_array_equal(back.qpos, clip.qpos)
    assert back.fps == clip.fps
    return back


def assert_unit_continuous(qpos: np.ndarray) -> None:
    quat = qpos[:, 3:7].astype(np.float64)
    np.testing.assert_allclose(np.linalg.norm(quat, axis=1), 1.0, atol=1e-6)
    assert np.all(np.einsum("ij,ij->i", quat[1:], quat[:-1]) > 0)

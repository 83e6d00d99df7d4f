"""Helpers and pytest fixtures for testing limmt plugins; installed as a pytest plugin, so the fixtures are there
in any test suite once limmt is installed.

Fixtures:
    limmt_plugin_manager: a fresh plugin manager with only the built-in plugins, installed as the process-wide one
        for the test. Register the plugin under test with ``limmt_plugin_manager.register(MyPlugin())``.
    limmt_tiny_corpus: a corpus store of a few short, smooth G1 clips (two frame rates, two sources) in a temporary
        folder.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.plugins.manager import LimmtPluginManager, build_plugin_manager, set_plugin_manager
from limmt.robot import RobotSpec, load_robot


def make_clip(robot: RobotSpec | None = None, *, frames: int = 60, fps: float = 30.0, seed: int = 0,
              name: str | None = None, source: str = "test") -> Clip:
    """A smooth, deterministic clip: joints swing sinusoidally inside their ranges, the root walks forward at
    0.75 m height turning slowly about z. Different seeds give different motions."""
    robot = robot or load_robot()
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None] / fps
    limits = robot.position_limits
    middle, half_range = limits.mean(axis=1), np.diff(limits, axis=1)[:, 0] / 2
    joints = middle + 0.3 * half_range * np.sin(2 * np.pi * rng.uniform(0.3, 1.5, robot.ndof) * t
                                                 + rng.uniform(0, 2 * np.pi, robot.ndof))
    yaw = 0.2 * t[:, 0] + rng.uniform(-np.pi, np.pi)
    root_pos = np.stack([0.5 * t[:, 0], np.zeros(frames), np.full(frames, 0.75)], axis=1)
    quat = np.stack([np.cos(yaw / 2), np.zeros(frames), np.zeros(frames), np.sin(yaw / 2)], axis=1)
    qpos = np.concatenate([root_pos, quat, joints], axis=1)
    return Clip(name=name or f"clip_{seed}", fps=fps, qpos=qpos, source=source)


def make_corpus(path: Path, clips: list[Clip], robot: RobotSpec | None = None) -> Corpus:
    """A new store at ``path`` holding ``clips``."""
    corpus = Corpus.create(path, robot or load_robot())
    with corpus.writer() as writer:
        for clip in clips:
            writer.append(clip)
    return corpus


@pytest.fixture
def limmt_plugin_manager() -> Iterator[LimmtPluginManager]:
    pm = build_plugin_manager(load_entrypoints=False)
    previous = set_plugin_manager(pm)
    try:
        yield pm
    finally:
        set_plugin_manager(previous)


@pytest.fixture
def limmt_tiny_corpus(tmp_path: Path) -> Corpus:
    clips = [make_clip(frames=45 + 15 * i, fps=30.0 if i % 2 else 50.0, seed=i,
                       source="alpha" if i < 3 else "beta") for i in range(5)]
    return make_corpus(tmp_path / "tiny.zarr", clips)

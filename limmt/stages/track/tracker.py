"""The tracker interface: a motion-tracking policy trainer and evaluator (paper §4.1), registered by plugins through
``register_trackers``.

A tracker trains on the clips of a training selection and evaluates on test clips. ``train`` may do nothing (a
tracker without learning, e.g. a physics probe); ``evaluate`` rolls out every test clip from its first frame and returns
per-clip results, from which :mod:`limmt.stages.track.metrics` computes success rate, MPJPE and MPKPE the same way for
every tracker. Built-in trackers are registered like third-party ones (``limmt/plugins/builtin/trackers.py``).
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict

from limmt.formats.clip import Clip
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec, load_robot


class NoOptions(BaseModel):
    """The ``Config`` of a tracker without settings."""

    model_config = ConfigDict(extra="forbid")


@dataclass
class Rollout:
    """What a tracker did on one test clip.

    Attributes:
        clip: the clip's name (as in the corpus).
        frames: frames of the reference clip.
        qpos: (T', nq) the robot's tracked motion, T' ≤ ``frames``, at the reference's frame rate (MuJoCo qpos,
            root quaternion w,x,y,z); None when the tracker reports only errors.
        bodies: the K key bodies the body errors are of (the robot spec's ``key_bodies`` unless the tracker says).
        joint_error: (T',) per frame, the mean absolute joint-angle error, rad.
        body_error: (T', K) per frame and key body, the global position error, m.
        body_error_local: (T', K) the same with each body taken relative to the root (pelvis), m.
        height_error: (T', K) the absolute height (z) error of each body, m (BeyondMimic's termination reads it).
        failed_at: the frame the tracker itself ended the rollout at (its own termination), or None; the metrics'
            termination rule decides failure either way.
        info: anything else the tracker reports per clip (e.g. the root assistance used), JSON-serialisable.
    """

    clip: str
    frames: int
    bodies: tuple[str, ...]
    joint_error: np.ndarray
    body_error: np.ndarray
    body_error_local: np.ndarray
    height_error: np.ndarray
    qpos: np.ndarray | None = None
    failed_at: int | None = None
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def tracked(self) -> int:
        """Frames the rollout followed (it may stop early, e.g. on falling)."""
        return int(self.joint_error.shape[0])


class TrackProgress(Protocol):
    """Called while a tracker trains or evaluates with the stage ("train" or "evaluate"), the steps done, the steps
    in all and what a step is (``unit``: "rollouts" in evaluate, one per test clip; what the tracker counts in
    train, e.g. "iterations")."""

    def __call__(self, stage: str, done: int, total: int, unit: str = "steps") -> None: ...


class Tracker(ABC):
    """A motion-tracking trainer and evaluator.

    Subclasses set ``name``, ``version``, ``description`` and ``Config`` (a pydantic model that forbids unknown keys;
    the ``track:`` block of a spec validates against it), and implement :meth:`train` and :meth:`evaluate`. Set
    ``learns = False`` for a tracker that does not learn, so reports can say that its figures are a probe, not a
    policy's. :meth:`train` and :meth:`evaluate` may say how far they got with :meth:`progress` (``limmt track``
    shows it); a tracker that does not is silent until it is done.
    """

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    description: ClassVar[str] = ""
    Config: ClassVar[type[BaseModel]] = NoOptions
    learns: ClassVar[bool] = True
    on_progress: TrackProgress | None = None
    """Where :meth:`progress` reports to; set by the runner (:func:`limmt.stages.track.run.track`)."""

    def progress(self, stage: str, done: int, total: int, unit: str = "steps") -> None:
        """Report ``done`` of ``total`` ``unit`` of ``stage`` ("train" or "evaluate"; in evaluate, count "rollouts",
        one per test clip): call it after each step, e.g. each rollout."""
        if self.on_progress is not None:
            self.on_progress(stage, done, total, unit)

    def __init__(self, config: BaseModel | None = None, robot: RobotSpec | str = "g1") -> None:
        self.config = config if config is not None else self.Config()
        self.robot = load_robot(robot) if isinstance(robot, str) else robot

    @abstractmethod
    def train(self, clips: list[Clip], workdir: Path) -> Any:
        """Train on ``clips`` (the training selection), writing anything it keeps under ``workdir``; returns the
        artifact :meth:`evaluate` takes (a path, a policy, or None for a tracker that does not learn)."""

    @abstractmethod
    def evaluate(self, artifact: Any, clips: list[Clip], workdir: Path) -> list[Rollout]:
        """Roll out the trained artifact on every test clip from its first frame; one :class:`Rollout` per clip,
        in order."""


def make_tracker(registry: Registry, settings: BaseModel | dict[str, Any] | None = None,
                 robot: RobotSpec | str = "g1") -> Tracker:
    """The tracker of ``registry`` a ``track:`` block names (default: ``pd-replay``), configured by it."""
    return registry.build("trackers", settings, "pd-replay", robot)

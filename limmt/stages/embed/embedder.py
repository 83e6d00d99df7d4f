"""The embedder interface (Stage II): a clip in, one D-dimensional vector out, with a model trained on the clips
Stage I kept.

A plugin registers an ``Embedder`` subclass from a ``register_embedders`` hook; ``limmt embed`` and the spec's
``embed`` stage run it over a corpus (see :mod:`limmt.stages.embed.run`): ``fit`` on the kept clips (or ``load`` a saved
model), then ``embed`` every clip.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Sequence
from pathlib import Path
from typing import Any, ClassVar, Protocol

import numpy as np
from pydantic import BaseModel, ConfigDict

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec, load_robot


class FitProgress(Protocol):
    """Called while fitting with a stage label (e.g. "cutting windows", "epoch 3/10"), the steps done, the steps in
    all (of the whole training, so that the share done and the time left can be told), the latest loss (None when
    the stage has none) and, optionally, what a step is (the ``unit``, e.g. "windows"; default "steps")."""

    def __call__(self, stage: str, done: int, total: int, loss: float | None, unit: str = "steps") -> None: ...


class NoOptions(BaseModel):
    """An embedder without settings."""

    model_config = ConfigDict(extra="forbid")


class Embedder(ABC):
    """Embeds clips of one robot.

    Subclasses set ``name``, ``version`` (bump it when the same model and clip would embed differently),
    ``description``, a pydantic ``Config`` and ``suffix`` (the file name ending of a saved model).
    """

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    description: ClassVar[str] = ""
    Config: ClassVar[type[BaseModel]] = NoOptions
    suffix: ClassVar[str] = ".model"

    def __init__(self, config: BaseModel | None = None, robot: RobotSpec | str = "g1") -> None:
        self.config = config if config is not None else self.Config()
        self.robot = load_robot(robot) if isinstance(robot, str) else robot

    @property
    @abstractmethod
    def dimension(self) -> int:
        """D, the length of a clip's embedding."""

    @abstractmethod
    def fit(self, corpus: Corpus, clips: np.ndarray, on_progress: FitProgress | None = None) -> dict[str, Any]:
        """Train on the clips ``clips`` (indices into ``corpus``); returns figures worth reporting (e.g. the final
        loss), JSON-serialisable."""

    @abstractmethod
    def save(self, path: Path) -> None:
        """Write the fitted model to one file (atomically: a reader never sees half of it)."""

    @abstractmethod
    def load(self, path: Path) -> dict[str, Any]:
        """Read a model :meth:`save` wrote; returns the figures :meth:`fit` reported. Raises ``LimmtError`` naming
        the file when it is not such a model or was made with other settings."""

    @abstractmethod
    def embed(self, clips: Sequence[Clip]) -> np.ndarray:
        """(len(clips), D) float64 embeddings of clips of any length and frame rate."""


def make_embedder(registry: Registry, settings: BaseModel | dict[str, Any] | None = None,
                  robot: RobotSpec | str = "g1") -> Embedder:
    """The embedder of ``registry`` a spec's ``embed`` block names, with its settings (default: ``pae`` with the
    paper's)."""
    return registry.build("embedders", settings, "pae", robot)

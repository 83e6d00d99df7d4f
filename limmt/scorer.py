"""The scorer interface (Stage I): a scorer reduces each clip to one row of per-clip columns.

A plugin registers a ``Scorer`` subclass from a ``register_scorers`` hook; ``limmt score`` and the spec's ``score``
stage run it over a corpus through an executor (see :mod:`limmt.scoring`). Scorers are pickled to the workers, so
they build heavy state (a MuJoCo model) lazily, on first use, and leave it out of their pickled state.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from limmt.formats.clip import Clip
from limmt.formats.producer import Producer
from limmt.plugins import get_registry
from limmt.robot import RobotSpec, load_robot

COLUMN_TYPES = (float, bool, str)
"""What a column may hold."""


class NoOptions(BaseModel):
    """A scorer without settings."""

    model_config = ConfigDict(extra="forbid")


class Scorer(ABC):
    """Scores clips of one robot.

    Subclasses set ``name``, ``version`` (bump it when the same clip and config would score differently),
    ``description`` and a pydantic ``Config`` (extra keys forbidden) whose defaults are the paper's values.
    """

    name: ClassVar[str]
    version: ClassVar[str] = "1"
    description: ClassVar[str] = ""
    Config: ClassVar[type[BaseModel]] = NoOptions

    def __init__(self, config: BaseModel | None = None, robot: RobotSpec | str = "g1") -> None:
        self.config = config if config is not None else self.Config()
        self.robot = load_robot(robot) if isinstance(robot, str) else robot

    @property
    def producer(self) -> Producer:
        """The stamp of the columns this scorer writes: its name, version and full configuration."""
        return Producer(name=self.name, version=self.version, config=self.config.model_dump(mode="json"))

    @abstractmethod
    def columns(self) -> dict[str, type]:
        """The columns it writes: store path (e.g. ``scores/physics/s_phy``) to type (one of ``COLUMN_TYPES``)."""

    @abstractmethod
    def score(self, clip: Clip) -> dict[str, Any]:
        """One clip's value for every column of :meth:`columns`."""

    def summary(self, values: dict[str, np.ndarray], names: np.ndarray) -> dict[str, Any]:
        """What ``limmt score`` reports after a run, from the scorer's columns (path to (N,) array) and the clip
        names: ``counts`` (label to number), ``terms`` (rows of per-term figures) and ``worst`` (rows about the worst
        clips). JSON-serialisable; the default reports the number of clips."""
        return {"counts": {"clips": int(names.size)}, "terms": [], "worst": []}

    def failure(self, message: str) -> dict[str, Any]:
        """The row of a clip whose scoring raised: NaN numbers, false flags and the message in every string column
        (so a scorer's ``reason`` column says what went wrong)."""
        blank = {float: math.nan, bool: False, str: message}
        return {path: blank[kind] for path, kind in self.columns().items()}


def make_scorer(settings: BaseModel | dict[str, Any] | None = None, robot: RobotSpec | str = "g1") -> Scorer:
    """The scorer a spec's ``score`` block names, with its settings (default: ``physics`` with the paper's).

    ``settings`` is the validated block (its ``type`` names the scorer) or a plain mapping of the same shape; both
    give the same configuration, and so the same config hash, as the defaults spelled out."""
    return get_registry().build("scorers", settings, "physics", robot)

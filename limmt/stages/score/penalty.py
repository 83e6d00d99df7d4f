"""Physics penalty terms (paper §3.1): each a pure reduction of one clip's kinematic replay to one number, with its
unit stated. The physics scorer weighs them into ``S_phy = 100 − Σ w_i·L_i``; a plugin adds a term by registering a
``PenaltyTerm`` subclass from a ``register_penalties`` hook.

A term's weight is part of its settings, so a spec sets ``terms: {floating: {weight: 30, window_s: 0.4}}`` in one
place, and ``limmt analyze calibrate`` prints a block of that shape.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import TYPE_CHECKING, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from limmt.robot.spec import RobotSpec

if TYPE_CHECKING:  # a replay is handed in; importing MuJoCo here would load it for `limmt --help`
    from limmt.robot.replay import Replay


class TermConfig(BaseModel):
    """Settings every term has: its weight, in S_phy points per unit of the term."""

    model_config = ConfigDict(extra="forbid")

    weight: float = Field(0.0, ge=0, description="S_phy points lost per unit of the term (0: recorded, not counted)")


class PenaltyTerm(ABC):
    """One penalty: ``term(replay, robot) -> L`` in the term's ``unit``, 0 for a clean clip, larger is worse.

    Subclasses set ``name``, ``unit`` and ``description``, and a ``Config`` (a ``TermConfig`` subclass, extra keys
    forbidden) whose defaults, the weight included, are the paper's values; the scorer builds each term with its
    configured settings.
    """

    name: ClassVar[str]
    unit: ClassVar[str]
    description: ClassVar[str] = ""
    Config: ClassVar[type[TermConfig]] = TermConfig

    def __init__(self, config: TermConfig | None = None) -> None:
        self.config = config if config is not None else self.Config()

    @property
    def weight(self) -> float:
        return self.config.weight

    @abstractmethod
    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        """The penalty of one replayed clip."""

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        """(W,) the penalty of each window of ``length`` frames from ``starts`` (W,), each taken as a clip of its
        own (``replay.window``). A term that can reduce all windows at once overrides this; it must agree."""
        return np.array([self(replay.window(int(start), int(start) + length), robot) for start in starts])

"""Physics penalty terms (paper §3.1): each a pure reduction of one clip's kinematic replay to one number, with its
unit stated. The physics scorer weighs them into ``S_phy = 100 − Σ w_i·L_i``; a plugin adds a term by registering a
``PenaltyTerm`` subclass from a ``register_penalties`` hook.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import ClassVar

from pydantic import BaseModel, ConfigDict

from limmt.replay import Replay
from limmt.robot import RobotSpec


class NoOptions(BaseModel):
    """A term without settings."""

    model_config = ConfigDict(extra="forbid")


class PenaltyTerm(ABC):
    """One penalty: ``term(replay, robot) -> L`` in the term's ``unit``, 0 for a clean clip, larger is worse.

    Subclasses set ``name``, ``unit`` and ``description``, and a pydantic ``Config`` (extra keys forbidden) whose
    defaults are the paper's values; the scorer builds each term with its configured settings.
    """

    name: ClassVar[str]
    unit: ClassVar[str]
    description: ClassVar[str] = ""
    Config: ClassVar[type[BaseModel]] = NoOptions

    def __init__(self, config: BaseModel | None = None) -> None:
        self.config = config if config is not None else self.Config()

    @abstractmethod
    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        """The penalty of one replayed clip."""

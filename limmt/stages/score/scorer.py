"""The scorer interface (Stage I): a scorer reduces each clip to one row of per-clip columns.

A plugin registers a ``Scorer`` subclass from a ``register_scorers`` hook; ``limmt score`` and the spec's ``score``
stage run it over a corpus through an executor (see :mod:`limmt.stages.score.run`). Scorers are pickled to the
workers, so they build heavy state (a MuJoCo model) lazily, on first use, and leave it out of their pickled state.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict

from limmt.errors import LimmtError, PluginError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec, load_robot

COLUMN_TYPES = (float, bool, str)
"""What a column may hold."""

ROLES = {
    "keep": "bool: the clip passed Stage I; Stage II trains on these clips and Stage III chooses among them (required)",
    "valid": "bool: the clip passed the hard constraints; the candidates when the filter is ablated",
    "score": "float: the clip's quality, larger is better (S_phy for physics); what score-ranked samplers rank by",
    "reason": "str: why a clip was dropped, empty when kept",
    "worst_window_score": "float: the score of the clip's worst stretch, a window scored as a clip of its own, on the "
                          "score's scale",
    "worst_window_start": "float, s: where in the clip that stretch begins",
}
"""The roles a scorer's columns can play for the other stages, and what each means."""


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
    roles: ClassVar[dict[str, str]] = {}
    """Which of its columns plays which role for the other stages (a key of ``ROLES`` to a store path, ``keep``
    required), e.g. ``{"keep": "scores/mine/keep", "score": "scores/mine/value"}``: the other stages read a scorer's
    results only through these."""

    @classmethod
    def check_contract(cls) -> None:
        """Called when the scorer is registered: its roles must name known roles, ``keep`` among them."""
        unknown = set(cls.roles) - set(ROLES)
        if unknown:
            raise PluginError(f"scorer {cls.name!r}: unknown column roles {sorted(unknown)}; the roles are: "
                              f"{', '.join(ROLES)}")
        if "keep" not in cls.roles:
            raise PluginError(f"scorer {cls.name!r} declares no 'keep' column in its roles; set e.g. "
                              f"roles = {{'keep': 'scores/{cls.name}/keep'}}")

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
        """What ``limmt score`` and the report show of a run, from the scorer's columns (path to (N,) array) and the
        clip names. JSON-serialisable:

        - ``counts``: label to number (``clips``, ``kept``, ``dropped``, and whatever else the scorer counts);
        - ``terms``: rows of per-term figures, each with ``term``, ``unit`` and ``column`` (its store path), and
          ``weight``, ``decisive`` (dropped clips it decided) where the scorer weighs terms;
        - ``worst``: rows about the worst clips (``clip``, and ``score``/``reason`` where the scorer has them);
        - ``threshold``: the ``score`` a clip needs to be kept, where there is one;
        - ``window_s``: the length (s) of the windows behind the ``worst_window_*`` roles, where the scorer has them.

        The default counts the clips its ``keep`` column keeps."""
        keep = np.asarray(values[self.roles["keep"]], dtype=bool)
        return {"counts": {"clips": int(names.size), "kept": int(keep.sum()), "dropped": int((~keep).sum())},
                "terms": [], "worst": []}

    def failure(self, message: str) -> dict[str, Any]:
        """The row of a clip whose scoring raised: NaN numbers, false flags and the message in every string column
        (so a scorer's ``reason`` column says what went wrong)."""
        blank = {float: math.nan, bool: False, str: message}
        return {path: blank[kind] for path, kind in self.columns().items()}


DEFAULT_SCORER = "physics"


def make_scorer(registry: Registry, settings: BaseModel | dict[str, Any] | None = None,
                robot: RobotSpec | str = "g1") -> Scorer:
    """The scorer of ``registry`` a spec's ``score`` block names, with its settings (default: ``physics`` with the
    paper's).

    ``settings`` is the validated block (its ``type`` names the scorer) or a plain mapping of the same shape; both
    give the same configuration, and so the same config hash, as the defaults spelled out."""
    return registry.build("scorers", settings, DEFAULT_SCORER, robot)


def scorer_roles(registry: Registry, name: str | None = None) -> dict[str, str]:
    """The column roles of the scorer ``name`` (default: ``physics``), which the other stages read it through."""
    return dict(registry.get("scorers", name or DEFAULT_SCORER).obj.roles)


def role_column(corpus: Corpus, roles: dict[str, str], role: str, hint: str) -> np.ndarray:
    """The (N,) column playing ``role``; an error saying what to run when the scorer has no such role, or the store
    lacks the column or has it for fewer clips."""
    if role not in roles:
        raise LimmtError(f"the scorer declares no {role!r} column (its roles: {', '.join(roles) or 'none'})")
    return corpus.read_clip_column(roles[role], hint)


def stored_scorer(registry: Registry, corpus: Corpus, name: str | None = None, *,
                  or_defaults: bool = False) -> Scorer:
    """The scorer ``name`` (default: ``physics``) as it scored ``corpus``: built with the config its ``keep``
    column's producer stamp records, so its ``summary`` speaks of the run the store holds.

    Args:
        or_defaults: for a store this scorer has not scored yet, the scorer with its defaults instead of an error
            (the report of a store before Stage I shows the rest, with a note saying what to run).

    Raises:
        UnknownChoiceError: for a scorer no plugin registered (the message lists the registered ones).
        LimmtError: the store has no ``keep`` column of this scorer, unless ``or_defaults``.
    """
    component = registry.get("scorers", name or DEFAULT_SCORER).obj
    keep = component.roles["keep"]
    stamp = next((info.producer for info in corpus.columns() if info.path == keep), None)
    if stamp is None and or_defaults:
        return make_scorer(registry, {"type": name or DEFAULT_SCORER}, corpus.robot)
    if stamp is None:
        raise LimmtError(f"{corpus.path} has no {keep} column: the {component.name} scorer has not scored it; run "
                         f"`limmt score {corpus.path}` first")
    config = component.Config.model_validate(stamp.get("config", {}), context={"registry": registry})
    return component(config, corpus.robot)

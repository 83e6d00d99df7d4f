"""The ``physics`` scorer (paper §3.1): hard constraints, then ``S_phy = 100 − Σ w_i·L_i`` over the registered
penalty terms, kept when valid and ``S_phy ≥ threshold``; it also writes the clip's motion complexity (§3.3), which
Stage III reads, since the replay has the joint derivatives at hand.

Columns: ``scores/physics/<term>`` for every registered term (in the term's unit), ``scores/physics/s_phy``,
``scores/physics/valid`` (passed the hard constraints), ``scores/physics/keep`` (valid and S_phy ≥ threshold),
``scores/physics/reason`` (why a clip was dropped, empty when kept) and ``scores/complexity``.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator
from pydantic_core import PydanticCustomError

import limmt
from limmt.complexity import motion_complexity
from limmt.errors import UnknownChoiceError
from limmt.formats.clip import Clip
from limmt.penalties import PenaltyTerm
from limmt.plugins import get_registry
from limmt.plugins.builtin.penalties import VelocityViolation
from limmt.plugins.hookspecs import Register
from limmt.replay import Replayer
from limmt.robot import RobotSpec
from limmt.scorer import Scorer

COLUMN_PREFIX = "scores/physics/"
COMPLEXITY_COLUMN = "scores/complexity"
FAILED = "error:"
"""How the reason of a clip whose scoring raised begins."""


def registered_terms() -> dict[str, type[PenaltyTerm]]:
    """The penalty terms the loaded plugins registered, by name."""
    return {component.name: component.obj for component in get_registry().components("penalties")}


class PhysicsConfig(BaseModel):
    """Settings of the physics scorer; every default is the paper's."""

    model_config = ConfigDict(extra="forbid")

    threshold: float = Field(90.0, description="keep clips with S_phy at or above this")
    min_duration_s: float = Field(0.5, ge=0, description="s: shorter clips are invalid")
    velocity_margin: float = Field(0.05, ge=0, description="rad/s: a larger velocity violation makes a clip invalid")
    complexity_lambda: float = Field(0.01, ge=0, description="s²: weight λ of ‖q̈‖² in the complexity "
                                                             "mean_t(‖q̇‖² + λ‖q̈‖²)")
    terms: dict[str, dict[str, Any]] = Field(
        default_factory=dict, validate_default=True,
        description="per penalty term, its settings (weight and the term's own); terms not given keep their "
                    "defaults. Filled in with every registered term's full settings.")

    @field_validator("terms")
    @classmethod
    def _resolve_terms(cls, value: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
        known = registered_terms()
        for name in value:
            if name not in known:
                raise _settings_error(str(UnknownChoiceError("penalty term", name, list(known))))
        resolved = {}
        for name, term in known.items():
            try:
                resolved[name] = term.Config.model_validate(value.get(name, {})).model_dump(mode="json")
            except ValidationError as error:
                problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or name}: {e['msg']}" for e in error.errors())
                raise _settings_error(f"term {name!r}: {problems}") from None
        return resolved


def _settings_error(message: str) -> PydanticCustomError:
    # A custom error carries the message as it is (a ValueError gets "Value error, " put in front); passed as context,
    # since pydantic would read braces in the message as placeholders.
    return PydanticCustomError("term_settings", "{message}", {"message": message})


class PhysicsScorer(Scorer):
    """Physical feasibility from a kinematic MuJoCo replay: six weighted penalty terms and two hard constraints."""

    name = "physics"
    version = "1"
    description = "physical feasibility S_phy from a MuJoCo replay (paper §3.1)"
    Config = PhysicsConfig

    def __init__(self, config: PhysicsConfig | None = None, robot: RobotSpec | str = "g1") -> None:
        super().__init__(config, robot)
        known = registered_terms()
        self.terms = [known[name](known[name].Config.model_validate(options))
                      for name, options in self.config.terms.items()]
        self._velocity = VelocityViolation()
        self._replayer: Replayer | None = None

    def __getstate__(self) -> dict[str, Any]:
        # The compiled model stays behind; each worker builds its own on first use.
        return {**self.__dict__, "_replayer": None}

    @property
    def replayer(self) -> Replayer:
        if self._replayer is None:
            self._replayer = Replayer(self.robot)
        return self._replayer

    def columns(self) -> dict[str, type]:
        terms = {COLUMN_PREFIX + term.name: float for term in self.terms}
        return {**terms, COLUMN_PREFIX + "s_phy": float, COLUMN_PREFIX + "valid": bool, COLUMN_PREFIX + "keep": bool,
                COLUMN_PREFIX + "reason": str, COMPLEXITY_COLUMN: float}

    def score(self, clip: Clip) -> dict[str, Any]:
        config = self.config
        replay = self.replayer.replay(clip.qpos, clip.fps)
        values = {term.name: term(replay, self.robot) for term in self.terms}
        losses = {term.name: term.weight * values[term.name] for term in self.terms}
        s_phy = 100.0 - sum(losses.values())
        problems = []
        duration = clip.length / clip.fps
        if duration < config.min_duration_s:
            problems.append(f"too short: {duration:.2f} s < {config.min_duration_s:g} s")
        velocity = values["velocity"] if "velocity" in values else self._velocity(replay, self.robot)
        if velocity > config.velocity_margin:
            problems.append(f"velocity violation {velocity:.3f} rad/s > {config.velocity_margin:g} rad/s")
        valid = not problems
        if valid and s_phy < config.threshold:
            worst = sorted((loss, name) for name, loss in losses.items() if loss > 0)[::-1][:3]
            costs = ", ".join(f"{name} {values[name]:.3g} (-{loss:.1f})" for loss, name in worst)
            problems.append(f"S_phy {s_phy:.1f} < {config.threshold:g}: {costs}")
        row: dict[str, Any] = {COLUMN_PREFIX + name: value for name, value in values.items()}
        row.update({
            COLUMN_PREFIX + "s_phy": s_phy,
            COLUMN_PREFIX + "valid": valid,
            COLUMN_PREFIX + "keep": valid and s_phy >= config.threshold,
            COLUMN_PREFIX + "reason": "; ".join(problems),
            COMPLEXITY_COLUMN: motion_complexity(replay.joint_vel, replay.joint_acc, config.complexity_lambda),
        })
        return row

    def failure(self, message: str) -> dict[str, Any]:
        return super().failure(f"{FAILED} {message}")

    def summary(self, values: dict[str, np.ndarray], names: np.ndarray, worst: int = 10) -> dict[str, Any]:
        """Kept and dropped counts (``invalid``: failed a hard constraint; ``failed``: scoring raised), per-term
        percentiles, ``mean_loss`` (S_phy points) and ``decisive`` (dropped clips whose largest loss it is), and the
        dropped clips with the lowest S_phy (failures first)."""
        keep, valid = values[COLUMN_PREFIX + "keep"], values[COLUMN_PREFIX + "valid"]
        s_phy, reason = values[COLUMN_PREFIX + "s_phy"], values[COLUMN_PREFIX + "reason"]
        failed = np.array([text.startswith(FAILED) for text in reason.tolist()], dtype=bool)
        counts = {"clips": int(names.size), "kept": int(keep.sum()), "dropped": int((~keep).sum()),
                  "invalid": int((~valid & ~failed).sum()), "below_threshold": int((valid & ~keep).sum()),
                  "failed": int(failed.sum())}
        losses = np.stack([term.weight * values[COLUMN_PREFIX + term.name] for term in self.terms])  # (terms, N)
        dropped = ~keep & ~failed
        decisive = np.bincount(np.nan_to_num(losses[:, dropped], nan=-1.0).argmax(axis=0), minlength=len(self.terms))
        terms = []
        for row, term in enumerate(self.terms):
            value = values[COLUMN_PREFIX + term.name][~failed]
            p50, p90, p99 = np.percentile(value, [50, 90, 99]) if value.size else (np.nan,) * 3
            terms.append({"term": term.name, "unit": term.unit, "weight": term.weight, "p50": float(p50),
                          "p90": float(p90), "p99": float(p99), "max": float(value.max()) if value.size else np.nan,
                          "mean_loss": float(np.nanmean(losses[row])) if names.size else np.nan,
                          "decisive": int(decisive[row]) if dropped.any() else 0})
        dropped_clips = np.flatnonzero(~keep)  # failures first, then the lowest S_phy
        order = dropped_clips[np.argsort(np.where(failed, -np.inf, s_phy)[dropped_clips], kind="stable")]
        rows = [{"clip": str(names[i]), "s_phy": float(s_phy[i]), "reason": str(reason[i])} for i in order[:worst]]
        return {"counts": counts, "terms": terms, "worst": rows}


@limmt.hookimpl
def register_scorers(register: Register) -> None:
    register(PhysicsScorer)

"""The ``physics`` scorer (paper §3.1): hard constraints, then ``S_phy = 100 − Σ w_i·L_i`` over the registered
penalty terms, kept when valid and ``S_phy ≥ threshold``.

Columns: ``scores/physics/<term>`` for every registered term (in the term's unit), ``scores/physics/s_phy``
(role ``score``), ``scores/physics/valid`` (passed the hard constraints; role ``valid``), ``scores/physics/keep``
(valid and S_phy ≥ threshold; role ``keep``) and ``scores/physics/reason`` (why a clip was dropped, empty when kept;
role ``reason``).

Every term is also computed over sliding windows of the clip (4 s every 1 s by default), each scored as a clip of its
own: ``scores/physics/worst_window_s_phy`` (role ``worst_window_score``) and ``worst_window_start_s`` (s; role
``worst_window_start``) say which stretch is worst. The paper scores seconds-long AMASS clips and 576-frame LaFAN1
cuts; over a long clip the mean dilutes a bad stretch (20 s of hovering in a 261 s walk costs the clip 3.5 points),
which the worst window shows. ``keep_rule: window`` drops a clip whose worst window is below the threshold, and its
reason names that window. :meth:`PhysicsScorer.windows` gives every window of a clip (:class:`ClipWindows`), for
trimming (:mod:`limmt.stages.score.trim`) and per-window calibration (:mod:`limmt.stages.score.calibrate`).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PrivateAttr,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

from limmt.errors import UnknownChoiceError
from limmt.formats.clip import Clip
from limmt.plugins import get_registry
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec
from limmt.stages.score.penalty import PenaltyTerm
from limmt.stages.score.scorer import Scorer
from limmt.stages.score.terms import VelocityViolation

if TYPE_CHECKING:
    from limmt.robot.replay import Replay, Replayer

COLUMN_PREFIX = "scores/physics/"
FAILED = "error:"
"""How the reason of a clip whose scoring raised begins."""


def registered_terms(registry: Registry | None = None) -> dict[str, type[PenaltyTerm]]:
    """The penalty terms of ``registry`` (default: the process-wide one), by name."""
    return {component.name: component.obj for component in (registry or get_registry()).components("penalties")}


class WindowConfig(BaseModel):
    """The sliding windows every term is also computed over."""

    model_config = ConfigDict(extra="forbid")

    length_s: float = Field(4.0, gt=0, description="s: window length (PHUMA filters 4 s chunks)")
    stride_s: float = Field(1.0, gt=0, description="s: from one window's start to the next")


class PhysicsConfig(BaseModel):
    """Settings of the physics scorer; every default is the paper's (the windows are limmt's addition)."""

    model_config = ConfigDict(extra="forbid")

    threshold: float = Field(90.0, le=100, description="keep clips with S_phy at or above this (S_phy is at most 100)")
    min_duration_s: float = Field(0.5, ge=0, description="s: shorter clips are invalid")
    velocity_margin: float = Field(0.05, ge=0, description="rad/s: a larger velocity violation makes a clip invalid")
    windows: WindowConfig = Field(default_factory=WindowConfig, description="sliding windows, scored as clips of "
                                                                            "their own (worst_window_s_phy)")
    keep_rule: Literal["clip", "window"] = Field(
        "clip", description="clip: keep on the clip's S_phy (the paper's rule); window: every window must also reach "
                            "the threshold, so a bad stretch of a long clip drops it")
    terms: dict[str, dict[str, Any]] = Field(
        default_factory=dict, validate_default=True,
        description="per penalty term, its settings (weight and the term's own); terms not given keep their "
                    "defaults. Filled in with every registered term's full settings.")

    _term_classes: dict[str, type[PenaltyTerm]] = PrivateAttr(default_factory=dict)

    @field_validator("terms")
    @classmethod
    def _resolve_terms(cls, value: dict[str, dict[str, Any]], info: ValidationInfo) -> dict[str, dict[str, Any]]:
        known = registered_terms((info.context or {}).get("registry"))
        # Every problem, each located below `terms` (pydantic puts the field's location in front of the locations
        # of a ValidationError its validator raises), so that a spec's error points at the term's own key.
        problems = [{"type": _settings_error(str(UnknownChoiceError("penalty term", name, list(known)))),
                     "loc": (name,), "input": value[name]} for name in value if name not in known]
        resolved = {}
        for name, term in known.items():
            try:
                resolved[name] = term.Config.model_validate(value.get(name, {})).model_dump(mode="json")
            except ValidationError as error:
                problems += [{"type": _settings_error(e["msg"], e["type"]), "loc": (name, *e["loc"]),
                              "input": e["input"]} for e in error.errors()]
        if problems:
            raise ValidationError.from_exception_data("terms", problems)
        return resolved

    @model_validator(mode="after")
    def _remember_classes(self, info: ValidationInfo) -> PhysicsConfig:
        # The term classes of the registry the config was validated against, so the scorer weighs those.
        known = registered_terms((info.context or {}).get("registry"))
        self._term_classes = {name: known[name] for name in self.terms}
        return self


@dataclass(frozen=True)
class ClipWindows:
    """Everything about one clip's sliding windows, each scored as a clip of its own.

    Attributes:
        starts: (W,) int64 first frame of each window (:meth:`PhysicsScorer.window_starts`).
        length: frames per window (the clip's length when it is shorter than a window).
        values: term name → (W,) float64 value of the term over each window, in the term's unit.
        s_phy: (W,) float64 S_phy of each window.
    """

    starts: np.ndarray
    length: int
    values: dict[str, np.ndarray]
    s_phy: np.ndarray


def _costs(values: dict[str, float], losses: dict[str, float]) -> str:
    """The three largest losses, as ``name value (-points)``, leaving out those under 0.05 points (printed as 0.0)."""
    worst = sorted((loss, name) for name, loss in losses.items() if loss >= 0.05)[::-1][:3]
    return ", ".join(f"{name} {values[name]:.3g} (-{loss:.1f})" for loss, name in worst)


def _settings_error(message: str, kind: str = "term_settings") -> PydanticCustomError:
    # A custom error carries the message as it is (a ValueError gets "Value error, " put in front); passed as context,
    # since pydantic would read braces in the message as placeholders. ``kind``: the type of a term's own error, kept.
    return PydanticCustomError(kind, "{message}", {"message": message})


class PhysicsScorer(Scorer):
    """Physical feasibility from a kinematic MuJoCo replay: six weighted penalty terms and two hard constraints."""

    name = "physics"
    version = "1"
    description = "physical feasibility S_phy from a MuJoCo replay (paper §3.1)"
    Config = PhysicsConfig
    roles = {"keep": COLUMN_PREFIX + "keep", "valid": COLUMN_PREFIX + "valid", "score": COLUMN_PREFIX + "s_phy",
             "reason": COLUMN_PREFIX + "reason", "worst_window_score": COLUMN_PREFIX + "worst_window_s_phy",
             "worst_window_start": COLUMN_PREFIX + "worst_window_start_s"}

    def __init__(self, config: PhysicsConfig | None = None, robot: RobotSpec | str = "g1") -> None:
        super().__init__(config, robot)
        known = self.config._term_classes or registered_terms()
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
            from limmt.robot.replay import Replayer  # MuJoCo loads when a clip is scored, not when plugins load

            self._replayer = Replayer(self.robot)
        return self._replayer

    def columns(self) -> dict[str, type]:
        terms = {COLUMN_PREFIX + term.name: float for term in self.terms}
        return {**terms, COLUMN_PREFIX + "s_phy": float, COLUMN_PREFIX + "worst_window_s_phy": float,
                COLUMN_PREFIX + "worst_window_start_s": float, COLUMN_PREFIX + "valid": bool,
                COLUMN_PREFIX + "keep": bool, COLUMN_PREFIX + "reason": str}

    def _weigh(self, replay: Replay) -> tuple[dict[str, float], dict[str, float], float]:
        """Every term's value and loss on ``replay``, and S_phy."""
        values = {term.name: term(replay, self.robot) for term in self.terms}
        losses = {term.name: term.weight * values[term.name] for term in self.terms}
        return values, losses, 100.0 - sum(losses.values())

    def replay_windows(self, replay: Replay) -> ClipWindows:
        """The windows of an already replayed clip: their first frames, length, every term's values and S_phy."""
        starts = self.window_starts(replay.length, replay.fps)
        length = min(self.window_frames(replay.fps), replay.length)
        values = {term.name: term.windows(replay, self.robot, starts, length) for term in self.terms}
        return ClipWindows(starts, length, values, 100.0 - sum(term.weight * values[term.name] for term in self.terms))

    def windows(self, clip: Clip) -> ClipWindows:
        """The clip's windows (replayed here): first frames, length, every term's values and S_phy."""
        return self.replay_windows(self.replayer.replay(clip.qpos, clip.fps))

    def window_frames(self, fps: float) -> int:
        """Frames in a window at ``fps`` (at least one)."""
        return max(1, round(self.config.windows.length_s * fps))

    def window_starts(self, frames: int, fps: float) -> np.ndarray:
        """The first frame of each window over a clip of ``frames`` at ``fps``: every stride, the last one flush with
        the clip's end so that every frame is in a window; one window, the clip, when it is shorter than a window."""
        length = self.window_frames(fps)
        if frames <= length:
            return np.zeros(1, dtype=np.int64)
        starts = np.arange(0, frames - length + 1, max(1, round(self.config.windows.stride_s * fps)))
        return starts if starts[-1] == frames - length else np.append(starts, frames - length)

    def score(self, clip: Clip) -> dict[str, Any]:
        config = self.config
        replay = self.replayer.replay(clip.qpos, clip.fps)
        values, losses, s_phy = self._weigh(replay)
        windows = self.replay_windows(replay)
        worst = int(np.argmin(windows.s_phy))
        worst_s_phy, worst_start = float(windows.s_phy[worst]), int(windows.starts[worst])
        worst_values = {name: float(value[worst]) for name, value in windows.values.items()}
        worst_losses = {term.name: term.weight * worst_values[term.name] for term in self.terms}
        problems = []
        duration = clip.length / clip.fps
        if duration < config.min_duration_s:
            problems.append(f"too short: {duration:.2f} s < {config.min_duration_s:g} s")
        velocity = values["velocity"] if "velocity" in values else self._velocity(replay, self.robot)
        if velocity > config.velocity_margin:
            problems.append(f"velocity violation {velocity:.3f} rad/s > {config.velocity_margin:g} rad/s")
        valid = not problems
        if valid and s_phy < config.threshold:
            problems.append(f"S_phy {s_phy:.1f} < {config.threshold:g}: {_costs(values, losses)}")
        elif valid and config.keep_rule == "window" and worst_s_phy < config.threshold:
            start_s = worst_start / clip.fps
            stop_s = start_s + windows.length / clip.fps
            problems.append(f"window {start_s:.1f}-{stop_s:.1f} s: S_phy {worst_s_phy:.1f} < "
                            f"{config.threshold:g}: {_costs(worst_values, worst_losses)}")
        row: dict[str, Any] = {COLUMN_PREFIX + name: value for name, value in values.items()}
        row.update({
            COLUMN_PREFIX + "s_phy": s_phy,
            COLUMN_PREFIX + "worst_window_s_phy": worst_s_phy,
            COLUMN_PREFIX + "worst_window_start_s": worst_start / clip.fps,
            COLUMN_PREFIX + "valid": valid,
            COLUMN_PREFIX + "keep": valid and not problems,
            COLUMN_PREFIX + "reason": "; ".join(problems),
        })
        return row

    def failure(self, message: str) -> dict[str, Any]:
        return super().failure(f"{FAILED} {message}")

    def summary(self, values: dict[str, np.ndarray], names: np.ndarray, worst: int = 10) -> dict[str, Any]:
        """Kept and dropped counts (``invalid``: failed a hard constraint; ``failed``: scoring raised), per-term
        percentiles, ``mean_loss`` (S_phy points), ``decisive`` (clips below the threshold whose largest loss it is)
        and ``limit`` (the value past which the term makes a clip invalid, None for most), the dropped clips with
        the lowest S_phy (failures first), the threshold and ``window_s``, the window length (s)."""
        keep, valid = values[COLUMN_PREFIX + "keep"], values[COLUMN_PREFIX + "valid"]
        s_phy, reason = values[COLUMN_PREFIX + "s_phy"], values[COLUMN_PREFIX + "reason"]
        failed = np.array([text.startswith(FAILED) for text in reason.tolist()], dtype=bool)
        counts = {"clips": int(names.size), "kept": int(keep.sum()), "dropped": int((~keep).sum()),
                  "invalid": int((~valid & ~failed).sum()), "below_threshold": int((valid & ~keep).sum()),
                  "failed": int(failed.sum())}
        losses = np.stack([term.weight * values[COLUMN_PREFIX + term.name] for term in self.terms])  # (terms, N)
        dropped = valid & ~keep  # the clips S_phy dropped; an invalid one was dropped by a hard constraint
        decisive = np.bincount(np.nan_to_num(losses[:, dropped], nan=-1.0).argmax(axis=0), minlength=len(self.terms))
        terms = []
        for row, term in enumerate(self.terms):
            value = values[COLUMN_PREFIX + term.name][~failed]
            p50, p90, p99 = np.percentile(value, [50, 90, 99]) if value.size else (np.nan,) * 3
            terms.append({"term": term.name, "unit": term.unit, "column": COLUMN_PREFIX + term.name,
                          "weight": term.weight, "p50": float(p50),
                          "p90": float(p90), "p99": float(p99), "max": float(value.max()) if value.size else np.nan,
                          "mean_loss": float(np.nanmean(losses[row])) if names.size else np.nan,
                          "decisive": int(decisive[row]) if dropped.any() else 0,
                          "limit": self.config.velocity_margin if term.name == "velocity" else None})
        dropped_clips = np.flatnonzero(~keep)  # failures first, then the lowest S_phy
        order = dropped_clips[np.argsort(np.where(failed, -np.inf, s_phy)[dropped_clips], kind="stable")]
        rows = [{"clip": str(names[i]), "s_phy": float(s_phy[i]), "reason": str(reason[i])} for i in order[:worst]]
        return {"counts": counts, "terms": terms, "worst": rows, "threshold": self.config.threshold,
                "window_s": self.config.windows.length_s}

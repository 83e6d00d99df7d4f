"""Tracking metrics (paper §4.1): success rate, MPJPE and MPKPE of the rollouts a tracker returns, computed the same way
for every tracker.

Failure. A termination rule, chosen by name from :data:`TERMINATION_RULES`, marks the frames at which a rollout has
lost the reference; a rollout fails at the first such frame. It also fails where the tracker ended it itself
(``Rollout.failed_at``) and where it followed fewer frames than the reference has, whichever comes first:

* ``phc`` (default): the mean over the key bodies of the global position error exceeds 0.5 m (PHC's evaluation,
  ``_termination_distances = 0.5``).
* ``beyondmimic``: the height error of the anchor (``torso_link``) or of an end effector (the ankle-roll and
  wrist-yaw links) exceeds 0.25 m (BeyondMimic ``mdp/terminations.py``; mjlab uses the same thresholds). Its third
  condition, the anchor's orientation, needs body orientations a :class:`~limmt.stages.track.tracker.Rollout` does not
  carry, so it is not applied.
* ``twist2``: the largest root-relative key-body position error exceeds 0.7 m (TWIST2 ``pose_termination_dist``).

Per clip. ``tracked`` is the number of frames before the failure frame (all frames when the rollout succeeded); the
errors are means over those frames: MPJPE in rad (the per-frame mean absolute joint-angle error), MPKPE in mm over
frames and key bodies, global and root-relative (each body's position minus the root's, PHC's ``mpjpe_l``).

Over clips. Success rate is the fraction of clips that did not fail. Errors are pooled over frames, as PHC's
``compute_metrics_lite`` concatenates the per-frame errors of all rollouts, once over the successful rollouts (the PHC
convention the paper's tables follow) and once over all. Over seeds, each figure is the mean and the sample standard
deviation of the per-seed aggregates.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.stages.track.tracker import Rollout

MM_PER_M = 1000.0

BEYONDMIMIC_ANCHOR = "torso_link"
BEYONDMIMIC_END_EFFECTORS = ("left_ankle_roll_link", "right_ankle_roll_link", "left_wrist_yaw_link",
                             "right_wrist_yaw_link")


def _phc(rollout: Rollout, threshold: float) -> np.ndarray:
    return rollout.body_error.mean(axis=1) > threshold


def _beyondmimic(rollout: Rollout, threshold: float) -> np.ndarray:
    needed = (BEYONDMIMIC_ANCHOR, *BEYONDMIMIC_END_EFFECTORS)
    missing = [body for body in needed if body not in rollout.bodies]
    if missing:
        # Leaving a body out would make the rule weaker than BeyondMimic's without saying so; refuse instead.
        raise LimmtError(f"the beyondmimic termination rule reads the height errors of {', '.join(needed)}; the "
                         f"rollout of clip {rollout.clip!r} has none for {', '.join(missing)}")
    columns = [rollout.bodies.index(body) for body in needed]
    return (rollout.height_error[:, columns] > threshold).any(axis=1)


def _twist2(rollout: Rollout, threshold: float) -> np.ndarray:
    return rollout.body_error_local.max(axis=1, initial=0.0) > threshold


@dataclass(frozen=True)
class TerminationRule:
    """A per-frame test of whether a rollout has lost the reference.

    Attributes:
        name: the rule's name in :data:`TERMINATION_RULES`.
        threshold: m, the deviation above which a frame counts as lost.
        description: what the rule compares, for reports.
    """

    name: str
    threshold: float
    description: str
    _test: Callable[[Rollout, float], np.ndarray] = dataclasses.field(repr=False, compare=False)

    def exceeded(self, rollout: Rollout) -> np.ndarray:
        """(T',) True at each tracked frame past the threshold.

        Raises:
            LimmtError: when the rule needs a body the rollout has no errors for (``beyondmimic``).
        """
        return np.asarray(self._test(rollout, self.threshold), dtype=bool)


TERMINATION_RULES: dict[str, TerminationRule] = {
    "phc": TerminationRule("phc", 0.5, "mean key-body global position error > threshold (m)", _phc),
    "beyondmimic": TerminationRule(
        "beyondmimic", 0.25, "height error of torso_link or of an ankle-roll / wrist-yaw link > threshold (m)",
        _beyondmimic),
    "twist2": TerminationRule("twist2", 0.7, "largest root-relative key-body position error > threshold (m)",
                              _twist2),
}
"""The termination rules by name, each with its paper's threshold."""

DEFAULT_RULE = "phc"


def termination_rule(rule: str | TerminationRule = DEFAULT_RULE, threshold: float | None = None) -> TerminationRule:
    """The rule named ``rule`` (or ``rule`` itself), with ``threshold`` (m) in place of its own when given.

    Raises:
        UnknownChoiceError: for a name not in :data:`TERMINATION_RULES`; the message lists them.
    """
    if isinstance(rule, str):
        if rule not in TERMINATION_RULES:
            raise UnknownChoiceError("termination rule", rule, TERMINATION_RULES)
        rule = TERMINATION_RULES[rule]
    return rule if threshold is None else dataclasses.replace(rule, threshold=float(threshold))


def _check(rollout: Rollout) -> None:
    frames, bodies = rollout.tracked, len(rollout.bodies)
    if rollout.joint_error.ndim != 1:
        raise ValueError(f"clip {rollout.clip!r}: joint_error must be (T',), got {rollout.joint_error.shape}")
    for what in ("body_error", "body_error_local", "height_error"):
        shape = getattr(rollout, what).shape
        if shape != (frames, bodies):
            raise ValueError(f"clip {rollout.clip!r}: {what} must be ({frames}, {bodies}), got {shape}")
    if frames > rollout.frames:
        raise ValueError(f"clip {rollout.clip!r}: {frames} tracked frames, more than the reference's {rollout.frames}")


def failure_frame(rollout: Rollout, rule: str | TerminationRule = DEFAULT_RULE) -> int | None:
    """The frame at which ``rollout`` fails, or None when it tracked the whole reference: the first frame past the
    rule's threshold, the tracker's own ``failed_at``, or the first frame it did not track, whichever comes first."""
    _check(rollout)
    lost = np.flatnonzero(termination_rule(rule).exceeded(rollout))
    candidates = [int(lost[0])] if lost.size else []
    if rollout.failed_at is not None:
        candidates.append(int(rollout.failed_at))
    if rollout.tracked < rollout.frames:
        candidates.append(rollout.tracked)
    return min(candidates) if candidates else None


@dataclass(frozen=True)
class ClipMetrics:
    """The metrics of one rollout.

    Attributes:
        clip: the clip's name.
        rule: the termination rule that decided failure.
        frames: frames of the reference.
        tracked: frames before the failure frame; ``frames`` when the rollout succeeded.
        failed: whether the rollout failed.
        failure_frame: the frame it failed at, or None.
        mpjpe: rad, mean over the tracked frames of the per-frame mean absolute joint-angle error; NaN when no frame
            was tracked.
        mpkpe_global: mm, mean over the tracked frames and the key bodies of the global position error.
        mpkpe_local: mm, the same for positions relative to the root.
    """

    clip: str
    rule: str
    frames: int
    tracked: int
    failed: bool
    failure_frame: int | None
    mpjpe: float
    mpkpe_global: float
    mpkpe_local: float

    @property
    def completion(self) -> float:
        """Share of the reference's frames tracked, in [0, 1]."""
        return self.tracked / self.frames if self.frames else 0.0


def _mean(values: np.ndarray) -> float:
    return float(values.mean()) if values.size else math.nan


def clip_metrics(rollout: Rollout, rule: str | TerminationRule = DEFAULT_RULE) -> ClipMetrics:
    """The metrics of one rollout under ``rule`` (a name in :data:`TERMINATION_RULES` or a rule)."""
    rule = termination_rule(rule)
    failed_at = failure_frame(rollout, rule)
    tracked = rollout.frames if failed_at is None else failed_at
    return ClipMetrics(
        clip=rollout.clip, rule=rule.name, frames=rollout.frames, tracked=tracked, failed=failed_at is not None,
        failure_frame=failed_at, mpjpe=_mean(rollout.joint_error[:tracked]),
        mpkpe_global=_mean(rollout.body_error[:tracked]) * MM_PER_M,
        mpkpe_local=_mean(rollout.body_error_local[:tracked]) * MM_PER_M)


def evaluate_rollouts(rollouts: Sequence[Rollout], rule: str | TerminationRule = DEFAULT_RULE) -> list[ClipMetrics]:
    """:func:`clip_metrics` of each rollout, in order."""
    rule = termination_rule(rule)
    return [clip_metrics(rollout, rule) for rollout in rollouts]


@dataclass(frozen=True)
class Aggregate:
    """The metrics of a set of rollouts (one seed of one selection).

    Errors are pooled over frames (each clip weighs by its tracked frames, PHC's concatenation); NaN where no frame
    is pooled (e.g. the ``_success`` figures when no rollout succeeded).

    Attributes:
        rule: the termination rule.
        clips: rollouts aggregated.
        successes: rollouts that did not fail.
        success_rate: ``successes / clips``, in [0, 1].
        mpjpe_success: rad, over the frames of the successful rollouts.
        mpkpe_global_success: mm, global key-body error over the same frames.
        mpkpe_local_success: mm, root-relative key-body error over the same frames.
        mpjpe_all, mpkpe_global_all, mpkpe_local_all: the same over the tracked frames of every rollout.
    """

    rule: str
    clips: int
    successes: int
    success_rate: float
    mpjpe_success: float
    mpkpe_global_success: float
    mpkpe_local_success: float
    mpjpe_all: float
    mpkpe_global_all: float
    mpkpe_local_all: float


def _pooled(metrics: Sequence[ClipMetrics], field: str) -> float:
    weights = np.array([m.tracked for m in metrics], dtype=np.float64)
    if weights.sum() == 0:
        return math.nan
    values = np.array([getattr(m, field) if m.tracked else 0.0 for m in metrics])
    return float((values * weights).sum() / weights.sum())


def aggregate(metrics: Sequence[ClipMetrics]) -> Aggregate:
    """Success rate and pooled errors of a set of per-clip metrics.

    Raises:
        ValueError: when ``metrics`` is empty or mixes termination rules.
    """
    if not metrics:
        raise ValueError("no rollouts to aggregate")
    rules = sorted({m.rule for m in metrics})
    if len(rules) > 1:
        raise ValueError(f"the rollouts were judged by different termination rules: {', '.join(rules)}")
    succeeded = [m for m in metrics if not m.failed]
    return Aggregate(
        rule=rules[0], clips=len(metrics), successes=len(succeeded), success_rate=len(succeeded) / len(metrics),
        mpjpe_success=_pooled(succeeded, "mpjpe"), mpkpe_global_success=_pooled(succeeded, "mpkpe_global"),
        mpkpe_local_success=_pooled(succeeded, "mpkpe_local"), mpjpe_all=_pooled(metrics, "mpjpe"),
        mpkpe_global_all=_pooled(metrics, "mpkpe_global"), mpkpe_local_all=_pooled(metrics, "mpkpe_local"))


@dataclass(frozen=True)
class Stat:
    """A figure over seeds: the mean, and the sample standard deviation (ddof = 1) when there are several seeds."""

    mean: float
    std: float | None = None

    def format(self, digits: int) -> str:
        """``"mean ± std"`` (``"mean"`` for one seed) with ``digits`` decimals."""
        text = f"{self.mean:.{digits}f}"
        return text if self.std is None else f"{text} ± {self.std:.{digits}f}"


SEED_FIELDS = ("success_rate", "mpjpe_success", "mpkpe_global_success", "mpkpe_local_success", "mpjpe_all",
               "mpkpe_global_all", "mpkpe_local_all")
"""The :class:`Aggregate` figures :func:`over_seeds` summarises."""


def over_seeds(aggregates: Sequence[Aggregate]) -> dict[str, Stat]:
    """Mean and sample standard deviation over seeds (one aggregate per seed) of each of :data:`SEED_FIELDS`; the
    standard deviation is None for a single seed. A NaN figure of any seed makes that figure's mean NaN.

    Raises:
        ValueError: when ``aggregates`` is empty.
    """
    if not aggregates:
        raise ValueError("no seeds to summarise")
    summary = {}
    for name in SEED_FIELDS:
        values = np.array([getattr(a, name) for a in aggregates], dtype=np.float64)
        std = float(values.std(ddof=1)) if values.size > 1 else None
        summary[name] = Stat(float(values.mean()), std)
    return summary


COLUMNS = ("SR ↑", "MPJPE (rad) ↓", "MPKPE (mm) ↓")
DIGITS = (3, 3, 2)
"""Decimals of each column, as the paper's tables print them."""


@dataclass(frozen=True)
class MetricsTable:
    """Rows of SR, MPJPE and MPKPE in the layout of the paper's tables.

    Attributes:
        label: the heading of the row-name column (e.g. ``"Selection"``).
        rows: (name, (SR, MPJPE in rad, MPKPE in mm)) per row, each a :class:`Stat` over the row's seeds.
        over: ``"success"`` (errors over the successful rollouts) or ``"all"``.
        mpkpe: ``"global"`` or ``"local"`` (root-relative): which MPKPE the third column holds.
        rule: the termination rule.
        seeds: the number of seeds of each row.
    """

    label: str
    rows: tuple[tuple[str, tuple[Stat, Stat, Stat]], ...]
    over: str
    mpkpe: str
    rule: str
    seeds: tuple[int, ...]

    @property
    def columns(self) -> tuple[str, ...]:
        return (self.label, *COLUMNS)

    def to_dict(self) -> dict[str, Any]:
        """Plain data (JSON-serialisable): the columns, and per row its name, seeds, and each figure's mean and std."""
        keys = ("success_rate", "mpjpe", "mpkpe")
        return {
            "columns": list(self.columns), "over": self.over, "mpkpe": self.mpkpe, "rule": self.rule,
            "rows": [{"name": name, "seeds": seeds, **{k: dataclasses.asdict(s) for k, s in zip(keys, stats)}}
                     for (name, stats), seeds in zip(self.rows, self.seeds)],
        }

    def markdown(self) -> str:
        """A Markdown table, with a line under it that says what the figures are."""
        lines = ["| " + " | ".join(self.columns) + " |", "|" + "---|" + "---:|" * len(COLUMNS)]
        for name, stats in self.rows:
            lines.append("| " + " | ".join([name, *(s.format(d) for s, d in zip(stats, DIGITS))]) + " |")
        errors = "successful rollouts (PHC convention)" if self.over == "success" else "all rollouts"
        seeds = sorted(set(self.seeds))
        spread = f"mean ± std over {'/'.join(map(str, seeds))} seeds" if seeds != [1] else "one seed"
        lines += ["", f"Termination rule {self.rule}; MPJPE and MPKPE over the frames of {errors}; MPKPE "
                      f"{'global' if self.mpkpe == 'global' else 'root-relative'}; {spread}."]
        return "\n".join(lines) + "\n"


def metrics_table(rows: Mapping[str, Sequence[Aggregate]], *, label: str = "Selection",
                  over: Literal["success", "all"] = "success",
                  mpkpe: Literal["global", "local"] = "global") -> MetricsTable:
    """The table of ``rows``: per row name (e.g. a selection), its aggregates, one per seed.

    Raises:
        ValueError: for an unknown ``over`` or ``mpkpe``, a row without aggregates, or rows judged by different
            termination rules.
    """
    if over not in ("success", "all") or mpkpe not in ("global", "local"):
        raise ValueError(f"over must be 'success' or 'all' and mpkpe 'global' or 'local', got {over!r}, {mpkpe!r}")
    rules = sorted({a.rule for seeds in rows.values() for a in seeds})
    if len(rules) > 1:
        raise ValueError(f"the rows were judged by different termination rules: {', '.join(rules)}")
    built = []
    for name, seeds in rows.items():
        summary = over_seeds(seeds)
        built.append((name, (summary["success_rate"], summary[f"mpjpe_{over}"], summary[f"mpkpe_{mpkpe}_{over}"])))
    return MetricsTable(label=label, rows=tuple(built), over=over, mpkpe=mpkpe, rule=rules[0] if rules else "",
                        seeds=tuple(len(seeds) for seeds in rows.values()))

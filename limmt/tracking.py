"""Running a tracker: train on one set of clips, evaluate on another, once per seed, and judge the rollouts with
:mod:`limmt.metrics`. ``limmt track`` and the ``track`` stage of ``limmt apply`` both run through :func:`track`."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from limmt import metrics
from limmt.formats.clip import Clip
from limmt.jsonable import jsonable
from limmt.robot import RobotSpec
from limmt.tracker import make_tracker

RESULTS = "metrics.json"
"""The file :func:`track` writes in its folder."""


@dataclass(frozen=True)
class TrackRun:
    """What :func:`track` did: the tracker, whether it learns, the rule, per seed its aggregate and per-clip metrics
    (with each rollout's ``info``), the summary over seeds, and the results file."""

    tracker: str
    learns: bool
    rule: str
    train_clips: int
    test_clips: int
    seeds: list[dict[str, Any]]
    summary: dict[str, metrics.Stat]
    results: Path
    seconds: float

    def aggregates(self) -> list[metrics.Aggregate]:
        return [metrics.Aggregate(**seed["aggregate"]) for seed in self.seeds]

    def to_json(self) -> dict[str, Any]:
        return {"tracker": self.tracker, "learns": self.learns, "rule": self.rule, "train_clips": self.train_clips,
                "test_clips": self.test_clips, "seeds": self.seeds,
                "summary": {name: dataclasses.asdict(stat) for name, stat in self.summary.items()},
                "seconds": round(self.seconds, 3)}


def _configured(settings: dict[str, Any], seed: int, robot: RobotSpec) -> Any:
    """The tracker of ``settings`` with ``seed`` set, when its config has a seed."""
    tracker = make_tracker(settings, robot)
    if "seed" in type(tracker.config).model_fields:
        tracker = make_tracker({**settings, "seed": seed}, robot)
    return tracker


def track(settings: dict[str, Any], train: Sequence[Clip], test: Sequence[Clip], folder: Path, robot: RobotSpec, *,
          seeds: Sequence[int] = (0,), rule: str = metrics.DEFAULT_RULE,
          labels: dict[str, Any] | None = None) -> TrackRun:
    """Train the tracker ``settings`` names (a ``track:`` block: ``type`` and the tracker's settings) on ``train`` and
    evaluate it on ``test``, once per seed, in ``folder/seed-<seed>/{train,evaluate}``; writes ``folder/metrics.json``
    (with ``labels`` added, e.g. the selections' names) and returns the run."""
    started = time.perf_counter()
    rule = metrics.termination_rule(rule).name
    runs, learns, name = [], True, str(settings.get("type", "pd-replay"))
    for seed in seeds:
        tracker = _configured(settings, seed, robot)
        learns, name = tracker.learns, tracker.name
        workdir = folder / f"seed-{seed}"
        (workdir / "train").mkdir(parents=True, exist_ok=True)
        (workdir / "evaluate").mkdir(parents=True, exist_ok=True)
        artifact = tracker.train(list(train), workdir / "train")
        rollouts = tracker.evaluate(artifact, list(test), workdir / "evaluate")
        judged = metrics.evaluate_rollouts(rollouts, rule)
        runs.append({"seed": seed, "aggregate": dataclasses.asdict(metrics.aggregate(judged)),
                     "clips": [{**dataclasses.asdict(m), "info": r.info} for m, r in zip(judged, rollouts,
                                                                                          strict=True)]})
    summary = metrics.over_seeds([metrics.Aggregate(**run["aggregate"]) for run in runs])
    result = TrackRun(name, learns, rule, len(train), len(test), runs, summary, folder / RESULTS,
                      time.perf_counter() - started)
    folder.mkdir(parents=True, exist_ok=True)
    temporary = folder / (RESULTS + ".tmp")
    temporary.write_text(json.dumps(jsonable({**(labels or {}), **result.to_json()}), indent=2, allow_nan=False)
                         + "\n")
    os.replace(temporary, result.results)
    return result

"""Running a tracker: train on one set of clips, evaluate on another, once per seed, and judge the rollouts with
:mod:`limmt.stages.track.metrics`. ``limmt track`` and the ``track`` stage of ``limmt apply`` both run through
:func:`track`; ``limmt track`` first turns its store, selections and settings into a checked :class:`TrackJob` with
:func:`prepare_track`."""

from __future__ import annotations

import dataclasses
import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.jsonable import jsonable
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec
from limmt.stages.export import chosen_clips
from limmt.stages.track import metrics
from limmt.stages.track.tracker import make_tracker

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


def _configured(registry: Registry, settings: dict[str, Any], seed: int, robot: RobotSpec) -> Any:
    """The tracker of ``settings`` with ``seed`` set, when its config has a seed."""
    tracker = make_tracker(registry, settings, robot)
    if "seed" in type(tracker.config).model_fields:
        tracker = make_tracker(registry, {**settings, "seed": seed}, robot)
    return tracker


def track(registry: Registry, settings: dict[str, Any], train: Sequence[Clip], test: Sequence[Clip], folder: Path,
          robot: RobotSpec, *, seeds: Sequence[int] = (0,), rule: str = metrics.DEFAULT_RULE,
          labels: dict[str, Any] | None = None) -> TrackRun:
    """Train the tracker of ``registry`` that ``settings`` names (a ``track:`` block: ``type`` and the tracker's
    settings) on ``train`` and evaluate it on ``test``, once per seed, in ``folder/seed-<seed>/{train,evaluate}``;
    writes ``folder/metrics.json`` (with ``labels`` added, e.g. the selections' names) and returns the run."""
    started = time.perf_counter()
    rule = metrics.termination_rule(rule).name
    runs, learns, name = [], True, str(settings.get("type", "pd-replay"))
    for seed in seeds:
        tracker = _configured(registry, settings, seed, robot)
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


@dataclass(frozen=True)
class TrackJob:
    """A tracker run on clips of a store, checked and ready: :meth:`run` trains and evaluates.

    Attributes:
        registry: the registry the tracker was found in.
        settings: the ``track:`` block: ``type`` (the tracker) and its settings.
        robot: the robot of the store's clips.
        train: the training clips; ``train_by`` says what chose them (``selections/<name>``, the keep column, or
            ``all``).
        test: the test clips; ``test_by`` says what chose them (for another store's, prefixed by its path).
        test_store: the store the test clips come from.
        workdir: where the tracker trains and evaluates (``seed-<seed>/{train,evaluate}``) and ``metrics.json`` goes.
        seed: the seed of the one run.
        rule: the termination rule that decides failure.
        labels: what ``metrics.json`` records besides the results: the stores, what chose the clips, the tracker's
            package, whether its figures are a policy's or a feasibility probe's, the rule's threshold (m).
    """

    registry: Registry = field(repr=False)
    settings: dict[str, Any]
    robot: RobotSpec
    train: list[Clip]
    train_by: str
    test: list[Clip]
    test_by: str
    test_store: Path
    workdir: Path
    seed: int
    rule: metrics.TerminationRule
    labels: dict[str, Any]

    def run(self) -> TrackRun:
        """Train on :attr:`train` and evaluate on :attr:`test` (see :func:`track`)."""
        return track(self.registry, self.settings, self.train, self.test, self.workdir, self.robot,
                     seeds=(self.seed,), rule=self.rule.name, labels=self.labels)


def prepare_track(registry: Registry, store: str | Path, tracker: str, settings: dict[str, Any] | None = None, *,
                  keep: str | None, selection: str | None = None, test: str | None = None, seed: int | None = None,
                  rule: str = metrics.DEFAULT_RULE, workdir: Path | None = None) -> TrackJob:
    """Check a run of ``tracker`` on clips of ``store`` and read its clips, so that bad settings fail before
    anything trains.

    Args:
        tracker: the tracker's name in ``registry``; ``settings`` are its settings (``{"format": ...}``).
        keep: the scorer's ``keep`` column, which says what Stage I kept (None: every clip).
        selection: train on this selection (None: every clip Stage I kept; every clip of a store not scored yet).
        test: evaluate on this selection of ``store``, or on the kept clips of the store at this path (None: the
            training clips).
        seed: the tracker's ``seed`` setting (None: 0, for a tracker that has one).
        rule: the termination rule (see :mod:`limmt.stages.track.metrics`).
        workdir: where the tracker works (None: ``<store>.track/<tracker>`` beside the store).

    Raises:
        UnknownChoiceError: for an unknown rule or tracker (the message lists them).
        LimmtError: for a seed given to a tracker without one, invalid settings (one line per problem), an unknown
            selection, a ``test`` that is neither a selection nor a store, another store of another robot, or no
            clips to train or evaluate on.
    """
    termination = metrics.termination_rule(rule)  # an unknown rule fails before anything trains
    component = registry.get("trackers", tracker)
    config: dict[str, Any] = {"type": tracker, **(settings or {})}
    if seed is not None and "seed" not in component.obj.Config.model_fields:
        raise LimmtError(f"tracker {tracker!r} has no seed setting")
    corpus = Corpus.open(store)
    try:
        built = make_tracker(registry, config, corpus.robot)  # checked here, so bad settings fail before any export
    except ValidationError as error:  # the settings' own validation: one line per problem, as for a spec
        problems = "; ".join(f"{'.'.join(map(str, e['loc'])) or 'settings'}: {e['msg']}" for e in error.errors())
        raise LimmtError(f"tracker {tracker!r}: {problems}") from None
    indices, train_by = chosen_clips(corpus, selection, keep)
    train = corpus.read_clips(indices)
    test_store, tested, test_by = _test_clips(corpus, test, keep, train, train_by)
    if not train or not tested:
        raise LimmtError(f"no clips to {'train on' if not train else 'evaluate on'} "
                         f"({train_by if not train else test_by})")
    workdir = workdir or Path(store).with_name(f"{Path(store).name}.track") / tracker
    labels = {"store": str(corpus.path), "workdir": str(workdir), "package": component.package,
              "figures": "policy" if built.learns else "feasibility probe",
              "train": {"store": str(corpus.path), "chosen_by": train_by},
              "test": {"store": str(test_store), "chosen_by": test_by},
              "threshold_m": termination.threshold}
    return TrackJob(registry, config, corpus.robot, train, train_by, tested, test_by, test_store, workdir,
                    0 if seed is None else seed, termination, labels)


def _test_clips(corpus: Corpus, test: str | None, keep: str | None, train: list[Clip],
                train_by: str) -> tuple[Path, list[Clip], str]:
    """The store, clips and description of the test clips ``test`` names: a selection of ``corpus``, another
    store's kept clips (by the ``keep`` column; it must hold clips of the same robot), or (None) the training
    clips."""
    if test is None:
        return corpus.path, train, train_by
    if test in {info.name for info in corpus.selections()}:
        indices, chosen_by = chosen_clips(corpus, test, keep)
        return corpus.path, corpus.read_clips(indices), chosen_by
    if not Path(test).exists():
        names = ", ".join(info.name for info in corpus.selections()) or "(none)"
        raise LimmtError(f"--test {test!r} is neither a selection of {corpus.path} (selections: {names}) nor a store")
    other = Corpus.open(test)
    if other.robot_name != corpus.robot_name:
        raise LimmtError(f"--test {test} holds {other.robot_name} clips; {corpus.path} holds {corpus.robot_name} clips")
    indices, chosen_by = chosen_clips(other, None, keep)
    return other.path, other.read_clips(indices), f"{other.path}: {chosen_by}"

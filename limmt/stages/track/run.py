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

import numpy as np
from pydantic import ValidationError

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.splits import TEST, TRAIN, split_counts, split_mask
from limmt.jsonable import jsonable
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec
from limmt.stages.export import chosen_clips
from limmt.stages.track import metrics
from limmt.stages.track.tracker import TrackProgress, make_tracker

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
          labels: dict[str, Any] | None = None, on_progress: TrackProgress | None = None) -> TrackRun:
    """Train the tracker of ``registry`` that ``settings`` names (a ``track:`` block: ``type`` and the tracker's
    settings) on ``train`` and evaluate it on ``test``, once per seed, in ``folder/seed-<seed>/{train,evaluate}``;
    writes ``folder/metrics.json`` (with ``labels`` added, e.g. the selections' names) and returns the run.
    ``on_progress`` gets what the tracker reports through ``Tracker.progress`` (each stage prefixed with
    "seed N: " when there are several seeds)."""
    started = time.perf_counter()
    rule = metrics.termination_rule(rule).name
    runs, learns, name = [], True, str(settings.get("type", "pd-replay"))
    for seed in seeds:
        tracker = _configured(registry, settings, seed, robot)
        learns, name = tracker.learns, tracker.name
        if on_progress is not None:
            tracker.on_progress = on_progress if len(seeds) == 1 else _seeded(on_progress, seed)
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


def _seeded(on_progress: TrackProgress, seed: int) -> TrackProgress:
    """``on_progress`` with each stage prefixed by the seed it is of."""
    def report(stage: str, done: int, total: int, unit: str = "steps") -> None:
        on_progress(f"seed {seed}: {stage}", done, total, unit)
    return report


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

    def run(self, on_progress: TrackProgress | None = None) -> TrackRun:
        """Train on :attr:`train` and evaluate on :attr:`test`, telling ``on_progress`` (see :func:`track`)."""
        return track(self.registry, self.settings, self.train, self.test, self.workdir, self.robot,
                     seeds=(self.seed,), rule=self.rule.name, labels=self.labels, on_progress=on_progress)


def prepare_track(registry: Registry, store: str | Path, tracker: str, settings: dict[str, Any] | None = None, *,
                  keep: str | None, selection: str | None = None, test: str | None = None, split: str = TEST,
                  allow_overlap: bool = False, seed: int | None = None, rule: str = metrics.DEFAULT_RULE,
                  workdir: Path | None = None) -> TrackJob:
    """Check a run of ``tracker`` on clips of ``store`` and read its clips, so that bad settings fail before
    anything trains.

    Args:
        tracker: the tracker's name in ``registry``; ``settings`` are its settings (``{"format": ...}``).
        keep: the scorer's ``keep`` column, which says what Stage I kept (None: every clip).
        selection: train on this selection (None: every ``train`` clip Stage I kept; of a store not scored yet,
            every ``train`` clip).
        test, split, allow_overlap: what to evaluate on, see :func:`evaluation_clips`.
        seed: the tracker's ``seed`` setting (None: 0, for a tracker that has one).
        rule: the termination rule (see :mod:`limmt.stages.track.metrics`).
        workdir: where the tracker works (None: ``<store>.track/<tracker>`` beside the store).

    Raises:
        UnknownChoiceError: for an unknown rule or tracker (the message lists them).
        LimmtError: for a seed given to a tracker without one, invalid settings (one line per problem), an unknown
            selection, no clips to train or evaluate on, or as :func:`evaluation_clips` does.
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
    if selection is None:
        indices = indices[split_mask(corpus, TRAIN)[indices]]
        train_by += f", {TRAIN} split"
    if not indices.size:
        raise LimmtError(f"no clips to train on ({train_by})")
    train = corpus.read_clips(indices)
    test_store, tested, test_by = evaluation_clips(corpus, indices, keep, test=test, split=split,
                                                   allow_overlap=allow_overlap)
    if not tested:
        raise LimmtError(f"no clips to evaluate on ({test_by})")
    workdir = workdir or Path(store).with_name(f"{Path(store).name}.track") / tracker
    labels = {"store": str(corpus.path), "workdir": str(workdir), "package": component.package,
              "figures": "policy" if built.learns else "feasibility probe",
              "train": {"store": str(corpus.path), "chosen_by": train_by},
              "test": {"store": str(test_store), "chosen_by": test_by},
              "threshold_m": termination.threshold}
    return TrackJob(registry, config, corpus.robot, train, train_by, tested, test_by, test_store, workdir,
                    0 if seed is None else seed, termination, labels)


def evaluation_clips(corpus: Corpus, train: np.ndarray, keep: str | None, *, test: str | None = None,
                     split: str = TEST, allow_overlap: bool = False) -> tuple[Path, list[Clip], str]:
    """The store, clips and description of what a tracker trained on clips ``train`` (indices into ``corpus``) is
    evaluated on: the selection ``test`` of ``corpus``, the kept clips of the store at path ``test`` (same robot; of
    its ``split`` clips when it has any, e.g. AMASS's official test split), or (None) the clips of ``split`` that
    Stage I kept (by the ``keep`` column).

    A tracker evaluated on clips it trained on measures memory, not tracking, so a test clip that is also a training
    clip (the same clip_id) is an error unless ``allow_overlap``; a store with no ``split`` clips then evaluates on
    the training clips.

    Raises:
        LimmtError: ``test`` is neither a selection nor a store, the other store holds another robot's clips, no clip
            of ``split`` was kept (without ``allow_overlap``), or test and training clips overlap.
    """
    train_ids = set(corpus.clip_column("clip_id")[train].tolist())
    if test is None:
        if not (corpus.clip_column("split") == split).any():
            if allow_overlap:
                return corpus.path, corpus.read_clips(train), "the training clips (allow_overlap)"
            counts = ", ".join(f"{name} {count:,}" for name, count in split_counts(corpus).items())
            raise LimmtError(f"{corpus.path} has no {split!r} clips to evaluate on (clips per split: {counts}); hold "
                             f"some out with `limmt corpus split {corpus.path} --test 0.2`, name a test selection or "
                             f"store (--test), or evaluate on the training clips (--allow-overlap)")
        indices, chosen_by = chosen_clips(corpus, None, keep)
        indices = indices[split_mask(corpus, split)[indices]]
        store, ids, chosen_by = corpus, corpus.clip_column("clip_id")[indices], f"{chosen_by}, {split} split"
    elif test in {info.name for info in corpus.selections()}:
        indices, chosen_by = chosen_clips(corpus, test, keep)
        store, ids = corpus, corpus.clip_column("clip_id")[indices]
    elif Path(test).exists():
        store = Corpus.open(test)
        if store.robot_name != corpus.robot_name:
            raise LimmtError(f"--test {test} holds {store.robot_name} clips; {corpus.path} holds {corpus.robot_name} "
                             f"clips")
        indices, chosen_by = chosen_clips(store, None, keep)
        if (store.clip_column("split") == split).any():  # a store with a held-out split is evaluated on it
            indices, chosen_by = indices[split_mask(store, split)[indices]], f"{chosen_by}, {split} split"
        ids, chosen_by = store.clip_column("clip_id")[indices], f"{store.path}: {chosen_by}"
    else:
        names = ", ".join(info.name for info in corpus.selections()) or "(none)"
        raise LimmtError(f"--test {test!r} is neither a selection of {corpus.path} (selections: {names}) nor a store")
    shared = sorted(train_ids.intersection(ids.tolist()))
    if shared and not allow_overlap:
        raise LimmtError(f"{len(shared):,} of the {ids.size:,} test clips ({chosen_by}) are training clips too; a "
                         f"tracker evaluated on what it trained on measures memory. Hold clips out with `limmt "
                         f"corpus split`, or allow it (--allow-overlap; allow_overlap: true in a spec)")
    return store.path, store.read_clips(indices), chosen_by

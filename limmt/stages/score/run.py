"""Running a scorer over a corpus: per-clip work through an executor, one writer, resumable.

Workers read their clips' frames straight from the store and return rows; this process is the only writer. Rows
collect in memory and go to a checkpoint beside the store (``<store>.partial/score-<scorer>.npz``) every
``checkpoint_s`` seconds and when the run is interrupted, so ``resume=True`` picks up where it stopped. Finished
columns carry their producer (scorer, version, config hash); a later run with the same producer reuses them and
scores only clips appended since. A clip whose scoring raises gets the scorer's failure row (for the physics scorer:
invalid, with the error as its reason) and the run goes on.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.tasks import split_tasks
from limmt.stages.score.scorer import Scorer

if TYPE_CHECKING:
    from limmt.pipeline.executor import Executor

CHECKPOINT_S = 30.0
"""Seconds between checkpoints of a running score."""

Progress = Callable[[int, int, int, int], None]
"""Called with the clips and frames scored so far in this run, and the clips and frames it has to score."""


@dataclass(frozen=True)
class ScoreRun:
    """What a run did.

    Attributes:
        scorer: the scorer's name.
        clips: clips in the corpus.
        scored: clips scored by this run.
        reused: clips whose rows came from earlier columns or a checkpoint.
        failed: clips of this run whose scoring raised.
        frames: frames scored by this run.
        seconds: wall time of the scoring.
        workers: how many tasks the executor ran at once.
    """

    scorer: str
    clips: int
    scored: int
    reused: int
    failed: int
    frames: int
    seconds: float
    workers: int


def checkpoint_path(store: Path, scorer: str) -> Path:
    """Where a running score of ``store`` keeps its checkpoint (beside the store: Zarr owns what is inside it)."""
    store = Path(store)
    return store.with_name(store.name + ".partial") / f"score-{scorer}.npz"


class _Table:
    """The rows being filled: one array per column, and which clips are done."""

    def __init__(self, columns: dict[str, type], clips: int) -> None:
        blank = {float: lambda: np.full(clips, math.nan), bool: lambda: np.zeros(clips, dtype=bool),
                 str: lambda: np.full(clips, "", dtype=object)}
        self.columns = columns
        self.values = {path: blank[kind]() for path, kind in columns.items()}
        self.done = np.zeros(clips, dtype=bool)

    def fill(self, clips: np.ndarray, rows: list[dict[str, Any]]) -> None:
        for path, array in self.values.items():
            array[clips] = [row[path] for row in rows]
        self.done[clips] = True

    def take(self, clips: np.ndarray, values: dict[str, np.ndarray]) -> None:
        for path, array in self.values.items():
            array[clips] = values[path][: clips.size]
        self.done[clips] = True


def _stored_rows(corpus: Corpus, table: _Table, producer: Producer) -> int:
    """Take rows from columns that this producer wrote before; returns how many clips they cover."""
    stored = {info.path: info for info in corpus.columns()}
    infos = [stored.get(path) for path in table.columns]
    if any(info is None or info.producer.get("config_hash") != producer.config_hash
           or info.producer.get("version") != producer.version or info.producer.get("name") != producer.name
           for info in infos):
        return 0
    covered = min(min(info.shape[0] for info in infos if info is not None), corpus.n_clips)
    table.take(np.arange(covered), {path: corpus.read_column(path) for path in table.columns})
    return covered


def _save_checkpoint(path: Path, producer: Producer, table: _Table) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    arrays = {f"column:{name}": (values.astype(str) if values.dtype == object else values)
              for name, values in table.values.items()}
    meta = json.dumps({"producer": producer.model_dump(), "clips": int(table.done.size)})
    temporary = path.with_name(path.name + ".tmp.npz")
    np.savez(temporary, done=table.done, meta=np.array(meta), **arrays)
    os.replace(temporary, path)  # atomic: a checkpoint on disk is always a whole one


def checkpoint_matches(store: Path, scorer: Scorer) -> bool:
    """Whether ``store`` has a checkpoint that a run of ``scorer`` (same version and config) can resume."""
    path = checkpoint_path(store, scorer.name)
    if not path.exists():
        return False
    with np.load(path, allow_pickle=False) as saved:
        meta = json.loads(str(saved["meta"]))
    return (meta["producer"]["config_hash"], meta["producer"]["version"]) == (scorer.producer.config_hash,
                                                                            scorer.producer.version)


def _load_checkpoint(path: Path, producer: Producer, table: _Table) -> int:
    """Take the rows of a matching checkpoint; returns how many clips it had done."""
    if not path.exists():
        return 0
    with np.load(path, allow_pickle=False) as saved:
        meta = json.loads(str(saved["meta"]))
        if meta["producer"]["config_hash"] != producer.config_hash or meta["producer"]["version"] != producer.version:
            raise LimmtError(f"{path} is a checkpoint of a run with other settings "
                             f"(config {meta['producer']['config_hash']}, now {producer.config_hash}); "
                             f"score without --resume to start over")
        done = np.flatnonzero(saved["done"][: table.done.size])
        table.take(done, {name: saved[f"column:{name}"][done] for name in table.columns})
    return int(done.size)


@functools.lru_cache(maxsize=4)
def _reader(store: str, state: str) -> Corpus:
    # Kept open across a worker's tasks (a fresh open reads the clip table again, ~0.1 s), keyed by the store's state
    # so that a store grown or made again at the same path is never served stale.
    return Corpus.open(store)


@dataclass(frozen=True)
class _Task:
    store: str
    state: str
    scorer: Scorer
    clips: np.ndarray


def _run_task(task: _Task) -> tuple[list[dict[str, Any]], int]:
    """Score one task's clips in a worker; returns the rows and how many of them are failures."""
    corpus = _reader(task.store, task.state)
    rows, failed = [], 0
    for clip in corpus.iter_clips(task.clips):
        try:
            rows.append(task.scorer.score(clip))
        except Exception as error:  # one bad clip must not stop a run over a million
            rows.append(task.scorer.failure(f"{type(error).__name__}: {error}"))
            failed += 1
    return rows, failed


def score_corpus(corpus: Corpus, scorer: Scorer, executor: Executor, *, resume: bool = False, force: bool = False,
                 frames_per_task: int | None = None, on_progress: Progress | None = None,
                 checkpoint_s: float = CHECKPOINT_S) -> ScoreRun:
    """Score every clip of a writable ``corpus`` that has no row from this scorer and config yet, and write the
    scorer's columns.

    Args:
        resume: continue from the checkpoint an interrupted run left (one with other settings is an error); without
            it a checkpoint is discarded.
        force: score every clip again, ignoring stored columns.
        frames_per_task: frames handed to a worker at once (default: about an eighth of the work per worker, within
            2,000-50,000).
        on_progress: called before the first task and after each one (see ``Progress``).
    """
    started = time.perf_counter()
    producer = scorer.producer
    table = _Table(scorer.columns(), corpus.n_clips)
    checkpoint = checkpoint_path(corpus.path, scorer.name)
    with corpus.hold():
        corpus.refresh()
        from_columns = 0 if force else _stored_rows(corpus, table, producer)
        if resume:
            _load_checkpoint(checkpoint, producer, table)
        reused = int(table.done.sum())
        todo = np.flatnonzero(~table.done)
        lengths = corpus.clip_column("length")[todo]
        if frames_per_task is None:
            share = int(lengths.sum()) // (8 * executor.workers)
            frames_per_task = max(2_000, min(50_000, share))
        tasks = [_Task(str(corpus.path), corpus.state, scorer, todo[group])
                 for group in split_tasks(lengths, frames_per_task)]
        scored = frames = failed = 0
        total_frames = int(lengths.sum())
        if on_progress is not None:
            on_progress(0, 0, todo.size, total_frames)
        last_save = time.monotonic()
        try:
            for i, (rows, task_failed) in executor.imap(_run_task, tasks):
                table.fill(tasks[i].clips, rows)
                scored += len(rows)
                failed += task_failed
                frames += int(corpus.clip_column("length")[tasks[i].clips].sum())
                if on_progress is not None:
                    on_progress(scored, frames, todo.size, total_frames)
                if time.monotonic() - last_save > checkpoint_s:
                    _save_checkpoint(checkpoint, producer, table)
                    last_save = time.monotonic()
        except BaseException:
            if scored:
                _save_checkpoint(checkpoint, producer, table)
            raise
        if from_columns < corpus.n_clips:
            corpus.write_columns({path: values.astype(str) if values.dtype == object else values
                                  for path, values in table.values.items()}, producer)
            corpus.add_provenance("score", {"scorer": scorer.name, "config_hash": producer.config_hash,
                                            "scored": scored, "reused": reused, "failed": failed})
    checkpoint.unlink(missing_ok=True)
    if checkpoint.parent.exists() and not any(checkpoint.parent.iterdir()):
        checkpoint.parent.rmdir()
    return ScoreRun(scorer.name, corpus.n_clips, scored, reused, failed, frames, time.perf_counter() - started,
                    executor.workers)


def score_summary(corpus: Corpus, scorer: Scorer, run: ScoreRun) -> dict[str, Any]:
    """What ``limmt score`` prints of ``run`` over ``corpus``, JSON-ready: ``run`` (the :class:`ScoreRun`'s fields,
    ``seconds`` rounded to 0.01 s) and the scorer's :meth:`~limmt.stages.score.scorer.Scorer.summary` of the
    columns it wrote (``counts``, ``terms``, ``worst``, and ``threshold`` where it has one)."""
    values = {path: corpus.read_column(path) for path in scorer.columns()}
    return {"run": {**dataclasses.asdict(run), "seconds": round(run.seconds, 2)},
            **scorer.summary(values, corpus.clip_column("name"))}

"""Retargeting a human corpus to a robot corpus: per-clip IK through an executor, one writer, resumable.

Workers read their clips from the human store and return robot qpos and quality figures; this process appends the
clips to the robot store, which commits as it goes, and records each clip's figures in a journal beside it
(``<robot store>.partial/retarget.jsonl``). An interrupted run keeps every clip committed so far, and ``resume=True``
retargets only the rest. At the end the figures become the robot store's ``retarget/<figure>`` columns (NaN for clips
that did not come from this human store) and the journal is removed. A clip that cannot be retargeted (no frames,
NaN poses, a skeleton the mapping table does not fit) is reported with its file and reason and the run goes on.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import shutil
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.clip import robot_clip
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.tasks import split_tasks
from limmt.retarget.mapping import load_mapping
from limmt.retarget.retargeter import QUALITY_UNITS, RetargetConfig, WholeBodyIK, retarget
from limmt.robot.spec import ROOT_DIM, RobotSpec

if TYPE_CHECKING:
    from limmt.pipeline.executor import Executor

VERSION = "1"
Progress = Callable[[int, int, int, int], None]
"""Called with the clips and source frames done so far in this run, and the clips and frames it has to do."""


@dataclass(frozen=True)
class RetargetRun:
    """What a run did: clips retargeted now, kept from an interrupted run, failed (with (file, name, reason)),
    robot frames written, wall time, and the executor's width."""

    clips: int
    retargeted: int
    resumed: int
    failures: list[tuple[str, str, str]] = field(default_factory=list)
    frames: int = 0
    source_frames: int = 0
    seconds: float = 0.0
    workers: int = 1


def journal_path(store: Path) -> Path:
    store = Path(store)
    return store.with_name(store.name + ".partial") / "retarget.jsonl"


@functools.lru_cache(maxsize=2)
def _reader(store: str, state: str) -> Corpus:
    # Kept open across a worker's tasks, keyed by the store's state: a store made again is never served stale.
    return Corpus.open(store)


@functools.lru_cache(maxsize=4)
def _solver(robot: str, skeleton: str) -> WholeBodyIK:
    # One per worker process: building the placo problem costs more than retargeting a short clip.
    from limmt.robot.spec import load_robot

    return WholeBodyIK(load_robot(robot), load_mapping(robot, skeleton))


@dataclass(frozen=True)
class _Task:
    store: str
    state: str
    robot: str
    config: RetargetConfig
    clips: np.ndarray


def _run_task(task: _Task) -> list[dict[str, Any]]:
    from limmt.robot.spec import load_robot

    human = _reader(task.store, task.state)
    robot = load_robot(task.robot)
    rows = []
    for index in task.clips.tolist():
        motion = human.read_human(index)
        row: dict[str, Any] = {"index": index, "name": motion.name, "file": motion.file, "frames": motion.length}
        try:
            ik = _solver(task.robot, motion.skeleton.name)
            done = retarget(motion, ik.table, robot, task.config, ik)
        except LimmtError as error:
            row["error"] = str(error)
        else:
            row.update(qpos=done.clip.qpos, quality=done.quality)
        rows.append(row)
    return rows


def _read_journal(path: Path) -> list[dict[str, Any]]:
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(json.loads(line))
        except ValueError:
            break  # a line cut short by the interruption: everything before it is whole
    return rows


def retarget_corpus(human: Corpus, out: str | Path, robot: RobotSpec, executor: Executor, *,
                    config: RetargetConfig | None = None, resume: bool = False,
                    on_progress: Progress | None = None) -> RetargetRun:
    """Retarget every clip of the human store ``human`` into the robot store ``out`` (created when missing).

    Raises:
        LimmtError: ``human`` is not a human store; ``out`` exists and ``resume`` is false; the skeleton has no
            mapping table for ``robot``.
    """
    started = time.perf_counter()
    config = config or RetargetConfig()
    out = Path(out)
    if human.kind != "human":
        raise LimmtError(f"{human.path} holds {human.kind} motion; `limmt retarget` reads a human store (import "
                         f"AMASS, LaFAN1 BVH or PHUMA SMPL-X files with `limmt corpus import`)")
    load_mapping(robot.name, human.skeleton.name)  # a missing table is an error before any work
    journal = journal_path(out)
    if out.exists() and not resume:
        raise LimmtError(f"{out} exists; add --resume to continue an interrupted retarget into it, or choose a new "
                         f"--out")
    target = Corpus.open_or_create(out, robot, provenance={"retarget_of": str(human.path)})
    stored = set(zip(target.clip_column("file").tolist(), target.clip_column("name").tolist(), strict=True))
    kept = [row for row in _read_journal(journal) if (row["file"], row["name"]) in stored] if resume else []
    done_ids = {row["human_clip_id"] for row in kept}
    human_ids = human.clip_column("clip_id")
    todo = np.array([i for i in range(human.n_clips) if human_ids[i] not in done_ids], dtype=np.int64)
    lengths = human.clip_column("length")[todo]
    share = int(lengths.sum()) // max(1, 8 * executor.workers)
    tasks = [_Task(str(human.path), human.state, robot.name, config, todo[group])
             for group in split_tasks(lengths, max(300, min(20_000, share)))]
    total_frames = int(lengths.sum())
    if on_progress is not None:
        on_progress(0, 0, todo.size, total_frames)
    journal.parent.mkdir(parents=True, exist_ok=True)
    failures: list[tuple[str, str, str]] = []
    retargeted = frames = source_frames = clips_done = 0
    with target.writer(provenance={"command": "retarget", "human_store": str(human.path)}) as writer, \
            journal.open("a") as log:
        for _, rows in executor.imap(_run_task, tasks):
            for row in rows:
                clips_done += 1
                source_frames += row["frames"]
                if "error" in row:
                    failures.append((row["file"], row["name"], row["error"]))
                    continue
                qpos = row["qpos"]
                clip = robot_clip(robot, name=row["name"], file=row["file"], source=human.clip_column("source")[
                    row["index"]], split=human.clip_column("split")[row["index"]], fps=config.fps,
                    root_pos=qpos[:, :3], root_quat_wxyz=qpos[:, 3:ROOT_DIM], joints=qpos[:, ROOT_DIM:])
                if not writer.append(clip):
                    failures.append((row["file"], row["name"], "its robot motion is already in the store"))
                    continue
                log.write(json.dumps({"human_clip_id": str(human_ids[row["index"]]), "file": row["file"],
                                      "name": row["name"], "quality": row["quality"]}) + "\n")
                log.flush()
                retargeted += 1
                frames += qpos.shape[0]
            if on_progress is not None:
                on_progress(clips_done, source_frames, todo.size, total_frames)
    # The journal holds every clip appended, this run's and the interrupted one's; rows of clips not in the store
    # (appended but never committed) are dropped by position, and a clip redone since keeps its last row.
    _write_quality(target, _read_journal(journal), config)
    shutil.rmtree(journal.parent, ignore_errors=True)
    return RetargetRun(target.n_clips, retargeted, len(kept), failures, frames, source_frames,
                       time.perf_counter() - started, executor.workers)


def _write_quality(target: Corpus, rows: list[dict[str, Any]], config: RetargetConfig) -> None:
    target.refresh()
    position = {key: i for i, key in enumerate(zip(target.clip_column("file").tolist(),
                                                   target.clip_column("name").tolist(), strict=True))}
    columns = {f"retarget/{figure}": np.full(target.n_clips, np.nan) for figure in QUALITY_UNITS}
    human_ids = np.full(target.n_clips, "", dtype=object)
    for row in rows:
        i = position.get((row["file"], row["name"]))
        if i is None:
            continue
        human_ids[i] = row["human_clip_id"]
        for figure, value in row["quality"].items():
            columns[f"retarget/{figure}"][i] = value
    columns["retarget/human_clip_id"] = human_ids.astype(str)
    producer = Producer(name="retarget", version=VERSION, config=config.model_dump(mode="json"))
    with target.hold():
        target.write_columns(columns, producer)
        target.add_provenance("retarget", {"clips": len(rows), "config_hash": producer.config_hash})


def retarget_quality(corpus: Corpus) -> dict[str, dict[str, Any]]:
    """Per quality column ``retarget/<figure>`` of a robot store (see ``QUALITY_UNITS``), over the clips where it is
    finite: its ``unit``, median ``p50``, 90th percentile ``p90`` and ``max``, in that unit. A figure no clip has
    is left out."""
    figures = {}
    for figure, unit in QUALITY_UNITS.items():
        values = corpus.read_column(f"retarget/{figure}")
        values = values[np.isfinite(values)]
        if values.size:
            figures[figure] = {"unit": unit, **{f"p{q}": float(np.percentile(values, q)) for q in (50, 90)},
                               "max": float(values.max())}
    return figures


def retarget_summary(corpus: Corpus, run: RetargetRun) -> dict[str, Any]:
    """What ``limmt retarget`` prints of ``run`` into the robot store ``corpus``, JSON-ready: ``run`` (the
    :class:`RetargetRun`'s fields, failures as [file, name, reason]) and ``quality`` (:func:`retarget_quality`)."""
    return {"run": dataclasses.asdict(run), "quality": retarget_quality(corpus)}

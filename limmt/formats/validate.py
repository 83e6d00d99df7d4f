"""Checks that a corpus store is sound: its clip table, its frames and its derived columns agree."""

from __future__ import annotations

import numpy as np
import zarr

from limmt.errors import LimmtError
from limmt.formats.corpus import CLIP_COLUMNS, FRAMES_PER_SHARD, Corpus
from limmt.formats.metadata import add_to_stats, empty_stats
from limmt.quaternion import NORM_TOLERANCE
from limmt.robot import ROOT_DIM, load_robot


def validate_corpus(corpus: Corpus) -> list[str]:
    """Every problem found, as one sentence each; an empty list means the store is sound.

    Checks the robot and joint count, the clip table (column lengths, contiguous starts, positive lengths and fps,
    unique ids), every frame (finite values, unit root quaternions) and the derived columns and selections.
    """
    problems: list[str] = []
    n_clips, n_frames = corpus.n_clips, corpus.n_frames
    root = corpus._root  # noqa: SLF001 - validation inspects the raw arrays on purpose
    try:
        robot = load_robot(corpus.robot_name)
    except LimmtError as error:
        problems.append(str(error))
        robot = None
    frames = corpus.frames
    if robot is not None:
        if tuple(corpus.joint_names) != robot.joint_names:
            problems.append(f"joint names differ from the {robot.name} spec")
        if frames.shape[1] != robot.nq:
            problems.append(f"frames/qpos has {frames.shape[1]} columns; robot {robot.name} needs {robot.nq} "
                            f"(7 root + {robot.ndof} joints)")
    if frames.shape[1] != ROOT_DIM + len(corpus.joint_names):
        problems.append(f"frames/qpos has {frames.shape[1]} columns for {len(corpus.joint_names)} joint names")
    if frames.shape[0] < n_frames:
        problems.append(f"the store says {n_frames} frames but frames/qpos holds only {frames.shape[0]}")
    for name in CLIP_COLUMNS:
        if root[f"clips/{name}"].shape[0] < n_clips:
            problems.append(f"clips/{name} has {root[f'clips/{name}'].shape[0]} rows for {n_clips} clips")
    if problems:
        return problems  # the checks below index these arrays

    starts, lengths = corpus.clip_column("start"), corpus.clip_column("length")
    fps, names = corpus.clip_column("fps"), corpus.clip_column("name")
    expected = np.concatenate([[0], np.cumsum(lengths)[:-1]]) if n_clips else starts
    for what, bad in (("length is not positive", lengths <= 0), ("fps is not positive", ~(fps > 0)),
                      ("start does not follow the previous clip", starts != expected)):
        for i in np.flatnonzero(bad)[:5]:
            problems.append(f"clip {i} ({names[i]}): {what}")
    if n_clips and int(lengths.sum()) != n_frames:
        problems.append(f"clip lengths sum to {int(lengths.sum())}, the store says {n_frames} frames")
    ids, counts = np.unique(corpus.clip_column("clip_id"), return_counts=True)
    for clip_id in ids[counts > 1][:5]:
        problems.append(f"clip_id {clip_id} appears {int(counts[ids == clip_id][0])} times")
    clips = [{"fps": f, "length": n, "source": s}
             for f, n, s in zip(fps.tolist(), lengths.tolist(), corpus.clip_column("source").tolist())]
    stats, recounted = corpus.attrs["stats"], add_to_stats(empty_stats(), clips)
    if (stats["fps"], stats["sources"]) != (recounted["fps"], recounted["sources"]) or not np.isclose(
            stats["duration_s"], recounted["duration_s"]):
        problems.append("the summary statistics in the root attributes do not match the clip table")
    problems += _check_frames(corpus, starts)
    problems += _check_derived(corpus)
    return problems


def _check_derived(corpus: Corpus) -> list[str]:
    """Derived columns and selections against the root index: present, one row per clip, indices in range."""
    problems = []
    n_clips, root = corpus.n_clips, corpus._root  # noqa: SLF001
    arrays = {name for name, node in root.members(max_depth=None) if isinstance(node, zarr.Array)}
    for column in corpus.columns():
        if column.path not in arrays:
            problems.append(f"column {column.path} is in the index but not in the store")
        elif root[column.path].shape[0] != n_clips:
            problems.append(f"column {column.path} has {root[column.path].shape[0]} rows for {n_clips} clips "
                            f"(clips were added after it was computed)")
    for selection in corpus.selections():
        if f"selections/{selection.name}" not in arrays:
            problems.append(f"selection {selection.name} is in the index but not in the store")
            continue
        chosen = corpus.read_selection(selection.name)
        if chosen.size and (chosen[0] < 0 or chosen[-1] >= n_clips or np.any(np.diff(chosen) <= 0)):
            problems.append(f"selection {selection.name} is not a sorted set of clip indices in [0, {n_clips})")
    indexed = {c.path for c in corpus.columns()} | {f"selections/{s.name}" for s in corpus.selections()}
    for name in sorted(arrays - indexed):
        if name.split("/")[0] not in ("frames", "clips"):
            problems.append(f"array {name} is not in the corpus index (written without limmt?)")
    return problems


def _check_frames(corpus: Corpus, starts: np.ndarray) -> list[str]:
    """Non-finite values and non-unit root quaternions, scanned a shard at a time; one problem per clip."""
    problems = []
    frames = corpus.frames
    names = corpus.clip_column("name")
    bad_clips: dict[int, list[str]] = {}
    for lo in range(0, corpus.n_frames, FRAMES_PER_SHARD):
        block = frames[lo : min(lo + FRAMES_PER_SHARD, corpus.n_frames)]
        finite = np.isfinite(block).all(axis=1)
        norm_error = np.abs(np.linalg.norm(block[:, 3:7], axis=1) - 1.0)
        not_unit = finite & (norm_error > NORM_TOLERANCE)
        for what, bad in (("non-finite values", ~finite), ("non-unit root quaternions", not_unit)):
            rows = np.flatnonzero(bad) + lo
            if rows.size:
                clips, counts = np.unique(np.searchsorted(starts, rows, side="right") - 1, return_counts=True)
                for clip, count in zip(clips, counts):
                    bad_clips.setdefault(int(clip), []).append(f"{count} frames with {what}")
    for clip, found in sorted(bad_clips.items()):
        problems.append(f"clip {clip} ({names[clip]}): {', '.join(found)}")
    return problems

"""Checks that a corpus store is sound: every array reads back whole (checksums, chunk files), and its clip table,
its frames and its derived columns agree."""

from __future__ import annotations

import numpy as np

from limmt.errors import CorpusDamageError, LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.integrity import find_arrays, is_checksummed, open_array
from limmt.formats.layout import FRAME_ARRAYS, FRAMES_PER_SHARD, HUMAN_JOINT_WIDTH, clip_columns, skeleton_problems
from limmt.formats.metadata import add_to_stats, empty_stats
from limmt.quaternion import NORM_TOLERANCE
from limmt.robot.spec import ROOT_DIM, load_robot


def validate_corpus(corpus: Corpus) -> list[str]:
    """Every problem found, as one sentence each; an empty list means the store is sound.

    Checks the robot and joint count (a robot store) or the skeleton and the frames' width of 7 per joint (a human
    store), the clip table (column lengths, contiguous starts (a segment store's: within the shared frames), positive
    lengths and fps, unique ids; a human store's heights and betas; a mirror store's parents), every frame (finite
    values, unit root or joint quaternions) and the derived columns and selections. Every array is read whole: a file
    that is missing, fails its checksum or does not decode is a problem naming it.
    """
    n_clips, n_frames = corpus.n_clips, corpus.n_frames
    root = corpus._root  # noqa: SLF001 - validation inspects the raw arrays on purpose
    frames, frames_path = corpus.frames, FRAME_ARRAYS[corpus.kind]
    problems = _check_robot(corpus) if corpus.kind == "robot" else _check_skeleton(corpus)
    if frames.shape[0] < n_frames:
        problems.append(f"the store says {n_frames} frames but {frames_path} holds only {frames.shape[0]}")
    columns = clip_columns(corpus.kind, segments=corpus.is_segments, mirrored=corpus.is_mirrored)
    for name, (_, row) in columns.items():
        try:
            shape = open_array(root, f"clips/{name}", corpus.path).shape
        except CorpusDamageError as error:
            problems.append(error.problem)
            continue
        if shape[0] < n_clips:
            problems.append(f"clips/{name} has {shape[0]} rows for {n_clips} clips")
        if shape[1:] != row:
            problems.append(f"clips/{name} has rows of shape {shape[1:]}, expected {row}")
    for name in columns if not problems else ():
        try:
            corpus.clip_column(name)
        except CorpusDamageError as error:
            problems.append(error.problem)
    if problems:
        return problems  # the checks below index these arrays

    starts, lengths = corpus.clip_column("start"), corpus.clip_column("length")
    fps, names = corpus.clip_column("fps"), corpus.clip_column("name")
    checks = [("length is not positive", lengths <= 0), ("fps is not positive", ~(fps > 0))]
    if corpus.is_segments:  # stretches of the parent's clips, in its frames: they may overlap and leave gaps
        checks.append(("lies outside the frames", (starts < 0) | (starts + lengths > n_frames)))
    else:
        expected = np.concatenate([[0], np.cumsum(lengths)[:-1]]) if n_clips else starts
        checks.append(("start does not follow the previous clip", starts != expected))
    if corpus.kind == "human":
        height = corpus.clip_column("height")
        checks += [("height is neither positive nor unknown (NaN)", ~((height > 0) | np.isnan(height))),
                   ("betas are not finite", ~np.isfinite(corpus.clip_column("betas")).all(axis=1))]
    for what, bad in checks:
        for i in np.flatnonzero(bad)[:5]:
            problems.append(f"clip {i} ({names[i]}): {what}")
    if n_clips and not corpus.is_segments and int(lengths.sum()) != n_frames:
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
    if corpus.is_mirrored and not corpus.is_segments:  # a segment's parent is a clip of the store it was cut from
        problems += _check_mirror(corpus)
    problems += _check_frames(corpus, starts)
    problems += _check_derived(corpus)
    return problems


def unchecksummed_arrays(corpus: Corpus) -> list[str]:
    """The paths of the store's arrays that carry no checksums (written before format 1.2; ``limmt corpus upgrade``
    adds them): not a problem, but damage to them can read as data."""
    arrays, _ = find_arrays(corpus._root, corpus.path)  # noqa: SLF001
    return sorted(name for name, array in arrays.items() if not is_checksummed(array))


def _check_robot(corpus: Corpus) -> list[str]:
    """The robot spec is installed and the joint names and the qpos width agree with it."""
    problems = []
    width = corpus.frames.shape[1]
    try:
        robot = load_robot(corpus.robot_name)
    except LimmtError as error:
        problems.append(str(error))
    else:
        if tuple(corpus.joint_names) != robot.joint_names:
            problems.append(f"joint names differ from the {robot.name} spec")
        if width != robot.nq:
            problems.append(f"frames/qpos has {width} columns; robot {robot.name} needs {robot.nq} "
                            f"(7 root + {robot.ndof} joints)")
    if width != ROOT_DIM + len(corpus.joint_names):
        problems.append(f"frames/qpos has {width} columns for {len(corpus.joint_names)} joint names")
    return problems


def _check_skeleton(corpus: Corpus) -> list[str]:
    """The stored skeleton is sound and the frames hold 7 columns per joint."""
    skeleton = corpus.attrs.get("skeleton", {})
    problems = skeleton_problems(skeleton)
    joints, width = len(skeleton.get("joints", [])), corpus.frames.shape[1]
    if width != HUMAN_JOINT_WIDTH * joints:
        problems.append(f"frames/joints has {width} columns; skeleton {skeleton.get('name')!r} with {joints} joints "
                        f"needs {HUMAN_JOINT_WIDTH * joints} (x,y,z then w,x,y,z per joint)")
    return problems


def _check_mirror(corpus: Corpus) -> list[str]:
    """A mirror store's originals are their own parents, and each mirrored copy's parent is an original of the store
    with the same fps, length and split; at most five problems of each kind."""
    ids, parents, mirrored = corpus.clip_column("clip_id"), corpus.clip_column("parent"), corpus.clip_column("mirrored")
    names, splits = corpus.clip_column("name"), corpus.clip_column("split")
    fps, lengths = corpus.clip_column("fps"), corpus.clip_column("length")
    problems = [f"clip {i} ({names[i]}): an original whose parent is {parents[i]}, not its own clip_id"
                for i in np.flatnonzero(~mirrored & (parents != ids))[:5]]
    row_of = {clip_id: row for row, clip_id in enumerate(ids.tolist())}
    copies = np.flatnonzero(mirrored)
    original = np.array([row_of.get(parent, -1) for parent in parents[copies].tolist()], dtype=np.int64)
    known = original >= 0
    at = np.where(known, original, 0)  # row 0 stands in for an unknown parent; `known` masks it out below
    of_copy = known & mirrored[at]
    of_original = known & ~of_copy
    checks = [("names no clip of the store as its parent", ~known),
              ("is the mirrored copy of another mirrored copy", of_copy),
              ("differs from its original in fps or length",
               of_original & ((fps[copies] != fps[at]) | (lengths[copies] != lengths[at]))),
              ("has another split than its original (a mirror must stay on its original's side of the split)",
               of_original & (splits[copies] != splits[at]))]
    for what, bad in checks:
        problems += [f"clip {i} ({names[i]}): a mirrored copy that {what}" for i in copies[bad][:5]]
    return problems


def _check_derived(corpus: Corpus) -> list[str]:
    """Derived columns and selections against the root index: present, one row per clip, indices in range; and
    every array's metadata readable."""
    n_clips, root = corpus.n_clips, corpus._root  # noqa: SLF001
    found, problems = find_arrays(root, corpus.path)
    arrays = set(found)
    for column in corpus.columns():
        if column.path not in arrays:
            problems.append(f"column {column.path} is in the index but not in the store")
            continue
        rows = root[column.path].shape[0]
        if rows < n_clips:
            problems.append(f"column {column.path} has {rows} rows for {n_clips} clips (clips were added after it "
                            f"was computed)")
        elif rows > n_clips:
            problems.append(f"column {column.path} has {rows} rows for {n_clips} clips (the store's n_clips is "
                            f"smaller than when the column was computed)")
        try:
            corpus.read_column(column.path)
        except CorpusDamageError as error:
            problems.append(error.problem)
    for selection in corpus.selections():
        if f"selections/{selection.name}" not in arrays:
            problems.append(f"selection {selection.name} is in the index but not in the store")
            continue
        try:
            chosen = corpus.read_selection(selection.name)
        except CorpusDamageError as error:
            problems.append(error.problem)
            continue
        if chosen.size and (chosen[0] < 0 or chosen[-1] >= n_clips or np.any(np.diff(chosen) <= 0)):
            problems.append(f"selection {selection.name} is not a sorted set of clip indices in [0, {n_clips})")
    indexed = {c.path for c in corpus.columns()} | {f"selections/{s.name}" for s in corpus.selections()}
    for name in sorted(arrays - indexed):
        if name.split("/")[0] not in ("frames", "clips"):
            problems.append(f"array {name} is not in the corpus index (written without limmt?)")
    return problems


def _check_frames(corpus: Corpus, starts: np.ndarray) -> list[str]:
    """Non-finite values and non-unit quaternions (a robot's root, or every joint of a human), scanned a shard at a
    time; one problem per clip."""
    problems = []
    frames = corpus.frames
    names = corpus.clip_column("name")
    human = corpus.kind == "human"
    quaternions = "joint quaternions" if human else "root quaternions"
    bad_clips: dict[int, list[str]] = {}
    shard = frames.shards[0] if frames.shards else FRAMES_PER_SHARD
    for lo in range(0, corpus.n_frames, shard):
        try:
            block = corpus.read_frames(lo, min(lo + shard, corpus.n_frames))
        except CorpusDamageError as error:
            problems.append(error.problem)
            continue
        finite = np.isfinite(block).all(axis=1)
        # (rows, Q, 4): Q = 1 root quaternion of qpos, or one per joint of (x,y,z, w,x,y,z) joint blocks
        quats = block.reshape(block.shape[0], -1, HUMAN_JOINT_WIDTH)[..., 3:] if human else block[:, None, 3:7]
        norm_error = np.abs(np.linalg.norm(quats, axis=2) - 1.0).max(axis=1)
        not_unit = finite & (norm_error > NORM_TOLERANCE)
        for what, bad in (("non-finite values", ~finite), (f"non-unit {quaternions}", not_unit)):
            rows = np.flatnonzero(bad) + lo
            if rows.size:
                clips, counts = np.unique(np.searchsorted(starts, rows, side="right") - 1, return_counts=True)
                for clip, count in zip(clips, counts):
                    bad_clips.setdefault(int(clip), []).append(f"{count} frames with {what}")
    for clip, found in sorted(bad_clips.items()):
        problems.append(f"clip {clip} ({names[clip]}): {', '.join(found)}")
    return problems

"""Exporting clips to the files a tracker reads: one file per clip, a manifest, and the tracker's motion-library
index where it reads one. :func:`export_clips` exports a corpus's selection (or its kept clips),
:func:`export_clip_list` a list of clips in hand (a tracker's training or test clips); both write through the same
code.

An export is written into a hidden sibling folder and renamed into place when complete, so the output folder only
ever holds a whole export: an interrupted run leaves at most that hidden folder behind, a failed one leaves the
previous export as it was.

An export replaces an earlier one of the same format, selection and store (an update), never silently another:
exporting into a folder that holds another export is refused unless ``force`` is given.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import re
import shutil
import time
import uuid
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import limmt
from limmt.errors import LimmtError, writing_to
from limmt.formats.base import ExportEntry, MotionFormat, WriteOptions
from limmt.formats.clip import Clip, resample_clip
from limmt.formats.corpus import Corpus
from limmt.plugins import get_registry
from limmt.plugins.registry import Registry
from limmt.robot.spec import RobotSpec

MANIFEST = "export.json"

_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
_STEM_LENGTH = 100  # far below every filesystem's 255-byte name limit, with room for a suffix and a clip id


@dataclass(frozen=True)
class ExportRun:
    """What an export wrote.

    Attributes:
        format: the format's name.
        out: the export folder.
        selection: the selection exported, or None for every clip Stage I kept (every clip when unscored) and for
            a list of clips.
        clips: clips written.
        files: the clip files, relative to ``out``, in clip order.
        manifest: the path of ``export.json``.
        seconds: wall time.
    """

    format: str
    out: Path
    selection: str | None
    clips: int
    files: tuple[str, ...]
    manifest: Path
    seconds: float

    def to_json(self) -> dict[str, Any]:
        return {**dataclasses.asdict(self), "out": str(self.out), "manifest": str(self.manifest),
                "files": list(self.files)}


def export_clips(
    corpus: Corpus | str | Path,
    format_name: str,
    out: str | Path,
    *,
    selection: str | None = None,
    keep: str | None = None,
    options: WriteOptions | Mapping[str, Any] | None = None,
    registry: Registry | None = None,
    on_progress: Callable[[int, int], None] | None = None,
    force: bool = False,
) -> ExportRun:
    """Write clips of ``corpus`` to the folder ``out`` in format ``format_name``, replacing an earlier export of the
    same format, selection and store there.

    Args:
        corpus: a robot corpus, or the path of its store.
        selection: the name of a stored selection; None exports every clip Stage I kept, or every clip of a store
            not scored yet.
        keep: the scorer's ``keep`` column (its role), which says what Stage I kept.
        options: the format's write options (its ``WriteOptions``, or a mapping of them); its defaults when None.
        registry: where the format is looked up (default: the process-wide registry).
        on_progress: called as ``on_progress(clips done, clips total)`` after each clip.
        force: replace the export ``out`` holds even when it is another one (another format, selection or store).

    Returns:
        What was written. ``out`` holds one file per clip, named after the clip (made filesystem-safe and unique),
        ``export.json`` and any library index the format writes (``motions.yaml`` for ``gmr_pkl``).

    Raises:
        UnknownChoiceError: for a format no plugin registered (the message lists the registered ones).
        LimmtError: for a format without a writer, bad options, an unknown selection, a human corpus, or an ``out``
            that exists and holds something other than an earlier export of the same format, selection and store
            (another export only without ``force``).
    """
    started = time.perf_counter()
    fmt, checked = _writer(format_name, options, registry)
    if not isinstance(corpus, Corpus):
        corpus = Corpus.open(corpus)
    robot = corpus.robot  # a human store raises here, naming `limmt retarget`
    indices, chosen_by = chosen_clips(corpus, selection, keep)
    clip_ids = corpus.clip_column("clip_id")[indices].tolist()
    return _export(fmt, checked, robot, zip(clip_ids, corpus.iter_clips(indices)), len(indices), Path(out),
                   {"store": str(corpus.path), "selection": selection, "chosen_by": chosen_by}, started, on_progress,
                   force)


def export_clip_list(
    clips: Sequence[Clip],
    format_name: str,
    out: str | Path,
    robot: RobotSpec,
    *,
    options: WriteOptions | Mapping[str, Any] | None = None,
    registry: Registry | None = None,
    on_progress: Callable[[int, int], None] | None = None,
) -> ExportRun:
    """Write ``clips`` of ``robot`` to the folder ``out`` in format ``format_name``, as :func:`export_clips` writes a
    store's clips: the same files, manifest and library index, with ``store`` and ``selection`` null, ``chosen_by``
    ``"clips"`` and each clip's id its ``content_id`` (which is the ``clip_id`` of a clip read from a store). It
    replaces any export ``out`` holds: the folder is its caller's (a tracker's workdir), whose clips change by design.

    Raises:
        UnknownChoiceError: for a format no plugin registered.
        LimmtError: for a format without a writer, bad options, or an ``out`` that holds something other than an
            earlier export.
    """
    started = time.perf_counter()
    fmt, checked = _writer(format_name, options, registry)
    return _export(fmt, checked, robot, ((clip.content_id, clip) for clip in clips), len(clips), Path(out),
                   {"store": None, "selection": None, "chosen_by": "clips"}, started, on_progress, force=True)


def _writer(format_name: str, options: WriteOptions | Mapping[str, Any] | None,
            registry: Registry | None) -> tuple[MotionFormat, WriteOptions]:
    """The format ``format_name`` and its checked write options; refuses a format without a writer."""
    fmt: MotionFormat = (registry or get_registry()).get("formats", format_name).obj
    if not fmt.can_write:
        raise LimmtError(f"format {format_name!r} reads files but has no writer; choose a format that writes")
    return fmt, fmt.write_options(options)


def _export(fmt: MotionFormat, options: WriteOptions, robot: RobotSpec, clips: Iterable[tuple[str, Clip]],
            total: int, out: Path, origin: dict[str, Any], started: float,
            on_progress: Callable[[int, int], None] | None, force: bool) -> ExportRun:
    """Write ``clips`` (clip id, clip) into a staging folder, with the manifest (``origin`` gives its ``store``,
    ``selection`` and ``chosen_by``), and swap it in for ``out`` (another export there only with ``force``).

    Raises:
        OSError: for a write that fails (disk full, ...), naming the file or else ``out``; ``out`` is left as it was.
    """
    with writing_to(out):
        _check_replaceable(out, fmt.name, origin, force)
        out.parent.mkdir(parents=True, exist_ok=True)
        staging = out.parent / f".{out.name}.partial-{uuid.uuid4().hex[:8]}"
        staging.mkdir()
        try:
            entries = _write_clips(fmt, options, robot, clips, total, staging, on_progress)
            library = fmt.write_library(staging, out, entries)
            manifest = {
                "format": fmt.name, "format_version": fmt.version, "quaternion_order": fmt.quaternion_order,
                "fps": options.fps or fmt.default_fps, "options": options.model_dump(),
                "robot": robot.name, "joint_names": list(robot.joint_names),
                **({"body_names": names} if (names := fmt.body_names(robot, options)) is not None else {}),
                **origin, "limmt_version": limmt.__version__, "library": library,
                "clips": [dataclasses.asdict(entry) for entry in entries],
            }
            (staging / MANIFEST).write_text(json.dumps(manifest, indent=2) + "\n")
            _swap(staging, out)
        except BaseException:
            shutil.rmtree(staging, ignore_errors=True)
            raise
    return ExportRun(format=fmt.name, out=out, selection=origin["selection"], clips=len(entries),
                     files=tuple(entry.file for entry in entries), manifest=out / MANIFEST,
                     seconds=time.perf_counter() - started)


def chosen_clips(corpus: Corpus, selection: str | None, keep: str | None) -> tuple[np.ndarray, str]:
    """The indices of the clips a command works on when given ``selection`` (None: every clip Stage I kept by the
    scorer's ``keep`` column, every clip of a store without it), and what chose them (``selections/<name>``, the keep
    column, or ``all``).

    Raises:
        LimmtError: for an unknown selection, or a keep column that does not cover the store.
    """
    if selection is not None:
        return corpus.read_selection(selection), f"selections/{selection}"
    if keep is None or not any(column.path == keep for column in corpus.columns()):
        return np.arange(corpus.n_clips), "all"
    return np.flatnonzero(corpus.read_clip_column(keep, "run `limmt score` again, or name a selection")), keep


def _write_clips(fmt: MotionFormat, options: WriteOptions, robot: RobotSpec, clips: Iterable[tuple[str, Clip]],
                 total: int, folder: Path, on_progress: Callable[[int, int], None] | None) -> list[ExportEntry]:
    suffix = fmt.suffixes[0]
    taken: set[str] = {MANIFEST.lower()}
    entries = []
    for done, (clip_id, clip) in enumerate(clips, 1):
        file = _file_name(clip.name, clip_id, suffix, taken)
        # Resampled here, once, so the manifest can give the frames written; the writer then finds the rate it wants.
        written = resample_clip(clip, fmt.export_fps(clip, options))
        fmt.write(written, folder / file, robot, options)
        entries.append(ExportEntry(file=file, name=clip.name, clip_id=clip_id, source=clip.source, fps=written.fps,
                                   frames=written.length, missing_joints=clip.missing_joints))
        if on_progress is not None:
            on_progress(done, total)
    return entries


def _file_name(name: str, clip_id: str, suffix: str, taken: set[str]) -> str:
    """A file name for a clip: its name with anything but letters, digits, ``.``, ``_`` and ``-`` replaced, made
    unique among ``taken`` (compared without case, for case-insensitive filesystems) with the clip id, and added to
    ``taken``."""
    stem = _UNSAFE.sub("_", name).strip("._-")[:_STEM_LENGTH] or "clip"
    candidates = itertools.chain([stem, f"{stem}-{clip_id}"], (f"{stem}-{clip_id}-{n}" for n in itertools.count(2)))
    file = next(f"{c}{suffix}" for c in candidates if f"{c}{suffix}".lower() not in taken)
    taken.add(file.lower())
    return file


def _check_replaceable(out: Path, format_name: str, origin: dict[str, Any], force: bool) -> None:
    """Refuse an ``out`` that is not a folder, holds files that are no export, or (without ``force``) holds another
    export than the one of ``format_name`` and ``origin`` about to be written."""
    if not out.exists():
        return
    if not out.is_dir():
        raise LimmtError(f"{out} exists and is not a folder; choose a folder to export into")
    if not (out / MANIFEST).is_file():
        if any(out.iterdir()):
            raise LimmtError(f"{out} exists and holds files that are not a limmt export (no {MANIFEST}); choose a "
                             f"new or empty folder")
        return
    try:
        held = json.loads((out / MANIFEST).read_text())
    except (OSError, ValueError):
        held = None  # unreadable: not known to be this export, so replaced only when forced
    if force or isinstance(held, dict) and _same_export(held, format_name, origin):
        return
    theirs = _described(held) if isinstance(held, dict) else f"its {MANIFEST} cannot be read"
    raise LimmtError(f"{out} holds another export ({theirs}; this one: {_described({**origin, 'format': format_name})})"
                     f"; export into another folder, or replace it with --force (in a spec: force: true)")


def _same_export(held: dict[str, Any], format_name: str, origin: dict[str, Any]) -> bool:
    """Whether the manifest ``held`` is of the same format, selection and store as the export about to be written:
    then writing it again is an update (the store's clips or kept set may have changed since)."""
    stores = [held.get("store"), origin["store"]]
    same_store = stores[0] == stores[1] or None not in stores and Path(stores[0]).resolve() == Path(stores[1]).resolve()
    return held.get("format") == format_name and held.get("selection") == origin["selection"] and same_store


def _described(manifest: dict[str, Any]) -> str:
    """An export in a few words, from its manifest (or what will be its manifest): format, clips, store."""
    if manifest.get("chosen_by") == "clips":
        clips = "a list of clips"
    elif manifest.get("selection") is not None:
        clips = f"selection {manifest['selection']!r}"
    else:
        clips = "the kept clips"
    store = f" of {manifest['store']}" if manifest.get("store") else ""
    return f"{manifest.get('format')}: {clips}{store}"


def _swap(staging: Path, out: Path) -> None:
    """Rename the finished ``staging`` folder to ``out``, replacing an earlier export, which is restored if the
    rename fails."""
    if not out.exists():
        staging.rename(out)
        return
    previous = out.parent / f".{out.name}.previous-{uuid.uuid4().hex[:8]}"
    out.rename(previous)
    try:
        staging.rename(out)
    except BaseException:
        previous.rename(out)
        raise
    shutil.rmtree(previous, ignore_errors=True)

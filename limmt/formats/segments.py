"""Segments: a store whose clips are stretches of another store's clips, sharing its frames.

The paper cuts LaFAN1 into 576-frame clips and PHUMA filters 4 s chunks; a long clip with one bad stretch is then one
bad segment among good ones. :func:`write_segments` makes a new store at ``path`` whose ``frames/`` is a link to the
parent store's (no frame is copied) and whose clip rows point into it: each segment has its own ``clip_id`` (the hash
of its fps and frames, as any clip's), a name ``<parent name>[<first>:<end>]``, the parent's source, split, file and
subject columns (and a mirror store's ``clips/mirrored``), and ``clips/parent`` (the parent's clip_id) and
``clips/parent_start`` (its first frame in the parent). Scoring, selection and export then work per segment. Like a
view (``view_of``), the store takes no clips of its own; derived columns and selections are its own.

:func:`fixed_segments` gives the stretches of fixed length (with an overlap, the last one kept when long enough), and
:func:`segment_corpus` writes them (``limmt corpus segment``).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import zarr

from limmt.errors import CorpusError, LimmtError
from limmt.formats.clip import motion_id
from limmt.formats.corpus import Corpus
from limmt.formats.layout import STRING, clip_columns, create_column
from limmt.formats.lock import WriterLock
from limmt.formats.metadata import add_to_stats, empty_stats, new_store_id, provenance_record


@dataclass(frozen=True)
class Segment:
    """Frames ``start`` to ``stop`` (exclusive) of clip ``clip`` (an index) of the parent store."""

    clip: int
    start: int
    stop: int


def fixed_segments(corpus: Corpus, frames: int, *, overlap: int = 0, min_frames: int | None = None) -> list[Segment]:
    """Every clip of ``corpus`` cut into stretches of ``frames`` frames, each starting ``frames - overlap`` after the
    one before; a clip's last, shorter stretch is kept when it has at least ``min_frames`` (default ``frames // 2``),
    and so is a whole clip shorter than ``frames`` that long.

    Raises:
        LimmtError: ``frames`` < 1, or ``overlap`` not in [0, frames).
    """
    if frames < 1:
        raise LimmtError(f"segments need at least 1 frame, got frames={frames}")
    if not 0 <= overlap < frames:
        raise LimmtError(f"overlap must be at least 0 and below frames={frames}, got {overlap}")
    least = frames // 2 if min_frames is None else min_frames
    step = frames - overlap
    pieces = []
    for clip, length in enumerate(corpus.clip_column("length").tolist()):
        for start in range(0, length, step):
            stop = min(start + frames, length)
            if stop - start >= max(least, 1):
                pieces.append(Segment(clip, start, stop))
            if stop == length:
                break
    return pieces


def write_segments(parent: Corpus, path: str | Path, segments: list[Segment], *, action: str,
                   details: dict | None = None, on_clip: Callable[[int], None] | None = None) -> Corpus:
    """A new store at ``path`` holding ``segments`` of ``parent`` as its clips, sharing ``parent``'s frames;
    ``on_clip`` is called with the number of parent clips read so far (each is read once, to hash its segments).

    Raises:
        CorpusError: ``path`` exists, or ``parent`` is itself a view or segment store (its frames are another's).
        LimmtError: a segment lies outside its clip.
    """
    path = Path(path)
    if path.exists():
        raise CorpusError(f"{path} already exists; remove it or choose another --out")
    if "view_of" in parent.attrs:
        raise CorpusError(f"{parent.path} shares the frames of {parent.attrs['view_of']}; segment that store")
    lengths = parent.clip_column("length")
    for piece in segments:
        if not 0 <= piece.clip < lengths.size or not 0 <= piece.start < piece.stop <= lengths[piece.clip]:
            raise LimmtError(f"{parent.path}: segment {piece} lies outside clip {piece.clip}")
    kind = parent.kind
    # A mirror store's segments keep their clip's `mirrored` flag; their `parent` is the clip they are cut from.
    columns = {name: parent.clip_column(name) for name in clip_columns(kind, mirrored=parent.is_mirrored)}
    index = np.array([p.clip for p in segments], dtype=np.int64)
    offset = np.array([p.start for p in segments], dtype=np.int64)
    length = np.array([p.stop - p.start for p in segments], dtype=np.int64)
    rows = {name: values[index] for name, values in columns.items()}
    rows["start"] = columns["start"][index] + offset
    rows["length"] = length
    rows["name"] = np.array([f"{name}[{a}:{a + n}]" for name, a, n in zip(rows["name"].tolist(), offset.tolist(),
                                                                          length.tolist(), strict=True)], dtype=STRING)
    # Each parent clip read once, however many segments it gives.
    ids, clip_frames, current, read = [], None, -1, 0
    for piece, fps in zip(segments, rows["fps"].tolist(), strict=True):
        if piece.clip != current:
            current, read = piece.clip, read + 1
            if on_clip is not None:
                on_clip(read)
            start = int(columns["start"][current])
            clip_frames = parent.read_frames(start, start + int(lengths[current]))
        ids.append(motion_id(fps, np.ascontiguousarray(clip_frames[piece.start:piece.stop])))
    rows["clip_id"] = np.array(ids, dtype=STRING)
    rows["parent"] = columns["clip_id"][index]
    rows["parent_start"] = offset
    path.mkdir(parents=True)
    (path / "frames").symlink_to((Path(parent.path) / "frames").resolve(), target_is_directory=True)
    with WriterLock(path):
        root = zarr.open_group(path, mode="a", zarr_format=3)
        for name, (dtype, row) in clip_columns(kind, segments=True, mirrored=parent.is_mirrored).items():
            create_column(root, f"clips/{name}", (len(segments), *row), dtype)[...] = np.asarray(rows[name],
                                                                                                  dtype=dtype)
        stats = add_to_stats(empty_stats(), [{"fps": f, "length": n, "source": s} for f, n, s in zip(
            rows["fps"].tolist(), length.tolist(), rows["source"].tolist(), strict=True)])
        record = provenance_record(action, {"of": str(parent.path), "segments": len(segments), **(details or {})})
        root.attrs.put({**parent.attrs, "store_id": new_store_id(), "n_clips": len(segments), "stats": stats,
                        "columns": {}, "selections": {},
                        "view_of": str(Path(parent.path).resolve()), "segments_of": str(Path(parent.path).resolve()),
                        "provenance": [*parent.provenance, record]})
    return Corpus.open(path, writable=True)


def segment_corpus(parent: Corpus, path: str | Path, frames: int, *, overlap: int = 0,
                   min_frames: int | None = None, provenance: dict | None = None,
                   on_clip: Callable[[int], None] | None = None) -> Corpus:
    """``parent``'s clips cut into :func:`fixed_segments`, written as a segment store at ``path`` (``on_clip``: as
    for :func:`write_segments`)."""
    pieces = fixed_segments(parent, frames, overlap=overlap, min_frames=min_frames)
    details = {"frames": frames, "overlap": overlap, "min_frames": min_frames, **(provenance or {})}
    return write_segments(parent, path, pieces, action="segment", details=details, on_clip=on_clip)

"""A new store made of clips of existing ones: what ``limmt corpus subset`` and ``limmt corpus merge`` share.

:func:`building` gives a temporary path beside the destination and renames it into place only once the block
inside has finished, so a store at the destination is always complete: a failure midway removes the temporary store,
and a killed process leaves ``<name>.incomplete`` beside it (the name :mod:`limmt.formats.mirror` uses too; not
``.partial``, which holds a finished store's scoring checkpoint), which the next build of ``<name>`` removes.

:func:`write_clips` fills a new store with the clips of some :class:`Part` s, in order, their clip rows (every
``clips/`` column of the kind, clip ids kept) copied and their frames either

- copied bit for bit, streamed in blocks of at most one shard, neighbouring clips served by one read (plain stores,
  views included: the new store owns its frames), or
- shared: parts that are all segment stores of one store (:mod:`limmt.formats.segments`) make a segment store of that
  same store, whose ``frames/`` links to its frames and whose clip rows keep their ``start``, ``parent`` and
  ``parent_start`` (nothing is copied, and the lineage stays one link deep).

:func:`write_derived` writes derived columns grouped by producer, one commit per producer.
"""

from __future__ import annotations

import os
import shutil
from collections.abc import Callable, Iterator, Mapping, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import zarr

from limmt.errors import CorpusError
from limmt.formats.corpus import Corpus
from limmt.formats.layout import FRAME_ARRAYS, clip_columns, create_column, create_store, for_writing
from limmt.formats.lock import WriterLock
from limmt.formats.metadata import ColumnInfo, add_to_stats, empty_stats, new_store_id, read_root_attrs
from limmt.formats.producer import Producer

OnClip = Callable[[int, int], None]
"""Progress: called with (clips written so far, clips to write)."""


@dataclass(frozen=True)
class Part:
    """Clips ``clips`` of ``corpus``: (n,) int64 row indices, sorted and unique."""

    corpus: Corpus
    clips: np.ndarray


def shares_frames(corpus: Corpus) -> bool:
    """Whether clips of ``corpus`` go into a new store by reference (a segment store's), not copied."""
    return corpus.is_segments


@contextmanager
def building(path: Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to build a store at, renamed to ``path`` when the block ends and removed
    when it raises; ``path``'s writer lock is held meanwhile, so two builds of one store do not race.

    Raises:
        CorpusError: ``path`` exists.
    """
    if path.exists():
        raise CorpusError(f"{path} already exists; remove it or choose another --out")
    path.parent.mkdir(parents=True, exist_ok=True)  # the lock file lives there
    # The lock on `path` makes `<path>.incomplete` this build's alone, so one an interrupted build left can go.
    with WriterLock(path):
        partial = path.with_name(path.name + ".incomplete")
        if partial.exists():
            _remove_unfinished(partial)
        try:
            yield partial
            if path.exists():
                raise CorpusError(f"{path} appeared while it was being written; remove it or choose another --out")
            os.rename(partial, path)
        except BaseException:
            shutil.rmtree(partial, ignore_errors=True)  # a segment store's frames/ is a link: removed, not followed
            raise


def _remove_unfinished(partial: Path) -> None:
    """Remove the store an interrupted build left at ``partial``, after checking that a corpus store is what it is."""
    try:
        read_root_attrs(partial)
    except CorpusError:
        raise CorpusError(f"{partial} exists and is not an unfinished corpus store; remove it or choose another "
                          f"--out") from None
    shutil.rmtree(partial)


def write_clips(path: Path, parts: Sequence[Part], *, provenance: list[dict[str, Any]],
                on_clip: OnClip | None = None) -> Corpus:
    """A new store at ``path`` holding the clips of ``parts`` in order, with the kind, subject and frame width of the
    first part's store (the caller checks that the others agree), no derived columns and no selections, and the
    root attribute ``provenance`` = ``provenance``. Parts that are segment stores must all be of one store; their
    clips then share its frames (see the module's docs).

    Returns:
        the store, open for writing.
    """
    template = parts[0].corpus
    # Mirror columns stay where every part has them; a mirrored copy's parent is then an original of some part.
    mirrored = all(part.corpus.is_mirrored for part in parts)
    rows = _clip_rows(parts, segments=shares_frames(template), mirrored=mirrored)
    lengths = rows["length"]
    stats = add_to_stats(empty_stats(), [{"fps": f, "length": n, "source": s} for f, n, s in zip(
        rows["fps"].tolist(), lengths.tolist(), rows["source"].tolist(), strict=True)])
    total = int(lengths.size)
    if shares_frames(template):
        root = _shared_root(path, template)
        n_frames = max(part.corpus.n_frames for part in parts)
    else:
        subject = "skeleton" if template.kind == "human" else "robot"
        root = create_store(path, template.kind, template.frames.shape[1], template.attrs[subject], None,
                            mirror_of=template.attrs["mirror_of"] if mirrored else None)
        rows["start"] = np.cumsum(lengths) - lengths
        n_frames = int(lengths.sum())
        _copy_frames(parts, for_writing(root[FRAME_ARRAYS[template.kind]]), n_frames, total, on_clip)
    for name, (dtype, row) in clip_columns(template.kind, segments=shares_frames(template),
                                           mirrored=mirrored).items():
        create_column(root, f"clips/{name}", (total, *row), dtype, overwrite=True)[...] = np.asarray(rows[name],
                                                                                                     dtype=dtype)
    # The commit: counts and index last, once every array is written.
    root.attrs.update({"n_clips": total, "n_frames": n_frames, "stats": stats, "columns": {}, "selections": {},
                       "provenance": provenance})
    if on_clip is not None:
        on_clip(total, total)
    return Corpus.open(path, writable=True)


def _clip_rows(parts: Sequence[Part], *, segments: bool, mirrored: bool) -> dict[str, np.ndarray]:
    """Every ``clips/`` column of the new store, (n,) or (n, D): the parts' rows one after another."""
    kind = parts[0].corpus.kind
    return {name: np.concatenate([part.corpus.clip_column(name)[part.clips] for part in parts])
            for name in clip_columns(kind, segments=segments, mirrored=mirrored)}


def _shared_root(path: Path, template: Corpus) -> zarr.Group:
    """The root group of a new segment store at ``path`` over the frames ``template`` (a segment store) shares:
    ``frames/`` a link to them, root attributes the template's with a new store id (counts and index set at the
    commit)."""
    path.mkdir(parents=True)
    (path / "frames").symlink_to((Path(template.path) / "frames").resolve(), target_is_directory=True)
    root = zarr.open_group(path, mode="a", zarr_format=3)
    root.attrs.put({**template.attrs, "store_id": new_store_id(), "n_clips": 0, "columns": {}, "selections": {}})
    return root


def _copy_frames(parts: Sequence[Part], frames: zarr.Array, n_frames: int, total: int,
                 on_clip: OnClip | None) -> None:
    """Copy the parts' clip frames, in order, into the empty ``frames`` array: (``n_frames``, width) float32, written
    a whole shard at a time (a partial shard costs a read-modify-write of its file)."""
    width = frames.shape[1]
    frames.resize((n_frames, width))
    shard = frames.shards[0]
    buffer = np.empty((min(shard, n_frames), width), dtype=np.float32)
    filled = written = 0
    for lo, block, pieces, done in _reads(parts, shard):
        for a, b in pieces:
            # A piece may cross the end of the output shard: write the shard, go on with the rest.
            while a < b:
                take = min(b - a, buffer.shape[0] - filled)
                buffer[filled : filled + take] = block[a - lo : a - lo + take]
                filled, a = filled + take, a + take
                if filled == buffer.shape[0] or written + filled == n_frames:
                    frames[written : written + filled] = buffer[:filled]
                    written, filled = written + filled, 0
        if on_clip is not None:
            on_clip(done, total)


def _reads(parts: Sequence[Part], block: int) -> Iterator[tuple[int, np.ndarray, list[tuple[int, int]], int]]:
    """The parts' frames as read: (lo, (hi - lo, width) frames from ``lo``, the (a, b) source ranges in them to copy
    in order, the clips of all parts done with this read), each read at most ``block`` frames."""
    clips_before = 0
    for part in parts:
        starts = part.corpus.clip_column("start")[part.clips]
        ends = starts + part.corpus.clip_column("length")[part.clips]
        for lo, hi, pieces in _windows(starts, ends, gap=part.corpus.frames.chunks[0], block=block):
            yield lo, part.corpus.read_frames(lo, hi), pieces, clips_before + int(np.searchsorted(ends, hi, "right"))
        clips_before += part.clips.size


def _windows(starts: np.ndarray, ends: np.ndarray, *, gap: int, block: int) -> Iterator[tuple[int, int,
                                                                                                list[tuple[int, int]]]]:
    """The reads that serve clips ``[starts, ends)`` (source frames, in the order given): (lo, hi, pieces), each
    piece a (a, b) range inside [lo, hi) to copy out, in order. Touching clips make one piece; a read spans at most
    ``block`` frames and skips no more than ``gap`` frames (a chunk) between pieces, so a sparse subset does not decode
    the frames between its clips."""
    if not starts.size:
        return
    # Runs of touching clips, each cut into pieces of at most `block` frames.
    breaks = np.flatnonzero(starts[1:] != ends[:-1]) + 1
    run_lo = starts[np.concatenate([[0], breaks])].tolist()
    run_hi = ends[np.concatenate([breaks - 1, [ends.size - 1]])].tolist()
    pieces = [(a, min(a + block, b)) for lo, b in zip(run_lo, run_hi, strict=True) for a in range(lo, b, block)]
    lo, hi, chosen = pieces[0][0], pieces[0][1], [pieces[0]]
    for a, b in pieces[1:]:
        if a < hi or a - hi > gap or b - lo > block:  # a clip before the previous one's end starts a new read too
            yield lo, hi, chosen
            lo, chosen = a, []
        chosen.append((a, b))
        hi = b
    yield lo, hi, chosen


def producer_of(info: ColumnInfo | Mapping[str, Any]) -> Producer:
    """The :class:`Producer` stamped on a derived column (its :class:`ColumnInfo`) or a selection (its producer
    attributes)."""
    stamp = info.producer if isinstance(info, ColumnInfo) else info
    return Producer(**{key: stamp[key] for key in ("name", "version", "config")})


def write_derived(store: Corpus, columns: Mapping[str, tuple[np.ndarray, Producer]]) -> None:
    """Write derived columns, path -> ((N,) or (N, D) values, producer), one commit per producer."""
    by_producer: dict[tuple[str, str, str], tuple[Producer, dict[str, np.ndarray]]] = {}
    for path, (values, producer) in columns.items():
        key = (producer.name, producer.version, producer.config_hash)
        by_producer.setdefault(key, (producer, {}))[1][path] = values
    for producer, group in by_producer.values():
        store.write_columns(group, producer)

"""Merging: a new store holding the clips of several stores, each motion once.

:func:`merge_corpora` writes the inputs' clips one input after another, each in its store's order, into a new store
(see :mod:`limmt.formats.assemble`: clip ids and every ``clips/`` column kept, frames copied bit for bit). A clip
whose ``clip_id`` an earlier input, or an earlier row of the same input, already gave is skipped: ids hash a clip's
fps and frames, so it is the same motion.

The inputs must hold one kind of motion of one subject: the same robot (name and joint names), or the same skeleton
(name, joints, parents and rest offsets). Segment stores merge into a segment store when all of them are segments of
one store (its frames shared, ``clips/parent`` and ``clips/parent_start`` kept); a segment store does not merge with
a plain store or with segments of another store (merge their parents, or subset each and merge those).

A derived column is merged only where every input has it, for every clip, from the same producer (name, version and
config hash) with the same row shape and dtype; the others are dropped and reported with the reason. Selections are
dropped: an input's selection was chosen among that input's clips, and no union of them is a selection of the merged
store.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from limmt.errors import CorpusError, LimmtError
from limmt.formats.assemble import OnClip, Part, building, producer_of, shares_frames, write_clips, write_derived
from limmt.formats.corpus import Corpus
from limmt.formats.metadata import ColumnInfo, provenance_record
from limmt.formats.producer import Producer


@dataclass(frozen=True)
class MergeResult:
    """What :func:`merge_corpora` made.

    Attributes:
        corpus: the merged store, open for writing.
        inputs: the input stores' paths, in order.
        kept: (len(inputs),) how many clips each input gave.
        skipped: (len(inputs),) how many each had that an earlier input (or row) already gave.
        columns: the derived columns merged.
        dropped_columns: path -> why it was not merged, for every derived column of any input left out.
        dropped_selections: input path -> the names of its selections (all dropped).
    """

    corpus: Corpus
    inputs: tuple[str, ...]
    kept: tuple[int, ...]
    skipped: tuple[int, ...]
    columns: tuple[str, ...]
    dropped_columns: dict[str, str]
    dropped_selections: dict[str, list[str]]

    @property
    def clips(self) -> int:
        return sum(self.kept)

    def to_json(self) -> dict[str, Any]:
        return {"store": str(self.corpus.path), "clips": self.clips, "skipped": sum(self.skipped),
                "frames": int(self.corpus.clip_column("length").sum()),
                "inputs": [{"store": store, "kept": kept, "skipped": skipped}
                           for store, kept, skipped in zip(self.inputs, self.kept, self.skipped, strict=True)],
                "columns": list(self.columns), "dropped_columns": self.dropped_columns,
                "dropped_selections": self.dropped_selections}


def merge_corpora(stores: Sequence[Corpus], path: str | Path, *, provenance: dict[str, Any] | None = None,
                  on_clip: OnClip | None = None) -> MergeResult:
    """A new store at ``path`` holding the clips of ``stores`` (see the module's docs).

    Args:
        stores: one or more stores (the same one may be given twice: its second copy adds nothing).
        provenance: details for the merged store's provenance record (e.g. the command line).
        on_clip: called with (clips written, clips to write).

    Raises:
        CorpusError: ``path`` exists, or an input holds another kind or subject than the first, or segments that
            cannot share frames with the others.
        LimmtError: no stores.
    """
    path = Path(path)
    if not stores:
        raise LimmtError(f"cannot merge into {path}: no stores given")
    _check_compatible(stores)
    ids = np.concatenate([store.clip_column("clip_id") for store in stores])
    first = np.zeros(ids.size, dtype=bool)
    first[np.unique(ids, return_index=True)[1]] = True
    bounds = np.cumsum([0, *(store.n_clips for store in stores)])
    parts = [Part(store, np.flatnonzero(first[lo:hi])) for store, lo, hi in zip(stores, bounds[:-1], bounds[1:],
                                                                                    strict=True)]
    columns, dropped = _merged_columns(parts)
    result_inputs = tuple(str(store.path) for store in stores)
    kept = tuple(int(part.clips.size) for part in parts)
    skipped = tuple(store.n_clips - count for store, count in zip(stores, kept, strict=True))
    dropped_selections = {str(store.path): [s.name for s in store.selections()] for store in stores
                          if store.selections()}
    record = provenance_record("merge", {
        "of": [{"store": str(store.path), "store_id": store.attrs.get("store_id"), "clips": store.n_clips,
                "kept": count, "provenance": store.provenance} for store, count in zip(stores, kept, strict=True)],
        "dropped_columns": dropped, "dropped_selections": dropped_selections, **(provenance or {})})
    with building(path) as partial:
        store = write_clips(partial, parts, provenance=[record], on_clip=on_clip)
        write_derived(store, columns)
    return MergeResult(Corpus.open(path, writable=True), result_inputs, kept, skipped, tuple(sorted(columns)),
                       dropped, dropped_selections)


def _subject(store: Corpus) -> tuple[str, Any]:
    """What a store's clips are of, for comparison: its kind and its robot or skeleton attribute."""
    return store.kind, store.attrs["skeleton" if store.kind == "human" else "robot"]


def _describe(store: Corpus) -> str:
    kind, subject = _subject(store)
    what = (f"human motion on skeleton {subject['name']!r} ({len(subject['joints'])} joints)" if kind == "human"
            else f"robot clips of {subject['name']!r} ({len(subject['joint_names'])} joints)")
    if store.is_segments:
        what += f", segments of {store.attrs['segments_of']}"
    return what


def _check_compatible(stores: Sequence[Corpus]) -> None:
    """Raise naming the first store that cannot be merged with the first one."""
    first = stores[0]
    for store in stores[1:]:
        if _subject(store) != _subject(first):
            raise CorpusError(f"cannot merge {store.path}: it holds {_describe(store)}, but {first.path} holds "
                              f"{_describe(first)}; merge stores of one kind and one robot (or skeleton)")
        if (shares_frames(store), store.attrs.get("segments_of")) != (shares_frames(first),
                                                                      first.attrs.get("segments_of")):
            raise CorpusError(f"cannot merge {store.path} ({_describe(store)}) with {first.path} ({_describe(first)}): "
                              f"segment stores merge only with segments of the same store, whose frames they share; "
                              f"merge their parents, or plain stores")


def _merged_columns(parts: Sequence[Part]) -> tuple[dict[str, tuple[np.ndarray, Producer]], dict[str, str]]:
    """The derived columns every part's store has alike, path -> (merged values, producer), and path -> why for
    those left out."""
    infos = [{info.path: info for info in part.corpus.columns()} for part in parts]
    merged, dropped = {}, {}
    for column in sorted(set().union(*infos)):
        reason = _mismatch(column, parts, infos)
        if reason:
            dropped[column] = reason
            continue
        values = np.concatenate([part.corpus.read_column(column)[part.clips] for part in parts])
        merged[column] = (values, producer_of(infos[0][column]))
    return merged, dropped


def _mismatch(column: str, parts: Sequence[Part], infos: list[dict[str, ColumnInfo]]) -> str | None:
    """Why ``column`` cannot be merged, or None when every store has it alike."""
    stores = [part.corpus for part in parts]
    missing = [str(store.path) for store, index in zip(stores, infos, strict=True) if column not in index]
    if missing:
        return f"not in {', '.join(missing)}"
    for store, index in zip(stores, infos, strict=True):
        if index[column].shape[0] != store.n_clips:
            return f"covers {index[column].shape[0]} of {store.n_clips} clips of {store.path}"
    first = infos[0][column]
    for store, index in zip(stores[1:], infos[1:], strict=True):
        info = index[column]
        if _stamp(info) != _stamp(first):
            return (f"producers differ: {_stamp_text(first)} in {stores[0].path}, {_stamp_text(info)} in "
                    f"{store.path}")
        if (info.shape[1:], info.dtype) != (first.shape[1:], first.dtype):
            return (f"rows differ: {first.dtype} {first.shape[1:]} in {stores[0].path}, {info.dtype} "
                    f"{info.shape[1:]} in {store.path}")
    return None


def _stamp(info: ColumnInfo) -> tuple[str, str, str]:
    """A column's producer as compared: name, version, config hash."""
    producer = producer_of(info)
    return producer.name, producer.version, producer.config_hash


def _stamp_text(info: ColumnInfo) -> str:
    name, version, digest = _stamp(info)
    return f"{name} {version} (config {digest})"

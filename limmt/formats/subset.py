"""Subsets: a new store holding some of a store's clips, with their derived columns and selections.

:func:`subset_corpus` copies the chosen clips, in the store's order, into a new store (see
:mod:`limmt.formats.assemble`): every ``clips/`` column of the kind (a human store's height, gender and betas
included), clip ids kept, and

- frames copied bit for bit, so the subset stands on its own; except that a subset of a segment store (``limmt corpus
  segment`` or ``trim``) is a segment store of the same store, sharing its frames, with ``clips/parent`` and
  ``clips/parent_start`` kept: its clips' parents are clips of that store, so the lineage stays one link deep;
- every derived column (``scores/...``, ``embeddings/...``, ``labels/...``) sliced to the chosen clips with its
  producer kept; the values are the parent's, computed over the parent (a rank-normalised score stays ranked among
  the parent's clips). A column that covers fewer clips than the store (clips were added after it was computed) is
  dropped;
- every selection narrowed to its chosen clips and renumbered to the subset's indices, producer kept; a selection
  with none of them is dropped.

What was dropped, and why, is in the subset's last provenance record (``dropped_columns``, ``dropped_selections``).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.assemble import OnClip, Part, building, producer_of, write_clips, write_derived
from limmt.formats.corpus import Corpus
from limmt.formats.metadata import provenance_record


def subset_corpus(corpus: Corpus, clips: np.ndarray, path: str | Path, *, provenance: dict[str, Any] | None = None,
                  on_clip: OnClip | None = None) -> Corpus:
    """A new store at ``path`` holding clips ``clips`` of ``corpus`` (see the module's docs).

    Args:
        clips: (n,) clip indices of ``corpus``, in any order, repeats ignored: the subset keeps the store's order.
        provenance: details for the subset's provenance record (e.g. the command line).
        on_clip: called with (clips written, clips to write).

    Returns:
        the subset, open for writing.

    Raises:
        CorpusError: ``path`` exists.
        LimmtError: ``clips`` are not integers or lie outside ``[0, N)``.
    """
    path = Path(path)
    clips = np.asarray(clips)
    if clips.size and clips.dtype.kind not in "iu":
        raise LimmtError(f"{corpus.path}: a subset takes clip indices (integers), got {clips.dtype}")
    chosen = np.unique(clips.astype(np.int64))
    if chosen.size and (chosen[0] < 0 or chosen[-1] >= corpus.n_clips):
        raise LimmtError(f"{corpus.path}: clip indices must lie in [0, {corpus.n_clips}), got "
                         f"{chosen[0]}..{chosen[-1]}")
    columns, dropped_columns = {}, {}
    for info in corpus.columns():
        if info.shape[0] != corpus.n_clips:
            dropped_columns[info.path] = f"covers {info.shape[0]} of {corpus.n_clips} clips"
        else:
            columns[info.path] = (corpus.read_column(info.path)[chosen], producer_of(info))
    selections, dropped_selections = {}, []
    for info in corpus.selections():
        members = corpus.read_selection(info.name)
        renumbered = np.searchsorted(chosen, members[np.isin(members, chosen)])
        if renumbered.size:
            selections[info.name] = (renumbered, producer_of(info.producer))
        else:
            dropped_selections.append(info.name)
    record = provenance_record("subset", {
        "of": str(corpus.path), "store_id": corpus.attrs.get("store_id"), "clips": int(chosen.size),
        "of_clips": corpus.n_clips, "dropped_columns": dropped_columns, "dropped_selections": dropped_selections,
        **(provenance or {})})
    with building(path) as partial:
        store = write_clips(partial, [Part(corpus, chosen)], provenance=[*corpus.provenance, record],
                            on_clip=on_clip)
        write_derived(store, columns)
        for name, (members, producer) in selections.items():
            store.write_selection(name, members, producer)
    return Corpus.open(path, writable=True)

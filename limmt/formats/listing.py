"""``limmt corpus ls`` as a query: a store's per-clip columns, chosen, filtered, sorted and cut to a number of clips.

The columns are those a ``--where`` expression may name (:mod:`limmt.formats.where`): the clip table's one-value
columns, the derived (N,) columns and a boolean column per selection (whether each clip is in it), each named by its
path or by any shorter ending of it that no other column ends with (``s_phy`` for ``scores/physics/s_phy``).
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.where import ColumnNames, clips_where, columns_of

_DIRECTIONS = ("asc", "desc")


@dataclass(frozen=True)
class ClipListing:
    """The clips a query lists.

    Attributes:
        columns: path -> (n,) values of the listed clips, in the order asked.
        indices: (n,) int64 the listed clips' indices in the store, in the listed order.
        headers: path -> its shortest name among the store's columns (``s_phy``), for a table's header.
        matched: how many clips the ``where`` condition holds for (every clip without one), before ``limit``.
        total: the store's clips.
    """

    columns: dict[str, np.ndarray]
    indices: np.ndarray
    headers: dict[str, str]
    matched: int
    total: int

    @property
    def count(self) -> int:
        """How many clips are listed."""
        return len(next(iter(self.columns.values()))) if self.columns else 0

    def rows(self) -> list[dict[str, Any]]:
        """One mapping per listed clip, path -> value as a Python scalar (JSON-ready; NaN stays a float)."""
        listed = {path: values.tolist() for path, values in self.columns.items()}
        return [dict(zip(listed, values, strict=True)) for values in zip(*listed.values(), strict=True)]

    def csv(self) -> str:
        """The listed clips as CSV: a header row of paths, then a row per clip (floats in full precision)."""
        text = io.StringIO()
        writer = csv.writer(text, lineterminator="\n")
        writer.writerow(self.columns)
        writer.writerows(row.values() for row in self.rows())
        return text.getvalue()


def list_clips(corpus: Corpus, *, columns: Sequence[str] | None = None, where: str | None = None,
               sort: str | None = None, offset: int = 0, limit: int | None = None) -> ClipListing:
    """The clips of ``corpus`` for which ``where`` holds (see :mod:`limmt.formats.where`), sorted by ``sort``, the
    ``limit`` of them from the ``offset``-th on, with ``columns``.

    Args:
        corpus: the store.
        columns: the columns to list, by path or shorter name, in this order; default: those of
            :meth:`~limmt.formats.reader.CorpusReading.scalar_column_names` (clip_id, name, source, fps, length, ...,
            then every derived (N,) column), then a column per selection.
        where: a condition on each clip; default: every clip.
        sort: ``COLUMN``, ``COLUMN:asc`` or ``COLUMN:desc``: the clips in that column's order (stable; NaN last
            either way); default: the store's order.
        offset: skip this many of the clips ``where`` and ``sort`` give (a page of a table past the first).
        limit: list at most this many clips (after ``where``, ``sort`` and ``offset``).

    Raises:
        LimmtError: an unknown or ambiguous column (naming the option, and listing the columns or the candidates),
            a direction other than asc or desc, or any error of ``where``.
    """
    known = columns_of(corpus)
    if columns is None:
        paths = [*corpus.scalar_column_names(), *known.selections]
    else:
        paths = [_resolved(known.names, name, "--columns") for name in columns]
    chosen = np.arange(corpus.n_clips) if where is None else clips_where(corpus, where)
    matched = chosen.size
    if sort is not None:
        name, _, direction = sort.partition(":")  # no column name holds a colon
        if direction not in ("", *_DIRECTIONS):
            raise LimmtError(f"--sort {sort!r}: the direction after ':' must be asc or desc")
        key = known.read(corpus, _resolved(known.names, name, "--sort"))[chosen]
        chosen = chosen[_order(key, descending=direction == "desc")]
    chosen = chosen[offset:][:limit]
    return ClipListing(columns={path: known.read(corpus, path)[chosen] for path in paths}, indices=chosen,
                       headers={path: known.names.short(path) for path in paths}, matched=matched,
                       total=corpus.n_clips)


def _resolved(names: ColumnNames, name: str, option: str) -> str:
    """The path ``name`` picks, an error prefixed with the option that named it."""
    try:
        return names.resolve(name.strip())
    except LimmtError as error:
        raise LimmtError(f"{option}: {error}") from None


def _order(values: np.ndarray, *, descending: bool) -> np.ndarray:
    """The indices that sort (n,) ``values`` stably, ties in their order, NaN last in either direction."""
    missing = np.isnan(values) if values.dtype.kind == "f" else np.zeros(values.shape, dtype=bool)
    present = np.flatnonzero(~missing)
    if descending:
        # Stable descending: sort the reversed values ascending and reverse, so that ties keep their order.
        ranked = present[::-1][np.argsort(values[present][::-1], kind="stable")][::-1]
    else:
        ranked = present[np.argsort(values[present], kind="stable")]
    return np.concatenate([ranked, np.flatnonzero(missing)])

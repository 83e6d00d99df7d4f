"""The limmt corpus (a Zarr v3 store) and the readers and writers of outside motion formats.

Names are imported on first use, so commands that only read a store's metadata start without loading Zarr.
"""

from __future__ import annotations

from limmt.lazy import lazy_names

_EXPORTS = {
    "MotionFormat": "limmt.formats.base",
    "WriteOptions": "limmt.formats.base",
    "Clip": "limmt.formats.clip",
    "robot_clip": "limmt.formats.clip",
    "ColumnInfo": "limmt.formats.metadata",
    "Corpus": "limmt.formats.corpus",
    "CorpusWriter": "limmt.formats.writer",
    "SelectionInfo": "limmt.formats.metadata",
    "FORMAT_VERSION": "limmt.formats.metadata",
    "Producer": "limmt.formats.producer",
}

__all__ = tuple(sorted(_EXPORTS))


__getattr__, __dir__ = lazy_names(__name__, _EXPORTS)

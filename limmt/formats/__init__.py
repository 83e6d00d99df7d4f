"""The limmt corpus (a Zarr v3 store) and the readers and writers of outside motion formats.

Names are imported on first use, so commands that only read a store's metadata start without loading Zarr.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "MotionFormat": "limmt.formats.base",
    "WriteOptions": "limmt.formats.base",
    "Clip": "limmt.formats.clip",
    "robot_clip": "limmt.formats.clip",
    "ColumnInfo": "limmt.formats.corpus",
    "Corpus": "limmt.formats.corpus",
    "CorpusWriter": "limmt.formats.corpus",
    "SelectionInfo": "limmt.formats.corpus",
    "FORMAT_VERSION": "limmt.formats.metadata",
    "Producer": "limmt.formats.producer",
}

__all__ = tuple(sorted(_EXPORTS))


def __getattr__(name: str) -> Any:
    if name not in _EXPORTS:
        raise AttributeError(f"module 'limmt.formats' has no attribute {name!r}")
    return getattr(importlib.import_module(_EXPORTS[name]), name)

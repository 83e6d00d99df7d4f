"""Reading the pickled motion dicts that PHUMA (``.npy``) and GMR (``.pkl``) write.

Unpickling runs code from the file: import such files only from sources you trust.
"""

from __future__ import annotations

import pickle
from collections.abc import Callable
from pathlib import Path
from typing import Any

from limmt.errors import MotionFileError


def read_pickled_motion(path: Path, load: Callable[[Path], Any], what: str, keys: tuple[str, ...]) -> dict[str, Any]:
    """Load a pickled motion dict with ``load`` and check that it has ``keys``.

    Raises:
        MotionFileError: for an empty, corrupt or truncated file, a pickle that is not a dict, or missing keys.
    """
    if path.stat().st_size == 0:
        raise MotionFileError(path, "empty file")
    try:
        data = load(path)
    except (pickle.UnpicklingError, EOFError, ValueError, OSError, AttributeError, ImportError) as error:
        raise MotionFileError(path, f"not a readable {what} (truncated or corrupt?): {error}") from None
    if not isinstance(data, dict):
        shape = getattr(data, "shape", None)
        found = f"a {getattr(data, 'dtype', '')} array of shape {shape}" if shape else type(data).__name__
        raise MotionFileError(path, f"holds {found}, not a {what} dict of {', '.join(keys)}")
    missing = [k for k in keys if k not in data]
    if missing:
        raise MotionFileError(path, f"missing keys {missing}; found {sorted(data)}")
    return data

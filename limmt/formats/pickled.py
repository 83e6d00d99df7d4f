"""Reading pickles: the motion dicts that PHUMA (``.npy``) and GMR (``.pkl``) write, and plain data.

Unpickling a motion dict runs code from the file: import such files only from sources you trust.
:func:`load_data_pickle` reads pickles of plain data (lists, dicts, strings, numpy arrays) without running any: a
global outside :data:`_SAFE_GLOBALS` is refused before it is looked up.
"""

from __future__ import annotations

import io
import pickle
from collections import OrderedDict
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from limmt.errors import MotionFileError

_SAFE_GLOBALS = {
    # numpy arrays and scalars (numpy 2 names, and numpy 1's for older files): data, no code.
    ("numpy", "ndarray"): np.ndarray,
    ("numpy", "dtype"): np.dtype,
    **{(f"numpy.{core}.multiarray", "_reconstruct"): np._core.multiarray._reconstruct for core in ("_core", "core")},
    **{(f"numpy.{core}.multiarray", "scalar"): np._core.multiarray.scalar for core in ("_core", "core")},
    **{(f"numpy.{core}.numeric", "_frombuffer"): np._core.numeric._frombuffer for core in ("_core", "core")},
    # Protocols 0-2 build sets and ordered dicts by calling their class.
    **{(module, name): kind for module in ("builtins", "__builtin__")
       for name, kind in (("set", set), ("frozenset", frozenset))},
    ("collections", "OrderedDict"): OrderedDict,
}
"""The only globals a data pickle may name: constructors of plain data."""


class RefusedPickle(pickle.UnpicklingError):
    """A pickle that names a global outside :data:`_SAFE_GLOBALS`."""


class _DataUnpickler(pickle.Unpickler):
    """Unpickles plain data only: any global outside :data:`_SAFE_GLOBALS` (a function to call, a class to build)
    is refused before it is looked up."""

    def find_class(self, module: str, name: str) -> Any:
        if (module, name) in _SAFE_GLOBALS:
            return _SAFE_GLOBALS[module, name]
        raise RefusedPickle(f"it refers to {module}.{name}")


def load_data_pickle(data: bytes) -> Any:
    """The plain data pickled in ``data``, unpickled without running any code.

    Raises:
        RefusedPickle: it names a global outside :data:`_SAFE_GLOBALS` (code to run, a class to build).
        pickle.UnpicklingError, EOFError, ValueError, TypeError, IndexError, KeyError: a truncated or corrupt pickle.
    """
    return _DataUnpickler(io.BytesIO(data)).load()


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

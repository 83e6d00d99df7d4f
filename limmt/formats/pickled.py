"""Reading pickles: the motion dicts that PHUMA (``.npy``) and GMR / TWIST2 (``.pkl``) write, and plain data.

Unpickling can run any code a file holds. :func:`load_data_pickle` reads pickles of plain data (lists, dicts,
strings, numbers, numpy arrays and dtypes: what GMR, TWIST2 and PHUMA files hold) without running any: a global
outside :data:`_SAFE_GLOBALS` is refused before it is looked up. Motion files are read so by default; inside
``with trusted_pickles():`` (``limmt corpus import --trust-pickles``, ``trust_pickles: true`` in a spec's files
source) they are unpickled as they are, objects and all.
"""

from __future__ import annotations

import contextlib
import io
import pickle
from collections import OrderedDict
from collections.abc import Callable, Iterator
from contextvars import ContextVar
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


_TRUSTED: ContextVar[bool] = ContextVar("trusted_pickles", default=False)


@contextlib.contextmanager
def trusted_pickles(trusted: bool = True) -> Iterator[None]:
    """Within the block, motion pickles are unpickled as they are (any object, any code) when ``trusted``."""
    token = _TRUSTED.set(trusted)
    try:
        yield
    finally:
        _TRUSTED.reset(token)


def load_pickle_file(path: Path) -> Any:
    """The object pickled in the file ``path``: plain data only (:func:`load_data_pickle`), unless trusted."""
    data = path.read_bytes()
    return pickle.loads(data) if _TRUSTED.get() else load_data_pickle(data)


def load_npy_object(path: Path) -> Any:
    """The object an ``.npy`` file of dtype object holds (``np.save`` of a dict: the dict), read as plain data
    unless trusted; a numeric ``.npy`` is read as an array."""
    if _TRUSTED.get():
        data = np.load(path, allow_pickle=True)
    else:
        with path.open("rb") as file:
            version = np.lib.format.read_magic(file)
            read_header = np.lib.format.read_array_header_1_0 if version[0] == 1 else (
                np.lib.format.read_array_header_2_0)
            _, _, dtype = read_header(file)
            if dtype != np.dtype(object):
                return np.load(path, allow_pickle=False)
            data = load_data_pickle(file.read())  # np.save pickles an object array whole, after the header
    return data.item() if isinstance(data, np.ndarray) and data.dtype == object and data.shape == () else data


def read_pickled_motion(path: Path, load: Callable[[Path], Any], what: str, keys: tuple[str, ...]) -> dict[str, Any]:
    """Load a pickled motion dict with ``load`` (:func:`load_pickle_file`, :func:`load_npy_object`) and check that it
    has ``keys``.

    Raises:
        MotionFileError: for an empty, corrupt or truncated file, a pickle that holds more than plain data (and is
            not trusted), a trusted pickle whose code raises, a pickle that is not a dict, or missing keys.
    """
    if path.stat().st_size == 0:
        raise MotionFileError(path, "empty file")
    try:
        data = load(path)
    except RefusedPickle as refused:
        raise MotionFileError(path, f"the pickle holds more than plain data ({refused}): unpickling it could run "
                                    f"code. Import it with --trust-pickles (trust_pickles: true in a spec) only if "
                                    f"you trust where it came from") from None
    except (pickle.UnpicklingError, EOFError, ValueError, TypeError, IndexError, KeyError, OSError, AttributeError,
            ImportError) as error:
        raise MotionFileError(path, f"not a readable {what} (truncated or corrupt?): {error}") from None
    except Exception as error:
        if not _TRUSTED.get():
            raise  # the data unpickler runs no code of the file's, so this is limmt's bug
        # A trusted pickle runs its own code, which may raise anything: still this file's failure alone.
        raise MotionFileError(path, f"unpickling it raised {type(error).__name__}: {error}") from None
    if not isinstance(data, dict):
        shape = getattr(data, "shape", None)
        found = f"a {getattr(data, 'dtype', '')} array of shape {shape}" if shape else type(data).__name__
        raise MotionFileError(path, f"holds {found}, not a {what} dict of {', '.join(keys)}")
    missing = [k for k in keys if k not in data]
    if missing:
        raise MotionFileError(path, f"missing keys {missing}; found {sorted(data)}")
    return data

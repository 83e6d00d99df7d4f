"""The report's pictures as PNG data, and a folder that keeps them by the hash of what drew them, so that a report
rebuilt after a change (``limmt apply`` after one ratio changed) draws only the figures whose inputs changed.

A figure's key hashes the function that draws it (module and name), every input it is given (arrays by dtype, shape
and bytes; dataclasses and pydantic models by their fields; mappings, sequences and plain values by value), the
source of the report's modules and the versions of the libraries that draw (matplotlib, MuJoCo, Pillow). A drawing
function must depend on nothing else: a figure is redrawn when, and only when, one of those changes.
"""

from __future__ import annotations

import base64
import dataclasses
import functools
import hashlib
import html
import io
import json
import os
from collections.abc import Callable, Mapping
from importlib.metadata import version
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from pydantic import BaseModel

DRAWING_LIBRARIES = ("matplotlib", "mujoco", "pillow")
"""The libraries whose versions are part of every key: a new one may draw differently."""


def data_url(png: bytes) -> str:
    return "data:image/png;base64," + base64.b64encode(png).decode("ascii")


def image_html(png: bytes, alt: str) -> str:
    """An ``<img>`` holding the PNG."""
    return f'<img src="{data_url(png)}" alt="{html.escape(alt)}">'


def figure_png(figure: Figure) -> bytes:
    buffer = io.BytesIO()
    FigureCanvasAgg(figure).print_png(buffer, metadata={"Software": None})  # no version stamp: stable bytes
    return buffer.getvalue()


class FigureCache:
    """PNGs by the hash of what drew them (see the module), kept as ``<key>.png`` in ``folder``; without a folder
    every figure is drawn."""

    def __init__(self, folder: Path | None) -> None:
        self.folder = folder
        self._used: set[str] = set()

    def html(self, draw: Callable[..., Figure], *inputs: Any, alt: str) -> str:
        """The ``<img>`` of the matplotlib figure ``draw(*inputs)`` returns."""
        return image_html(self.png(draw, *inputs, to_png=figure_png), alt)

    def png(self, draw: Callable[..., Any], *inputs: Any, to_png: Callable[[Any], bytes] | None = None) -> bytes:
        """The PNG ``draw(*inputs)`` makes (its bytes, or ``to_png`` of what it returns), read from the folder where
        the same function drew it from the same inputs before."""
        key = digest(draw.__module__, draw.__qualname__, _context(), *inputs)
        self._used.add(key)
        path = self.folder / f"{key}.png" if self.folder is not None else None
        if path is not None and path.is_file():
            return path.read_bytes()
        made = draw(*inputs)
        png = to_png(made) if to_png is not None else made
        if path is not None:
            path.parent.mkdir(parents=True, exist_ok=True)
            partial = path.with_name(f".{path.name}.{os.getpid()}")
            partial.write_bytes(png)
            partial.replace(path)  # whole or not at all: a report interrupted mid-write leaves no half PNG
        return png

    def prune(self) -> None:
        """Delete the PNGs this cache did not use: the folder keeps the latest report's figures only."""
        if self.folder is None or not self.folder.is_dir():
            return
        for path in self.folder.glob("*.png"):
            if path.stem not in self._used:
                path.unlink(missing_ok=True)


def digest(*values: Any) -> str:
    """The sha256 (32 hex digits) of the values, as described in the module."""
    hasher = hashlib.sha256()
    for value in values:
        _feed(hasher, value)
    return hasher.hexdigest()[:32]


def _feed(hasher: Any, value: Any) -> None:
    # Each value is tagged with its type, so that 1, 1.0, "1" and [1] differ.
    if value is None or isinstance(value, (bool, int, float, str, Path, np.generic)):
        hasher.update(f"{type(value).__name__}:{value!r}\0".encode())
    elif isinstance(value, np.ndarray):
        if value.dtype == object:
            _feed(hasher, value.tolist())
            return
        hasher.update(f"ndarray:{value.dtype.str}:{value.shape}\0".encode())
        hasher.update(np.ascontiguousarray(value).tobytes())
    elif isinstance(value, Mapping):
        hasher.update(f"{type(value).__name__}:{len(value)}\0".encode())
        for key, item in value.items():
            _feed(hasher, key)
            _feed(hasher, item)
    elif isinstance(value, (list, tuple)) and all(isinstance(item, str) for item in value):
        # Names and reasons of every clip: one unambiguous encoding in one update, not one per item.
        hasher.update(f"{type(value).__name__} of str:{json.dumps(value)}\0".encode())
    elif isinstance(value, (list, tuple)):
        hasher.update(f"{type(value).__name__}:{len(value)}\0".encode())
        for item in value:
            _feed(hasher, item)
    elif dataclasses.is_dataclass(value) and not isinstance(value, type):
        hasher.update(f"{type(value).__qualname__}\0".encode())
        for field in dataclasses.fields(value):
            _feed(hasher, getattr(value, field.name))
    elif isinstance(value, BaseModel):
        hasher.update(f"{type(value).__qualname__}:{value.model_dump_json()}\0".encode())
    else:
        raise TypeError(f"the figure cache cannot hash a {type(value).__qualname__}")


@functools.cache
def _context() -> str:
    """The digest of the report's modules and of the drawing libraries' versions: a change to how a figure is
    drawn redraws it."""
    sources = [path.read_bytes().decode() for path in sorted(Path(__file__).parent.glob("*.py"))]
    return digest(*sources, *map(version, DRAWING_LIBRARIES))

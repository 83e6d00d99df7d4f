"""Reading a store's arrays so that damage is reported, never taken for data: a chunk whose checksum fails, a chunk
file that is missing, bytes that do not decode, array metadata that is gone or unreadable. Each is a
:class:`~limmt.errors.CorpusError` naming the file.

Stores of format 1.2 on carry a crc32c checksum on every chunk of every array and store every chunk (see
:mod:`limmt.formats.layout`), so a missing chunk file inside the committed rows is damage. Older stores carry no
checksums and skip chunks of fill values only: there a missing chunk still reads as the fill value, as it always did,
and only bytes that no longer decode are caught. The frames' own fast path (:mod:`limmt.formats.shards`) makes the
same checks on the shard files it reads.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.storage import LocalStore

from limmt.errors import CorpusDamageError


def codec_names(metadata: dict[str, Any]) -> list[str]:
    """The names of an array's codecs as its ``zarr.json`` lists them, a sharded array's inner chain included."""
    names = []
    for codec in metadata.get("codecs", []):
        names.append(codec.get("name"))
        if codec.get("name") == "sharding_indexed":
            names += [inner.get("name") for inner in codec.get("configuration", {}).get("codecs", [])]
    return names


def is_checksummed(array: zarr.Array) -> bool:
    """Whether every chunk of ``array`` carries a crc32c checksum (and, written so, every chunk is stored)."""
    return "crc32c" in codec_names(array.metadata.to_dict())


def open_array(root: zarr.Group, path: str, store: Path) -> zarr.Array:
    """The array at ``path`` of the store ``root`` (at ``store``), or a :class:`CorpusDamageError` naming it when it
    is missing or its metadata cannot be read."""
    try:
        node = root[path]
    except KeyError:
        raise CorpusDamageError(store, f"{path} is missing") from None
    except Exception as error:  # a damaged zarr.json fails in JSON, Zarr or numpy, depending on the byte
        raise CorpusDamageError(store, f"{path}/zarr.json cannot be read ({_reason(error)})") from error
    if not isinstance(node, zarr.Array):
        raise CorpusDamageError(store, f"{path} is a group, not an array")
    return node


def find_arrays(root: zarr.Group, store: Path) -> tuple[dict[str, zarr.Array], list[str]]:
    """Every array of the store ``root`` (at ``store``) by path, found by walking its folders (linked ones too), so
    that one damaged ``zarr.json`` does not hide the rest as Zarr's own listing would; and a problem, one sentence
    each, for every node whose metadata cannot be read."""
    arrays, problems = {}, []
    for folder, _, names in sorted(os.walk(store, followlinks=True)):
        path = Path(folder).relative_to(store).as_posix()
        if "zarr.json" not in names or path == ".":
            continue
        try:
            node = root[path]
        except Exception as error:  # as in open_array
            problems.append(f"{path}/zarr.json cannot be read ({_reason(error)})")
            continue
        if isinstance(node, zarr.Array):
            arrays[path] = node
    return arrays, problems


def storage_keys(array: zarr.Array, lo: int, hi: int) -> Iterator[tuple[int, int, str]]:
    """The files that hold rows ``[lo, hi)`` of ``array``: (first row, past-the-last row, path in the store) per file
    (a shard of a sharded array, a chunk of another)."""
    rows = array.shards[0] if array.shards else array.chunks[0]
    for index in range(lo // rows, (hi - 1) // rows + 1 if hi > lo else lo // rows):
        key = array.metadata.encode_chunk_key((index, *([0] * (array.ndim - 1))))
        yield max(lo, index * rows), min(hi, (index + 1) * rows), f"{array.path}/{key}"


def read_rows(array: zarr.Array, lo: int, hi: int, store: Path) -> np.ndarray:
    """Rows ``[lo, hi)`` of ``array`` (of the store at ``store``), checked: a chunk file missing from a checksummed
    array, a checksum that fails or bytes that do not decode raise a :class:`CorpusDamageError` naming the file."""
    if is_checksummed(array) and isinstance(array.store, LocalStore):
        for _, _, key in storage_keys(array, lo, hi):
            if not (Path(array.store.root) / key).exists():
                raise CorpusDamageError(store, f"{key} is missing, though the store's counts say it was written")
    try:
        return array[lo:hi]
    except Exception as error:  # Zarr, Blosc and the checksum codec each raise their own kind
        raise CorpusDamageError(store, f"{_damaged_key(array, lo, hi)} cannot be read ({_reason(error)})") from error


def _damaged_key(array: zarr.Array, lo: int, hi: int) -> str:
    """The first file of rows ``[lo, hi)`` that fails to read on its own (the array's path when none does)."""
    for a, b, key in storage_keys(array, lo, hi):
        try:
            array[a:b]
        except Exception:
            return key
    return array.path


def _reason(error: BaseException) -> str:
    """An exception as a short phrase: the checksum codec's message carries the checksums, which tell a user
    nothing."""
    text = str(error).splitlines()[0] if str(error) else type(error).__name__
    return "its checksum does not match its bytes" if "checksum" in text.lower() else text

"""A fast reader for the corpus's frame array on local disk: whole byte ranges of Zarr v3 shard files, decoded by
Blosc on every core straight into the output.

zarr-python reads the same data at about a sixth of the speed of ``np.load`` on this project's machines: its event
loop handles each chunk and copies it in one thread, while Blosc itself decodes LZ4 at several GB/s per core. This
module reads only arrays whose layout it fully understands, as written by :mod:`limmt.formats.layout` (regular
chunk grid, one ``sharding_indexed`` codec with little-endian ``bytes`` + ``blosc`` (+ ``crc32c`` from format 1.2)
inside and a ``bytes`` + ``crc32c`` index at the end of each shard, on a local directory store); :func:`frame_reader`
returns ``None`` for anything else and the corpus reads through Zarr. Writing always goes through Zarr.

It checks what it reads as :mod:`limmt.formats.integrity` does: each chunk's checksum where the array carries them,
the shard index's always, and a missing chunk raises where the array stores every chunk (format 1.2 on; before, a
chunk of zeros only was not stored and reads as zeros). A missing shard file raises in a store of any version: no
real motion holds a whole shard of zeros.
"""

from __future__ import annotations

import functools
import mmap
import os
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import Any

import google_crc32c
import numcodecs.blosc
import numpy as np
import zarr
from zarr.storage import LocalStore

from limmt.errors import CorpusDamageError


def _crc32c_function():
    """The CRC32C of chunks and shard indexes: this package's extension where it was built, else google_crc32c (the
    same checksum). The extension runs at about 1.7 times google_crc32c's speed on 1 MB chunks and releases the GIL,
    so the threads decoding a shard check their chunks in parallel; google_crc32c holds the GIL, and the checksums
    cost a sixth of the read speed through it. The extension is optional (no compiler, no extension)."""
    try:
        from limmt.formats import _crc32c
    except ImportError:
        return google_crc32c.value
    return _crc32c.value


_crc32c_value = _crc32c_function()

_MISSING = np.uint64(2**64 - 1)
"""Index entry of a chunk that was never written."""


@functools.cache
def _pool() -> ThreadPoolExecutor:
    # Blosc releases the GIL while decoding, so threads decode chunks in parallel.
    return ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="limmt-decode")


def _sharded_blosc_layout(meta: dict[str, Any]) -> tuple[int, int, bool] | None:
    """(frames per shard, frames per chunk, whether each chunk ends in a crc32c checksum) when ``meta`` is the layout
    this reader handles, else ``None``."""
    codecs = meta.get("codecs", [])
    if len(codecs) != 1 or codecs[0].get("name") != "sharding_indexed":
        return None
    config = codecs[0]["configuration"]
    inner = [c.get("name") for c in config.get("codecs", [])]
    index = [c.get("name") for c in config.get("index_codecs", [])]
    little = all(c.get("configuration", {}).get("endian", "little") == "little"
                 for c in config["codecs"] + config["index_codecs"] if c.get("name") == "bytes")
    if inner not in (["bytes", "blosc"], ["bytes", "blosc", "crc32c"]) or index != ["bytes", "crc32c"] or config.get(
            "index_location") != "end":
        return None
    shard, chunk = meta["chunk_grid"]["configuration"]["chunk_shape"], config["chunk_shape"]
    if not little or meta.get("data_type") != "float32" or len(shard) != 2 or shard[1] != chunk[1]:
        return None
    if meta.get("chunk_key_encoding", {}).get("configuration", {}).get("separator", "/") != "/":
        return None
    return int(shard[0]), int(chunk[0]), inner[-1] == "crc32c"


class FrameReader:
    """Reads rows ``[lo, hi)`` of a 2-D float32 sharded array straight from its shard files, checking them."""

    def __init__(self, store: Path, root: Path, path: str, frames_per_shard: int, frames_per_chunk: int, width: int,
                 fill: float, checksummed: bool) -> None:
        self.store, self.root, self.path = store, root, path  # the store as named, its folder, the array in it
        self.shard_rows, self.chunk_rows, self.width = frames_per_shard, frames_per_chunk, width
        self.chunks_per_shard = frames_per_shard // frames_per_chunk
        self.fill, self.checksummed = np.float32(fill), checksummed

    def read(self, lo: int, hi: int) -> np.ndarray:
        """(hi - lo, width) float32 rows ``lo`` to ``hi`` (the caller keeps them inside the array's shape)."""
        out = np.empty((max(hi - lo, 0), self.width), dtype=np.float32)
        if hi <= lo:
            return out
        jobs = []
        for shard in range(lo // self.shard_rows, (hi - 1) // self.shard_rows + 1):
            jobs += self._shard_jobs(shard, lo, hi, out)
        list(_pool().map(lambda job: job(), jobs))
        return out

    def _shard_jobs(self, shard: int, lo: int, hi: int, out: np.ndarray) -> list[Any]:
        """Read one shard's needed bytes now; return the decode jobs that fill ``out`` from them."""
        first = max(lo, shard * self.shard_rows) // self.chunk_rows
        last = (min(hi, (shard + 1) * self.shard_rows) - 1) // self.chunk_rows
        key = f"{self.path}/c/{shard}/0"
        path = self.root / key
        local = np.arange(first, last + 1) - shard * self.chunks_per_shard
        index_bytes = self.chunks_per_shard * 16 + 4
        try:
            with path.open("rb") as f:
                # Mapped, not read: decoding straight from the page cache saves a copy of every shard. The mapping
                # also pins this version of the file, which a writer replaces atomically.
                size = os.fstat(f.fileno()).st_size
                data = memoryview(mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ)) if size >= index_bytes else None
        except FileNotFoundError:
            raise CorpusDamageError(self.store, f"{key} is missing, though the store's counts say it was "
                                                f"written") from None
        if data is None:
            raise CorpusDamageError(self.store, f"{key} is cut off: {size} bytes, too short for a shard of "
                                                f"{self.chunks_per_shard} chunks")
        raw = data[-index_bytes:]
        if _crc32c_value(raw[:-4]) != int.from_bytes(raw[-4:], "little"):
            raise CorpusDamageError(self.store, f"{key}: the shard index fails its checksum")
        index = np.frombuffer(raw[:-4], dtype="<u8").reshape(-1, 2)[local]
        jobs = []
        for k, chunk in enumerate(range(first, last + 1)):
            row0 = chunk * self.chunk_rows
            a, b = max(lo, row0), min(hi, row0 + self.chunk_rows)
            target = out[a - lo : b - lo]
            offset, length = int(index[k, 0]), int(index[k, 1])
            missing = index[k, 0] == _MISSING
            if missing and not self.checksummed:
                target[...] = self.fill
                continue
            if missing or offset + length > len(data) - index_bytes:
                raise CorpusDamageError(self.store, f"{key}: chunk {chunk - shard * self.chunks_per_shard} (frames "
                                                    f"{row0}..{row0 + self.chunk_rows}) is "
                                                    f"{'missing' if missing else 'cut off'}")
            jobs.append(functools.partial(self._decode, data[offset : offset + length], target, a - row0, b - a,
                                          key))
        return jobs

    def _decode(self, stored: memoryview, target: np.ndarray, skip: int, rows: int, key: str) -> None:
        payload = stored[:-4] if self.checksummed else stored
        whole = target if skip == 0 and rows == self.chunk_rows else np.empty((self.chunk_rows, self.width),
                                                                               dtype=np.float32)
        try:
            numcodecs.blosc.decompress(payload, whole)  # a whole chunk goes straight into the output
        except (RuntimeError, ValueError) as error:
            self._verify(stored, key)  # damaged bytes are named as such where the chunk carries a checksum
            raise CorpusDamageError(self.store, f"{key}: a chunk of frames does not decode ({error})") from error
        # Checked after decoding, not before: the bytes are then in the cache, which halves the checksum's cost. Blosc
        # decodes untrusted bytes safely into an output of fixed size, and nothing decoded leaves this read unless
        # the checksum matches.
        self._verify(stored, key)
        if whole is not target:
            target[...] = whole[skip : skip + rows]

    def _verify(self, stored: memoryview, key: str) -> None:
        """Raise unless the chunk's bytes match the checksum after them (where the array carries checksums)."""
        if self.checksummed and _crc32c_value(stored[:-4]) != int.from_bytes(stored[-4:], "little"):
            raise CorpusDamageError(self.store, f"{key}: a chunk of frames fails its checksum")


def frame_reader(array: zarr.Array, store: Path) -> FrameReader | None:
    """A fast reader for ``array`` (of the store at ``store``) when it is a local, sharded Blosc float32 array;
    ``None`` otherwise."""
    if not isinstance(array.store, LocalStore) or array.ndim != 2:
        return None
    layout = _sharded_blosc_layout(array.metadata.to_dict())
    if layout is None:
        return None
    shard_rows, chunk_rows, checksummed = layout
    return FrameReader(store, Path(array.store.root), array.path, shard_rows, chunk_rows, int(array.shape[1]),
                       float(array.metadata.fill_value), checksummed)

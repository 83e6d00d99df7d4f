"""A fast reader for the corpus's frame array on local disk: whole byte ranges of Zarr v3 shard files, decoded by
Blosc on every core straight into the output.

zarr-python reads the same data at about a sixth of the speed of ``np.load`` on this project's machines: its event
loop handles each chunk and copies it in one thread, while Blosc itself decodes LZ4 at several GB/s per core. This
module reads only arrays whose layout it fully understands, as written by :mod:`limmt.formats.layout` (regular
chunk grid, one ``sharding_indexed`` codec with little-endian ``bytes`` + ``blosc`` inside and a ``bytes`` +
``crc32c`` index at the end of each shard, on a local directory store); :func:`frame_reader` returns ``None`` for
anything else and the corpus reads through Zarr. Writing always goes through Zarr.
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

from limmt.errors import CorpusError

_MISSING = np.uint64(2**64 - 1)
"""Index entry of a chunk that was never written (it holds only the fill value)."""


@functools.cache
def _pool() -> ThreadPoolExecutor:
    # Blosc releases the GIL while decoding, so threads decode chunks in parallel.
    return ThreadPoolExecutor(max_workers=os.cpu_count() or 1, thread_name_prefix="limmt-decode")


def _sharded_blosc_layout(meta: dict[str, Any]) -> tuple[int, int] | None:
    """(frames per shard, frames per chunk) when ``meta`` is the layout this reader handles, else ``None``."""
    codecs = meta.get("codecs", [])
    if len(codecs) != 1 or codecs[0].get("name") != "sharding_indexed":
        return None
    config = codecs[0]["configuration"]
    inner = [c.get("name") for c in config.get("codecs", [])]
    index = [c.get("name") for c in config.get("index_codecs", [])]
    little = all(c.get("configuration", {}).get("endian", "little") == "little"
                 for c in config["codecs"] + config["index_codecs"] if c.get("name") == "bytes")
    if inner != ["bytes", "blosc"] or index != ["bytes", "crc32c"] or config.get("index_location") != "end":
        return None
    shard, chunk = meta["chunk_grid"]["configuration"]["chunk_shape"], config["chunk_shape"]
    if not little or meta.get("data_type") != "float32" or len(shard) != 2 or shard[1] != chunk[1]:
        return None
    if meta.get("chunk_key_encoding", {}).get("configuration", {}).get("separator", "/") != "/":
        return None
    return int(shard[0]), int(chunk[0])


class FrameReader:
    """Reads rows ``[lo, hi)`` of a 2-D float32 sharded array straight from its shard files."""

    def __init__(self, folder: Path, frames_per_shard: int, frames_per_chunk: int, width: int, fill: float) -> None:
        self.folder = folder
        self.shard_rows, self.chunk_rows, self.width = frames_per_shard, frames_per_chunk, width
        self.chunks_per_shard = frames_per_shard // frames_per_chunk
        self.fill = np.float32(fill)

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
        path = self.folder / "c" / str(shard) / "0"
        local = np.arange(first, last + 1) - shard * self.chunks_per_shard
        try:
            with path.open("rb") as f:
                # Mapped, not read: decoding straight from the page cache saves a copy of every shard. The mapping
                # also pins this version of the file, which a writer replaces atomically.
                data = memoryview(mmap.mmap(f.fileno(), 0, access=mmap.ACCESS_READ))
        except FileNotFoundError:
            data = None
        if data is not None:
            raw = data[-(self.chunks_per_shard * 16 + 4):]
            if google_crc32c.value(raw[:-4]) != int.from_bytes(raw[-4:], "little"):
                raise CorpusError(f"{path}: shard index checksum mismatch (the file is damaged)")
            index = np.frombuffer(raw[:-4], dtype="<u8").reshape(-1, 2)[local]
            stored = index[:, 0] != _MISSING
        else:
            index, stored = None, np.zeros(len(local), dtype=bool)
        jobs = []
        for k, chunk in enumerate(range(first, last + 1)):
            row0 = chunk * self.chunk_rows
            a, b = max(lo, row0), min(hi, row0 + self.chunk_rows)
            target = out[a - lo : b - lo]
            if not stored[k]:
                target[...] = self.fill
                continue
            offset, size = int(index[k, 0]), int(index[k, 1])
            jobs.append(functools.partial(self._decode, data[offset : offset + size], target, a - row0, b - a))
        return jobs

    def _decode(self, compressed: memoryview, target: np.ndarray, skip: int, rows: int) -> None:
        if skip == 0 and rows == self.chunk_rows:
            numcodecs.blosc.decompress(compressed, target)  # a whole chunk: straight into the output
            return
        whole = np.empty((self.chunk_rows, self.width), dtype=np.float32)
        numcodecs.blosc.decompress(compressed, whole)
        target[...] = whole[skip : skip + rows]


def frame_reader(array: zarr.Array) -> FrameReader | None:
    """A fast reader for ``array`` when it is a local, sharded Blosc float32 array; ``None`` otherwise."""
    store = array.store
    if not isinstance(store, LocalStore) or array.ndim != 2:
        return None
    layout = _sharded_blosc_layout(array.metadata.to_dict())
    if layout is None:
        return None
    shard_rows, chunk_rows = layout
    return FrameReader(Path(store.root) / array.path, shard_rows, chunk_rows, int(array.shape[1]),
                       float(array.metadata.fill_value))

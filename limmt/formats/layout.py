"""The arrays of a corpus store: their paths, dtypes, row shapes, chunking and codec, and the making of them empty.

The layout itself (which array holds what, in which units) is described in :mod:`limmt.formats.corpus`. A reader
learns the chunking of an existing store from its array metadata, never from the constants here: they are only what
:func:`create_store` gives a new store, so a store written by another version (or with other constants, as the tests
set them) reads the same.
"""

from __future__ import annotations

import warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import zarr
from zarr.codecs import BloscCodec, Crc32cCodec

from limmt.formats.lock import WriterLock
from limmt.formats.metadata import FORMAT, FORMAT_VERSION, empty_stats, new_store_id, provenance_record

FRAME_CHUNK = 8192
"""Frames per compressed chunk: the unit a read decodes (1.2 MB of G1 qpos)."""
FRAMES_PER_SHARD = FRAME_CHUNK * 64
"""Frames per shard file: the unit of storage, so a million clips are a few thousand files."""
CLIP_CHUNK = 65536
"""Rows per chunk of the per-clip columns."""

STRING = np.dtypes.StringDType()
CLIP_COLUMNS: dict[str, Any] = {
    "clip_id": STRING,
    "name": STRING,
    "source": STRING,
    "split": STRING,
    "file": STRING,
    "fps": np.float64,
    "start": np.int64,
    "length": np.int64,
    "missing_joints": STRING,
}
"""The columns of ``clips/`` in every store, each (N,)."""

BETAS = 16
"""Shape coefficients kept per human clip: SMPL-X's 16 as AMASS and PHUMA give them (SMPL's 10 are zero-padded)."""
HUMAN_COLUMNS: dict[str, tuple[Any, tuple[int, ...]]] = {
    "height": (np.float64, ()),
    "gender": (STRING, ()),
    "betas": (np.float64, (BETAS,)),
}
"""The further ``clips/`` columns of a human store: name -> (dtype, shape of one row)."""

FRAME_ARRAYS = {"robot": "frames/qpos", "human": "frames/joints"}
"""The frames array of each kind of store."""
HUMAN_JOINT_WIDTH = 7
"""Columns per joint in ``frames/joints``: position x,y,z then quaternion w,x,y,z."""


SEGMENT_COLUMNS: dict[str, Any] = {"parent": STRING, "parent_start": np.int64}
"""The further ``clips/`` columns of a segment store (:mod:`limmt.formats.segments`), each (N,): the parent clip's
clip_id and the segment's first frame in it."""


MIRROR_COLUMNS: dict[str, Any] = {"mirrored": np.bool_, "parent": STRING}
"""The further ``clips/`` columns of a mirror store (:mod:`limmt.formats.mirror`), each (N,): whether the clip is a
mirrored copy, and the clip_id of the original motion (the clip it mirrors; an original's own id). A segment store of
a mirror store keeps ``mirrored`` and has its segments' ``parent``."""


def clip_columns(kind: str, *, segments: bool = False,
                 mirrored: bool = False) -> dict[str, tuple[Any, tuple[int, ...]]]:
    """The ``clips/`` columns of a store of ``kind`` (a segment store's when ``segments``, a mirror store's or a
    store made from one when ``mirrored``): name -> (dtype, shape of one row)."""
    columns = {name: (dtype, ()) for name, dtype in CLIP_COLUMNS.items()}
    if kind == "human":
        columns.update(HUMAN_COLUMNS)
    if segments:
        columns.update({name: (dtype, ()) for name, dtype in SEGMENT_COLUMNS.items()})
    if mirrored:
        columns.update({name: (dtype, ()) for name, dtype in MIRROR_COLUMNS.items()})
    return columns


# LZ4 rather than zstd: on real G1 motion (the LaFAN1 retargets; float32 with noisy low mantissa bits) zstd stored
# 86.3 % of the raw bytes against LZ4's 87.7 %, but decoded 8x slower, costing each random clip read ~0.8 ms and a
# full read ~20 % of its throughput.
CODEC = BloscCodec(cname="lz4", clevel=5, shuffle="shuffle")
CHECKSUM = Crc32cCodec()
"""Last in every array's codec chain (inside the shards for frames): a chunk whose bytes changed fails its read."""
NUMBER_CODECS = (CODEC, CHECKSUM)
"""The codecs of the frames and of every numeric array."""
STRING_CODECS = (CHECKSUM,)
"""The codecs of a string array: no compression (Blosc takes fixed-size items only)."""
WRITE_CONFIG = {"write_empty_chunks": True}
"""Every array is written storing every chunk, also one of fill values only (Zarr skips those by default): a chunk
file that is missing is then damage a read reports, never silently zeros."""


def for_writing(array: zarr.Array) -> zarr.Array:
    """``array`` as a write must use it: storing every chunk (see :data:`WRITE_CONFIG`). Zarr keeps this setting
    per opened array, not in the store, so every array opened to be written goes through here."""
    return array.with_config(WRITE_CONFIG)


def create_column(root: zarr.Group, path: str, shape: tuple[int, ...], dtype: Any, overwrite: bool = False,
                  attributes: dict[str, Any] | None = None) -> zarr.Array:
    """A per-clip array at ``path`` of ``shape`` (N,) or (N, D), chunked by :data:`CLIP_CHUNK` rows; strings are
    stored uncompressed; every chunk carries its :data:`CHECKSUM`."""
    chunks = (CLIP_CHUNK, *shape[1:])
    is_string = np.dtype(dtype).kind == "T"
    with warnings.catch_warnings():
        # Variable-length strings are not yet in the Zarr v3 core spec; zarr-python reads and writes them fine.
        warnings.filterwarnings("ignore", message=".*not part of the Zarr format 3 specification.*")
        return root.create_array(
            path, shape=shape, dtype=str if is_string else dtype, chunks=chunks, overwrite=overwrite,
            compressors=STRING_CODECS if is_string else NUMBER_CODECS, attributes=attributes, config=WRITE_CONFIG,
        )


def create_store(path: Path, kind: str, width: int, subject: dict[str, Any],
                 provenance: dict[str, Any] | None, *, mirror_of: str | None = None) -> zarr.Group:
    """The root group of a new, empty store of ``kind`` at ``path`` (which must not exist), holding the writer lock
    while it is made: frames (0, ``width``) float32 chunked by :data:`FRAME_CHUNK` rows in shards of
    :data:`FRAMES_PER_SHARD`, empty ``clips/`` columns, and root attributes with zero counts. ``subject`` is the
    store's ``robot`` or ``skeleton`` attribute; ``mirror_of`` (the store it mirrors) makes a mirror store, with the
    :data:`MIRROR_COLUMNS` and a ``mirror_of`` root attribute."""
    with WriterLock(path):
        root = zarr.open_group(path, mode="w-", zarr_format=3)
        root.create_array(
            FRAME_ARRAYS[kind], shape=(0, width), dtype=np.float32, chunks=(FRAME_CHUNK, width),
            shards=(FRAMES_PER_SHARD, width), compressors=NUMBER_CODECS, config=WRITE_CONFIG,
        )
        for name, (dtype, row) in clip_columns(kind, mirrored=mirror_of is not None).items():
            create_column(root, f"clips/{name}", (0, *row), dtype)
        root.attrs.put({
            "format": FORMAT,
            "format_version": FORMAT_VERSION,
            "kind": kind,
            "skeleton" if kind == "human" else "robot": subject,
            "store_id": new_store_id(),
            "n_clips": 0,
            "n_frames": 0,
            "stats": empty_stats(),
            "columns": {},
            "selections": {},
            "provenance": [provenance_record("create", provenance)],
            **({} if mirror_of is None else {"mirror_of": mirror_of}),
        })
    return root


def skeleton_problems(skeleton: Mapping[str, Any]) -> list[str]:
    """What is wrong with a skeleton in its stored form (``{name, joints, parents, offsets}``, JSON lists), one
    sentence each; empty when it is sound: unique joint names, one parent index per joint with the root (joint 0) at
    -1 and each parent before its child, and one finite (x, y, z) offset per joint."""
    name, joints = skeleton.get("name"), list(skeleton.get("joints", []))
    parents, offsets = list(skeleton.get("parents", [])), np.asarray(skeleton.get("offsets", []), dtype=np.float64)
    where = f"skeleton {name!r}"
    if not joints:
        return [f"{where} has no joints"]
    problems = []
    if len(set(joints)) != len(joints):
        problems.append(f"{where} names a joint twice")
    if len(parents) != len(joints) or offsets.shape != (len(joints), 3):
        problems.append(f"{where} has {len(joints)} joints but {len(parents)} parents and offsets of shape "
                        f"{offsets.shape} (expected ({len(joints)}, 3))")
    elif parents[0] != -1 or any(not 0 <= parent < i for i, parent in enumerate(parents[1:], start=1)):
        problems.append(f"{where}: the root (joint 0) must have parent -1 and every other joint a parent before it")
    elif not np.isfinite(offsets).all():
        problems.append(f"{where} has non-finite offsets")
    return problems

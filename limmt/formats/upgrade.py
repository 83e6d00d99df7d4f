"""Bringing a store written before format 1.2 up to it: a crc32c checksum on every chunk of every array, every chunk
stored (see :mod:`limmt.formats.layout`).

Each array without checksums is copied, a shard or chunk row at a time and through the checked reads, to a new array
beside the store (``<store>.upgrade/``), with its own codecs plus the checksum, then swapped into place in one atomic
exchange of the two directories, so a reader sees either the old array or the new one whole, and an interrupted
upgrade leaves the store as readable as before (running it again finishes the work). Frames a store shares with
another (a view or a segment store: ``frames/`` a link) are the other store's to upgrade.
"""

from __future__ import annotations

import ctypes
import errno
import os
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import zarr
from zarr.storage import LocalStore

from limmt.errors import CorpusDamageError
from limmt.formats import layout
from limmt.formats.corpus import Corpus
from limmt.formats.integrity import find_arrays, is_checksummed, open_array, read_rows, storage_keys
from limmt.formats.metadata import FORMAT_VERSION

OnArray = Callable[[str, int, int], None]
"""Progress callback: (array path, arrays done, arrays to do)."""


@dataclass(frozen=True)
class Upgrade:
    """What :func:`upgrade_store` did: the arrays given checksums, those left to the store that owns them (shared
    frames), and the store's format version after it."""

    upgraded: list[str]
    shared: list[str]
    format_version: str


def upgrade_store(path: Path, *, on_array: OnArray | None = None) -> Upgrade:
    """Give every array of the store at ``path`` that lacks them checksums, holding the store's writer lock; the
    store's ``format_version`` becomes the current one once no array of its own lacks them.

    Raises:
        CorpusError: the store cannot be opened, is locked by a writer, or an array cannot be read whole (a damaged
            array is not copied: ``limmt corpus validate`` says what is wrong).
    """
    corpus = Corpus.open(path, writable=True)
    work = Path(f"{path}.upgrade")
    with corpus.hold():
        shutil.rmtree(work, ignore_errors=True)  # what an interrupted upgrade left
        arrays, problems = find_arrays(corpus._root, Path(path))  # noqa: SLF001 - the raw arrays, on purpose
        if problems:
            raise CorpusDamageError(path, problems[0])
        todo, shared = [], []
        for name, array in sorted(arrays.items()):
            if not is_checksummed(array):
                (shared if _is_shared(Path(path), name) else todo).append(name)
        for done, name in enumerate(todo):
            if on_array is not None:
                on_array(name, done, len(todo))
            _upgrade_array(Path(path), corpus._root, name, work)  # noqa: SLF001
        shutil.rmtree(work, ignore_errors=True)
        if not shared:
            corpus.refresh()
            corpus._commit(format_version=FORMAT_VERSION)  # noqa: SLF001 - the one attribute an upgrade changes
        corpus.add_provenance("upgrade", {"arrays": todo})
    if on_array is not None:
        on_array("", len(todo), len(todo))
    return Upgrade(upgraded=todo, shared=sorted(shared), format_version=Corpus.open(path).format_version)


def _is_shared(store: Path, name: str) -> bool:
    """Whether the array ``name`` lies under a link (frames shared with another store)."""
    parts = Path(name).parts
    return any((store.joinpath(*parts[: i + 1])).is_symlink() for i in range(len(parts)))


def _upgrade_array(store: Path, root: zarr.Group, name: str, work: Path) -> None:
    """Copy the array ``name`` to ``work`` with a checksum after its codecs, then exchange the two directories."""
    old = open_array(root, name, store)
    new = zarr.create_array(
        LocalStore(work), name=name, shape=old.shape, dtype=str if old.dtype.kind == "T" else old.dtype,
        chunks=old.chunks, shards=old.shards, filters=old.filters, serializer=old.serializer,
        compressors=(*old.compressors, layout.CHECKSUM), fill_value=old.fill_value, attributes=dict(old.attrs),
        config=layout.WRITE_CONFIG,
    )
    for lo, hi, _ in storage_keys(old, 0, old.shape[0]):  # a whole shard (or chunk row) at a time
        new[lo:hi] = read_rows(old, lo, hi, store)
    _exchange(work / name, store / name)


def _exchange(a: Path, b: Path) -> None:
    """Swap the directories ``a`` and ``b`` in one step (Linux's renameat2 RENAME_EXCHANGE); where the file system
    cannot, move ``b`` aside and ``a`` into its place (a moment in which ``b`` is missing)."""
    libc = ctypes.CDLL(None, use_errno=True)
    renameat2 = getattr(libc, "renameat2", None)
    if renameat2 is not None:
        at_cwd, exchange = -100, 2
        if renameat2(at_cwd, os.fsencode(a), at_cwd, os.fsencode(b), exchange) == 0:
            return
        code = ctypes.get_errno()
        if code not in (errno.EINVAL, errno.ENOSYS, errno.ENOTSUP):
            raise OSError(code, os.strerror(code), str(b))
    aside = a.with_name(a.name + ".old")
    os.rename(b, aside)
    os.rename(a, b)
    os.rename(aside, a)

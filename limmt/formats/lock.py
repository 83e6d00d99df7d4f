"""The single-writer lock of a corpus store: a file beside the store, held with ``flock``.

The kernel drops an ``flock`` when its process dies, so a crashed writer never leaves the store locked. The file
sits beside the store rather than in it because Zarr treats every entry inside a store as part of the hierarchy.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import sys
import time
from pathlib import Path
from types import TracebackType

from limmt.errors import CorpusLockedError


def lock_path(store: Path) -> Path:
    """Where the writer lock of ``store`` lives: ``<store>.lock`` in the same folder."""
    store = Path(store)
    return store.with_name(store.name + ".lock")


class WriterLock:
    """Exclusive, non-blocking, re-entrant within one object: ``with WriterLock(store): ...``."""

    def __init__(self, store: Path) -> None:
        self.store = Path(store)
        self.path = lock_path(self.store)
        self._fd: int | None = None
        self._depth = 0

    def acquire(self) -> None:
        if self._depth:
            self._depth += 1
            return
        while True:
            fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                holder = _read_holder(fd)
                os.close(fd)
                raise CorpusLockedError(
                    f"{self.store} is being written by another process ({holder}); "
                    f"wait for it to finish, one writer at a time"
                ) from None
            # The previous holder may have unlinked the file between our open and our flock; then we hold a lock
            # on a file nobody else can see, so try again on the current one.
            try:
                same = os.fstat(fd).st_ino == os.stat(self.path).st_ino
            except FileNotFoundError:
                same = False
            if same:
                break
            os.close(fd)
        holder = {"pid": os.getpid(), "host": socket.gethostname(), "since": time.strftime("%Y-%m-%dT%H:%M:%S"),
                  "command": " ".join(Path(sys.argv[0]).name.split() + sys.argv[1:])}
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps(holder).encode())
        self._fd = fd
        self._depth = 1

    def release(self) -> None:
        if not self._depth:
            return
        self._depth -= 1
        if self._depth or self._fd is None:
            return
        os.unlink(self.path)
        fcntl.flock(self._fd, fcntl.LOCK_UN)
        os.close(self._fd)
        self._fd = None

    def __enter__(self) -> WriterLock:
        self.acquire()
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.release()


def _read_holder(fd: int) -> str:
    try:
        info = json.loads(os.pread(fd, 4096, 0).decode() or "{}")
    except (OSError, ValueError):
        return "holder unknown"
    if not info:
        return "holder unknown"
    return f"pid {info.get('pid')} on {info.get('host')} since {info.get('since')}: {info.get('command')}"

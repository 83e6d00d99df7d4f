from __future__ import annotations

import multiprocessing

import pytest

from limmt.errors import CorpusLockedError
from limmt.formats.corpus import Corpus
from limmt.formats.lock import WriterLock, lock_path
from limmt.testing import make_clip, make_corpus


def _try_to_write(path, queue):
    try:
        with Corpus.open(path, writable=True).writer():
            queue.put("wrote")
    except CorpusLockedError as error:
        queue.put(str(error))


def test_a_second_writer_is_refused_with_who_holds_the_lock(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(seed=0)])
    queue = multiprocessing.get_context("spawn").Queue()
    with corpus.writer():
        process = multiprocessing.get_context("spawn").Process(target=_try_to_write, args=(tmp_path / "c.zarr", queue))
        process.start()
        process.join(60)
        message = queue.get(timeout=5)
    assert "being written by another process" in message and "pid" in message
    assert not (tmp_path / "c.zarr.lock").exists()  # released and cleaned up
    with corpus.writer():  # free again
        pass


def test_the_lock_is_reentrant_and_released_at_the_outermost_exit(tmp_path):
    lock = WriterLock(tmp_path / "s.zarr")
    with lock:
        with lock:
            assert lock_path(tmp_path / "s.zarr").exists()
        assert lock_path(tmp_path / "s.zarr").exists()
        with pytest.raises(CorpusLockedError, match="one writer at a time"):
            WriterLock(tmp_path / "s.zarr").acquire()
    assert not lock_path(tmp_path / "s.zarr").exists()

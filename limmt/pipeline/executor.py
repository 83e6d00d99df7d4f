"""Executors: where per-clip work (scoring, embedding, retargeting) runs. One interface, three places:

- ``inline``: this process, one task after another (``workers=1``; also what tests and debuggers want);
- ``local``: a pool of processes on this machine (the default, one per core);
- ``dask``: a Dask distributed cluster, for corpora that outgrow one machine (the corpus must be on storage every
  worker reaches).

Workers only compute; the caller is the one writer and stores the results. Work is handed out as tasks of many
clips each (see :func:`limmt.formats.tasks.split_tasks`) so that shipping a task costs little next to computing it.
Functions and tasks must be picklable: a module-level function, or a ``functools.partial`` of one.
"""

from __future__ import annotations

import concurrent.futures
import ctypes
import multiprocessing
import os
import signal
import sys
from abc import ABC, abstractmethod
from collections.abc import Callable, Iterator, Sequence
from types import TracebackType
from typing import Any, ClassVar, Literal, TypeVar

from pydantic import BaseModel, ConfigDict, Field

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.pipeline import EXECUTORS

T = TypeVar("T")
R = TypeVar("R")


class Executor(ABC):
    """Runs a function over tasks and yields each result as soon as it is ready."""

    name: ClassVar[str]

    @abstractmethod
    def imap(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[tuple[int, R]]:
        """Yield ``(i, fn(tasks[i]))`` for every task, in the order they finish. An exception raised by ``fn``
        propagates (catch per clip inside ``fn`` to let a run go on past a bad clip)."""

    @property
    def workers(self) -> int:
        """How many tasks run at once."""
        return 1

    def close(self) -> None:
        """Stop the workers; tasks not started are dropped."""

    def __enter__(self) -> Executor:
        return self

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        self.close()


class InlineExecutor(Executor):
    """Runs every task in this process, in order."""

    name = "inline"

    def imap(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[tuple[int, R]]:
        for i, task in enumerate(tasks):
            yield i, fn(task)


class LocalExecutor(Executor):
    """A pool of worker processes on this machine.

    Workers are started with ``spawn``: forking a process that already runs Zarr's or a renderer's threads can
    deadlock the child. On Linux each worker asks the kernel for SIGTERM when its parent dies, so a killed run
    (SIGKILL, a closed terminal) leaves no workers behind holding its stdout, nor multiprocessing's resource tracker,
    which exits when the last of them has.
    """

    name = "local"

    def __init__(self, workers: int | None = None) -> None:
        self._workers = workers or os.cpu_count() or 1
        self._pool = concurrent.futures.ProcessPoolExecutor(self._workers,
                                                            mp_context=multiprocessing.get_context("spawn"),
                                                            initializer=_die_with_parent, initargs=(os.getpid(),))

    @property
    def workers(self) -> int:
        return self._workers

    def imap(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[tuple[int, R]]:
        futures = {self._pool.submit(fn, task): i for i, task in enumerate(tasks)}
        try:
            for future in concurrent.futures.as_completed(futures):
                yield futures[future], future.result()
        finally:
            for future in futures:
                future.cancel()

    def close(self) -> None:
        self._pool.shutdown(wait=True, cancel_futures=True)


PR_SET_PDEATHSIG = 1
"""prctl(2)'s option that has the kernel signal a process when its parent dies."""


def _die_with_parent(parent: int) -> None:
    """A pool worker's first act: SIGTERM when ``parent`` dies; exit at once if it already has."""
    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(PR_SET_PDEATHSIG, signal.SIGTERM)
    if os.getppid() != parent:  # the parent died before the request was made
        os._exit(1)


class DaskExecutor(Executor):
    """Tasks on a Dask distributed cluster, given by its scheduler address, or a ``distributed.Client``.

    ``timeout_s``: how long to keep trying to reach the scheduler before giving up."""

    name = "dask"

    def __init__(self, address: str | Any, *, timeout_s: float = 20.0) -> None:
        import distributed  # imported here: it takes a second, and most runs are local

        if isinstance(address, distributed.Client):
            self._client, self._own_client = address, False
        else:
            try:
                self._client = distributed.Client(address, timeout=f"{timeout_s}s")
            except (OSError, TimeoutError) as error:
                raise LimmtError(f"cannot reach the Dask scheduler at {address}: {error}") from error
            self._own_client = True

    @property
    def workers(self) -> int:
        return max(1, sum(w.get("nthreads", 1) for w in self._client.scheduler_info()["workers"].values()))

    def imap(self, fn: Callable[[T], R], tasks: Sequence[T]) -> Iterator[tuple[int, R]]:
        import distributed

        # pure=False: two tasks with equal arguments are still two pieces of work.
        futures = self._client.map(fn, list(tasks), pure=False)
        index = {future.key: i for i, future in enumerate(futures)}
        try:
            for future in distributed.as_completed(futures):
                yield index[future.key], future.result()
        finally:
            self._client.cancel(futures)

    def close(self) -> None:
        if self._own_client:
            self._client.close()


class LocalExecutorSpec(BaseModel):
    """``executor: {type: local, workers: N}``: processes on this machine (default: one per core)."""

    model_config = ConfigDict(extra="forbid")

    type: Literal["local"]
    workers: int | None = Field(default=None, ge=1, description="worker processes; default: one per core")


class DaskExecutorSpec(BaseModel):
    """``executor: {type: dask, address: tcp://HOST:PORT}``: a running Dask distributed scheduler."""

    model_config = ConfigDict(extra="forbid")

    type: Literal["dask"]
    address: str = Field(description="the scheduler, e.g. tcp://10.0.0.5:8786")



def make_executor(kind: str = "local", *, workers: int | None = None, address: str | None = None) -> Executor:
    """The executor ``kind`` (one of ``EXECUTORS``); ``local`` with one worker runs inline."""
    if kind == "local":
        return InlineExecutor() if workers == 1 else LocalExecutor(workers)
    if kind == "inline":
        return InlineExecutor()
    if kind == "dask":
        if not address:
            raise LimmtError("the dask executor needs the scheduler's address, e.g. --address tcp://10.0.0.5:8786")
        return DaskExecutor(address)
    raise UnknownChoiceError("executor", kind, EXECUTORS)

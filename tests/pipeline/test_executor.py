from __future__ import annotations

import functools

import numpy as np
import pytest

from limmt.errors import LimmtError, UnknownChoiceError
from limmt.pipeline.executor import DaskExecutor, InlineExecutor, LocalExecutor, make_executor

TASKS = [np.arange(n, dtype=np.float64) for n in (5, 1, 7, 3, 0, 9)]


def results(executor, fn=np.sum):
    out = {}
    for i, value in executor.imap(fn, TASKS):
        assert i not in out
        out[i] = value
    return [out[i] for i in range(len(TASKS))]


def test_inline_and_local_pool_give_the_same_results():
    expected = [float(np.sum(t)) for t in TASKS]
    assert results(InlineExecutor()) == expected
    with LocalExecutor(workers=2) as pool:
        assert pool.workers == 2
        assert results(pool) == expected
        assert results(pool, functools.partial(np.linalg.norm, ord=1)) == expected  # partials travel too


def test_an_error_in_a_task_reaches_the_caller():
    with LocalExecutor(workers=2) as pool, pytest.raises(ValueError):
        list(pool.imap(np.linalg.cholesky, [np.eye(2), -np.eye(2)[:1]]))


def test_dask_local_cluster_matches_the_pool():
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with DaskExecutor(cluster.scheduler_address) as executor:
            assert executor.workers == 2
            assert results(executor) == [float(np.sum(t)) for t in TASKS]


def test_make_executor_choices():
    assert isinstance(make_executor("local", workers=1), InlineExecutor)
    with pytest.raises(LimmtError, match="needs the scheduler's address"):
        make_executor("dask")
    with pytest.raises(UnknownChoiceError, match="choose one of: dask, inline, local"):
        make_executor("ray")
    with pytest.raises(LimmtError, match="cannot reach the Dask scheduler"):
        DaskExecutor("tcp://127.0.0.1:1", timeout_s=1)

"""limmt.formats.tasks: clips grouped into tasks of neighbouring clips."""

import numpy as np

from limmt.formats.tasks import split_tasks


def test_split_tasks_keeps_neighbours_together():
    tasks = split_tasks([50, 300, 50, 30, 30, 90], frames_per_task=100)
    assert [t.tolist() for t in tasks] == [[0], [1], [2, 3], [4], [5]]
    assert np.concatenate(tasks).tolist() == list(range(6))
    assert split_tasks([], 100) == []
    assert [t.tolist() for t in split_tasks([10, 10, 10], 1000)] == [[0, 1, 2]]

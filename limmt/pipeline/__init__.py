"""The ``limmt apply`` pipeline: specs, plans, steps, executors and the run lock.

``EXECUTORS`` lives here rather than in :mod:`limmt.pipeline.executor` so that the command line's ``--executor``
option can list the choices without importing the executors (pydantic, multiprocessing) on every start."""

EXECUTORS = ("inline", "local", "dask")
"""The kinds of executor :func:`limmt.pipeline.executor.make_executor` makes."""

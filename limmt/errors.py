"""The exceptions limmt raises for problems a user can fix.

Every message names the thing at fault (a file, a store, a plugin, a spec key) and, where there is a closed set of
valid choices, lists them. The CLI prints a ``LimmtError`` as one line and exits with code 2.

Two failures that are not limmt's own also reach the user as one line: Ctrl-C (:data:`INTERRUPTED`) and a file system
that refuses writes (:data:`WRITES_REFUSED`, named by :func:`writing_to`).
"""

from __future__ import annotations

import contextlib
import errno
from collections.abc import Iterable, Iterator
from pathlib import Path

INTERRUPTED = "Interrupted: what was already written is kept; run the same command again to go on."
"""What Ctrl-C prints before exit code 130, at start-up (``limmt.__main__``) as in any command (the root group)."""

WRITES_REFUSED: dict[int, str] = {
    errno.ENOSPC: "free some space and run the same command again",
    errno.EDQUOT: "free some space (or raise the quota) and run the same command again",
    errno.EROFS: "write to another file system",
}
"""The ``errno`` values of a file system that refuses every write (full, over quota, read-only), each with what the
user can do. Not one file's fault, so an import stops at the first instead of failing each file the same way."""


@contextlib.contextmanager
def writing_to(path: str | Path) -> Iterator[None]:
    """Within the block, an ``OSError`` that names no file is raised again naming ``path``, what the block writes.

    A failed ``write()``, which is how a full disk shows, names no file (only a failed ``open()`` does), and the user
    needs to know which disk to free."""
    try:
        yield
    except OSError as error:
        if error.filename is not None or error.errno is None:
            raise
        raise OSError(error.errno, error.strerror, str(path)) from error


class LimmtError(Exception):
    """Base class of every error limmt reports to the user without a traceback."""


def _choices(choices: Iterable[str]) -> str:
    names = sorted(choices)
    return ", ".join(names) if names else "(none registered)"


class UnknownChoiceError(LimmtError, KeyError):
    """A name that is not among the registered or allowed choices."""

    def __init__(self, what: str, name: str, choices: Iterable[str]) -> None:
        self.what = what
        self.name = name
        self.choices = sorted(choices)
        super().__init__(f"unknown {what} {name!r}; choose one of: {_choices(self.choices)}")

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0])


class MotionFileError(LimmtError):
    """A motion file that cannot be read as the format it claims to be."""

    def __init__(self, path: str | Path, reason: str) -> None:
        self.path = Path(path)
        self.reason = reason
        super().__init__(f"{path}: {reason}")

    def __reduce__(self) -> tuple[type[MotionFileError], tuple[Path, str]]:
        return type(self), (self.path, self.reason)  # so that it crosses from a pool worker whole


class CorpusError(LimmtError):
    """A corpus store that is missing, malformed or used the wrong way."""


class CorpusDamageError(CorpusError):
    """A store whose files no longer hold what was committed: a file missing, a checksum failing, bytes that do not
    decode. ``problem`` names the file, relative to the store."""

    def __init__(self, store: str | Path, problem: str) -> None:
        self.store = Path(store)
        self.problem = problem
        super().__init__(f"{store}: {problem}; the store is damaged (`limmt corpus validate {store}` lists what is "
                         f"wrong)")

    def __reduce__(self) -> tuple[type[CorpusDamageError], tuple[Path, str]]:
        return type(self), (self.store, self.problem)  # so that it crosses from a pool worker whole


class CorpusVersionError(CorpusError):
    """A store written by a newer, incompatible limmt."""


class CorpusLockedError(CorpusError):
    """Another process holds the store's writer lock."""


class PluginError(LimmtError):
    """A plugin that failed to import or to register its components."""


class StepError(LimmtError):
    """A step of ``limmt apply`` that stopped on a ``LimmtError`` (its ``__cause__``): the message names the step
    (``score``, ``select.main``, ``export.0``) before the error's own, so that a run of many steps says which failed.

    Attributes:
        step: the step's name, as the plan and ``limmt.lock`` name it.
        error: the error it stopped on.
    """

    def __init__(self, step: str, error: LimmtError) -> None:
        self.step = step
        self.error = error
        super().__init__(f"step {step} failed: {error}")


class SpecError(LimmtError):
    """A spec file with one or more located problems.

    Attributes:
        problems: ``(line, column, message)`` triples, 1-based, in file order.
    """

    def __init__(self, path: str | Path, problems: list[tuple[int, int, str]]) -> None:
        self.path = Path(path)
        self.problems = problems
        super().__init__("\n".join(f"{path}:{line}:{col}: {msg}" for line, col, msg in problems))

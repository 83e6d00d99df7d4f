"""The exceptions limmt raises for problems a user can fix.

Every message names the thing at fault (a file, a store, a plugin, a spec key) and, where there is a closed set of
valid choices, lists them. The CLI prints a ``LimmtError`` as one line and exits with code 2.
"""

from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path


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


class CorpusError(LimmtError):
    """A corpus store that is missing, malformed or used the wrong way."""


class CorpusVersionError(CorpusError):
    """A store written by a newer, incompatible limmt."""


class CorpusLockedError(CorpusError):
    """Another process holds the store's writer lock."""


class PluginError(LimmtError):
    """A plugin that failed to import or to register its components."""


class SpecError(LimmtError):
    """A spec file with one or more located problems.

    Attributes:
        problems: ``(line, column, message)`` triples, 1-based, in file order.
    """

    def __init__(self, path: str | Path, problems: list[tuple[int, int, str]]) -> None:
        self.path = Path(path)
        self.problems = problems
        super().__init__("\n".join(f"{path}:{line}:{col}: {msg}" for line, col, msg in problems))

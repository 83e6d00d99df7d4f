"""Finding motion files under the paths a user gives, and choosing the format that reads each."""

from __future__ import annotations

import glob
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from limmt.errors import UnknownChoiceError
from limmt.formats.base import MotionFormat


@dataclass
class Discovery:
    """The outcome of looking through the given paths.

    Attributes:
        files: (path, format) for every file to read, in a stable order.
        problems: (path, reason) for given paths that cannot be read at all.
        ignored: files inside given folders that no format reads (READMEs, other data).
    """

    files: list[tuple[Path, MotionFormat]] = field(default_factory=list)
    problems: list[tuple[Path, str]] = field(default_factory=list)
    ignored: set[Path] = field(default_factory=set)


def discover(paths: Iterable[str | Path], formats: Sequence[MotionFormat],
             format_name: str | None = None) -> Discovery:
    """Expand files, folders (recursively) and glob patterns into motion files, each with the one of ``formats``
    (the registered ones, in registration order) that reads it.

    With ``format_name`` every file is read as that format; otherwise by suffix, with ``sniff`` deciding among
    formats that share one. Raises ``UnknownChoiceError`` for a ``format_name`` that is not among ``formats``.
    """
    formats = list(formats)
    forced = None
    if format_name:
        forced = next((f for f in formats if f.name == format_name), None)
        if forced is None:
            raise UnknownChoiceError("format", format_name, [f.name for f in formats])
    suffixes = set(forced.suffixes) if forced else {s for f in formats for s in f.suffixes}
    found = Discovery()
    seen: set[Path] = set()
    for given in _expand_globs(paths, found):
        if given.is_dir():
            candidates = sorted(p for p in given.rglob("*") if p.is_file())
            readable = [p for p in candidates if p.suffix.lower() in suffixes]
            found.ignored.update(p.resolve() for p in candidates if p.suffix.lower() not in suffixes)
        elif given.is_file():
            readable = [given]
        else:
            found.problems.append((given, "no such file or folder"))
            continue
        for path in readable:
            if path.resolve() in seen:
                continue
            seen.add(path.resolve())
            fmt = forced or _detect(path, formats)
            if fmt is None:
                found.problems.append((path, _unread(path, formats)))
            else:
                found.files.append((path, fmt))
    return found


def _expand_globs(paths: Iterable[str | Path], found: Discovery) -> list[Path]:
    """The paths, with glob patterns (``data/**/*.csv``) that name no existing path replaced by their matches."""
    expanded = []
    for given in paths:
        text = str(given)
        if Path(text).exists() or not any(ch in text for ch in "*?["):
            expanded.append(Path(text))
            continue
        matches = sorted(glob.glob(text, recursive=True))
        if not matches:
            found.problems.append((Path(text), "no file or folder matches this pattern"))
        expanded += map(Path, matches)
    return expanded


def _detect(path: Path, formats: list[MotionFormat]) -> MotionFormat | None:
    candidates = [f for f in formats if path.suffix.lower() in f.suffixes]
    if len(candidates) == 1:
        # Let the one reader that claims the suffix explain what is wrong with a file that does not sniff right.
        return candidates[0]
    return next((f for f in candidates if f.sniff(path)), None)


def _unread(path: Path, formats: list[MotionFormat]) -> str:
    """Why no format reads ``path``: the formats of its suffix that come closest (fewest keys missing, ties all
    named) with what it lacks of each, else every format with its suffixes."""
    lacking = [(f, missing) for f in formats if path.suffix.lower() in f.suffixes
               if (missing := f.missing_keys(path))]
    if not lacking:
        names = ", ".join(f"{f.name} ({'/'.join(f.suffixes)})" for f in formats)
        return f"no format reads this file; formats: {names}; or pass --format"
    fewest = min(len(missing) for _, missing in lacking)
    closest = "; ".join(f"{f.name} lacks {', '.join(missing)}" for f, missing in lacking if len(missing) == fewest)
    return f"no format reads this file; closest: {closest}; or pass --format"

"""Importing motion files into a corpus: every readable clip is appended, every bad file reported and skipped."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from limmt.errors import LimmtError, MotionFileError
from limmt.formats.corpus import Corpus
from limmt.formats.discover import discover
from limmt.plugins.registry import Registry
from limmt.robot import RobotSpec


@dataclass
class ImportReport:
    """What an import did.

    Attributes:
        files: motion files found.
        clips_added: clips appended to the store.
        clips_skipped: clips the store already held (same motion), not appended again.
        frames_added: frames appended.
        failures: (path, reason) of every file that could not be imported.
        ignored: files in the given folders that no format reads.
    """

    store: str
    files: int = 0
    clips_added: int = 0
    clips_skipped: int = 0
    frames_added: int = 0
    failures: list[tuple[str, str]] = field(default_factory=list)
    ignored: int = 0

    def to_json(self) -> dict[str, Any]:
        return {**self.__dict__, "failures": [{"path": p, "reason": r} for p, r in self.failures]}


def import_files(
    paths: Iterable[str | Path],
    store: str | Path,
    *,
    registry: Registry,
    robot: RobotSpec,
    format_name: str | None = None,
    source: str | None = None,
    split: str = "train",
    strict: bool = False,
    provenance: dict[str, Any] | None = None,
    on_file: Callable[[Path, int, int], None] | None = None,
) -> ImportReport:
    """Read every motion file under ``paths`` and append its clips to ``store`` (created when missing).

    Args:
        source: the dataset label of the clips; defaults to each file's format name.
        strict: stop at the first bad file and leave the store exactly as it was before this import.
        on_file: called after each file with (path, files done, files total), for progress display.

    Raises:
        LimmtError: in strict mode, for the first bad file (nothing of this import is kept).
    """
    found = discover(paths, registry, format_name)
    report = ImportReport(store=str(store), files=len(found.files), ignored=len(found.ignored),
                          failures=[(str(p), r) for p, r in found.problems])
    if strict and report.failures:
        raise LimmtError(f"{report.failures[0][0]}: {report.failures[0][1]}")
    if not found.files:
        return report
    corpus = Corpus.open_or_create(store, robot, provenance=provenance)
    with corpus.writer(provenance=provenance) as writer:
        start_frames = corpus.n_frames
        for done, (path, fmt) in enumerate(found.files, start=1):
            try:
                clips = fmt.read(path, robot)
            except MotionFileError as error:
                if strict:
                    writer.abort()
                    raise
                report.failures.append((str(path), error.reason))
            else:
                for clip in clips:
                    writer.append(replace(clip, source=source or fmt.name, split=split))
            if on_file is not None:
                on_file(path, done, len(found.files))
    report.clips_added, report.clips_skipped = writer.added, writer.skipped
    report.frames_added = corpus.n_frames - start_frames
    return report

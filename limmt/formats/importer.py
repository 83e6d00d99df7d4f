"""Importing motion files into a corpus: every readable clip is appended, every bad file reported and skipped.

Formats of ``kind`` ``human`` (default ``robot``) give :class:`~limmt.human.motion.HumanMotion` through
``read_human(path)`` and fill a human store; the others give robot clips through ``read(path, robot)``. One import
takes files of one kind, into a store of that kind.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterable, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, Any

from limmt.errors import WRITES_REFUSED, LimmtError, MotionFileError, writing_to
from limmt.formats.base import MotionFormat
from limmt.formats.corpus import Corpus, CorpusWriter
from limmt.formats.discover import discover
from limmt.formats.metadata import read_root_attrs
from limmt.formats.pickled import trusted_pickles
from limmt.robot.spec import RobotSpec

if TYPE_CHECKING:
    from limmt.formats.clip import Clip
    from limmt.human.body_model import BodyModels
    from limmt.human.motion import HumanMotion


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
    formats: Sequence[MotionFormat],
    robot: RobotSpec,
    format_name: str | None = None,
    source: str | None = None,
    split: str = "train",
    body_model: str | Path | None = None,
    strict: bool = False,
    trust_pickles: bool = False,
    provenance: dict[str, Any] | None = None,
    on_file: Callable[[Path, int, int], None] | None = None,
) -> ImportReport:
    """Read every motion file under ``paths`` and append its clips to ``store`` (created when missing: a robot store
    for ``robot`` up front, a human store at the first motion read, on that motion's skeleton).

    Args:
        formats: the formats to read files with (the registry's: ``registry.objects("formats")``).
        robot: the robot of robot clips (unused for human files).
        source: the dataset label of the clips; defaults to each file's format name.
        body_model: a folder of licensed SMPL / SMPL+H / SMPL-X model files: human files then get each subject's
            exact rest joints from its betas, instead of the built-in mean shape.
        strict: stop at the first bad file and leave the store exactly as it was before this import.
        trust_pickles: unpickle motion pickles (GMR pkl, PHUMA npy) as they are, objects and code included; by
            default one that holds more than plain data is that file's failure (:mod:`limmt.formats.pickled`).
        on_file: called after each file with (path, files done, files total), for progress display.

    Raises:
        LimmtError: for files of both kinds, or of another kind than the store's (before anything is read); in strict
            mode, for the first bad file (nothing of this import is kept).
        OSError: for a file system that refuses writes (:data:`~limmt.errors.WRITES_REFUSED`: disk full, ...),
            naming the file or else ``store``; the clips committed before it are kept.
    """
    from limmt.human.body_model import BodyModels

    body_models = BodyModels(body_model) if body_model is not None else None
    found = discover(paths, formats, format_name)
    report = ImportReport(store=str(store), files=len(found.files), ignored=len(found.ignored),
                          failures=[(_shown(p), r) for p, r in found.problems])
    if strict and report.failures:
        raise LimmtError(f"{report.failures[0][0]}: {report.failures[0][1]}")
    if not found.files:
        return report
    kind, files, strays = _kind_of(found.files, store)
    report.failures += [(_shown(path), reason) for path, reason in strays]
    if strict and strays:
        raise LimmtError(f"{report.failures[0][0]}: {report.failures[0][1]}")
    with writing_to(store), ExitStack() as stack:
        stack.enter_context(trusted_pickles(trust_pickles))
        writer: CorpusWriter | None = None
        if kind == "robot" or Path(store).exists():
            corpus = (Corpus.open_or_create(store, robot, provenance=provenance) if kind == "robot"
                      else Corpus.open(store, writable=True))
            writer = stack.enter_context(corpus.writer(provenance=provenance))
        start_frames = writer.corpus.n_frames if writer is not None else 0
        for done, (path, fmt) in enumerate(files, start=1):
            try:
                _check_name(path)
                motions = _read(fmt, path, kind, robot, body_models)
            except MotionFileError as error:
                if strict:
                    if writer is not None:
                        writer.abort()
                    raise
                report.failures.append((_shown(path), error.reason))
            else:
                for motion in motions:
                    if writer is None:  # a new human store, on the skeleton of its first motion
                        writer = stack.enter_context(
                            Corpus.create_human(store, motion.skeleton, provenance=provenance).writer(
                                provenance=provenance))
                    # Human sources may assign their own split (AMASS's by sub-dataset); it wins over the import's.
                    own = motion.split if kind == "human" else ""
                    writer.append(replace(motion, source=source or fmt.name), split=own or split)
            if on_file is not None:
                on_file(path, done, len(found.files))
    if writer is not None:
        report.clips_added, report.clips_skipped = writer.added, writer.skipped
        report.frames_added = writer.corpus.n_frames - start_frames
    return report


def _kind_of(files: list[tuple[Path, MotionFormat]],
             store: str | Path) -> tuple[str, list[tuple[Path, MotionFormat]], list[tuple[Path, str]]]:
    """The kind (``robot`` or ``human``) of motion to import, the files of that kind, and each file of the other kind
    with why it is not imported. The kind is the store's when it exists, else the one most files hold: one stray file
    of the other kind (a BVH among robot CSVs) is that file's failure, not the import's.

    Raises:
        LimmtError: every file is of another kind than the store's, or as many files are of one kind as of the other
            (naming the files of each kind).
    """
    by_kind: dict[str, list[tuple[Path, MotionFormat]]] = {}
    for path, fmt in files:
        by_kind.setdefault(getattr(fmt, "kind", "robot"), []).append((path, fmt))

    def describe(kind: str) -> str:
        members = by_kind[kind]
        formats = ", ".join(sorted({fmt.name for _, fmt in members}))
        return f"{kind} motion ({len(members)} files of {formats}, e.g. {members[0][0]})"

    if Path(store).exists():
        kind = read_root_attrs(store)["kind"]
        if kind not in by_kind:
            (other,) = by_kind
            hint = " (retarget it with `limmt retarget`)" if kind == "human" else ""
            raise LimmtError(f"{store} holds {kind} motion{hint}; the files hold {describe(other)}: import them into "
                             f"a {other} store")
    elif len(by_kind) > 1 and len(by_kind["robot"]) == len(by_kind["human"]):
        raise LimmtError(f"cannot import {' and '.join(describe(kind) for kind in sorted(by_kind))} together; "
                         f"import each kind into its own store")
    else:
        kind = max(by_kind, key=lambda name: len(by_kind[name]))
    strays = [(path, f"holds {other} motion ({fmt.name}) among {kind} motion; import it into a {other} store")
              for other, members in by_kind.items() if other != kind for path, fmt in members]
    return kind, by_kind[kind], strays


def _read(fmt: MotionFormat, path: Path, kind: str, robot: RobotSpec,
          body_models: BodyModels | None) -> list[Clip] | list[HumanMotion]:
    """The clips (robot ``kind``) or human motions in ``path``.

    Raises:
        MotionFileError: for a file ``fmt`` cannot read, and for one the system will not let it read (no permission,
            an I/O error): each is that file's failure.
        OSError: for a file system that refuses writes, which is not the file's failure: every file would fail alike.
    """
    try:
        return fmt.read_human(path, body_models) if kind == "human" else fmt.read(path, robot)
    except OSError as error:
        if error.errno in WRITES_REFUSED:
            raise
        raise MotionFileError(path, f"cannot read it: {error.strerror or error}") from None


def _check_name(path: Path) -> None:
    """A file whose name is not UTF-8 (undecodable bytes, kept as surrogates) cannot be stored in ``clips/file``."""
    try:
        str(path).encode("utf-8")
    except UnicodeEncodeError:
        raise MotionFileError(path, "its name is not valid UTF-8; rename the file") from None


def _shown(path: Path) -> str:
    """``path`` as text that prints and serialises: bytes of a name that are not UTF-8 become U+FFFD."""
    return os.fsencode(path).decode("utf-8", "replace")

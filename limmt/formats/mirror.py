"""Mirror stores: a robot store's clips together with their mirror images (the paper trains on AMASS and its
mirrored copy).

:func:`mirror_corpus` writes a new robot store whose first N clips are the parent store's, in its order and bit for
bit (frames, clip_id and labels; so the parent's clip indices and selections name the same clips), followed by the
mirrored copy of each, in the same order: its qpos reflected in the world x–z plane with left and right swapped
(:mod:`limmt.robot.mirror`), named ``<name>~mirror``, with its original's source, split, file and fps, and the
partners of its original's missing joints. Its frames are its own (a copy of the parent's, then the new mirrored
ones), written in shard-sized blocks while the parent is streamed twice, so memory stays bounded whatever the
corpus size.

The store has two more clip columns (:data:`~limmt.formats.layout.MIRROR_COLUMNS`): ``clips/mirrored`` (bool) and
``clips/parent``, the clip_id of the original motion: the original a copy mirrors, and an original's own id, so
grouping by ``parent`` pairs every clip with its mirror (as ``limmt corpus split --by clip`` does). The root attribute
``mirror_of`` names the parent store. A mirrored copy identical to a clip already stored (a motion that is its own
mirror image) is not stored twice.

The store is written at ``<path>.incomplete`` and renamed to ``path`` when complete, so an interrupted run never leaves
a store at ``path`` that looks whole; the next run removes the unfinished ``<path>.incomplete``.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path
from typing import Any

from limmt.errors import CorpusError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.layout import create_store
from limmt.formats.lock import WriterLock
from limmt.formats.metadata import provenance_record, read_root_attrs
from limmt.robot.mirror import MirrorMap, mirror_map, mirror_name
from limmt.robot.spec import RobotSpec

MIRROR_SUFFIX = "~mirror"
"""What a mirrored copy's name adds to its original's."""


def incomplete_path(path: Path) -> Path:
    """Where :func:`mirror_corpus` writes the store that becomes ``path``: ``<path>.incomplete`` beside it (not
    ``.partial``, which holds a scoring checkpoint or a retarget journal of the finished store)."""
    return path.with_name(path.name + ".incomplete")


def mirrored_clip(clip: Clip, mirror: MirrorMap, robot: RobotSpec) -> Clip:
    """The mirrored copy of ``clip`` (see the module docstring): qpos (T, 7 + ndof) float32 mirrored by ``mirror``,
    the name suffixed with :data:`MIRROR_SUFFIX`, the missing joints replaced by their partners (in ``robot``'s
    order), the other labels kept."""
    missing = {mirror_name(name) for name in clip.missing_joints}
    return Clip.stored(clip.name + MIRROR_SUFFIX, clip.fps, mirror.apply(clip.qpos), clip.source, clip.split,
                       clip.file, tuple(name for name in robot.joint_names if name in missing))


def check_mirrorable(parent: Corpus, path: str | Path) -> None:
    """Raise the errors :func:`mirror_corpus` raises before it writes anything (so a command can report them before
    it starts a progress bar).

    Raises:
        CorpusError: ``path`` exists, or ``parent`` is a human store or already holds mirrored copies (a mirror store,
            or segments of one).
    """
    if Path(path).exists():
        raise CorpusError(f"{path} already exists; remove it or choose another --out")
    if parent.kind != "robot":
        raise CorpusError(f"{parent.path} holds human motion; mirroring takes a robot store: retarget it with "
                          f"`limmt retarget` and mirror the robot store that makes")
    if parent.is_mirrored:
        raise CorpusError(f"{parent.path} already holds mirrored copies (made from {parent.attrs['mirror_of']}); "
                          f"mirroring it again would only repeat its clips")


def mirror_corpus(parent: Corpus, path: str | Path, *, provenance: dict[str, Any] | None = None,
                  on_clip: Callable[[int], None] | None = None) -> Corpus:
    """A new robot store at ``path`` holding every clip of ``parent`` and then its mirrored copy (see the module
    docstring); ``on_clip`` is called with the number of clips written so far, of 2·N.

    Raises:
        CorpusError: as :func:`check_mirrorable`; ``<path>.incomplete`` exists and is not an unfinished mirror store;
            another process is writing ``path``.
        LimmtError: the robot's model is not mirror-symmetric (see :func:`limmt.robot.mirror.mirror_map_of`).
    """
    path = Path(path)
    check_mirrorable(parent, path)
    robot = parent.robot
    mirror = mirror_map(robot)
    source = str(Path(parent.path).resolve())
    details = {"of": str(parent.path), **(provenance or {})}
    partial = incomplete_path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    # The lock on `path` makes `<path>.incomplete` this run's alone, so an unfinished one can be removed safely.
    with WriterLock(path):
        if partial.exists():
            _remove_unfinished(partial)
        store = Corpus(partial, create_store(partial, "robot", robot.nq,
                                             {"name": robot.name, "joint_names": list(robot.joint_names)},
                                             details, mirror_of=source))
        ids = parent.clip_column("clip_id").tolist()
        done = 0
        with store.writer(provenance=details) as writer:
            for clip in parent.iter_clips():
                writer.append(clip)
                done += 1
                if on_clip is not None:
                    on_clip(done)
            for clip_id, clip in zip(ids, parent.iter_clips(), strict=True):
                writer.append(mirrored_clip(clip, mirror, robot), mirror_of=clip_id)
                done += 1
                if on_clip is not None:
                    on_clip(done)
        mirrored = int(store.clip_column("mirrored").sum())
        record = provenance_record("mirror", {**details, "clips": parent.n_clips, "mirrored": mirrored})
        with store.hold():
            # The parent's history, then this step, as a segment store or a view records it.
            store._commit(provenance=[*parent.provenance, record])  # noqa: SLF001 - the store is still this run's
        if path.exists():
            raise CorpusError(f"{path} appeared while it was being written (by a process that did not take its "
                              f"lock); the mirror store is left at {partial}")
        partial.rename(path)
    return Corpus.open(path, writable=True)


def _remove_unfinished(partial: Path) -> None:
    """Remove what an interrupted :func:`mirror_corpus` left at ``partial``, after checking that is what it is."""
    try:
        unfinished = "mirror_of" in read_root_attrs(partial)
    except CorpusError:
        unfinished = False
    if not unfinished:
        raise CorpusError(f"{partial} exists and is not an unfinished mirror store; remove it or choose another --out")
    shutil.rmtree(partial)

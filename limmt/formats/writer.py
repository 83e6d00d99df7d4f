"""Writing a corpus store: appending clips (:class:`CorpusWriter`), derived columns, selections and provenance.

Every write holds the store's :class:`~limmt.formats.lock.WriterLock` and ends in a commit: one atomic rewrite of the
root ``zarr.json`` that makes what was written visible (see :mod:`limmt.formats.corpus`). Arrays are written first,
then indexed or counted, so an interrupted write leaves the store as its last commit left it.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from types import TracebackType
from typing import TYPE_CHECKING, Any, cast

import numpy as np

from limmt.errors import CorpusError, LimmtError
from limmt.formats.clip import Clip, motion_id
from limmt.formats.layout import BETAS, HUMAN_JOINT_WIDTH, STRING, clip_columns, create_column, for_writing
from limmt.formats.lock import WriterLock
from limmt.formats.metadata import add_to_stats, check_column_path, check_selection_name, provenance_record
from limmt.formats.producer import Producer
from limmt.formats.reader import CorpusReading
from limmt.human.motion import HumanMotion
from limmt.quaternion import NORM_TOLERANCE

if TYPE_CHECKING:
    from limmt.formats.corpus import Corpus


class CorpusWriting(CorpusReading):
    """The writes of a corpus store other than creating it; :meth:`writer` appends clips."""

    _lock: WriterLock

    if TYPE_CHECKING:
        # Bound by Corpus, which owns opening the store: re-read the root attributes and drop the caches.
        def refresh(self) -> None: ...

    def writer(self, *, provenance: dict[str, Any] | None = None) -> CorpusWriter:
        """A writer that appends clips; holds the store's lock until closed. Use as a context manager."""
        self._require_writable()
        if "view_of" in self._attrs:
            raise CorpusError(f"{self.path} is a view of {self._attrs['view_of']} and shares its frames; add clips to "
                              f"that store instead")
        return CorpusWriter(cast("Corpus", self), provenance)  # only Corpus mixes this class in

    def hold(self) -> WriterLock:
        """The store's writer lock, for a run that writes several columns and must not see clips appended meanwhile:
        ``with corpus.hold(): ...`` (re-entrant, so the writes inside take it again freely)."""
        self._require_writable()
        return self._lock

    def _require_writable(self) -> None:
        if self._root.read_only:
            raise CorpusError(f"{self.path} was opened read-only; open it with writable=True to change it")

    def _commit(self, **attrs: Any) -> None:
        """Update root attributes in one atomic rewrite of ``zarr.json``: the commit point of every write."""
        self._root.attrs.update(attrs)
        self._attrs.update(attrs)
        self._forget_columns()

    def add_provenance(self, action: str, details: dict[str, Any] | None = None) -> None:
        """Append a record (action, limmt version, time, details) to the store's provenance list."""
        self._require_writable()
        with self._lock:
            self.refresh()
            self._commit(provenance=[*self.provenance, provenance_record(action, details)])

    def write_clip_column(self, name: str, values: np.ndarray | Sequence[Any], details: dict[str, Any]) -> None:
        """Replace the labels of one ``clips/`` column (``split``, ``source``: not ``clip_id``, ``start``, ``length``
        or ``fps``, which the frames depend on) with (N,) ``values``, and record ``details`` in the provenance.

        The column is rewritten in place (one chunk per 65,536 clips); an interrupted rewrite leaves labels of the
        old and the new kind, never a store that cannot be read."""
        self._require_writable()
        if name not in ("split", "source", "file", "name"):
            raise LimmtError(f"clip column {name!r} cannot be rewritten; the labels that can: file, name, source, "
                             f"split")
        values = np.asarray(values, dtype=STRING)
        with self._lock:
            self.refresh()
            if values.shape != (self.n_clips,):
                raise LimmtError(f"clips/{name}: expected {self.n_clips} values, one per clip, got {values.shape}")
            for_writing(self._root[f"clips/{name}"])[: self.n_clips] = values
            self._commit(provenance=[*self.provenance, provenance_record(details.get("action", f"relabel {name}"),
                                                                         details)])

    def write_column(self, path: str, values: np.ndarray | Sequence[Any], producer: Producer) -> None:
        """Store a derived per-clip column (replacing one at the same path).

        Args:
            path: ``group/name`` or deeper, e.g. ``scores/physics/s_phy``; not under frames/, clips/, selections/.
            values: (N,) or (N, D) with N the number of clips; numbers, booleans or strings.
            producer: the plugin, version and config that computed it.
        """
        self.write_columns({path: values}, producer)

    def write_columns(self, columns: Mapping[str, np.ndarray | Sequence[Any]], producer: Producer) -> None:
        """Store several derived columns of one producer (see :meth:`write_column`), committed together: all of
        them become visible at once, and a scorer's dozen columns cost one commit, not twelve."""
        self._require_writable()
        arrays = {}
        for path, values in columns.items():
            check_column_path(path)
            values = np.asarray(values)
            if values.dtype.kind in "OU":
                values = values.astype(STRING)
            if values.dtype.kind not in "biufT":
                raise LimmtError(f"column {path!r}: values must be numbers, booleans or strings, not {values.dtype}")
            if values.ndim not in (1, 2) or values.shape[0] != self.n_clips:
                raise LimmtError(f"column {path!r}: expected shape ({self.n_clips},) or ({self.n_clips}, D) — one "
                                 f"row per clip — got {values.shape}")
            arrays[path] = values
        stamp = producer.model_dump()
        with self._lock:
            entries = {}
            for path, values in arrays.items():
                array = create_column(self._root, path, values.shape, values.dtype, overwrite=True,
                                      attributes={"producer": stamp})
                array[...] = values
                entries[path] = {"shape": list(values.shape), "dtype": str(array.dtype), "producer": stamp}
            self._index("columns", entries)

    def write_selection(self, name: str, indices: Iterable[int], producer: Producer) -> None:
        """Store a named selection of clips (replacing one of the same name); kept sorted and unique."""
        self._require_writable()
        check_selection_name(name)
        chosen = np.unique(np.asarray(list(indices), dtype=np.int64))
        if chosen.size and (chosen[0] < 0 or chosen[-1] >= self.n_clips):
            raise LimmtError(f"selection {name!r}: clip indices must lie in [0, {self.n_clips}), "
                             f"got {chosen[0]}..{chosen[-1]}")
        with self._lock:
            array = create_column(self._root, f"selections/{name}", chosen.shape, np.int64, overwrite=True,
                                  attributes={"producer": producer.model_dump()})
            array[...] = chosen
            self._index("selections", {name: {"size": int(chosen.size), "producer": producer.model_dump()}})

    def _index(self, kind: str, entries: dict[str, dict[str, Any]]) -> None:
        """Record derived arrays in the root attributes (after the arrays themselves are written: the commit
        point)."""
        self.refresh()
        self._commit(**{kind: {**self._attrs[kind], **entries}})


class CorpusWriter:
    """Appends clips to a corpus in shard-sized writes, committing after each; see :mod:`limmt.formats.corpus`. A
    robot store takes :class:`Clip` objects, a human store :class:`HumanMotion` ones.

    Leaving the ``with`` block commits what was appended, also when the block raised (so an interrupted import keeps
    every clip it finished); call :meth:`abort` first to drop everything this writer added instead.
    """

    def __init__(self, corpus: Corpus, provenance: dict[str, Any] | None) -> None:
        self.corpus = corpus
        self._provenance = provenance
        self._open = False

    def __enter__(self) -> CorpusWriter:
        corpus = self.corpus
        corpus._lock.acquire()
        try:
            corpus.refresh()
            self._kind = corpus.kind
            self._width = corpus.frames.shape[1]
            self._mirrored = corpus.is_mirrored
            self._columns = clip_columns(self._kind, mirrored=self._mirrored)
            # Write whole shards (the store's own, whatever this version's default): a partial one costs a
            # read-modify-write of the shard file.
            self._shard = corpus.frames.shards[0]
            self._start_clips = corpus.n_clips
            self._start_frames = corpus.n_frames
            self._start_stats = corpus.attrs["stats"]
            self._known_ids = set(corpus.clip_column("clip_id").tolist())
        except BaseException:
            corpus._lock.release()
            raise
        self._written = self._start_frames  # frames on disk, committed or not
        self._end = self._start_frames  # frames appended so far
        self._buffer: list[np.ndarray] = []
        self._rows: list[dict[str, Any]] = []  # appended clips not yet committed
        self.added = 0
        self.skipped = 0
        self._open = True
        return self

    def append(self, motion: Clip | HumanMotion, *, split: str | None = None, mirror_of: str | None = None) -> bool:
        """Append a robot clip to a robot store, or a human motion to a human store; returns ``False`` (and stores
        nothing) when the store already holds the same motion.

        Args:
            split: the split label to store; None: the clip's own ``split``, or ``train`` for a HumanMotion (which
                carries none).
            mirror_of: in a mirror store (:mod:`limmt.formats.mirror`), the clip_id of the clip this one is the
                mirrored copy of, stored as its ``parent`` with ``mirrored`` true; None: an original, stored as its
                own parent.

        Raises:
            CorpusError: for a motion of the other kind than the store's, or ``mirror_of`` for a store that is no
                mirror store.
            LimmtError: for one that does not fit the store: another qpos width, another skeleton, arrays of the
                wrong shape, non-finite values, non-unit quaternions, more than 16 betas.
        """
        if not self._open:
            raise CorpusError("append() outside the writer's `with` block")
        kind = "human" if isinstance(motion, HumanMotion) else "robot"
        if kind != self._kind:
            maker = "Corpus.create_human" if kind == "human" else "Corpus.create"
            raise CorpusError(f"cannot append {kind} motion {motion.name!r} to {self.corpus.path}: the store holds "
                              f"{self._kind} motion; {kind} motion goes into a {kind} store ({maker})")
        if mirror_of is not None and not self._mirrored:
            raise CorpusError(f"cannot append {motion.name!r} to {self.corpus.path} as a mirrored copy: the store is "
                              f"no mirror store (make one with `limmt corpus mirror`)")
        frames, row = self._human_row(motion) if isinstance(motion, HumanMotion) else self._robot_row(motion)
        clip_id = motion_id(row["fps"], frames)
        if clip_id in self._known_ids:
            self.skipped += 1
            return False
        self._known_ids.add(clip_id)
        row.update(clip_id=clip_id, start=self._end, length=frames.shape[0])
        if self._mirrored:
            row.update(mirrored=mirror_of is not None, parent=clip_id if mirror_of is None else mirror_of)
        if split is not None:
            row["split"] = split
        self._rows.append(row)
        self._buffer.append(frames)
        self._end += frames.shape[0]
        self.added += 1
        boundary = self._end - self._end % self._shard
        if boundary > self._written:
            self._write_frames(boundary)
        return True

    def _robot_row(self, clip: Clip) -> tuple[np.ndarray, dict[str, Any]]:
        """The (T, nq) frames and the clip row (less clip_id, start and length) of a robot clip."""
        if clip.qpos.shape[1] != self._width:
            raise LimmtError(f"clip {clip.name!r} has {clip.qpos.shape[1]} qpos columns; the corpus "
                             f"{self.corpus.path} stores {self._width}")
        return clip.qpos, {"name": clip.name, "source": clip.source, "split": clip.split, "file": clip.file,
                           "fps": clip.fps, "missing_joints": ",".join(clip.missing_joints)}

    def _human_row(self, motion: HumanMotion) -> tuple[np.ndarray, dict[str, Any]]:
        """The (T, 7·J) frames and the clip row (less clip_id, start and length) of a human motion, checked as
        ``limmt corpus validate`` would check it in the store."""
        skeleton, theirs = self.corpus.skeleton, motion.skeleton
        where = f"human motion {motion.name!r}"
        if (theirs.name, tuple(theirs.joints)) != (skeleton.name, skeleton.joints) or not np.array_equal(
                theirs.parents, skeleton.parents):
            raise LimmtError(f"{where} is on skeleton {theirs.name!r} ({len(theirs.joints)} joints); the corpus "
                             f"{self.corpus.path} holds skeleton {skeleton.name!r} ({len(skeleton.joints)} joints), "
                             f"and a clip must match its name, joints and parents")
        joints = len(skeleton.joints)
        positions = np.asarray(motion.positions, dtype=np.float32)
        rotations = np.asarray(motion.rotations, dtype=np.float32)
        length = positions.shape[0] if positions.ndim else 0
        if length == 0 or positions.shape != (length, joints, 3) or rotations.shape != (length, joints, 4):
            raise LimmtError(f"{where}: positions must be (T, {joints}, 3) and rotations (T, {joints}, 4) with T >= 1, "
                             f"got {positions.shape} and {rotations.shape}")
        if not (math.isfinite(motion.fps) and motion.fps > 0):
            raise LimmtError(f"{where}: fps must be positive, got {motion.fps}")
        frames = np.concatenate([positions, rotations], axis=2).reshape(length, HUMAN_JOINT_WIDTH * joints)
        if not np.isfinite(frames).all():
            raise LimmtError(f"{where} has non-finite positions or rotations")
        if np.any(np.abs(np.linalg.norm(rotations, axis=2) - 1.0) > NORM_TOLERANCE):
            raise LimmtError(f"{where} has non-unit rotation quaternions")
        betas = np.asarray(motion.betas, dtype=np.float64)
        if betas.ndim != 1 or betas.size > BETAS or not np.isfinite(betas).all():
            raise LimmtError(f"{where}: betas must be at most {BETAS} finite numbers, got shape {betas.shape}")
        height = math.nan if motion.height is None else float(motion.height)
        if not (math.isnan(height) or height > 0):
            raise LimmtError(f"{where}: height must be positive (or None when unknown), got {motion.height}")
        return frames, {"name": motion.name, "source": motion.source, "split": "train", "file": motion.file,
                        "fps": float(motion.fps), "missing_joints": "", "height": height, "gender": motion.gender,
                        "betas": np.pad(betas, (0, BETAS - betas.size))}

    def _write_frames(self, upto: int) -> None:
        """Write buffered frames up to absolute frame ``upto`` and commit the clips that now lie on disk."""
        frames = self.corpus.frames
        data = np.concatenate(self._buffer) if len(self._buffer) > 1 else self._buffer[0]
        count = upto - self._written
        if frames.shape[0] < upto:
            frames.resize((upto, self._width))
        frames[self._written : upto] = data[:count]
        self._written = upto
        self._buffer = [data[count:]] if count < data.shape[0] else []
        done = [row for row in self._rows if row["start"] + row["length"] <= upto]
        if done:
            self._commit_rows(done)
            self._rows = self._rows[len(done):]

    def _commit_rows(self, rows: list[dict[str, Any]]) -> None:
        """Write the clip rows of ``rows`` past the committed ones, then move the counts and stats over them."""
        root = self.corpus._root
        first = self.corpus.n_clips
        for name, (dtype, shape) in self._columns.items():
            array = for_writing(root[f"clips/{name}"])
            array.resize((first + len(rows), *shape))
            array[first:] = np.array([row[name] for row in rows], dtype=dtype)
        last = rows[-1]
        self.corpus._commit(n_clips=first + len(rows), n_frames=last["start"] + last["length"],
                            stats=add_to_stats(self.corpus.attrs["stats"], rows))

    def abort(self) -> None:
        """Drop every clip this writer added, committed or not, restoring the store as it was opened."""
        self._buffer, self._rows = [], []
        self._end = self._written = self._start_frames
        self.corpus._commit(n_clips=self._start_clips, n_frames=self._start_frames, stats=self._start_stats)
        self._truncate()
        self.added = 0

    def _truncate(self) -> None:
        """Cut arrays back to the committed counts, discarding anything an interrupted writer left past them."""
        root, corpus = self.corpus._root, self.corpus
        if corpus.frames.shape[0] != corpus.n_frames:
            corpus.frames.resize((corpus.n_frames, self._width))
        for name, (_, shape) in self._columns.items():
            if root[f"clips/{name}"].shape[0] != corpus.n_clips:
                root[f"clips/{name}"].resize((corpus.n_clips, *shape))

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        try:
            if self._buffer:
                self._write_frames(self._end)
            self._truncate()
            if self.added:
                details = dict(self._provenance or {})
                details.update(clips_added=self.added, frames_added=self.corpus.n_frames - self._start_frames)
                self.corpus._commit(provenance=[*self.corpus.provenance, provenance_record("append", details)])
        finally:
            self._open = False
            self.corpus._lock.release()

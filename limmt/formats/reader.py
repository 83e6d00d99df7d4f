"""Reading a corpus store: frames, the clip table, robot clips and human motions, derived columns and selections.

:class:`CorpusReading` is the reading half of :class:`~limmt.formats.corpus.Corpus`. Frames come straight from the
shard files through :mod:`limmt.formats.shards` when the store is local and laid out as this package writes it, else
through Zarr. Only what the committed counts cover is ever read: rows past ``n_clips`` / ``n_frames`` belong to an
unfinished write. Every read is checked (:mod:`limmt.formats.integrity`): damage raises a ``CorpusError`` naming the
file, never comes back as an array.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from concurrent.futures import ThreadPoolExecutor
from typing import Any

import numpy as np
import zarr

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.integrity import open_array, read_rows
from limmt.formats.layout import FRAMES_PER_SHARD, HUMAN_JOINT_WIDTH, MIRROR_COLUMNS, SEGMENT_COLUMNS, clip_columns
from limmt.formats.metadata import CorpusMetadata
from limmt.formats.shards import FrameReader
from limmt.human.motion import HumanMotion, Skeleton

LABELS = {"robot": ("name", "fps", "source", "split", "file", "missing_joints"),
          "human": ("name", "fps", "source", "file", "height", "gender")}
"""The scalar clip columns a read of each kind builds its motions from."""
LISTED = {"robot": ("clip_id", "name", "source", "fps", "length"),
          "human": ("clip_id", "name", "source", "fps", "length", "height", "gender")}
"""The clip columns :meth:`CorpusReading.scalar_columns` gives of each kind, before the derived ones."""


class CorpusReading(CorpusMetadata):
    """The reads of a corpus store. The state is bound by :class:`~limmt.formats.corpus.Corpus` (and re-bound by its
    ``refresh``); the caches here hold only committed rows and are dropped at every commit."""

    _root: zarr.Group
    _frames: zarr.Array  # the frames array of the store's kind (held: a lookup re-reads its metadata)
    _reader: FrameReader | None  # the fast shard reader, None where only Zarr can read the frames
    _columns: dict[str, np.ndarray]  # clips/ columns read so far, each (N,) or (N, D)
    _label_lists: dict[str, list[Any]] | None
    _skeleton: Skeleton | None

    @property
    def skeleton(self) -> Skeleton:
        """The skeleton of a human store's motion, with the rest offsets it was created with."""
        self._require_kind("human")
        if self._skeleton is None:
            attrs = self._attrs["skeleton"]
            self._skeleton = Skeleton(name=attrs["name"], joints=tuple(attrs["joints"]),
                                      parents=np.asarray(attrs["parents"], dtype=np.int64),
                                      offsets=np.asarray(attrs["offsets"], dtype=np.float64).reshape(-1, 3))
        return self._skeleton

    # ----------------------------------------------------------------------------------------------- clip table

    def clip_column(self, name: str) -> np.ndarray:
        """One ``clips/`` column, (N,), read once and cached."""
        columns = clip_columns(self.kind, segments=self.is_segments, mirrored=self.is_mirrored)
        if name not in columns:
            raise LimmtError(f"unknown clip column {name!r}; choose one of: {', '.join(columns)}")
        if name not in self._columns:
            self._columns[name] = self._read_array(f"clips/{name}", self.n_clips)
        return self._columns[name]

    def _read_array(self, path: str, rows: int | None = None) -> np.ndarray:
        """The first ``rows`` rows (all when None) of the array at ``path``, checked for damage."""
        array = open_array(self._root, path, self.path)
        return read_rows(array, 0, array.shape[0] if rows is None else rows, self.path)

    def index_of(self, clip: str | int) -> int:
        """The row index of a clip given by index, clip_id or name.

        A string of digits that is no clip's id or name is read as an index, so command lines can pass any of the
        three (and a clip named "3" stays reachable by name).
        """
        if isinstance(clip, str) and clip.lstrip("-").isdigit() and not any(
                np.any(self.clip_column(c) == clip) for c in ("clip_id", "name")):
            clip = int(clip)
        if isinstance(clip, (int, np.integer)):
            if not -self.n_clips <= clip < self.n_clips:
                raise LimmtError(f"{self.path}: clip index {clip} out of range (the corpus has {self.n_clips} clips)")
            return int(clip) % self.n_clips
        for column in ("clip_id", "name"):
            hits = np.flatnonzero(self.clip_column(column) == clip)
            if hits.size:
                return int(hits[0])
        raise LimmtError(f"{self.path}: no clip with id or name {clip!r}")

    def find_clip(self, name: str, file: str) -> int | None:
        """The index of the first clip named ``name`` from source file ``file``, or None when there is none: how the
        robot clip ``limmt retarget`` made of a human clip is found (it keeps the human clip's name and file)."""
        hits = np.flatnonzero((self.clip_column("name") == name) & (self.clip_column("file") == file))
        return int(hits[0]) if hits.size else None

    def scalar_columns(self, limit: int | None = None) -> dict[str, np.ndarray]:
        """Every per-clip scalar of the first ``limit`` clips (all when None), by column: the clip table's clip_id,
        name, source, fps and length (and a human store's height, m, NaN when unknown, and gender; a segment store's
        parent and parent_start; a mirror store's mirrored and parent), then each
        derived (N,) column, sorted by path (e.g. a scorer's score). Each is (n,), n = min(limit, N);
        (N, D) columns (embeddings) and columns covering fewer clips than the store are left out."""
        count = self.n_clips if limit is None else min(limit, self.n_clips)
        return {name: (self.read_column(name) if "/" in name else self.clip_column(name))[:count]
                for name in self.scalar_column_names()}

    def scalar_column_names(self) -> list[str]:
        """The columns :meth:`scalar_columns` gives, in its order: clip table columns bare, derived ones by path."""
        listed = dict.fromkeys((*LISTED[self.kind], *(SEGMENT_COLUMNS if self.is_segments else ()),
                                *(MIRROR_COLUMNS if self.is_mirrored else ())))
        return [*listed, *(column.path for column in self.columns()
                           if len(column.shape) == 1 and column.shape[0] == self.n_clips)]

    def _forget_columns(self) -> None:
        self._columns.clear()
        self._label_lists = None

    def _labels(self) -> dict[str, list[Any]]:
        """The label columns as Python lists, made once: building a clip then costs no numpy scalar conversions."""
        if self._label_lists is None:
            self._label_lists = {name: self.clip_column(name).tolist() for name in LABELS[self.kind]}
        return self._label_lists

    # ----------------------------------------------------------------------------------------------- frames

    @property
    def frames(self) -> zarr.Array:
        """The raw float32 frames array: (F', nq) qpos in a robot store, (F', 7·J) joints in a human one (see
        :mod:`limmt.formats.corpus`); rows past ``n_frames`` belong to no clip (an unfinished write)."""
        return self._frames

    def read_frames(self, lo: int, hi: int) -> np.ndarray:
        """(hi - lo, width) float32 frame rows ``lo`` to ``hi`` (straight from the shard files when the store is
        local)."""
        if not 0 <= lo <= hi <= self.n_frames:
            raise LimmtError(f"{self.path}: frames {lo}..{hi} are outside the corpus's {self.n_frames} frames")
        return self._reader.read(lo, hi) if self._reader is not None else read_rows(self._frames, lo, hi, self.path)

    def _frames_of(self, index: int) -> np.ndarray:
        """(T, width) the frames of clip ``index``."""
        start = int(self.clip_column("start")[index])
        return self.read_frames(start, start + int(self.clip_column("length")[index]))

    def _iter_frames(self, indices: Sequence[int] | np.ndarray | None,
                     block_frames: int) -> Iterator[tuple[int, np.ndarray]]:
        """(index, (T, width) frames) of each clip, all or ``indices`` in order: see :meth:`iter_clips`."""
        order = np.arange(self.n_clips) if indices is None else np.asarray(indices, dtype=np.int64)
        if order.size and (order.min() < 0 or order.max() >= self.n_clips):
            raise LimmtError(f"{self.path}: clip index out of range (the corpus has {self.n_clips} clips)")
        starts = self.clip_column("start")[order].tolist()
        lengths = self.clip_column("length")[order].tolist()
        ends = [start + length for start, length in zip(starts, lengths)]
        blocks = []  # (first, past-the-last) positions in `order` of the clips that one read serves
        i = 0
        while i < len(starts):
            lo, j = starts[i], i + 1
            while j < len(starts) and starts[j] >= lo and ends[j] - lo <= block_frames:
                j += 1
            blocks.append((i, j))
            i = j
        order_list = order.tolist()

        def read(block: tuple[int, int]) -> tuple[int, np.ndarray]:
            first, last = block
            lo = starts[first]
            return lo, self.read_frames(lo, max(ends[first:last]))

        with ThreadPoolExecutor(max_workers=1, thread_name_prefix="limmt-prefetch") as prefetch:
            pending = prefetch.submit(read, blocks[0]) if blocks else None
            for number, (first, last) in enumerate(blocks):
                lo, frames = pending.result()
                pending = prefetch.submit(read, blocks[number + 1]) if number + 1 < len(blocks) else None
                for k in range(first, last):
                    yield order_list[k], frames[starts[k] - lo : ends[k] - lo]

    # ----------------------------------------------------------------------------------------------- robot clips

    def _clip_at(self, index: int, qpos: np.ndarray) -> Clip:
        labels = self._labels()
        missing = labels["missing_joints"][index]
        return Clip.stored(labels["name"][index], labels["fps"][index], qpos, labels["source"][index],
                           labels["split"][index], labels["file"][index],
                           tuple(missing.split(",")) if missing else ())

    def read_clip(self, clip: str | int) -> Clip:
        """One robot clip, by index, clip_id or name."""
        self._require_kind("robot")
        index = self.index_of(clip)
        return self._clip_at(index, self._frames_of(index))

    def read_clips(self, indices: Sequence[int] | np.ndarray) -> list[Clip]:
        """Many robot clips by index, in the order given; neighbouring clips are fetched in one read."""
        return list(self.iter_clips(indices))

    def iter_clips(self, indices: Sequence[int] | np.ndarray | None = None,
                   block_frames: int = FRAMES_PER_SHARD) -> Iterator[Clip]:
        """Yield robot clips (all, or ``indices`` in the order given), reading frames in blocks of about
        ``block_frames``.

        Clips whose frames lie close together are served from one read, so a full pass decodes each chunk once; the
        next block is read in the background while the clips of the current one are handed out.
        """
        self._require_kind("robot")
        clip_at = self._clip_at
        return (clip_at(index, frames) for index, frames in self._iter_frames(indices, block_frames))

    # ----------------------------------------------------------------------------------------------- human motion

    def _human_at(self, index: int, frames: np.ndarray) -> HumanMotion:
        labels = self._labels()
        joints = frames.reshape(frames.shape[0], -1, HUMAN_JOINT_WIDTH)
        height = labels["height"][index]
        return HumanMotion(skeleton=self.skeleton, positions=np.ascontiguousarray(joints[..., :3]),
                           rotations=np.ascontiguousarray(joints[..., 3:]), fps=labels["fps"][index],
                           name=labels["name"][index], source=labels["source"][index], file=labels["file"][index],
                           height=None if math.isnan(height) else height,
                           betas=self.clip_column("betas")[index].copy(), gender=labels["gender"][index])

    def read_human(self, clip: str | int) -> HumanMotion:
        """One clip of a human store, by index, clip_id or name: positions (T, J, 3) and rotations (T, J, 4) as
        float32, ``height`` None where unknown, ``betas`` all 16 stored (zero-padded)."""
        self._require_kind("human")
        index = self.index_of(clip)
        return self._human_at(index, self._frames_of(index))

    def iter_human(self, indices: Sequence[int] | np.ndarray | None = None,
                   block_frames: int = FRAMES_PER_SHARD) -> Iterator[HumanMotion]:
        """Yield the clips of a human store (all, or ``indices`` in the order given) as :meth:`read_human` gives
        them, reading frames as :meth:`iter_clips` does."""
        self._require_kind("human")
        human_at = self._human_at
        return (human_at(index, frames) for index, frames in self._iter_frames(indices, block_frames))

    # ----------------------------------------------------------------------------------------------- derived arrays

    def read_column(self, path: str) -> np.ndarray:
        """A derived column, (N,) or (N, D)."""
        if path not in self._attrs["columns"]:
            choices = ", ".join(sorted(self._attrs["columns"])) or "(none)"
            raise LimmtError(f"{self.path} has no column {path!r}; columns: {choices}")
        return self._read_array(path)

    def read_clip_column(self, path: str, hint: str) -> np.ndarray:
        """A derived column that covers every clip, (N,) or (N, D); an error ending in ``hint`` (what to run) when the
        store lacks it or holds it for fewer clips (clips were added since it was written)."""
        if path not in self._attrs["columns"]:
            raise LimmtError(f"{self.path} has no {path} column; {hint}")
        values = self._read_array(path)
        if values.shape[0] != self.n_clips:
            raise LimmtError(f"{self.path}: {path} covers {values.shape[0]} of {self.n_clips} clips; {hint}")
        return values

    def read_selection(self, name: str) -> np.ndarray:
        """The sorted clip indices of a selection."""
        if name not in self._attrs["selections"]:
            choices = ", ".join(sorted(self._attrs["selections"])) or "(none)"
            raise LimmtError(f"{self.path} has no selection {name!r}; selections: {choices}")
        return self._read_array(f"selections/{name}")

"""The limmt corpus: one Zarr v3 store per corpus, every clip's frames back to back.

A store holds one kind of motion: ``robot`` clips (MuJoCo qpos of one robot), or ``human`` motion before
retargeting (global joint poses on one named skeleton, as the human readers give it). Layout (format 1.1)::

    zarr.json              attrs: format, format_version, kind, n_clips, n_frames, stats {duration_s, fps, sources},
                           columns {path: ...}, selections {name: ...}, provenance [...], and
                             robot:  robot {name, joint_names}
                             human:  skeleton {name, joints (J,), parents (J,), offsets (J, 3) m}
    frames/qpos            robot: (F, 7 + ndof) float32: root x,y,z (m), root quaternion w,x,y,z, joint angles (rad)
    frames/joints          human: (F, 7·J) float32: per joint, in skeleton order, its global position x,y,z (m, z up)
                           then its global orientation w,x,y,z
                           (either one chunked along frames only, sharded, Blosc-LZ4 with byte shuffle)
    clips/<column>         (N,) one row per clip: clip_id, name, source, split, file, fps, start, length,
                           missing_joints ("" in a human store)
    clips/height           human: (N,) float64 the subject's standing height, m; NaN when unknown
    clips/gender           human: (N,) male, female, neutral or ""
    clips/betas            human: (N, 16) float64 SMPL-family shape coefficients, zero-padded to 16 (all zero for
                           a subject without any); read back as all 16
    <group>/.../<name>     derived per-clip columns, (N,) or (N, D), e.g. scores/physics/s_phy, embeddings/pae
    selections/<name>      sorted clip indices

A human clip's fps is its source's. Its clip_id hashes its fps and stored frames, as a robot clip's does. Every clip of
a human store has the skeleton's joints and parents; the rest offsets are the skeleton's the store was created with,
and a subject's own proportions live in its positions and betas. Robot operations (robot clips, replay, scoring,
export) refuse a human store, naming ``limmt retarget``.

``n_clips`` and ``n_frames`` in the root attributes are the commit point: a writer first writes frames and clip rows
past the committed end, then moves the counts (with ``stats``, in the same atomic rewrite of the root ``zarr.json``).
A reader trusts only the counts, so an interrupted writer leaves the store exactly as its last commit left it. Derived
arrays likewise count once the root index (``columns``, ``selections``) lists them.
"""

from __future__ import annotations

import math
import time
import warnings
from collections.abc import Iterable, Iterator, Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path
from types import TracebackType
from typing import Any

import numpy as np
import zarr
from zarr.codecs import BloscCodec

import limmt
from limmt.errors import CorpusError, LimmtError
from limmt.formats.clip import Clip, motion_id
from limmt.formats.lock import WriterLock
from limmt.formats.metadata import (
    FORMAT,
    FORMAT_VERSION,
    add_to_stats,
    check_format,
    empty_stats,
    read_root_attrs,
    summarize,
)
from limmt.formats.producer import Producer
from limmt.formats.shards import frame_reader
from limmt.quaternion import NORM_TOLERANCE
from limmt.retarget.human import HumanMotion, Skeleton
from limmt.robot import RobotSpec, load_robot

FRAME_CHUNK = 8192
"""Frames per compressed chunk: the unit a read decodes (1.2 MB of G1 qpos)."""
FRAMES_PER_SHARD = FRAME_CHUNK * 64
"""Frames per shard file: the unit of storage, so a million clips are a few thousand files."""
CLIP_CHUNK = 65536
"""Rows per chunk of the per-clip columns."""

STRING = np.dtypes.StringDType()
CLIP_COLUMNS: dict[str, Any] = {
    "clip_id": STRING,
    "name": STRING,
    "source": STRING,
    "split": STRING,
    "file": STRING,
    "fps": np.float64,
    "start": np.int64,
    "length": np.int64,
    "missing_joints": STRING,
}
"""The columns of ``clips/`` in every store, each (N,)."""

BETAS = 16
"""Shape coefficients kept per human clip: SMPL-X's 16 as AMASS and PHUMA give them (SMPL's 10 are zero-padded)."""
HUMAN_COLUMNS: dict[str, tuple[Any, tuple[int, ...]]] = {
    "height": (np.float64, ()),
    "gender": (STRING, ()),
    "betas": (np.float64, (BETAS,)),
}
"""The further ``clips/`` columns of a human store: name -> (dtype, shape of one row)."""

FRAME_ARRAYS = {"robot": "frames/qpos", "human": "frames/joints"}
"""The frames array of each kind of store."""
HUMAN_JOINT_WIDTH = 7
"""Columns per joint in ``frames/joints``: position x,y,z then quaternion w,x,y,z."""
_LABELS = {"robot": ("name", "fps", "source", "split", "file", "missing_joints"),
           "human": ("name", "fps", "source", "file", "height", "gender")}
"""The scalar clip columns a read of each kind builds its motions from."""


def clip_columns(kind: str) -> dict[str, tuple[Any, tuple[int, ...]]]:
    """The ``clips/`` columns of a store of ``kind``: name -> (dtype, shape of one row)."""
    columns = {name: (dtype, ()) for name, dtype in CLIP_COLUMNS.items()}
    return {**columns, **HUMAN_COLUMNS} if kind == "human" else columns

# LZ4 rather than zstd: on real G1 motion (the LaFAN1 retargets; float32 with noisy low mantissa bits) zstd stored
# 86.3 % of the raw bytes against LZ4's 87.7 %, but decoded 8x slower, costing each random clip read ~0.8 ms and a
# full read ~20 % of its throughput.
_CODEC = BloscCodec(cname="lz4", clevel=5, shuffle="shuffle")


@dataclass(frozen=True)
class ColumnInfo:
    """A derived per-clip column: its path in the store, shape, dtype and producer attributes."""

    path: str
    shape: tuple[int, ...]
    dtype: str
    producer: dict[str, Any]


@dataclass(frozen=True)
class SelectionInfo:
    """A named selection: how many clips it holds and who made it."""

    name: str
    size: int
    producer: dict[str, Any]


class Corpus:
    """A corpus store on disk. Open with :meth:`open` or :meth:`create`; write clips through :meth:`writer`."""

    def __init__(self, path: Path, root: zarr.Group) -> None:
        self.path = path
        self._lock = WriterLock(path)
        self._columns: dict[str, np.ndarray] = {}
        self._bind(root)

    def _bind(self, root: zarr.Group) -> None:
        self._root = root
        self._attrs: dict[str, Any] = dict(root.attrs)
        # Held, not looked up per read: each lookup re-reads the array's metadata from the store.
        self._frames: zarr.Array = root[FRAME_ARRAYS[self.kind]]
        self._reader = frame_reader(self._frames)
        self._skeleton: Skeleton | None = None
        self._forget_columns()

    # ----------------------------------------------------------------------------------------------- opening

    @classmethod
    def create(cls, path: str | Path, robot: RobotSpec, *, provenance: dict[str, Any] | None = None) -> Corpus:
        """Create an empty robot corpus at ``path``, which must not exist yet."""
        return cls._create(path, "robot", robot.nq, {"name": robot.name, "joint_names": list(robot.joint_names)},
                           provenance)

    @classmethod
    def create_human(cls, path: str | Path, skeleton: Skeleton, *,
                     provenance: dict[str, Any] | None = None) -> Corpus:
        """Create an empty human corpus at ``path`` (which must not exist yet) for motion on ``skeleton``.

        Raises:
            LimmtError: for a malformed skeleton (see :func:`skeleton_problems`).
        """
        attrs = {"name": skeleton.name, "joints": list(skeleton.joints),
                 "parents": np.asarray(skeleton.parents).tolist(), "offsets": np.asarray(skeleton.offsets).tolist()}
        problems = skeleton_problems(attrs)
        if problems:
            raise LimmtError(f"cannot create {path}: {'; '.join(problems)}")
        return cls._create(path, "human", HUMAN_JOINT_WIDTH * len(skeleton.joints), attrs, provenance)

    @classmethod
    def _create(cls, path: str | Path, kind: str, width: int, subject: dict[str, Any],
                provenance: dict[str, Any] | None) -> Corpus:
        """An empty store of ``kind`` with frames ``width`` columns wide; ``subject`` is its ``robot`` or
        ``skeleton`` attribute."""
        path = Path(path)
        if path.exists():
            raise CorpusError(f"{path} already exists; open it to append, or choose a new path")
        with WriterLock(path):
            root = zarr.open_group(path, mode="w-", zarr_format=3)
            root.create_array(
                FRAME_ARRAYS[kind], shape=(0, width), dtype=np.float32, chunks=(FRAME_CHUNK, width),
                shards=(FRAMES_PER_SHARD, width), compressors=_CODEC,
            )
            for name, (dtype, row) in clip_columns(kind).items():
                _create_column(root, f"clips/{name}", (0, *row), dtype)
            root.attrs.put({
                "format": FORMAT,
                "format_version": FORMAT_VERSION,
                "kind": kind,
                "skeleton" if kind == "human" else "robot": subject,
                "n_clips": 0,
                "n_frames": 0,
                "stats": empty_stats(),
                "columns": {},
                "selections": {},
                "provenance": [_provenance_record("create", provenance)],
            })
        return cls(path, root)

    @classmethod
    def open(cls, path: str | Path, *, writable: bool = False) -> Corpus:
        """Open an existing store, checking that it is a limmt corpus this version can read."""
        path = Path(path)
        read_root_attrs(path)  # a clear error for a missing store, another format or version, before Zarr's own
        try:
            root = zarr.open_group(path, mode="r+" if writable else "r", zarr_format=3)
        except (ValueError, OSError, KeyError) as error:
            raise CorpusError(f"{path}: cannot open the Zarr store: {error}") from error
        check_format(path, dict(root.attrs))
        return cls(path, root)

    @classmethod
    def create_view(cls, path: str | Path, base: Corpus, *, provenance: dict[str, Any] | None = None) -> Corpus:
        """A new store at ``path`` that shares ``base``'s frames and clip rows (links, not copies) and starts with
        copies of its derived columns but no selections: what each run of a sweep writes its own columns into.

        A view takes no clips (its frames are ``base``'s); ``view_of`` in its attributes names ``base``.
        """
        path = Path(path)
        if path.exists():
            raise CorpusError(f"{path} already exists; remove it to make a new view of {base.path}")
        path.mkdir(parents=True)
        for group in ("frames", "clips"):
            (path / group).symlink_to((Path(base.path) / group).resolve(), target_is_directory=True)
        attrs = {**base.attrs, "columns": {}, "selections": {}, "view_of": str(Path(base.path).resolve()),
                 "provenance": [*base.provenance, _provenance_record("view", {"of": str(base.path),
                                                                              **(provenance or {})})]}
        root = zarr.open_group(path, mode="a", zarr_format=3)
        root.attrs.put(attrs)
        view = cls(path, root)
        by_producer: dict[str, tuple[Producer, dict[str, np.ndarray]]] = {}
        for info in base.columns():
            producer = Producer(**{key: info.producer[key] for key in ("name", "version", "config")})
            by_producer.setdefault(producer.config_hash + producer.name, (producer, {}))[1][info.path] = (
                base.read_column(info.path))
        for producer, columns in by_producer.values():
            view.write_columns(columns, producer)
        return view

    @classmethod
    def open_or_create(cls, path: str | Path, robot: RobotSpec, **kwargs: Any) -> Corpus:
        """Open ``path`` for writing if it exists (checking it is for ``robot``), else create it."""
        if Path(path).exists():
            corpus = cls.open(path, writable=True)
            if tuple(corpus.joint_names) != robot.joint_names:
                raise CorpusError(f"{path} holds clips of robot {corpus.robot_name!r} with other joints than "
                                  f"{robot.name!r}")
            return corpus
        return cls.create(path, robot, **kwargs)

    # ----------------------------------------------------------------------------------------------- metadata

    def refresh(self) -> None:
        """Re-read the root attributes and forget cached columns (another writer may have committed)."""
        self._bind(zarr.open_group(self.path, mode="r+" if not self._root.read_only else "r", zarr_format=3))

    @property
    def attrs(self) -> dict[str, Any]:
        return self._attrs

    @property
    def format_version(self) -> str:
        return str(self._attrs["format_version"])

    @property
    def kind(self) -> str:
        """``robot`` or ``human``: what the store's frames hold."""
        return str(self._attrs["kind"])

    def _require_kind(self, kind: str) -> None:
        if self.kind == kind:
            return
        if self.kind == "human":
            raise CorpusError(f"{self.path} holds human motion ({self._attrs['skeleton']['name']} skeleton), not "
                              f"robot clips; retarget it to a robot store with `limmt retarget` first")
        raise CorpusError(f"{self.path} holds robot clips ({self.robot_name}), not human motion")

    @property
    def robot_name(self) -> str:
        self._require_kind("robot")
        return str(self._attrs["robot"]["name"])

    @property
    def joint_names(self) -> list[str]:
        """The robot's joint names in qpos order (a robot store's)."""
        self._require_kind("robot")
        return list(self._attrs["robot"]["joint_names"])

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

    @property
    def robot(self) -> RobotSpec:
        """The installed robot spec this corpus was written for."""
        robot = load_robot(self.robot_name)
        if robot.joint_names != tuple(self.joint_names):
            raise CorpusError(f"{self.path}: its joint names differ from the installed {self.robot_name} spec")
        return robot

    @property
    def n_clips(self) -> int:
        return int(self._attrs["n_clips"])

    @property
    def n_frames(self) -> int:
        return int(self._attrs["n_frames"])

    @property
    def provenance(self) -> list[dict[str, Any]]:
        return list(self._attrs.get("provenance", []))

    def __len__(self) -> int:
        return self.n_clips

    def __repr__(self) -> str:
        return f"Corpus({str(self.path)!r}, clips={self.n_clips}, frames={self.n_frames})"

    def clip_column(self, name: str) -> np.ndarray:
        """One ``clips/`` column, (N,), read once and cached."""
        columns = clip_columns(self.kind)
        if name not in columns:
            raise LimmtError(f"unknown clip column {name!r}; choose one of: {', '.join(columns)}")
        if name not in self._columns:
            self._columns[name] = self._root[f"clips/{name}"][: self.n_clips]
        return self._columns[name]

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

    # ----------------------------------------------------------------------------------------------- reading

    @property
    def frames(self) -> zarr.Array:
        """The raw float32 frames array: (F', nq) qpos in a robot store, (F', 7·J) joints in a human one (see the
        module docstring); rows past ``n_frames`` belong to no clip (an unfinished write)."""
        return self._frames

    def read_frames(self, lo: int, hi: int) -> np.ndarray:
        """(hi - lo, width) float32 frame rows ``lo`` to ``hi`` (straight from the shard files when the store is
        local)."""
        if not 0 <= lo <= hi <= self.n_frames:
            raise LimmtError(f"{self.path}: frames {lo}..{hi} are outside the corpus's {self.n_frames} frames")
        return self._reader.read(lo, hi) if self._reader is not None else self._frames[lo:hi]

    def _forget_columns(self) -> None:
        self._columns.clear()
        self._label_lists = None

    def _labels(self) -> dict[str, list[Any]]:
        """The label columns as Python lists, made once: building a clip then costs no numpy scalar conversions."""
        if self._label_lists is None:
            self._label_lists = {name: self.clip_column(name).tolist() for name in _LABELS[self.kind]}
        return self._label_lists

    def _clip_at(self, index: int, qpos: np.ndarray) -> Clip:
        labels = self._labels()
        missing = labels["missing_joints"][index]
        return Clip.stored(labels["name"][index], labels["fps"][index], qpos, labels["source"][index],
                           labels["split"][index], labels["file"][index],
                           tuple(missing.split(",")) if missing else ())

    def _human_at(self, index: int, frames: np.ndarray) -> HumanMotion:
        labels = self._labels()
        joints = frames.reshape(frames.shape[0], -1, HUMAN_JOINT_WIDTH)
        height = labels["height"][index]
        return HumanMotion(skeleton=self.skeleton, positions=np.ascontiguousarray(joints[..., :3]),
                           rotations=np.ascontiguousarray(joints[..., 3:]), fps=labels["fps"][index],
                           name=labels["name"][index], source=labels["source"][index], file=labels["file"][index],
                           height=None if math.isnan(height) else height,
                           betas=self.clip_column("betas")[index].copy(), gender=labels["gender"][index])

    def _frames_of(self, index: int) -> np.ndarray:
        start = int(self.clip_column("start")[index])
        return self.read_frames(start, start + int(self.clip_column("length")[index]))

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

    # ----------------------------------------------------------------------------------------------- writing

    def writer(self, *, provenance: dict[str, Any] | None = None) -> CorpusWriter:
        """A writer that appends clips; holds the store's lock until closed. Use as a context manager."""
        self._require_writable()
        if "view_of" in self._attrs:
            raise CorpusError(f"{self.path} is a view of {self._attrs['view_of']} and shares its frames; add clips to "
                              f"that store instead")
        return CorpusWriter(self, provenance)

    def hold(self) -> WriterLock:
        """The store's writer lock, for a run that writes several columns and must not see clips appended meanwhile:
        ``with corpus.hold(): ...`` (re-entrant, so the writes inside take it again freely)."""
        self._require_writable()
        return self._lock

    def _require_writable(self) -> None:
        if self._root.read_only:
            raise CorpusError(f"{self.path} was opened read-only; open it with writable=True to change it")

    def _commit(self, **attrs: Any) -> None:
        self._root.attrs.update(attrs)
        self._attrs.update(attrs)
        self._forget_columns()

    def add_provenance(self, action: str, details: dict[str, Any] | None = None) -> None:
        """Append a record (action, limmt version, time, details) to the store's provenance list."""
        self._require_writable()
        with self._lock:
            self.refresh()
            self._commit(provenance=[*self.provenance, _provenance_record(action, details)])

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
            _check_column_path(path)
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
                array = _create_column(self._root, path, values.shape, values.dtype, overwrite=True,
                                       attributes={"producer": stamp})
                array[...] = values
                entries[path] = {"shape": list(values.shape), "dtype": str(array.dtype), "producer": stamp}
            self._index("columns", entries)

    def read_column(self, path: str) -> np.ndarray:
        """A derived column, (N,) or (N, D)."""
        if path not in self._attrs["columns"]:
            choices = ", ".join(sorted(self._attrs["columns"])) or "(none)"
            raise LimmtError(f"{self.path} has no column {path!r}; columns: {choices}")
        return self._root[path][...]

    def columns(self) -> list[ColumnInfo]:
        """Every derived per-clip column, sorted by path."""
        return [ColumnInfo(path, tuple(info["shape"]), info["dtype"], info["producer"])
                for path, info in sorted(self._attrs["columns"].items())]

    def write_selection(self, name: str, indices: Iterable[int], producer: Producer) -> None:
        """Store a named selection of clips (replacing one of the same name); kept sorted and unique."""
        self._require_writable()
        _check_selection_name(name)
        chosen = np.unique(np.asarray(list(indices), dtype=np.int64))
        if chosen.size and (chosen[0] < 0 or chosen[-1] >= self.n_clips):
            raise LimmtError(f"selection {name!r}: clip indices must lie in [0, {self.n_clips}), "
                             f"got {chosen[0]}..{chosen[-1]}")
        with self._lock:
            array = _create_column(self._root, f"selections/{name}", chosen.shape, np.int64, overwrite=True,
                                   attributes={"producer": producer.model_dump()})
            array[...] = chosen
            self._index("selections", {name: {"size": int(chosen.size), "producer": producer.model_dump()}})

    def _index(self, kind: str, entries: dict[str, dict[str, Any]]) -> None:
        """Record derived arrays in the root attributes (after the arrays themselves are written: the commit
        point)."""
        self.refresh()
        self._commit(**{kind: {**self._attrs[kind], **entries}})

    def read_selection(self, name: str) -> np.ndarray:
        """The sorted clip indices of a selection."""
        if name not in self._attrs["selections"]:
            choices = ", ".join(sorted(self._attrs["selections"])) or "(none)"
            raise LimmtError(f"{self.path} has no selection {name!r}; selections: {choices}")
        return self._root[f"selections/{name}"][...]

    def selections(self) -> list[SelectionInfo]:
        """Every named selection, sorted by name."""
        return [SelectionInfo(name, info["size"], info["producer"])
                for name, info in sorted(self._attrs["selections"].items())]

    # ----------------------------------------------------------------------------------------------- summary

    def summary(self) -> dict[str, Any]:
        """What ``limmt corpus info`` shows, from the root attributes alone (see ``limmt.formats.metadata``)."""
        return summarize(self.path, self._attrs)


class CorpusWriter:
    """Appends clips to a corpus in shard-sized writes, committing after each; see the module docstring. A robot
    store takes :class:`Clip` objects, a human store :class:`HumanMotion` ones.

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
            self._columns = clip_columns(self._kind)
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

    def append(self, motion: Clip | HumanMotion, *, split: str | None = None) -> bool:
        """Append a robot clip to a robot store, or a human motion to a human store; returns ``False`` (and stores
        nothing) when the store already holds the same motion.

        Args:
            split: the split label to store; None: the clip's own ``split``, or ``train`` for a HumanMotion (which
                carries none).

        Raises:
            CorpusError: for a motion of the other kind than the store's.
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
        frames, row = self._human_row(motion) if isinstance(motion, HumanMotion) else self._robot_row(motion)
        clip_id = motion_id(row["fps"], frames)
        if clip_id in self._known_ids:
            self.skipped += 1
            return False
        self._known_ids.add(clip_id)
        row.update(clip_id=clip_id, start=self._end, length=frames.shape[0])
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
        root = self.corpus._root
        first = self.corpus.n_clips
        for name, (dtype, shape) in self._columns.items():
            array = root[f"clips/{name}"]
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
                self.corpus._commit(provenance=[*self.corpus.provenance, _provenance_record("append", details)])
        finally:
            self._open = False
            self.corpus._lock.release()


# --------------------------------------------------------------------------------------------------- helpers


def _create_column(root: zarr.Group, path: str, shape: tuple[int, ...], dtype: Any, overwrite: bool = False,
                   attributes: dict[str, Any] | None = None) -> zarr.Array:
    chunks = (CLIP_CHUNK, *shape[1:])
    is_string = np.dtype(dtype).kind == "T"
    with warnings.catch_warnings():
        # Variable-length strings are not yet in the Zarr v3 core spec; zarr-python reads and writes them fine.
        warnings.filterwarnings("ignore", message=".*not part of the Zarr format 3 specification.*")
        return root.create_array(
            path, shape=shape, dtype=str if is_string else dtype, chunks=chunks, overwrite=overwrite,
            compressors=None if is_string else _CODEC, attributes=attributes,
        )


def skeleton_problems(skeleton: Mapping[str, Any]) -> list[str]:
    """What is wrong with a skeleton in its stored form (``{name, joints, parents, offsets}``, JSON lists), one
    sentence each; empty when it is sound: unique joint names, one parent index per joint with the root (joint 0) at
    -1 and each parent before its child, and one finite (x, y, z) offset per joint."""
    name, joints = skeleton.get("name"), list(skeleton.get("joints", []))
    parents, offsets = list(skeleton.get("parents", [])), np.asarray(skeleton.get("offsets", []), dtype=np.float64)
    where = f"skeleton {name!r}"
    if not joints:
        return [f"{where} has no joints"]
    problems = []
    if len(set(joints)) != len(joints):
        problems.append(f"{where} names a joint twice")
    if len(parents) != len(joints) or offsets.shape != (len(joints), 3):
        problems.append(f"{where} has {len(joints)} joints but {len(parents)} parents and offsets of shape "
                        f"{offsets.shape} (expected ({len(joints)}, 3))")
    elif parents[0] != -1 or any(not 0 <= parent < i for i, parent in enumerate(parents[1:], start=1)):
        problems.append(f"{where}: the root (joint 0) must have parent -1 and every other joint a parent before it")
    elif not np.isfinite(offsets).all():
        problems.append(f"{where} has non-finite offsets")
    return problems


def _is_name(part: str) -> bool:
    """A path part of a derived array: letters, digits and _-.= only."""
    return bool(part) and all(ch.isalnum() or ch in "_-.=" for ch in part)


def _check_column_path(path: str) -> None:
    parts = path.split("/")
    if len(parts) < 2 or not all(map(_is_name, parts)):
        raise LimmtError(f"column path {path!r} must be group/name (letters, digits, _-.=), e.g. scores/physics/s_phy")
    if parts[0] in ("frames", "clips", "selections"):
        raise LimmtError(f"column path {path!r}: frames/, clips/ and selections/ belong to the corpus itself")


def _check_selection_name(name: str) -> None:
    if not _is_name(name):
        raise LimmtError(f"selection name {name!r} must be letters, digits and _-.= only")


def _provenance_record(action: str, details: dict[str, Any] | None) -> dict[str, Any]:
    return {"action": action, "limmt": limmt.__version__, "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            **(details or {})}

"""The limmt corpus: one Zarr v3 store per corpus, every clip's frames back to back.

A store holds one kind of motion: ``robot`` clips (MuJoCo qpos of one robot), or ``human`` motion before
retargeting (global joint poses on one named skeleton, as the human readers give it). Layout (format 1.2)::

    zarr.json              attrs: format, format_version, kind, store_id, n_clips, n_frames, stats {duration_s, fps,
                           sources}, columns {path: ...}, selections {name: ...}, provenance [...], and
                             robot:  robot {name, joint_names}
                             human:  skeleton {name, joints (J,), parents (J,), offsets (J, 3) m}
    frames/qpos            robot: (F, 7 + ndof) float32: root x,y,z (m), root quaternion w,x,y,z, joint angles (rad)
    frames/joints          human: (F, 7·J) float32: per joint, in skeleton order, its global position x,y,z (m, z up)
                           then its global orientation w,x,y,z
                           (either one chunked along frames only, sharded, Blosc-LZ4 with byte shuffle; every
                           chunk of every array ends in a crc32c checksum, and every chunk is stored)
    clips/<column>         (N,) one row per clip: clip_id, name, source, split, file, fps, start, length,
                           missing_joints ("" in a human store)
    clips/height           human: (N,) float64 the subject's standing height, m; NaN when unknown
    clips/gender           human: (N,) male, female, neutral or ""
    clips/betas            human: (N, 16) float64 SMPL-family shape coefficients, zero-padded to 16 (all zero for
                           a subject without any); read back as all 16
    clips/parent, clips/parent_start   a segment store (attrs segments_of, view_of): the parent clip's clip_id and the
                           segment's first frame in it; frames/ is a link to the parent store's
    clips/mirrored, clips/parent       a mirror store (attrs mirror_of): whether the clip is a mirrored copy, and the
                           clip_id of its original (an original's own)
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

This module is the facade users import: :class:`Corpus` opens and creates stores, and takes its reads from
:mod:`limmt.formats.reader`, its writes from :mod:`limmt.formats.writer` (with :class:`CorpusWriter`), and what the
root attributes answer alone from :mod:`limmt.formats.metadata`; :mod:`limmt.formats.layout` holds the arrays'
dtypes, chunking and codec. The names those modules export that callers used from here are re-exported.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import zarr

from limmt.errors import CorpusError, LimmtError
from limmt.formats.integrity import open_array
from limmt.formats.layout import (
    BETAS,
    CLIP_CHUNK,
    CLIP_COLUMNS,
    FRAME_ARRAYS,
    FRAME_CHUNK,
    FRAMES_PER_SHARD,
    HUMAN_COLUMNS,
    HUMAN_JOINT_WIDTH,
    STRING,
    clip_columns,
    create_column,
    create_store,
    for_writing,
    skeleton_problems,
)
from limmt.formats.lock import WriterLock
from limmt.formats.metadata import (
    ColumnInfo,
    SelectionInfo,
    check_format,
    new_store_id,
    provenance_record,
    read_root_attrs,
)
from limmt.formats.producer import Producer
from limmt.formats.shards import frame_reader
from limmt.formats.writer import CorpusWriter, CorpusWriting
from limmt.human.motion import Skeleton
from limmt.robot.spec import RobotSpec, load_robot

__all__ = [
    "BETAS",
    "CLIP_CHUNK",
    "CLIP_COLUMNS",
    "FRAME_ARRAYS",
    "FRAME_CHUNK",
    "FRAMES_PER_SHARD",
    "HUMAN_COLUMNS",
    "HUMAN_JOINT_WIDTH",
    "STRING",
    "ColumnInfo",
    "Corpus",
    "CorpusWriter",
    "SelectionInfo",
    "clip_columns",
    "skeleton_problems",
]


class Corpus(CorpusWriting):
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
        self._frames: zarr.Array = for_writing(open_array(root, FRAME_ARRAYS[self.kind], self.path))
        self._reader = frame_reader(self._frames, self.path)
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
        return cls(path, create_store(path, kind, width, subject, provenance))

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
        """A new store at ``path`` that shares ``base``'s frames (a link, not a copy), has a copy of its clip table
        and starts with copies of its derived columns but no selections: what each run of a sweep writes its own
        columns into. The clip table is its own (a few bytes a clip) so that a run can hold out its own test split.

        A view takes no clips (its frames are ``base``'s); ``view_of`` in its attributes names ``base``.
        """
        path = Path(path)
        if path.exists():
            raise CorpusError(f"{path} already exists; remove it to make a new view of {base.path}")
        path.mkdir(parents=True)
        (path / "frames").symlink_to((Path(base.path) / "frames").resolve(), target_is_directory=True)
        root = zarr.open_group(path, mode="a", zarr_format=3)
        for name in clip_columns(base.kind, segments=base.is_segments, mirrored=base.is_mirrored):
            rows = base.clip_column(name)
            create_column(root, f"clips/{name}", rows.shape, rows.dtype)[...] = rows
        attrs = {**base.attrs, "store_id": new_store_id(), "columns": {}, "selections": {},
                 "view_of": str(Path(base.path).resolve()),
                 "provenance": [*base.provenance, provenance_record("view", {"of": str(base.path),
                                                                             **(provenance or {})})]}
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

    def refresh(self) -> None:
        """Re-read the root attributes and forget cached columns (another writer may have committed)."""
        self._bind(zarr.open_group(self.path, mode="r+" if not self._root.read_only else "r", zarr_format=3))

    # ----------------------------------------------------------------------------------------------- subject

    @property
    def robot(self) -> RobotSpec:
        """The installed robot spec this corpus was written for."""
        robot = load_robot(self.robot_name)
        if robot.joint_names != tuple(self.joint_names):
            raise CorpusError(f"{self.path}: its joint names differ from the installed {self.robot_name} spec")
        return robot

    def __len__(self) -> int:
        return self.n_clips

    def __repr__(self) -> str:
        return f"Corpus({str(self.path)!r}, clips={self.n_clips}, frames={self.n_frames})"

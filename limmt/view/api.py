"""The data answers of ``limmt view``: what the page asks the server for, answered from one open corpus store.

Each answer is plain data (JSON-ready dicts, or the bytes of a clip's frames); :mod:`limmt.view.server` turns the
requests into calls here and the answers and errors into HTTP. The table's rows come from
:func:`limmt.formats.listing.list_clips`, so a filter is a ``limmt corpus ls --where`` expression and a sort its
``--sort``: the page has no filter language of its own.
"""

from __future__ import annotations

import functools
import threading
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.formats.listing import list_clips
from limmt.formats.where import columns_of
from limmt.jsonable import jsonable
from limmt.pipeline.lock import locate_run
from limmt.plugins import get_registry
from limmt.stages.score.physics import PhysicsScorer
from limmt.stages.score.scorer import scorer_roles, stored_scorer
from limmt.view.human import on_timeline, skeleton_info
from limmt.view.traces import clip_traces

PAGE_LIMIT = 1000
"""The most rows one ``/api/clips`` answer holds: a page of the table, never the whole store."""
DEFAULT_LIMIT = 100
"""The rows of a page when the request names no ``limit``."""
CLIPS_PARAMETERS = ("offset", "limit", "sort", "where", "columns")
"""The query parameters ``/api/clips`` takes."""


class NotFound(LimmtError):
    """What a request asks for is not there (a clip index past the store's end): HTTP 404, not 400."""


@dataclass(frozen=True)
class Frames:
    """A clip's frames as the qpos, poses, joints and beside endpoints send them.

    Attributes:
        data: the float32 array, little-endian, row after row: (T, nq) qpos (root position in m, root quaternion
            wxyz, joint angles in rad), (T, B, 7) body poses (:func:`limmt.view.scene.clip_poses`) or (T, J, 3)
            human joint positions (m, z up).
        shape: the array's shape, (T, nq), (T, B, 7) or (T, J, 3).
        fps: frames per second.
    """

    data: bytes
    shape: tuple[int, ...]
    fps: float


class ViewData:
    """The answers about one corpus store, safe to call from the server's request threads.

    Args:
        corpus: the store, opened read-only.
        selection: a selection the table starts filtered to (``--selection``), or None.
        run_dir: the run directory of ``limmt apply`` the store was found through, or None.
        report: the HTML report of that run, or None (no run directory, or no report written in it).
        beside: a human store whose clips ``corpus``'s robot clips were retargeted from (``--beside``), or None.

    Raises:
        LimmtError: ``beside`` is given but ``corpus`` is not a robot store or ``beside`` not a human one.
    """

    def __init__(self, corpus: Corpus, *, selection: str | None = None, run_dir: Path | None = None,
                 report: Path | None = None, beside: Corpus | None = None) -> None:
        if selection is not None:
            corpus.read_selection(selection)  # an unknown name fails here, listing the store's selections
        self.corpus = corpus
        self.selection = selection
        self.run_dir = run_dir
        self.report = report
        if beside is not None and corpus.kind != "robot":
            raise LimmtError(f"--beside draws a robot clip beside its human source, but {corpus.path} holds human "
                             f"motion; give the robot store as STORE and the human store as --beside")
        if beside is not None and beside.kind != "human":
            raise LimmtError(f"--beside {beside.path} holds robot clips; give the human store the robot clips were "
                             f"retargeted from")
        self.beside = beside
        # The Corpus caches columns in plain dicts and reads shards through one file reader: one answer at a time.
        self._lock = threading.Lock()
        # The scorer that replays clips for their traces, built on first use; its replayer's buffers are one clip's.
        self._scorer: PhysicsScorer | None = None
        self._replaying = threading.Lock()

    @classmethod
    def open(cls, target: Path, *, selection: str | None = None, beside: Path | None = None) -> ViewData:
        """The answers about the store at ``target``, or about the store of the run directory ``target`` (it holds
        the ``limmt.lock`` that ``limmt apply`` writes), with that run's report where it holds one, and the human
        store at ``beside`` (None: none).

        Raises:
            LimmtError: ``target`` is neither, ``selection`` is not one of the store's selections, or ``beside`` is
                not a store, or not a human store beside a robot one.
        """
        store, lock, default_report = locate_run(target)
        human = None if beside is None else Corpus.open(beside)
        if lock is None:
            return cls(Corpus.open(store), selection=selection, beside=human)
        # The report step records its file: a spec's `report.out` may name another than report.html.
        recorded = lock.get("stages", {}).get("report", {}).get("outputs", {}).get("file")
        report = Path(target) / recorded if isinstance(recorded, str) else default_report
        return cls(Corpus.open(store), selection=selection, run_dir=Path(target),
                   report=report if report.is_file() else None, beside=human)

    def roles(self) -> dict[str, str] | None:
        """The physics scorer's roles (``keep``, ``reason``, ``score``, ...) -> their column paths, those the store
        holds; None when Stage I has not scored it (it holds no ``keep`` column)."""
        stored = {info.path for info in self.corpus.columns()}
        roles = scorer_roles(get_registry())
        if roles["keep"] not in stored:
            return None
        return {role: path for role, path in roles.items() if path in stored}

    def corpus_info(self) -> dict[str, Any]:
        """``/api/corpus``: the store's name, path, kind and subject (robot or skeleton), counts, the table's
        columns (path and header) in their default order, the derived columns, the selections, the scorer's roles
        (None if unscored), the selection the table starts filtered to, the run directory and its report's file
        (each None if none), a human store's ``skeleton`` (:func:`limmt.view.human.skeleton_info`; None for a robot
        store) and the ``beside`` store's name, path and skeleton (None without ``--beside``)."""
        with self._lock:
            summary = self.corpus.summary()
            known = columns_of(self.corpus)
            table = [*self.corpus.scalar_column_names(), *known.selections]
            return jsonable({
                "name": self.corpus.path.name, "path": summary["path"], "kind": summary["kind"],
                "subject": summary.get("robot") or summary["skeleton"]["name"],
                "clips": summary["clips"], "frames": summary["frames"], "duration_s": summary["duration_s"],
                "table": [{"path": path, "header": known.names.short(path)} for path in table],
                "columns": [{"path": info.path, "shape": list(info.shape), "dtype": info.dtype}
                            for info in self.corpus.columns()],
                "selections": [{"name": info.name, "size": info.size} for info in self.corpus.selections()],
                "roles": self.roles(), "selection": self.selection,
                "skeleton": skeleton_info(self.corpus.skeleton) if self.corpus.kind == "human" else None,
                "beside": None if self.beside is None else {
                    "name": self.beside.path.name, "path": str(self.beside.path),
                    "skeleton": skeleton_info(self.beside.skeleton)},
                "run_dir": None if self.run_dir is None else str(self.run_dir),
                "report": None if self.report is None else str(self.report), "page_limit": PAGE_LIMIT,
            })

    def clips(self, query: Mapping[str, str]) -> dict[str, Any]:
        """``/api/clips``: one page of the clip table.

        Args:
            query: the request's parameters: ``offset`` (default 0) and ``limit`` (default :data:`DEFAULT_LIMIT`,
                at most :data:`PAGE_LIMIT`), ``sort`` (``COLUMN[:asc|desc]``), ``where`` (an expression of
                :mod:`limmt.formats.where`) and ``columns`` (comma-separated names), as ``limmt corpus ls`` takes
                them.

        Returns:
            ``offset``, ``limit``, ``matched`` (clips ``where`` holds for), ``total``, ``columns`` (path and
            header of each), ``indices`` (each row's clip index in the store) and ``rows`` (one list of values per
            clip, in the columns' order; NaN as null).

        Raises:
            LimmtError: an unknown parameter, an offset or limit out of range, or any error of ``list_clips`` (a bad
                ``where`` gives its message, caret and all).
        """
        unknown = sorted(set(query) - set(CLIPS_PARAMETERS))
        if unknown:
            raise LimmtError(f"unknown query parameter {unknown[0]!r}; /api/clips takes {', '.join(CLIPS_PARAMETERS)}")
        offset = _count(query, "offset", default=0, least=0)
        limit = _count(query, "limit", default=DEFAULT_LIMIT, least=1, most=PAGE_LIMIT)
        where = query.get("where", "").strip() or None
        names = [name for name in query.get("columns", "").split(",") if name.strip()] or None
        with self._lock:
            listing = list_clips(self.corpus, columns=names, where=where, sort=query.get("sort") or None,
                                 offset=offset, limit=limit)
            return {"offset": offset, "limit": limit, "matched": listing.matched, "total": listing.total,
                    "columns": [{"path": path, "header": header} for path, header in listing.headers.items()],
                    "indices": listing.indices.tolist(),
                    "rows": jsonable([list(row.values()) for row in listing.rows()])}

    def clip(self, index: int) -> dict[str, Any]:
        """``/api/clip/<index>``: the clip's every column a ``where`` may name (path -> value, selections as
        booleans) with their headers, its frame count and fps, and Stage I's ``keep`` and ``reason`` for it (None
        where the store is unscored).

        Raises:
            NotFound: ``index`` is past the store's clips.
        """
        with self._lock:
            self._check_index(index)
            known = columns_of(self.corpus)
            values = {path: known.read(self.corpus, path)[index] for path in known.names.paths}
            roles = self.roles() or {}
            keep, reason = (values[roles[role]] if role in roles else None for role in ("keep", "reason"))
            return jsonable({
                "index": index, "name": values["name"], "frames": values["length"], "fps": values["fps"],
                "keep": keep, "reason": reason,
                "columns": values, "headers": {path: known.names.short(path) for path in values},
            })

    def qpos(self, index: int) -> Frames:
        """``/api/clip/<index>/qpos``: the clip's qpos, read from the store now (frames are never held for the
        table).

        Raises:
            NotFound: ``index`` is past the store's clips.
            LimmtError: a human store, whose frames are joint poses, not qpos.
        """
        with self._lock:
            self._check_index(index)
            if self.corpus.kind != "robot":
                raise LimmtError(f"{self.corpus.path} holds human motion (joint poses), not robot qpos")
            start = int(self.corpus.clip_column("start")[index])
            length = int(self.corpus.clip_column("length")[index])
            frames = np.ascontiguousarray(self.corpus.read_frames(start, start + length), dtype="<f4")
            return Frames(frames.tobytes(), (frames.shape[0], frames.shape[1]),
                          float(self.corpus.clip_column("fps")[index]))

    @functools.cached_property
    def robot_mesh(self) -> bytes:
        """``/api/robot/mesh``: the store's robot as triangle meshes per body (:func:`limmt.view.scene.encode_meshes`),
        built on first asking and kept for the server's life (two first askings at once build it twice, which is
        harmless).

        Raises:
            LimmtError: a human store, which has no robot.
        """
        if self.corpus.kind != "robot":
            raise LimmtError(f"{self.corpus.path} holds human motion: it has no robot to draw")
        # Imported here: MuJoCo takes a good part of a second to load, and the table must not wait for it.
        from limmt.robot.model import load_mujoco
        from limmt.view.scene import body_meshes, encode_meshes

        return encode_meshes(body_meshes(load_mujoco(self.corpus.robot_name, scene=False)))

    def poses(self, index: int) -> Frames:
        """``/api/clip/<index>/poses``: the (T, B, 7) pose of each body of :attr:`robot_mesh` in each frame
        (:func:`limmt.view.scene.clip_poses`), from the clip's stored qpos.

        Raises:
            NotFound: ``index`` is past the store's clips.
            LimmtError: a human store.
        """
        from limmt.view.scene import clip_poses

        frames = self.qpos(index)
        poses = clip_poses(np.frombuffer(frames.data, dtype="<f4").reshape(frames.shape), self.corpus.robot_name)
        return Frames(poses.astype("<f4").tobytes(), poses.shape, frames.fps)

    def joints(self, index: int) -> Frames:
        """``/api/clip/<index>/joints``: a human store's clip as (T, J, 3) joint positions (m, z up), in the order of
        the skeleton's joints.

        Raises:
            NotFound: ``index`` is past the store's clips.
            LimmtError: a robot store, whose frames are qpos.
        """
        with self._lock:
            self._check_index(index)
            if self.corpus.kind != "human":
                raise LimmtError(f"{self.corpus.path.name} holds robot clips (qpos), not joint positions; its body "
                                 f"poses are /api/clip/{index}/poses")
            motion = self.corpus.read_human(index)
        positions = np.ascontiguousarray(motion.positions, dtype="<f4")
        return Frames(positions.tobytes(), positions.shape, float(motion.fps))

    def beside_joints(self, index: int) -> Frames:
        """``/api/clip/<index>/beside``: the joints of the human clip robot clip ``index`` was retargeted from (the
        ``beside`` store's clip of the same name and file), on the robot clip's timeline: (T, J, 3), m, z up, one
        frame per robot frame at the robot clip's fps (:func:`limmt.view.human.on_timeline`).

        Raises:
            NotFound: ``index`` is past the store's clips, no ``beside`` store was given, or it holds no clip of
                that name and file.
        """
        with self._lock:
            self._check_index(index)
            if self.beside is None:
                raise NotFound("no human store to show beside the robot: start `limmt view` with --beside HUMAN_STORE")
            name, file = (str(self.corpus.clip_column(column)[index]) for column in ("name", "file"))
            frames = int(self.corpus.clip_column("length")[index])
            rate = float(self.corpus.clip_column("fps")[index])
            hit = self.beside.find_clip(name, file)
            if hit is None:
                raise NotFound(f"robot clip {index} ({name!r} from file {file!r}) has no human source in "
                               f"{self.beside.path.name}: no clip there has that name and file")
            motion = self.beside.read_human(hit)
        positions = on_timeline(motion.positions, motion.fps, rate, frames).astype("<f4")
        return Frames(positions.tobytes(), positions.shape, rate)

    def traces(self, index: int) -> dict[str, Any]:
        """``/api/clip/<index>/traces``: the clip's per-frame Stage I traces (:mod:`limmt.view.traces`), replayed
        now by the physics scorer as it scored the store (with its defaults on an unscored store, which gets no
        worst window and no drop).

        Raises:
            NotFound: ``index`` is past the store's clips.
            LimmtError: a human store (Stage I scores robot clips), or a store scored by a scorer other than
                ``physics``.
        """
        with self._lock:
            self._check_index(index)
            if self.corpus.kind != "robot":
                raise LimmtError(f"{self.corpus.path.name} holds human motion: Stage I's traces are of robot clips "
                                 f"(retarget it with `limmt retarget` first)")
            if self._scorer is None:
                scorer = stored_scorer(get_registry(), self.corpus, or_defaults=True)
                if not isinstance(scorer, PhysicsScorer):
                    raise LimmtError(f"the traces are those of the physics scorer, not of {scorer.name!r}")
                self._scorer = scorer
            clip = self.corpus.read_clip(index)
            roles = self.roles() or {}
            keep, start_s = (self._value(roles.get(role), index) for role in ("keep", "worst_window_start"))
        with self._replaying:
            traces = clip_traces(self._scorer, clip.qpos, clip.fps, worst_window_start_s=start_s,
                                 dropped=keep is not None and not keep)
        return jsonable({"index": index, "name": clip.name, **traces.as_json()})

    def report_html(self) -> bytes:
        """``/report``: the run's HTML report (self-contained: its figures are embedded), read now, so that a report
        rebuilt since start-up shows its new state; its path was fixed when the run directory was opened.

        Raises:
            NotFound: no run directory, no report in it, or the report has been deleted since.
        """
        if self.report is None:
            where = "is no run directory" if self.run_dir is None else "holds no report"
            raise NotFound(f"no report: {self.run_dir or self.corpus.path} {where} (`limmt apply` writes one)")
        try:
            return self.report.read_bytes()
        except FileNotFoundError:
            raise NotFound(f"no report: {self.report} has been deleted since `limmt view` started") from None

    def _value(self, path: str | None, index: int) -> Any:
        """The clip's value in the column ``path``; None for no column, or one written before the clip was added."""
        if path is None:
            return None
        values = self.corpus.read_column(path)
        return values[index].item() if index < values.shape[0] else None

    def _check_index(self, index: int) -> None:
        if not 0 <= index < self.corpus.n_clips:
            raise NotFound(f"no clip {index}: {self.corpus.path.name} has clips 0 to {self.corpus.n_clips - 1}")


def _count(query: Mapping[str, str], name: str, *, default: int, least: int, most: int | None = None) -> int:
    """The whole number the parameter ``name`` gives (``default`` when absent), from ``least`` to ``most`` (no
    bound when None); an error naming the parameter otherwise."""
    if name not in query:
        return default
    text = query[name].strip()
    if not text.isdigit() or int(text) < least or (most is not None and int(text) > most):
        bound = f"from {least}" + ("" if most is None else f" to {most}")
        raise LimmtError(f"{name}={query[name]!r}: must be a whole number {bound}")
    return int(text)

"""The root metadata of a corpus store: format checks, stats, the index of derived columns and selections, the
provenance list, and the summary ``limmt corpus info`` shows.

Everything ``info`` needs lives in the root ``zarr.json`` attributes, kept current by every commit: clip and frame
counts, per-fps and per-source clip counts, total duration, and an index of derived columns and selections. So the
summary of a million-clip corpus is one small JSON read, and this module needs neither numpy nor zarr, which keeps the
command quick to start.

:class:`CorpusMetadata` is the part of :class:`~limmt.formats.corpus.Corpus` answered from those attributes alone.
"""

from __future__ import annotations

import json
import time
import uuid
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import limmt
from limmt.errors import CorpusError, CorpusVersionError, LimmtError

FORMAT = "limmt-corpus"
FORMAT_VERSION = "1.2"
"""1.1 added human stores (``kind: human``); 1.2 a crc32c checksum on every chunk of every array, and every chunk
stored (also one holding only the fill value), so that a missing chunk file is damage, not zeros. Stores of 1.0 and 1.1
read as before; ``limmt corpus upgrade`` adds the checksums."""
KINDS = ("robot", "human")
"""What a store's frames can hold: robot clips (qpos) or human motion (joint poses on a skeleton)."""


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


# --------------------------------------------------------------------------------------------------- stats


def empty_stats() -> dict[str, Any]:
    """The ``stats`` attribute of a corpus with no clips."""
    return {"duration_s": 0.0, "fps": {}, "sources": {}}


def add_to_stats(stats: dict[str, Any], clips: list[dict[str, Any]]) -> dict[str, Any]:
    """``stats`` with the clip rows (``fps``, ``length``, ``source``) added; ``stats`` itself is not changed."""
    fps, sources = dict(stats["fps"]), dict(stats["sources"])
    duration = float(stats["duration_s"])
    for clip in clips:
        key = fps_key(clip["fps"])
        fps[key] = fps.get(key, 0) + 1
        sources[clip["source"]] = sources.get(clip["source"], 0) + 1
        duration += clip["length"] / clip["fps"]
    return {"duration_s": duration, "fps": dict(sorted(fps.items(), key=lambda kv: float(kv[0]))),
            "sources": dict(sorted(sources.items()))}


def fps_key(fps: float) -> str:
    """30.0 -> "30", 29.97 -> "29.97": frame rates as JSON object keys."""
    return str(int(fps)) if float(fps).is_integer() else repr(float(fps))


# --------------------------------------------------------------------------------------------------- format


def check_format(path: Path, attrs: dict[str, Any]) -> None:
    """Raise unless ``attrs`` are those of a limmt corpus this version reads; warn on a newer minor version."""
    if attrs.get("format") != FORMAT:
        raise CorpusError(f"{path} is a Zarr store but not a limmt corpus (format is {attrs.get('format')!r})")
    found = str(attrs.get("format_version", ""))
    try:
        major, minor = (int(p) for p in found.split("."))
    except ValueError:
        raise CorpusError(f"{path}: unreadable format_version {found!r}") from None
    ours_major, ours_minor = (int(p) for p in FORMAT_VERSION.split("."))
    if major > ours_major:
        raise CorpusVersionError(
            f"{path} is corpus format {found}, newer than this limmt {limmt.__version__} reads "
            f"({ours_major}.x); upgrade limmt (`pip install --upgrade limmt`) to read it"
        )
    if major < ours_major:
        raise CorpusVersionError(f"{path} is corpus format {found}; this limmt reads {ours_major}.x only")
    if minor > ours_minor:
        warnings.warn(f"{path} is corpus format {found}, newer than {FORMAT_VERSION}; fields added since are ignored",
                      stacklevel=3)
    if attrs.get("kind") not in KINDS:
        raise CorpusError(f"{path}: unknown corpus kind {attrs.get('kind')!r}; this limmt reads {' and '.join(KINDS)}")


def read_root_attrs(path: str | Path) -> dict[str, Any]:
    """The checked root attributes of the store at ``path``, read straight from its ``zarr.json``."""
    path = Path(path)
    meta = path / "zarr.json"
    if not meta.is_file():
        what = "does not exist" if not path.exists() else "is not a Zarr v3 store (no zarr.json)"
        raise CorpusError(f"{path} {what}; create a corpus with `limmt corpus import FILES --out {path}`")
    try:
        attrs = json.loads(meta.read_text()).get("attributes", {})
    except (OSError, ValueError) as error:
        raise CorpusError(f"{meta}: unreadable store metadata: {error}") from None
    check_format(path, attrs)
    return attrs


# --------------------------------------------------------------------------------------------------- index


def column_infos(attrs: dict[str, Any]) -> list[ColumnInfo]:
    """Every derived column the root attributes index, sorted by path."""
    return [ColumnInfo(path, tuple(info["shape"]), info["dtype"], info["producer"])
            for path, info in sorted(attrs["columns"].items())]


def selection_infos(attrs: dict[str, Any]) -> list[SelectionInfo]:
    """Every selection the root attributes index, sorted by name."""
    return [SelectionInfo(name, info["size"], info["producer"]) for name, info in sorted(attrs["selections"].items())]


def is_name(part: str) -> bool:
    """A path part of a derived array: letters, digits and _-.= only."""
    return bool(part) and all(ch.isalnum() or ch in "_-.=" for ch in part)


def check_column_path(path: str) -> None:
    """Raise unless ``path`` may name a derived column: ``group/name`` or deeper, outside the corpus's own groups."""
    parts = path.split("/")
    if len(parts) < 2 or not all(map(is_name, parts)):
        raise LimmtError(f"column path {path!r} must be group/name (letters, digits, _-.=), e.g. scores/physics/s_phy")
    if parts[0] in ("frames", "clips", "selections"):
        raise LimmtError(f"column path {path!r}: frames/, clips/ and selections/ belong to the corpus itself")


def check_selection_name(name: str) -> None:
    """Raise unless ``name`` may name a selection (one path part)."""
    if not is_name(name):
        raise LimmtError(f"selection name {name!r} must be letters, digits and _-.= only")


def new_store_id() -> str:
    """A fresh ``store_id`` root attribute: every store made (created, segmented, viewed) gets its own, so a store made
    again at the same path is told apart from the one it replaced."""
    return uuid.uuid4().hex


def provenance_record(action: str, details: dict[str, Any] | None) -> dict[str, Any]:
    """One entry of the ``provenance`` list: the action, this limmt's version, the local time, and ``details``."""
    return {"action": action, "limmt": limmt.__version__, "time": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            **(details or {})}


# --------------------------------------------------------------------------------------------------- summary


def summarize(path: str | Path, attrs: dict[str, Any]) -> dict[str, Any]:
    """What ``limmt corpus info`` shows, from the root attributes alone: ``robot`` (its name) for a robot store,
    ``skeleton`` (``{name, joints}``, joints a count) for a human one."""
    stats = attrs["stats"]
    if attrs["kind"] == "human":
        subject: dict[str, Any] = {"skeleton": {"name": attrs["skeleton"]["name"],
                                                "joints": len(attrs["skeleton"]["joints"])}}
    else:
        subject = {"robot": attrs["robot"]["name"]}
    return {
        "path": str(path),
        "format_version": attrs["format_version"],
        "kind": attrs["kind"],
        **subject,
        "clips": attrs["n_clips"],
        "frames": attrs["n_frames"],
        "duration_s": stats["duration_s"],
        "fps": stats["fps"],
        "sources": stats["sources"],
        "columns": [{"path": p, **info} for p, info in sorted(attrs["columns"].items())],
        "selections": [{"name": n, **info} for n, info in sorted(attrs["selections"].items())],
    }


class CorpusMetadata:
    """What a :class:`~limmt.formats.corpus.Corpus` answers from its root attributes alone, without touching an
    array: its kind and subject, the committed counts, provenance, the column and selection index and the summary."""

    path: Path
    _attrs: dict[str, Any]  # the root attributes as last read or committed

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

    @property
    def is_segments(self) -> bool:
        """Whether the clips are segments of another store's (``clips/parent``, ``clips/parent_start``)."""
        return "segments_of" in self._attrs

    @property
    def is_mirrored(self) -> bool:
        """Whether the store holds clips with their mirrored copies (``clips/mirrored``, ``clips/parent``; see
        :mod:`limmt.formats.mirror`), or segments of such a store."""
        return "mirror_of" in self._attrs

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
    def n_clips(self) -> int:
        return int(self._attrs["n_clips"])

    @property
    def state(self) -> str:
        """An id of the store's committed state: it changes when clips are added or the store is made again at its
        path, so a worker may keep an open store for as long as the state it was handed is the same."""
        return f"{self._attrs.get('store_id', '')}:{self.n_clips}:{self.n_frames}"

    @property
    def n_frames(self) -> int:
        return int(self._attrs["n_frames"])

    @property
    def provenance(self) -> list[dict[str, Any]]:
        return list(self._attrs.get("provenance", []))

    def columns(self) -> list[ColumnInfo]:
        """Every derived per-clip column, sorted by path."""
        return column_infos(self._attrs)

    def selections(self) -> list[SelectionInfo]:
        """Every named selection, sorted by name."""
        return selection_infos(self._attrs)

    def summary(self) -> dict[str, Any]:
        """What ``limmt corpus info`` shows, from the root attributes alone (see ``limmt.formats.metadata``)."""
        return summarize(self.path, self._attrs)

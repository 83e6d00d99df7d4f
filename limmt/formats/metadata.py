"""The root metadata of a corpus store: format checks and the summary ``limmt corpus info`` shows.

Everything ``info`` needs lives in the root ``zarr.json`` attributes, kept current by every commit: clip and frame
counts, per-fps and per-source clip counts, total duration, and an index of derived columns and selections. So the
summary of a million-clip corpus is one small JSON read, and this module needs neither numpy nor zarr, which keeps the
command quick to start.
"""

from __future__ import annotations

import json
import warnings
from pathlib import Path
from typing import Any

import limmt
from limmt.errors import CorpusError, CorpusVersionError

FORMAT = "limmt-corpus"
FORMAT_VERSION = "1.1"
"""1.1 added human stores (``kind: human``); robot stores are laid out as in 1.0."""
KINDS = ("robot", "human")
"""What a store's frames can hold: robot clips (qpos) or human motion (joint poses on a skeleton)."""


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

"""The metrics file a ``command`` tracker's evaluate command writes, and its reading into ``Rollout`` objects.

The file (JSON, validated by :class:`MetricsFile`)::

    {
      "version": 1,                       // optional, the schema's version
      "bodies": ["pelvis", ...],          // optional: the key bodies of the body errors; default: the robot's
      "clips": [                          // one entry per test clip, any order
        {
          "name": "walk_01",              // the clip's name, as export.json lists it
          "file": "walk_01.pkl",          // optional: its exported file, needed only when test clips share a name
          "frames": 120,                  // the reference's frames, as exported (export.json's "frames")
          "tracked": 96,                  // frames the rollout followed, from frame 0
          "failed": true,                 // the evaluator ended the rollout (fell, deviated too far)
          "failed_at": 96,                // optional: the frame it ended at; default: `tracked` when failed
          "joint_error": [0.02, ...],     // rad, mean |q_ref - q| over the joints: one value per tracked frame,
                                          //   or one number, the clip's mean
          "body_error": [[0.01, ...], ...],   // m, global key-body position error: per tracked frame a list of one
                                              //   value per key body, or one number (the mean over the bodies);
                                              //   or one number, the clip's mean
          "body_error_local": 0.03,       // optional, m, the same relative to the root (pelvis)
          "height_error": [0.01, ...],    // optional, m, absolute z error of each key body
          "info": {}                      // optional: anything else, kept in the Rollout's info
        }
      ]
    }

Errors are non-negative finite numbers. A per-frame list has exactly ``tracked`` entries; a per-body row has one
value per body of ``bodies``. A number (a clip's mean, or a frame's mean over the bodies) is repeated over the frames
or bodies it stands for, so a metric's per-frame termination rule sees only that mean: give per-frame values where
failure should be decided by limmt's rule, or decide it yourself with ``failed``. An error that is not given is NaN in
the Rollout. Every problem is reported with the file's path and the entry's place in it (``clips.3.tracked``).
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, PlainValidator, ValidationError, model_validator
from pydantic_core import PydanticCustomError

from limmt.errors import LimmtError
from limmt.stages.track.tracker import Rollout


def _error(message: str) -> PydanticCustomError:
    # Passed as context, since pydantic would read braces in the message as placeholders.
    return PydanticCustomError("command_tracker", "{message}", {"message": message})


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value) or value < 0:
        raise _error(f"{where}expected a non-negative finite number, got {value!r}")
    return float(value)


def _joint_error(value: Any) -> float | list[float]:
    """A clip's mean, or one number per frame."""
    if not isinstance(value, list):
        return _number(value, "")
    return [_number(frame, f"frame {t}: ") for t, frame in enumerate(value)]


def _body_error(value: Any) -> float | list[float] | list[list[float]]:
    """A clip's mean, or per frame one number (the mean over the bodies) or a row of one number per body."""
    if not isinstance(value, list) or not any(isinstance(frame, list) for frame in value):
        return _joint_error(value)
    if not all(isinstance(frame, list) for frame in value):
        raise _error("give every frame as a row of per-body values, or every frame as one number; not both")
    return [[_number(v, f"frame {t}, body {k}: ") for k, v in enumerate(frame)] for t, frame in enumerate(value)]


# Validated by hand rather than as a pydantic union, which would report a bad value once per member of the union.
JointError = Annotated[float | list[float], PlainValidator(_joint_error)]
BodyError = Annotated[float | list[float] | list[list[float]], PlainValidator(_body_error)]


class ClipMetrics(BaseModel):
    """One test clip's entry of the metrics file (see the module's docstring)."""

    model_config = ConfigDict(extra="forbid")

    name: str = Field(min_length=1)
    file: str | None = None
    frames: int = Field(ge=1)
    tracked: int = Field(ge=0)
    failed: bool
    failed_at: int | None = Field(None, ge=0)
    joint_error: JointError
    body_error: BodyError
    body_error_local: BodyError | None = None
    height_error: BodyError | None = None
    info: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="after")
    def _consistent(self) -> ClipMetrics:
        if self.tracked > self.frames:
            raise _error(f"tracked ({self.tracked}) exceeds frames ({self.frames})")
        if self.failed_at is not None and not self.failed:
            raise _error(f"failed_at is {self.failed_at} but failed is false")
        if self.failed_at is not None and self.failed_at > self.frames:
            raise _error(f"failed_at ({self.failed_at}) exceeds frames ({self.frames})")
        for key in ("joint_error", "body_error", "body_error_local", "height_error"):
            value = getattr(self, key)
            if isinstance(value, list) and len(value) != self.tracked:
                raise _error(f"{key} has {len(value)} per-frame values; tracked is {self.tracked}")
        return self


class MetricsFile(BaseModel):
    """The metrics file an evaluate command writes (see the module's docstring)."""

    model_config = ConfigDict(extra="forbid")

    version: Literal[1] = 1
    bodies: list[str] | None = Field(None, min_length=1)
    # Each entry is validated as a ClipMetrics on its own, so that the problems of every entry are reported at once
    # together with those across entries (a clip without an entry, frames that differ from the export).
    clips: list[dict[str, Any]]


def _per_frame(value: float | list[float], tracked: int) -> np.ndarray:
    return np.full(tracked, float(value)) if not isinstance(value, list) else np.asarray(value, dtype=np.float64)


def _per_body(value: float | list[float] | list[list[float]] | None, tracked: int, bodies: int) -> np.ndarray:
    if value is None:
        return np.full((tracked, bodies), np.nan)
    rows = value if isinstance(value, list) else [value] * tracked
    return np.array([row if isinstance(row, list) else [row] * bodies for row in rows],
                    dtype=np.float64).reshape(tracked, bodies)


def _row_problems(entry: ClipMetrics, bodies: int) -> list[str]:
    """Per-body rows of an entry whose width is not the number of bodies."""
    problems = []
    for key in ("body_error", "body_error_local", "height_error"):
        frames = getattr(entry, key)
        widths = sorted({len(row) for row in frames if isinstance(row, list)}) if isinstance(frames, list) else []
        if widths and widths != [bodies]:
            problems.append(f"{key} has per-body rows of {', '.join(map(str, widths))} values; there are {bodies} "
                            f"bodies")
    return problems


def read_metrics(path: Path, exported: Sequence[Mapping[str, Any]], default_bodies: Sequence[str]) -> list[Rollout]:
    """The Rollouts of the metrics file ``path``, one per exported test clip in export order.

    Args:
        exported: the test export's clips, as its ``export.json`` lists them (``file``, ``name``, ``frames``).
        default_bodies: the key bodies when the file gives no ``bodies``.

    Raises:
        LimmtError: naming ``path`` and every problem: no such file, not JSON, an entry that does not match the
            schema, a clip without an entry or with two, an entry for no test clip, frames that differ from the export.
    """
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LimmtError(f"the evaluate command wrote no metrics file at {path} ({{metrics}})") from None
    except json.JSONDecodeError as error:
        raise LimmtError(f"{path}:{error.lineno}:{error.colno}: not JSON: {error.msg}") from None
    except (OSError, UnicodeDecodeError) as error:
        raise LimmtError(f"cannot read the metrics file {path}: {error}") from None
    try:
        metrics = MetricsFile.model_validate(data)
    except ValidationError as error:
        raise _schema_error(path, _problems(error)) from None
    bodies = tuple(metrics.bodies or default_bodies)
    problems: list[str] = []
    valid: list[tuple[int, ClipMetrics]] = []
    for number, raw in enumerate(metrics.clips):
        try:
            valid.append((number, ClipMetrics.model_validate(raw)))
        except ValidationError as error:
            problems += _problems(error, f"clips.{number}")
    by_file = {clip["file"]: index for index, clip in enumerate(exported)}
    by_name: dict[str, list[int]] = {}
    for index, clip in enumerate(exported):
        by_name.setdefault(clip["name"], []).append(index)
    entries: dict[int, tuple[int, ClipMetrics]] = {}
    for number, entry in valid:
        where = f"clips.{number}"
        problems += [f"{where}: {problem}" for problem in _row_problems(entry, len(bodies))]
        if entry.file is not None:
            index = by_file.get(entry.file)
            if index is None or exported[index]["name"] != entry.name:
                problems.append(f"{where}: no test clip {entry.name!r} was exported as {entry.file!r}")
                continue
        else:
            matches = by_name.get(entry.name, [])
            if len(matches) != 1:
                problems.append(f"{where}: no test clip is named {entry.name!r}" if not matches else
                                f"{where}: {len(matches)} test clips are named {entry.name!r} (files "
                                f"{', '.join(exported[i]['file'] for i in matches)}); give `file` to tell them apart")
                continue
            index = matches[0]
        if index in entries:
            problems.append(f"{where}: test clip {entry.name!r} ({exported[index]['file']}) already has an entry, "
                            f"clips.{entries[index][0]}")
            continue
        if entry.frames != exported[index]["frames"]:
            problems.append(f"{where}: frames is {entry.frames}, but {exported[index]['file']} holds "
                            f"{exported[index]['frames']} frames")
        entries[index] = (number, entry)
    missing = [clip["file"] for index, clip in enumerate(exported) if index not in entries]
    if missing and len(valid) == len(metrics.clips):  # else an entry that is not valid may be the missing one
        problems.append(f"no entry for {len(missing)} test clip(s): {', '.join(missing[:10])}"
                        f"{', ...' if len(missing) > 10 else ''}")
    if problems:
        raise _schema_error(path, problems)
    return [_rollout(entries[index][1], bodies) for index in range(len(exported))]


def _problems(error: ValidationError, prefix: str = "") -> list[str]:
    """One ``place: message`` per problem, the place a dotted path into the file (``clips.3.tracked``)."""
    return [f"{'.'.join([prefix, *map(str, e['loc'])] if prefix else map(str, e['loc'])) or '(top level)'}: "
            f"{e['msg']}" for e in error.errors()]


def _schema_error(path: Path, problems: list[str]) -> LimmtError:
    return LimmtError(f"{path}: the metrics file does not match the command tracker's schema (see README, "
                      f"\"The command tracker\"):\n" + "\n".join(f"  {problem}" for problem in problems))


def _rollout(entry: ClipMetrics, bodies: tuple[str, ...]) -> Rollout:
    means = [key for key in ("joint_error", "body_error", "body_error_local", "height_error")
             if getattr(entry, key) is not None and not isinstance(getattr(entry, key), list)]
    failed_at = entry.failed_at if entry.failed_at is not None else (entry.tracked if entry.failed else None)
    count = len(bodies)
    return Rollout(
        clip=entry.name, frames=entry.frames, bodies=bodies,
        joint_error=_per_frame(entry.joint_error, entry.tracked),
        body_error=_per_body(entry.body_error, entry.tracked, count),
        body_error_local=_per_body(entry.body_error_local, entry.tracked, count),
        height_error=_per_body(entry.height_error, entry.tracked, count),
        failed_at=failed_at,
        # Which errors were clip means tells a reader that their per-frame values are the mean repeated.
        info={**entry.info, **({"clip_means": means} if means else {})},
    )

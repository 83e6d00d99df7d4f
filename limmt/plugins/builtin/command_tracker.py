"""The ``command`` tracker: training and evaluation by programs of your own (a TWIST2, BeyondMimic or mjlab script,
a cluster submission wrapper), run as subprocesses on exported motion files.

``train(clips, workdir)`` exports the training clips in ``format`` to ``workdir/motions`` (with the format's
motion-library index, ``motions.yaml`` for ``gmr_pkl``) and runs the ``train`` command; the artifact is ``workdir``,
where the command leaves its checkpoint. ``evaluate(artifact, clips, workdir)`` exports the test clips to
``workdir/test_motions``, runs the ``evaluate`` command and reads the metrics file it must write to ``{metrics}``
(``workdir/metrics.json``). Each command's output goes to ``train.log`` / ``evaluate.log`` in its workdir; a command
that exits non-zero, runs past ``timeout_s`` or cannot start raises a ``LimmtError`` with the command, its exit status
and the last lines of its log.

A command is a list of arguments, run without a shell, or a string, split into arguments as a shell would
(``shlex.split``) but not run by one: use ``["bash", "-c", "..."]`` for pipes or ``&&``. Placeholders are filled in
each argument after splitting, so a path with spaces stays one argument; ``{{`` and ``}}`` are literal braces. Every
path is absolute; the commands run in the current directory.

==================  =============================================================================================
placeholder         value
==================  =============================================================================================
``{workdir}``       the workdir of the call (train's or evaluate's)
``{motion_dir}``    the training clips' export folder (``<train workdir>/motions``)
``{motion_yaml}``   its motion-library index (TWIST2's ``motions.yaml`` for ``gmr_pkl``); an error for a format
                    that writes none
``{seed}``          the ``seed`` setting
``{train_dir}``     evaluate only: the training workdir (the artifact), where the checkpoint is
``{test_dir}``      evaluate only: the test clips' export folder (``<workdir>/test_motions``)
``{test_yaml}``     evaluate only: its motion-library index
``{metrics}``       evaluate only: the metrics file the command must write (``<workdir>/metrics.json``)
==================  =============================================================================================

``env`` values may use the placeholders both commands have (``workdir``, ``motion_dir``, ``motion_yaml``, ``seed``).
Each export folder holds ``export.json``, which lists every clip's file, name, fps and frames.

The metrics file (JSON, validated by :class:`MetricsFile`)::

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
import os
import shlex
import signal
import string
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    PlainValidator,
    ValidationError,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

import limmt
from limmt.errors import LimmtError
from limmt.export import MANIFEST, export_clip_list
from limmt.formats.clip import Clip
from limmt.plugins import get_registry
from limmt.plugins.hookspecs import Register
from limmt.tracker import Rollout, Tracker

COMMON_PLACEHOLDERS = frozenset({"workdir", "motion_dir", "motion_yaml", "seed"})
"""Placeholders of both commands (and of ``env``)."""
EVALUATE_PLACEHOLDERS = COMMON_PLACEHOLDERS | {"train_dir", "test_dir", "test_yaml", "metrics"}
"""Placeholders of the evaluate command."""

MOTIONS, TEST_MOTIONS, METRICS = "motions", "test_motions", "metrics.json"
"""Where, in a workdir, the training export, the test export and the metrics file go."""

_LOG_TAIL_LINES = 20

Command = str | list[str]


def _error(message: str) -> PydanticCustomError:
    # A custom error carries the message as it is (a ValueError gets "Value error, " put in front); passed as context,
    # since pydantic would read braces in the message as placeholders.
    return PydanticCustomError("command_tracker", "{message}", {"message": message})


def _arguments(command: Command) -> list[str]:
    """The command's arguments, placeholders not yet filled: a list as it is, a string split as a shell would."""
    if isinstance(command, list):
        return command
    try:
        return shlex.split(command)
    except ValueError as error:  # an unclosed quote
        raise _error(f"cannot split {command!r} into arguments: {error}") from None


def _placeholders(text: str) -> list[str]:
    """The placeholder names in ``text``; only plain ``{name}`` is one (``{{`` is a literal brace)."""
    try:
        fields = list(string.Formatter().parse(text))
    except ValueError as error:  # a lone brace
        raise _error(f"{text!r}: {error}; write a literal brace as {{{{ or }}}}") from None
    names = []
    for _, name, spec, conversion in fields:
        if name is None:
            continue
        if spec or conversion:
            raise _error(f"{text!r}: write a placeholder as {{{name}}}, without a format or conversion")
        names.append(name)
    return names


def _check_placeholders(texts: Sequence[str], allowed: frozenset[str], where: str) -> None:
    unknown = sorted({name for text in texts for name in _placeholders(text)} - allowed)
    if unknown:
        raise _error(f"{where} uses {', '.join('{' + u + '}' for u in unknown)}; it can use: "
                     f"{', '.join('{' + a + '}' for a in sorted(allowed))}")


class CommandConfig(BaseModel):
    """Settings of the ``command`` tracker."""

    model_config = ConfigDict(extra="forbid")

    format: str = Field("gmr_pkl", description="the format the clips are exported in for the commands (a format "
                                               "of `limmt plugins` with a writer)")
    options: dict[str, Any] = Field(default_factory=dict, description="the format's write options, e.g. {fps: 50}")
    train: Command = Field(description="the training command: a list of arguments, or a string split into them as a "
                                       "shell would (no shell runs it); placeholders {workdir}, {motion_dir}, "
                                       "{motion_yaml}, {seed}")
    evaluate: Command = Field(description="the evaluation command; it must write the metrics JSON to {metrics}. "
                                          "Placeholders: those of train, and {train_dir}, {test_dir}, {test_yaml}, "
                                          "{metrics}")
    env: dict[str, str] = Field(default_factory=dict, description="environment variables set for both commands, "
                                                                  "on top of limmt's own; values may use the "
                                                                  "placeholders of train")
    timeout_s: float | None = Field(None, gt=0, description="s: stop a command that runs longer and fail; null: no "
                                                            "limit")
    seed: int = Field(0, description="filled in as {seed}")

    @field_validator("train", "evaluate")
    @classmethod
    def _a_command(cls, value: Command, info: ValidationInfo) -> Command:
        arguments = _arguments(value)
        if not arguments or not arguments[0].strip():
            raise _error(f"the {info.field_name} command is empty; give the program to run and its arguments")
        allowed = COMMON_PLACEHOLDERS if info.field_name == "train" else EVALUATE_PLACEHOLDERS
        _check_placeholders(arguments, allowed, f"the {info.field_name} command")
        return value

    @field_validator("env")
    @classmethod
    def _env_placeholders(cls, value: dict[str, str]) -> dict[str, str]:
        for key, text in value.items():
            _check_placeholders([text], COMMON_PLACEHOLDERS, f"env {key}")
        return value

    @model_validator(mode="after")
    def _a_writer(self) -> CommandConfig:
        # Checked here, not when the tracker runs, so a spec with a wrong format or option fails at validation.
        registry = get_registry()
        if not (registry.has("formats", self.format) and registry.get("formats", self.format).obj.can_write):
            writers = [c.name for c in registry.components("formats") if c.obj.can_write]
            raise _error(f"format {self.format!r} is not a format with a writer; choose one of: {', '.join(writers)}")
        try:
            registry.get("formats", self.format).obj.write_options(self.options)
        except LimmtError as error:
            raise _error(str(error)) from None
        return self


# ------------------------------------------------------------------------------------------------ metrics file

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


# ------------------------------------------------------------------------------------------------ the tracker


class CommandTracker(Tracker):
    """Trains and evaluates by running your commands on exported motion files, and reads the metrics they write."""

    name = "command"
    version = "1"
    description = "run your own train and evaluate commands on exported motion files; read their metrics JSON"
    Config = CommandConfig

    config: CommandConfig

    def train(self, clips: list[Clip], workdir: Path) -> Path:
        """Export ``clips`` to ``workdir/motions`` and run the train command; returns ``workdir`` (absolute)."""
        workdir = Path(workdir).absolute()
        workdir.mkdir(parents=True, exist_ok=True)
        motions = self._export(clips, workdir / MOTIONS)
        self._run("train", self.config.train, {**motions, "workdir": str(workdir)}, workdir)
        return workdir

    def evaluate(self, artifact: Any, clips: list[Clip], workdir: Path) -> list[Rollout]:
        """Export ``clips`` to ``workdir/test_motions``, run the evaluate command with ``artifact`` (the training
        workdir) as ``{train_dir}``, and read the metrics file it wrote."""
        if not isinstance(artifact, str | Path):
            raise LimmtError(f"the command tracker evaluates the training workdir that train() returned; got "
                             f"{artifact!r}")
        train_dir = Path(artifact).absolute()
        if not (train_dir / MOTIONS / MANIFEST).is_file():
            raise LimmtError(f"{train_dir} holds no training export ({MOTIONS}/{MANIFEST}); evaluate the workdir that "
                             f"train() returned")
        workdir = Path(workdir).absolute()
        workdir.mkdir(parents=True, exist_ok=True)
        test = self._export(clips, workdir / TEST_MOTIONS)
        metrics = workdir / METRICS
        metrics.unlink(missing_ok=True)  # a file left by an earlier run must not pass for this one's
        values = {"workdir": str(workdir), "motion_dir": str(train_dir / MOTIONS),
                  "motion_yaml": _library_index(train_dir / MOTIONS), "train_dir": str(train_dir),
                  "test_dir": test["motion_dir"], "test_yaml": test["motion_yaml"], "metrics": str(metrics)}
        self._run("evaluate", self.config.evaluate, values, workdir)
        exported = json.loads((workdir / TEST_MOTIONS / MANIFEST).read_text())["clips"]
        return read_metrics(metrics, exported, self.robot.key_bodies)

    def _export(self, clips: list[Clip], folder: Path) -> dict[str, str | None]:
        """Export ``clips`` to ``folder``; its ``motion_dir`` and ``motion_yaml`` placeholders."""
        export_clip_list(clips, self.config.format, folder, self.robot, options=self.config.options)
        return {"motion_dir": str(folder), "motion_yaml": _library_index(folder)}

    def _run(self, stage: str, command: Command, values: dict[str, str | None], workdir: Path) -> None:
        """Run ``command`` with ``values`` filled in, its output streamed to ``<stage>.log`` in ``workdir``."""
        values = {**values, "seed": str(self.config.seed)}
        argv = [_fill(argument, values, stage) for argument in _arguments(command)]
        env = {**os.environ, **{key: _fill(value, values, stage) for key, value in self.config.env.items()}}
        log = workdir / f"{stage}.log"
        shown = shlex.join(argv)
        with log.open("wb") as stream:
            stream.write(f"$ {shown}\n".encode())
            stream.flush()
            try:
                # Its own session, so that a timeout or an interrupt stops the command's children too.
                process = subprocess.Popen(argv, stdout=stream, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                           env=env, start_new_session=True)
            except OSError as error:
                raise LimmtError(f"the {stage} command `{shown}` could not start: {error.strerror or error}") from None
            try:
                code = process.wait(timeout=self.config.timeout_s)
            except subprocess.TimeoutExpired:
                _stop(process)
                raise LimmtError(f"the {stage} command `{shown}` ran past timeout_s = {self.config.timeout_s:g} s "
                                 f"and was stopped; the last lines of {log}:\n{_tail(log)}") from None
            except BaseException:  # an interrupt of limmt must not leave a trainer running
                _stop(process)
                raise
        if code != 0:
            status = f"was killed by signal {signal.Signals(-code).name}" if code < 0 else f"exited with code {code}"
            raise LimmtError(f"the {stage} command `{shown}` {status}; the last lines of {log}:\n{_tail(log)}")


def _library_index(folder: Path) -> str | None:
    """The motion-library index an export folder holds (from its ``export.json``), or None."""
    library = json.loads((folder / MANIFEST).read_text())["library"]
    return str(folder / library[0]) if library else None


def _fill(text: str, values: Mapping[str, str | None], stage: str) -> str:
    missing = [name for name in _placeholders(text) if values.get(name) is None]
    if missing:
        raise LimmtError(f"the {stage} command uses {{{missing[0]}}}, but the export format writes no "
                         f"motion-library index; use the export folder ({{motion_dir}} or {{test_dir}}) instead")
    return text.format_map(values)


def _stop(process: subprocess.Popen[bytes]) -> None:
    try:
        os.killpg(process.pid, signal.SIGKILL)
    except ProcessLookupError:  # it ended meanwhile
        pass
    process.wait()


def _tail(log: Path) -> str:
    with log.open("rb") as stream:
        stream.seek(max(0, log.stat().st_size - 64 * 1024))  # enough for the last lines of any sane log
        lines = stream.read().decode(errors="replace").splitlines()[-_LOG_TAIL_LINES:]
    return "\n".join(f"  {line}" for line in lines)


@limmt.hookimpl
def register_trackers(register: Register) -> None:
    register(CommandTracker)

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

The metrics file the evaluate command writes is described in :mod:`limmt.plugins.builtin.command_metrics`.
"""

from __future__ import annotations

import json
import os
import shlex
import signal
import string
import subprocess
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationInfo,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

import limmt
from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.plugins import get_registry
from limmt.plugins.builtin.command_metrics import read_metrics
from limmt.plugins.hookspecs import Register
from limmt.stages.export import MANIFEST, export_clip_list
from limmt.stages.track.tracker import Rollout, Tracker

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

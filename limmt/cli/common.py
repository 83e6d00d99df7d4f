"""What every command module of the ``limmt`` command line shares: the group classes, the stdout and stderr
consoles, the ``--json``, ``--scorer`` and executor options, the ``--set`` parser and the progress of long steps.

This module and the command modules import only Click, Rich and light parts of limmt at module level; each command
imports what it runs (torch, MuJoCo, matplotlib, zarr) when it runs, so ``limmt --help`` starts fast.
"""

from __future__ import annotations

import errno
import json
import os
import sys
import time
from collections.abc import Callable
from types import TracebackType
from typing import Any, TypeVar

import click
from rich.console import Console
from rich.measure import Measurement
from rich.table import Table

from limmt.errors import INTERRUPTED, WRITES_REFUSED, LimmtError, SpecError
from limmt.plugins import get_plugin_manager

F = TypeVar("F", bound=Callable[..., Any])

out = Console(soft_wrap=True)
"""Data: tables and figures (``--json`` prints with :func:`print_json` instead)."""
err = Console(stderr=True, soft_wrap=True)
"""Progress and messages, so that stdout stays data a script can read."""


class ListingGroup(click.Group):
    """A group that, run bare, lists its commands and exits 0 (Click's default is an error exit)."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, invoke_without_command=True, no_args_is_help=False, **kwargs)

    def invoke(self, ctx: click.Context) -> Any:
        result = super().invoke(ctx)
        if ctx.invoked_subcommand is None:
            click.echo(ctx.get_help())
        return result


class LimmtGroup(ListingGroup):
    """The root group: turns a ``LimmtError`` into a message and exit code 2 unless ``--debug`` is given, a file
    system that refuses a write (disk full, over quota, read-only) or a file it may not open (permission) into a
    message naming the file and exit code 1 (not 2: the command as typed is right, the file system refused it),
    Ctrl-C into a message and exit code 130 (commands that can say more, score and apply, say it first), and adds
    the plugins' commands (their ``register_commands`` hook) the first time a command is looked up or listed.

    Adding them imports the entry-point plugins (the built-ins, which add no commands, stay unimported: see
    :class:`limmt.plugins.manager.BuiltinPlugin`), so it waits until a command is looked up: importing the CLI,
    ``limmt --version`` and the tests that import ``cli`` stay fast, and ``limmt --help`` imports no component."""

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self._plugin_commands_added = False

    def invoke(self, ctx: click.Context) -> Any:
        try:
            return super().invoke(ctx)
        except LimmtError as error:
            if ctx.params.get("debug"):
                raise
            # A spec error is already one located line per problem.
            click.echo(str(error) if isinstance(error, SpecError) else f"Error: {error}", err=True)
            ctx.exit(2)
        except OSError as error:
            message = os_failure(error)
            if message is None or ctx.params.get("debug"):
                raise  # any other OSError is a bug to report, with its traceback
            # A note says where the write was refused (the step of limmt apply).
            click.echo("\n".join([message, *getattr(error, "__notes__", ())]), err=True)
            ctx.exit(1)
        except KeyboardInterrupt:
            # Every write is a commit, so what was committed before Ctrl-C is whole; 130 as the shell's own.
            click.echo(INTERRUPTED, err=True)
            ctx.exit(130)

    def get_command(self, ctx: click.Context, cmd_name: str) -> click.Command | None:
        self._add_plugin_commands()
        return super().get_command(ctx, cmd_name)

    def list_commands(self, ctx: click.Context) -> list[str]:
        self._add_plugin_commands()
        return super().list_commands(ctx)

    def _add_plugin_commands(self) -> None:
        if self._plugin_commands_added:
            return
        self._plugin_commands_added = True  # first, so that a plugin that looks a command up does not recurse
        pm = get_plugin_manager()
        for impl in pm.hook.register_commands.get_hookimpls():
            package, version = pm.origins.get(impl.plugin_name, ("(unknown)", ""))
            try:
                impl.function(cli=self)
            except Exception as error:  # a plugin's broken command must not take the CLI down
                pm.fail(impl.plugin_name, package, version, error)


def os_failure(error: OSError) -> str | None:
    """The one line for an ``OSError`` a user can act on, naming the file (``filename``, which
    :func:`limmt.errors.writing_to` supplies where the system gave none): a write refused whatever the file
    (:data:`~limmt.errors.WRITES_REFUSED`), or a file this user may not open. None for any other."""
    where = "a file the system did not name" if error.filename is None else str(error.filename)
    if error.errno in WRITES_REFUSED:
        # Stores and exports only ever commit whole steps, so the failed write took nothing that was there.
        return (f"Error: cannot write {where}: {error.strerror}; what was written before is kept: "
                f"{WRITES_REFUSED[error.errno]}")
    if error.errno in (errno.EACCES, errno.EPERM):
        return f"Error: {where}: {error.strerror}; change its permissions or choose another path"
    return None


def json_option(f: F) -> F:
    return click.option("json_", "--json", is_flag=True, help="Print JSON instead of a table.")(f)


def print_json(data: Any) -> None:
    click.echo(json.dumps(data, indent=2, default=str))


def scorer_option(f: F) -> F:
    """``--scorer NAME``: the Stage I scorer whose columns (kept clips, score) a command reads, through its roles."""
    return click.option("--scorer", "scorer_name", default="physics", show_default=True,
                        help="the scorer whose kept clips to use (`limmt plugins` lists them)")(f)


def executor_options(f: F) -> F:
    """``--workers``, ``--executor`` and ``--address``: where per-clip work runs."""
    from limmt.pipeline import EXECUTORS

    f = click.option("--address", help="The Dask scheduler, e.g. tcp://10.0.0.5:8786 (with --executor dask).")(f)
    f = click.option("--executor", "executor_kind", type=click.Choice(EXECUTORS),
                     help="local (default): a process pool here; dask: a Dask cluster; inline: this process. "
                          "Without it, a --config spec's executor: block decides.")(f)
    return click.option("--workers", type=click.IntRange(min=1),
                        help="Worker processes of the local pool (default: one per core).")(f)


def parse_settings(values: tuple[str, ...]) -> dict[str, Any]:
    """``--set KEY=VALUE`` options as a mapping, each value read as YAML (``--set alpha=0.9``, ``--set layout=x``)."""
    import yaml

    settings = {}
    for option in values:
        key, _, value = option.partition("=")
        if not value:
            raise click.BadParameter(f"expected KEY=VALUE, got {option!r}", param_hint="--set")
        settings[key] = yaml.safe_load(value)
    return settings


def provenance() -> dict[str, str]:
    """What a store records of the command that wrote it: the command line as typed."""
    return {"command": "limmt " + " ".join(sys.argv[1:])}


PROGRESS_INTERVAL_S = 10.0
"""Seconds between two plain progress lines when stderr is not a terminal (a log file, CI, a pipe); the environment
variable ``LIMMT_PROGRESS_INTERVAL`` overrides it (0: a line at every update)."""


def progress_interval() -> float:
    """The seconds between plain progress lines: ``LIMMT_PROGRESS_INTERVAL``, else :data:`PROGRESS_INTERVAL_S`."""
    value = os.environ.get("LIMMT_PROGRESS_INTERVAL")
    if value is None:
        return PROGRESS_INTERVAL_S
    try:
        seconds = float(value)
    except ValueError:
        seconds = float("nan")
    if not seconds >= 0:  # NaN too
        raise LimmtError(f"LIMMT_PROGRESS_INTERVAL must be a number of seconds, 0 or more; got {value!r}")
    return seconds


def compact(value: float) -> str:
    """A rate for a progress line, to two or three significant digits: 0.42, 7.5, 512, 2.1k, 38k, 1.2M."""
    if value < 10:
        return f"{value:.2g}"
    if value < 1000:
        return f"{value:.0f}"
    for scale, suffix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if value >= scale:
            scaled = value / scale
            return f"{scaled:.1f}{suffix}" if scaled < 10 else f"{scaled:.0f}{suffix}"
    raise AssertionError("unreachable: value >= 1000 here")


def clock(seconds: float) -> str:
    """A duration as m:ss, or h:mm:ss from an hour on: 1:20, 1:02:03."""
    hours, rest = divmod(round(seconds), 3600)
    minutes, whole = divmod(rest, 60)
    return f"{hours}:{minutes:02d}:{whole:02d}" if hours else f"{minutes}:{whole:02d}"


def progress_figures(done: int, total: int | None, unit: str, rate: float | None, seconds: float) -> dict[str, str]:
    """What a progress report shows of ``done`` of ``total`` (None: not known) ``unit`` at ``rate`` (units/s; None:
    not measured yet) after ``seconds``: ``count`` ("12,300/30,000 windows"), ``percent`` ("41 %", floored, so 100 %
    means all done), ``rate`` ("2.1k windows/s") and ``eta`` ("ETA 1:20"; "in 2:05" once all is done); a figure that
    is not known is ""."""
    named = f" {unit}" if unit else ""
    count = f"{done:,}{named}" if total is None else f"{done:,}/{total:,}{named}"
    percent = f"{100 * done // total} %" if total else ""
    eta = ""
    if total is not None and done >= total:
        eta = f"in {clock(seconds)}"
    elif total is not None and rate:
        eta = f"ETA {clock((total - done) / rate)}"
    return {"count": count, "percent": percent, "rate": f"{compact(rate)}{named}/s" if rate else "", "eta": eta}


class StepProgress:
    """The progress of one long step on stderr, whether or not stderr is a terminal.

    On a terminal: a transient rich bar (what, the bar, done/total, percent, rate, ETA, a note). Off
    one (a log file, CI, a pipe, Click's test runner): a plain line at most every ``interval`` seconds, e.g. ``embed:
    epoch 3/10, 12,300/30,000 windows, 41 %, 2.1k windows/s, ETA 1:20, loss 0.0123``, and, after any, one at the end
    of a step that finished (a step quicker than ``interval`` writes none: its command's summary says enough).

    The rate is measured over the current phase: a phase begins where the unit changes, ``done`` goes back or a known
    ``total`` changes (embed's cutting of windows, then its epochs, then its embedding pass; apply's steps), at that
    update when it reports nothing done yet, else at the update before it. Made by :func:`progress_bar`; the API
    layers take plain callbacks, which commands turn into :meth:`update` calls.
    """

    def __init__(self, name: str, unit: str = "", *, console: Console, interval: float,
                 clock: Callable[[], float] = time.monotonic) -> None:
        """``name``: the step (e.g. "embed"); ``unit``: what ``done`` counts (e.g. "clips") unless an update says;
        ``interval``: the seconds between plain lines; ``clock``: seconds, for the rate (tests pass a fake one)."""
        self.name, self.unit = name, unit
        self._console, self._interval, self._clock = console, interval, clock
        self._phase_start = self._written_at = clock()
        self._last: tuple[int, int | None, str, float] | None = None  # done, total, unit, time of the last update
        self._pending = ""  # the latest plain line, until written
        self._wrote = False  # whether any line was written, so that the last state is worth a line too
        self._bar: Any = None  # the rich Progress, on a terminal
        self._task: Any = None

    def __enter__(self) -> StepProgress:
        if self._console.is_terminal:
            from rich.progress import BarColumn, Progress, TextColumn

            # The figures of the plain line, so both say the same; a short bar leaves them room in 80 columns.
            fields = (TextColumn(f"{{task.fields[{key}]}}", markup=False)
                      for key in ("count", "percent", "rate", "eta", "note"))
            self._bar = Progress(TextColumn("{task.description}", style="bold", markup=False),
                                 BarColumn(bar_width=20), *fields, console=self._console, transient=True)
            self._bar.start()
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None,
                 traceback: TracebackType | None) -> None:
        self.stop()
        if kind is None and self._pending and self._wrote:  # a failed step ends with its error, not its progress
            self._write()

    def update(self, done: int, total: int | None = None, *, what: str = "", unit: str | None = None,
               note: str = "") -> None:
        """Report ``done`` of ``total`` (None: not known yet) in ``unit`` (default: the step's), while doing ``what``
        (e.g. "epoch 3/10"; "" for the step as a whole), with a ``note`` after the figures (e.g. "loss 0.0123")."""
        now, unit = self._clock(), self.unit if unit is None else unit
        new_phase = False
        if self._last is not None:
            last_done, last_total, last_unit, last_time = self._last
            new_phase = unit != last_unit or done < last_done or (total != last_total and last_total is not None)
            if new_phase:
                self._phase_start = now if done == 0 else last_time
        self._last = (done, total, unit, now)
        seconds = now - self._phase_start
        figures = progress_figures(done, total, unit, done / seconds if done and seconds > 0 else None, seconds)
        title = f"{self.name}: {what}" if what else self.name
        if self._bar is not None:
            if new_phase and self._task is not None:
                # A new task, not an update: rich cannot set a total back to unknown, and its time so far restarts.
                self._bar.remove_task(self._task)
                self._task = None
            if self._task is None:  # added at the first update, so a step that reports nothing shows no empty bar
                self._task = self._bar.add_task(title, total=total, completed=done, note=note, **figures)
            else:
                self._bar.update(self._task, description=title, total=total, completed=done, note=note, visible=True,
                                 **figures)
        elif done or total is not None:
            self._pending = f"{self.name}: " + ", ".join(part for part in (what, *figures.values(), note) if part)
            if now - self._written_at >= self._interval:
                self._write()
        else:  # nothing done of an unknown total (a step just begun): nothing to say, nor of the step before
            self._pending = ""

    def hide(self) -> None:
        """Hide the bar until the next :meth:`update` (e.g. while apply passes over steps that are up to date)."""
        if self._task is not None:
            self._bar.update(self._task, visible=False)

    def stop(self) -> None:
        """Take the bar away, e.g. before the message of a Ctrl-C."""
        if self._bar is not None:
            self._bar.stop()

    def _write(self) -> None:
        self._console.print(self._pending, markup=False, highlight=False)
        self._pending, self._written_at, self._wrote = "", self._clock(), True


def progress_bar(name: str, unit: str = "") -> StepProgress:
    """The progress of the step ``name`` (e.g. "embed") on stderr, counting ``unit`` (e.g. "clips"); see
    :class:`StepProgress`. Use it as a context manager."""
    return StepProgress(name, unit, console=err, interval=progress_interval())


def counted(count: int, noun: str, plural: str | None = None) -> str:
    """``count`` with thousands separators and ``noun``, in the plural unless ``count`` is 1: "1 clip", "1,200
    clips"; ``plural`` for a noun that does not take an -s ("stretches")."""
    return f"{count:,} {noun if count == 1 else plural or noun + 's'}"


def print_table(table: Table) -> None:
    """Print ``table`` (a :class:`rich.table.Table` of data) on stdout so that no number or name in it is ever cut
    with "…": on a terminal a cell too wide for its column folds onto more lines, and off one (piped, a CI log) the
    table is as wide as its widest cells, whatever width the console assumes there (80 columns, or ``COLUMNS``).
    Every table a command prints goes through here."""
    for column in table.columns:
        # Rich's default overflow cuts a long cell with "…", and it cuts a no_wrap column that does not fit too.
        column.overflow, column.no_wrap = "fold", False
    if out.is_terminal:
        out.print(table)
        return
    width = Measurement.get(out, out.options.update_width(sys.maxsize), table).maximum
    # A console of the table's own width: out.print caps a wider width at the console's.
    Console(file=out.file, width=width, soft_wrap=True).print(table)


def figure(value: Any) -> str:
    """A number for a table: floats to 4 significant digits, lists joined by commas."""
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(figure(v) for v in value)
    return str(value)

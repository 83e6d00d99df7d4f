"""What every command module of the ``limmt`` command line shares: the group classes, the stdout and stderr
consoles, the ``--json``, ``--scorer`` and executor options, the ``--set`` parser and the progress bar.

This module and the command modules import only Click, Rich and light parts of limmt at module level; each command
imports what it runs (torch, MuJoCo, matplotlib, zarr) when it runs, so ``limmt --help`` starts fast.
"""

from __future__ import annotations

import errno
import json
import sys
from collections.abc import Callable
from typing import Any, TypeVar

import click
from rich.console import Console
from rich.progress import BarColumn, MofNCompleteColumn, Progress, ProgressColumn, TextColumn, TimeElapsedColumn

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

    Loading the plugins imports every built-in component (MuJoCo among them), so it waits until a command needs
    it: importing the CLI, ``limmt --version`` and the tests that import ``cli`` stay fast."""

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
            click.echo(message, err=True)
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
    from limmt.pipeline.executor import EXECUTORS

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


def progress_bar(title: str, *columns: ProgressColumn, tail: tuple[ProgressColumn, ...] = ()) -> Progress:
    """A transient progress bar on stderr: ``title``, the bar, done/total, ``columns``, the time so far, ``tail``."""
    return Progress(TextColumn(title), BarColumn(), MofNCompleteColumn(), *columns, TimeElapsedColumn(), *tail,
                    console=err, transient=True)


def figure(value: Any) -> str:
    """A number for a table: floats to 4 significant digits, lists joined by commas."""
    if isinstance(value, float):
        return f"{value:.4g}"
    if isinstance(value, list):
        return ", ".join(figure(v) for v in value)
    return str(value)

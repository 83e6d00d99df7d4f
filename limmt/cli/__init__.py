"""The ``limmt`` command line. Data goes to stdout (a table, or JSON with ``--json``); progress and messages go to
stderr. A user error exits with code 2 and a short message, a write the file system refuses (disk full) with code 1
and a line naming the file, Ctrl-C with code 130; ``--debug`` shows the traceback instead.

This module is the root group and its wiring: each command group lives in a module of its own (``corpus``,
``score``, ``select``, ...) as a thin layer over the API, and what they share is in :mod:`limmt.cli.common`.
Plugins add their commands to the root group through the ``register_commands`` hook (see
:class:`limmt.cli.common.LimmtGroup`).
"""

from __future__ import annotations

import click

import limmt
from limmt.cli import analyze, apply, corpus, embed, plugins, report, retarget, robot, score, select, spec, track, view
from limmt.cli.common import LimmtGroup


@click.group(cls=LimmtGroup)
@click.version_option(limmt.__version__, prog_name="limmt")
@click.option("--debug", is_flag=True, help="Show tracebacks instead of one-line errors.")
def cli(debug: bool) -> None:
    """Curate humanoid motion data for whole-body motion tracking (the LIMMT pipeline)."""


COMMANDS: tuple[click.Command, ...] = (
    corpus.corpus, robot.robot, retarget.retarget, score.score, embed.embed, select.select, analyze.analyze,
    track.track, apply.apply_spec, report.report, spec.spec, plugins.plugins, view.view,
)
"""The built-in commands and groups, each from its module; Click lists them by name."""

for _command in COMMANDS:
    cli.add_command(_command)


def main() -> None:
    cli(prog_name="limmt")

"""The hooks a limmt plugin implements. Each ``register_<kind>`` hook receives a ``register`` callable; call it once
per component the plugin provides::

    import limmt

    @limmt.hookimpl
    def register_scorers(register):
        register(MyScorer)

A component is an object (or class) with a ``name`` attribute, unique within its kind; components that a spec can
configure also carry a pydantic ``Config`` model that forbids unknown keys. Plugins are found through the ``limmt``
entry-point group: ``[project.entry-points.limmt] myplugin = "myplugin"``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING, Any

import pluggy

if TYPE_CHECKING:
    import click

hookspec = pluggy.HookspecMarker("limmt")

Register = Callable[[Any], None]


@hookspec
def register_formats(register: Register) -> None:
    """Register motion-file formats: instances of ``limmt.formats.MotionFormat``."""


@hookspec
def register_penalties(register: Register) -> None:
    """Register physics penalty terms (``PenaltyTerm`` subclasses, ``limmt.stages.score.penalty``) for the physics
    scorer."""


@hookspec
def register_scorers(register: Register) -> None:
    """Register clip scorers (Stage I): physics feasibility and its penalty terms."""


@hookspec
def register_embedders(register: Register) -> None:
    """Register motion embedders (Stage II)."""


@hookspec
def register_samplers(register: Register) -> None:
    """Register subset samplers (Stage III) and their baselines."""


@hookspec
def register_trackers(register: Register) -> None:
    """Register tracking-policy trainers and evaluators."""


@hookspec
def register_commands(cli: click.Group) -> None:
    """Add commands or groups to the ``limmt`` command line."""

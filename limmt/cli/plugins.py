"""``limmt plugins``: the components the loaded plugins registered, with each penalty term's weight in S_phy, and
``limmt plugins new``, which writes a new plugin package."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import click
from rich.table import Table

from limmt.cli.common import err, json_option, print_json, print_table
from limmt.errors import LimmtError
from limmt.plugins import get_registry
from limmt.plugins.registry import KIND_SINGULAR, Component
from limmt.plugins.scaffold import TEMPLATES, plugin_names, write_plugin


def term_weight(term: Any) -> dict[str, Any]:
    """A penalty term's ``unit``, default ``weight`` (None for a term whose ``Config`` has no weight) and whether
    that weight ``changes_s_phy``: a term with a non-zero default weight lowers every S_phy scored where it is
    installed, unless a spec sets its weight to 0."""
    fields = getattr(getattr(term, "Config", None), "model_fields", {})
    weight = fields["weight"].get_default(call_default_factory=True) if "weight" in fields else None
    return {"unit": getattr(term, "unit", ""), "weight": weight, "changes_s_phy": bool(weight)}


def _weight_cell(row: dict[str, Any]) -> str:
    if row["kind"] != "penalties":
        return ""
    if row["weight"] is None:
        return "no weight setting"
    return f"{row['weight']:g} per {row['unit']}" if row["changes_s_phy"] else "0: recorded only"


@click.group("plugins", invoke_without_command=True)
@json_option
@click.pass_context
def plugins(ctx: click.Context, json_: bool) -> None:
    """List the registered components: name, kind, plugin, package and version; for a penalty term also its default
    weight in S_phy (S_phy points per unit of the term; 0: recorded, S_phy unchanged).

    `limmt plugins new KIND NAME` writes a new plugin package to start from."""
    if ctx.invoked_subcommand is not None:
        return
    components = get_registry().components()
    rows = [_row(component) for component in components]
    if json_:
        print_json(rows)
        return
    table = Table("kind", "name", "package", "version", "S_phy weight", "description")
    for row in rows:
        table.add_row(row["kind"], row["name"], row["package"], row["version"], _weight_cell(row), row["description"])
    print_table(table)
    for row in rows:
        # limmt's own terms define S_phy; another package's weighted term changes every score of this environment.
        if row["kind"] == "penalties" and row["changes_s_phy"] and row["package"] != "limmt":
            err.print(f"Note: penalty term {row['name']!r} of {row['package']} {row['version']} weighs "
                      f"{row['weight']:g} S_phy points per {row['unit']} by default: installed here, it changes every "
                      f"physics score (S_phy, keep) scored in this environment; `score: {{type: physics, terms: "
                      f"{{{row['name']}: {{weight: 0}}}}}}` in a spec leaves it out of S_phy", markup=False,
                      highlight=False)


def _row(component: Component) -> dict[str, Any]:
    row = {"name": component.name, "kind": component.kind, "plugin": component.plugin, "package": component.package,
           "version": component.version, "description": component.description}
    return {**row, **term_weight(component.obj)} if component.kind == "penalties" else row


@plugins.command("new", short_help="Write a new plugin package to start from.")
@click.argument("kind", type=click.Choice(list(TEMPLATES)))
@click.argument("name")
@click.option("--out", "out_dir", type=click.Path(path_type=Path),
              help="The folder to write the package into, new or empty [default: ./limmt-NAME].")
def new(kind: str, name: str, out_dir: Path | None) -> None:
    """Write a new plugin package, a KIND component called NAME, to start from.

    The package holds pyproject.toml with the `limmt` entry point, a module with a minimal working component, its
    tests (with limmt.testing's fixtures) and a README. NAME is lower-case letters and digits, words joined by '-' or
    '_' (e.g. knee_height): the component's name, with module limmt_NAME and package limmt-NAME. `pip install -e DIR`
    installs it; `limmt plugins` then lists it."""
    names = plugin_names(name)
    registry = get_registry()
    registry_kind = TEMPLATES[kind].kind
    if registry.has(registry_kind, names.component):
        owner = registry.get(registry_kind, names.component)
        raise LimmtError(f"a {KIND_SINGULAR[registry_kind]} named {name!r} is already registered (by {owner.package}); "
                         f"choose another NAME")
    if kind == "term":
        from limmt.stages.score.physics import COLUMN_PREFIX, PhysicsScorer

        # A term's column is scores/physics/<name>: it must not be one of the columns the scorer writes itself.
        own = sorted(path.removeprefix(COLUMN_PREFIX) for path in PhysicsScorer.roles.values())
        if names.component in own:
            raise LimmtError(f"the physics scorer writes scores/physics/{name} itself, so a term cannot be called "
                             f"{name!r} (nor any of: {', '.join(own)}); choose another NAME")
    folder = out_dir or Path(names.distribution)
    written = write_plugin(kind, names, folder)
    err.print(f"Wrote {names.distribution} (the {KIND_SINGULAR[registry_kind]} {names.component!r}) to {folder}: "
              f"{', '.join(path.relative_to(folder).as_posix() for path in written)}.\n"
              f"Next: pip install -e '{folder}[test]' && pytest {folder / 'tests'}; `limmt plugins` then lists "
              f"{names.component!r}.", markup=False, highlight=False)

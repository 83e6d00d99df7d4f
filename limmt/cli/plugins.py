"""``limmt plugins``: the components the loaded plugins registered."""

from __future__ import annotations

import click
from rich.table import Table

from limmt.cli.common import json_option, out, print_json
from limmt.plugins import get_registry


@click.command("plugins")
@json_option
def plugins(json_: bool) -> None:
    """List the registered components: name, kind, plugin, package and version."""
    rows = [{"name": c.name, "kind": c.kind, "plugin": c.plugin, "package": c.package, "version": c.version,
             "description": c.description} for c in get_registry().components()]
    if json_:
        print_json(rows)
        return
    table = Table("kind", "name", "package", "version", "description")
    for row in rows:
        table.add_row(row["kind"], row["name"], row["package"], row["version"], row["description"])
    out.print(table)

"""``limmt spec``: check spec files and print their schema and reference."""

from __future__ import annotations

from pathlib import Path

import click

from limmt.cli.common import ListingGroup, err, print_json


@click.group(cls=ListingGroup)
def spec() -> None:
    """Check spec files and print their schema."""


@spec.command("validate")
@click.argument("file", type=click.Path(path_type=Path))
def spec_validate(file: Path) -> None:
    """Check a spec file; print every problem as FILE:LINE:COL: message and exit 2, or exit 0 when valid."""
    from limmt.pipeline.spec import load_spec

    load_spec(file)
    err.print(f"{file}: valid", highlight=False)


@spec.command("reference")
def spec_reference() -> None:
    """Print every spec key and every option of the installed plugins as Markdown (README's spec reference)."""
    from limmt.pipeline.spec_reference import spec_reference as reference

    click.echo(reference(), nl=False)


@spec.command("schema")
def spec_schema() -> None:
    """Print the JSON Schema of spec files, for the plugins installed now."""
    from limmt.pipeline.spec import spec_json_schema

    print_json(spec_json_schema())

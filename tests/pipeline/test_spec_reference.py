"""limmt.pipeline.spec_reference: the Markdown reference of every spec key, and README's copy of it."""

from __future__ import annotations

from pathlib import Path

from limmt.pipeline.spec_reference import spec_reference
from limmt.plugins.manager import build_plugin_manager

README = Path(__file__).resolve().parents[2] / "README.md"
START, END = "<!-- spec-reference:start -->", "<!-- spec-reference:end -->"


def test_reference_lists_every_stage_component_and_option() -> None:
    text = spec_reference(build_plugin_manager(load_entrypoints=False).registry)
    for expected in ("#### `type: physics`", "| `threshold` | `float` | `90.0` |", "#### `type: wfps`",
                     "#### `type: pae`", "| `window_s` |", "#### `type: gmr_pkl`", "### `report`",
                     "| `sweep` |", "`Path \\| None`"):
        assert expected in text, expected


def test_readme_carries_the_generated_reference() -> None:
    readme = README.read_text()
    assert START in readme and END in readme, "README.md lacks the spec reference markers"
    section = readme.split(START, 1)[1].split(END, 1)[0].strip("\n")
    generated = spec_reference(build_plugin_manager(load_entrypoints=False).registry).strip("\n")
    assert section == generated, "README's spec reference is stale: regenerate it with `limmt spec reference`"

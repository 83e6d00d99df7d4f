"""Every ready-made spec in specs/ validates against the built-in plugins."""

from __future__ import annotations

from pathlib import Path

import pytest

from limmt.pipeline.spec import load_spec
from limmt.plugins.manager import build_plugin_manager

SPECS = sorted((Path(__file__).resolve().parents[2] / "specs").glob("*.yaml"))


@pytest.mark.parametrize("path", SPECS, ids=[p.name for p in SPECS])
def test_spec_is_valid(path):
    spec = load_spec(path, build_plugin_manager(load_entrypoints=False).registry)
    assert spec.corpus is not None


def test_there_are_specs():
    assert SPECS

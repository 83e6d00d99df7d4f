"""limmt.plugin_api: one surface for plugin authors. Every name it lists resolves; README's plugin section lists
them; the example plugins under examples/ import nothing of limmt past it (their tests also use limmt.testing)."""

from __future__ import annotations

import ast
import importlib
import re
import subprocess
import sys
from pathlib import Path

import pytest

import limmt.plugin_api as plugin_api

ROOT = Path(__file__).resolve().parents[1]
EXAMPLES = ROOT / "examples"


def test_every_name_resolves_to_its_home_module():
    for name in plugin_api.__all__:
        home = importlib.import_module(plugin_api._EXPORTS[name])
        assert getattr(plugin_api, name) is getattr(home, name), name
    with pytest.raises(AttributeError, match="it exports: .*Scorer"):
        plugin_api.NoSuchThing  # noqa: B018


def test_importing_it_loads_nothing_heavy():
    code = ("import sys, limmt.plugin_api; heavy = [m for m in ('mujoco', 'zarr', 'torch', 'matplotlib') "
            "if m in sys.modules]; print(','.join(heavy))")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert done.stdout.strip() == ""


def test_readme_lists_the_surface():
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("`limmt.plugin_api`"):]
    missing = [name for name in plugin_api.__all__ if f"`{name}`" not in section]
    assert not missing, f"README's plugin section does not list: {', '.join(missing)}"


def _limmt_imports(path: Path) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names if alias.name.split(".")[0] == "limmt"]
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] == "limmt":
            found.append((node.lineno, node.module))
    return found


def reach_past_the_api(path: Path, root: Path = ROOT) -> list[str]:
    """The imports of ``path`` that reach into limmt past ``limmt.plugin_api`` (and, in tests, ``limmt.testing``)."""
    allowed = {"limmt.plugin_api"} | ({"limmt.testing"} if "tests" in path.relative_to(root).parts else set())
    return [f"{path.relative_to(root)}:{line} imports {module}" for line, module in _limmt_imports(path)
            if module not in allowed]


def test_the_examples_import_only_the_plugin_api():
    sources = sorted(EXAMPLES.rglob("*.py"))
    assert len(sources) >= 4
    reached = [problem for path in sources for problem in reach_past_the_api(path)]
    assert not reached, "\n".join(reached)


def test_the_check_catches_a_reach_past_it(tmp_path):
    (tmp_path / "tests").mkdir()
    plugin, test = tmp_path / "plugin.py", tmp_path / "tests" / "test_plugin.py"
    plugin.write_text("from limmt.plugin_api import Scorer\nfrom limmt.stages.score.physics import COLUMN_PREFIX\n")
    test.write_text("import limmt.testing\nfrom limmt.testing import invoke\nfrom limmt.cli import cli\n")
    assert [re.sub(r":\d+", "", p) for p in reach_past_the_api(plugin, tmp_path)] == [
        "plugin.py imports limmt.stages.score.physics"]
    assert [re.sub(r":\d+", "", p) for p in reach_past_the_api(test, tmp_path)] == [
        "tests/test_plugin.py imports limmt.cli"]

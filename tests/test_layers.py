"""The package layout: every import inside limmt points down the layer order, and no two packages import each other
in a circle (DESIGN.md's layers, README's "Where things live"). Read from the AST, so an import inside a function
counts; imports under ``if TYPE_CHECKING:`` do not (they never run)."""

from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "limmt"

LAYERS: tuple[tuple[str, ...], ...] = (
    ("limmt", "limmt.errors", "limmt.jsonable", "limmt.lazy", "limmt.quaternion", "limmt.timeseries", "limmt.robots"),
    ("limmt.plugins",),
    ("limmt.robot", "limmt.human"),
    ("limmt.formats",),
    ("limmt.retarget",),
    ("limmt.stages",),
    ("limmt.plugins.builtin",),
    ("limmt.report",),
    ("limmt.pipeline",),
    ("limmt.view",),
    ("limmt.cli", "limmt.__main__"),
    ("limmt.plugin_api", "limmt.testing"),
)
"""Lowest first. A module belongs to the longest prefix listed; ``limmt`` alone is the package's ``__init__``."""


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def layer_of(module: str) -> tuple[int, str]:
    """The layer index and the prefix that placed ``module`` there."""
    best = (-1, "")
    for index, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            exact = prefix == "limmt"
            if (module == prefix if exact else module == prefix or module.startswith(prefix + ".")) and len(
                    prefix) > len(best[1]):
                best = (index, prefix)
    assert best[0] >= 0, f"{module} is in no layer; add it to LAYERS and to README's map"
    return best


def room_of(module: str) -> str:
    """The package a module lives in, for the cycle check: ``limmt.stages.score.run`` -> ``limmt.stages.score``,
    ``limmt.formats.corpus`` -> ``limmt.formats``; a top-level module is its own."""
    parts = module.split(".")
    deep = 3 if parts[1:2] == ["stages"] or parts[1:3] == ["plugins", "builtin"] else 2
    return ".".join(parts[:deep])


def _type_checking_nodes(tree: ast.AST) -> set[int]:
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped.update(id(child) for child in ast.walk(node))
    return skipped


def imports_of(path: Path) -> list[tuple[int, str]]:
    """(line, imported limmt module) for every import in the file that runs."""
    tree = ast.parse(path.read_text(), str(path))
    skipped = _type_checking_nodes(tree)
    own = module_name(path)
    found = []
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names if alias.name.split(".")[0] == "limmt"]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = own.split(".") if path.name == "__init__.py" else own.split(".")[:-1]
                base = base[: len(base) - node.level + 1]
                target = ".".join(base + ([node.module] if node.module else []))
            else:
                target = node.module or ""
            if target.split(".")[0] != "limmt":
                continue
            for alias in node.names:  # `from limmt.stages.embed import pae` imports the module limmt.stages.embed.pae
                sub = f"{target}.{alias.name}"
                is_module = PACKAGE.joinpath(*sub.split(".")[1:]).with_suffix(".py").exists() or PACKAGE.joinpath(
                    *sub.split(".")[1:], "__init__.py").exists()
                found.append((node.lineno, sub if is_module else target))
    return found


def all_imports() -> list[tuple[str, int, str]]:
    return [(module_name(path), line, target) for path in sorted(PACKAGE.rglob("*.py"))
            for line, target in imports_of(path)]


def test_no_module_imports_a_higher_layer():
    upward = []
    for module, line, target in all_imports():
        (own, own_prefix), (theirs, their_prefix) = layer_of(module), layer_of(target)
        if theirs > own:
            upward.append(f"{module}:{line} imports {target} ({their_prefix} sits above {own_prefix})")
    assert not upward, "imports that point up the layers:\n" + "\n".join(upward)


def test_no_cycle_between_packages():
    edges: dict[str, set[str]] = {}
    for module, _, target in all_imports():
        source, sink = room_of(module), room_of(target)
        if source != sink and not source.startswith(sink + ".") and not sink.startswith(source + "."):
            edges.setdefault(source, set()).add(sink)
    cycles = []
    for start in sorted(edges):
        stack, seen = [(start, [start])], set()
        while stack:
            node, trail = stack.pop()
            for nxt in sorted(edges.get(node, ())):
                if nxt == start:
                    cycles.append(" -> ".join(trail + [start]))
                elif nxt not in seen:
                    seen.add(nxt)
                    stack.append((nxt, trail + [nxt]))
    assert not cycles, "packages that import each other in a circle:\n" + "\n".join(sorted(set(cycles)))


def test_every_package_has_a_layer():
    for path in PACKAGE.rglob("*.py"):
        layer_of(module_name(path))


def test_layers_and_rooms_are_read_as_documented():
    assert layer_of("limmt.pipeline.apply")[0] > layer_of("limmt.stages.score.run")[0]
    assert layer_of("limmt.plugins.builtin.scorers")[0] > layer_of("limmt.stages.score.run")[0] > layer_of(
        "limmt.plugins.registry")[0]
    assert layer_of("limmt.robot.replay")[0] == layer_of("limmt.human.fk")[0] < layer_of("limmt.formats.clip")[0]
    assert room_of("limmt.stages.score.run") == "limmt.stages.score"
    assert room_of("limmt.plugins.builtin.scorers") == "limmt.plugins.builtin"
    assert room_of("limmt.formats.corpus") == "limmt.formats"
    assert room_of("limmt.errors") == "limmt.errors"

"""README's "Where things live" map names every package and top-level module of limmt, and nothing that is gone."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def mapped() -> list[str]:
    readme = (ROOT / "README.md").read_text()
    section = readme[readme.index("## Where things live"):]
    section = section[: section.index("\n## ", 1)]
    return re.findall(r"^\| `(limmt/[^`]*)` \|", section, re.M)


def present() -> set[str]:
    """Every room: a top-level package or module, each stage under ``limmt/stages/``, and the built-in plugins
    (a package inside a room, e.g. ``limmt/formats/synthetic/``, belongs to its room's line)."""
    package = ROOT / "limmt"
    found = {f"limmt/{path.name}" for path in package.glob("*.py") if path.stem not in ("__init__", "__main__")}
    found |= {f"limmt/{path.name}/" for path in package.iterdir() if (path / "__init__.py").exists()}
    stages = package / "stages"
    found.discard("limmt/stages/")
    found |= {f"limmt/stages/{path.name}" + ("/" if path.is_dir() else "") for path in stages.iterdir()
              if path.suffix == ".py" and path.stem != "__init__" or (path / "__init__.py").exists()}
    found.add("limmt/plugins/builtin/")
    return found


def test_the_map_matches_the_folders():
    listed = mapped()
    assert len(listed) == len(set(listed)), "a package is listed twice"
    missing, gone = present() - set(listed), set(listed) - present()
    assert not missing, f"README's map lacks: {', '.join(sorted(missing))}"
    assert not gone, f"README's map lists what is not there: {', '.join(sorted(gone))}"

"""The wheel carries the robot descriptions, so a plain `pip install .` works as well as an editable one."""

from __future__ import annotations

import importlib.util
import re
import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

from limmt.plugins.scaffold import TEMPLATES
from limmt.view.server import ASSETS

ROOT = Path(__file__).resolve().parents[1]


def test_the_wheel_ships_robots_and_the_entry_points(tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "limmt", source / "limmt", symlinks=True,  # without the extension built in place here
                    ignore=shutil.ignore_patterns("__pycache__", "*.so", "*.pyd"))
    shutil.copytree(ROOT / "robots", source / "robots", ignore=shutil.ignore_patterns("__pycache__"))
    build = "import sys, setuptools.build_meta as b; print(b.build_wheel(sys.argv[1]))"
    result = subprocess.run([sys.executable, "-c", build, str(tmp_path)], cwd=source, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    wheel = zipfile.ZipFile(tmp_path / result.stdout.strip().splitlines()[-1])
    names = wheel.namelist()
    assert "limmt/robots/g1/robot.yaml" in names and "limmt/robots/__init__.py" in names
    templates = {f"limmt/plugins/templates/{path.name}" for path in (ROOT / "limmt/plugins/templates").iterdir()}
    assert len(templates) == 2 + 2 * len(TEMPLATES) and templates <= set(names)  # what `limmt plugins new` copies
    assert {f"limmt/view/assets/{name}" for name, _ in ASSETS.values()} <= set(names)  # the page of `limmt view`
    text = wheel.read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert "limmt = limmt.__main__:main" in text and "limmt = limmt.testing" in text
    if importlib.util.find_spec("limmt.formats._crc32c") is not None:  # it compiles here, so the wheel builds it too
        assert any(re.fullmatch(r"limmt/formats/_crc32c\..*\.(so|pyd)", name) for name in names), names


def test_pyproject_comments_speak_of_what_is_there():
    """Issue 19, item 11: a comment cited a design file that is not in the repository, and a dependency's comment sat
    on another dependency's line."""
    text = (ROOT / "pyproject.toml").read_text()
    for cited in re.findall(r"#.*?\b([\w./-]+\.(?:md|py|toml|yaml))\b", text):
        assert (ROOT / cited).exists(), f"pyproject.toml cites {cited}, which is not in the repository"
    described = {"imageio-ffmpeg": "MP4", "matplotlib": "plots", "dask": "executor"}
    for line in text.splitlines():
        package = re.match(r'\s*"([\w-]+)', line)
        if package and "#" in line and package.group(1) in described:
            assert described[package.group(1)] in line.split("#", 1)[1], line
            assert line.count("#") == 1, f"two comments on one line: {line}"

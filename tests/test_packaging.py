"""The wheel carries the robot descriptions, so a plain `pip install .` works as well as an editable one."""

from __future__ import annotations

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_the_wheel_ships_robots_and_the_entry_points(tmp_path):
    source = tmp_path / "src"
    source.mkdir()
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    shutil.copytree(ROOT / "limmt", source / "limmt", symlinks=True,
                    ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "robots", source / "robots", ignore=shutil.ignore_patterns("__pycache__"))
    build = "import sys, setuptools.build_meta as b; print(b.build_wheel(sys.argv[1]))"
    result = subprocess.run([sys.executable, "-c", build, str(tmp_path)], cwd=source, capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    wheel = zipfile.ZipFile(tmp_path / result.stdout.strip().splitlines()[-1])
    names = wheel.namelist()
    assert "limmt/robots/g1/robot.yaml" in names and "limmt/robots/__init__.py" in names
    text = wheel.read(next(n for n in names if n.endswith("entry_points.txt"))).decode()
    assert "limmt = limmt.__main__:main" in text and "limmt = limmt.testing" in text

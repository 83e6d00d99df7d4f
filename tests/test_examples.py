"""The example third-party plugins under examples/ pass their own tests against this limmt; an installed one is
found through its entry point."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from importlib.metadata import PackageNotFoundError, distribution
from pathlib import Path

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"
EXAMPLE = EXAMPLES / "limmt-example-plugin"
TRACKER_EXAMPLE = EXAMPLES / "limmt-tracker-example"


def run_suite(example: Path) -> subprocess.CompletedProcess:
    """The example's own tests in a child process, its module importable whether or not it is installed."""
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(example), os.environ.get("PYTHONPATH", "")])}
    return subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(example / "tests")],
                          capture_output=True, text=True, env=env, cwd=example, timeout=300)


def test_example_plugin_suite():
    result = run_suite(EXAMPLE)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "2 passed" in result.stdout


def test_tracker_example_suite():
    result = run_suite(TRACKER_EXAMPLE)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "5 passed" in result.stdout


def limmt_process(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "limmt", *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def test_the_installed_tracker_example_is_listed_and_its_tracker_validates_in_a_spec(tmp_path):
    try:
        distribution("limmt-tracker-example")
    except PackageNotFoundError:
        pytest.skip("limmt-tracker-example is not installed (CI installs it: pip install -e "
                    "examples/limmt-tracker-example)")
    listed = limmt_process("plugins", "--json", cwd=tmp_path)
    assert listed.returncode == 0, listed.stderr
    ours = {(row["kind"], row["name"]) for row in json.loads(listed.stdout)
            if row["package"] == "limmt-tracker-example" and row["plugin"] == "tracker-example"}
    assert ours == {("trackers", "nearest-pose"), ("penalties", "arm_reach")}
    (tmp_path / "spec.yaml").write_text("corpus: {store: c.zarr}\ntrack: {type: nearest-pose, stride: 2}\n")
    checked = limmt_process("spec", "validate", "spec.yaml", cwd=tmp_path)
    assert checked.returncode == 0, checked.stdout + checked.stderr

"""``limmt --help`` starts fast: listing the commands imports none of the heavy libraries the components use, and
a plugin's commands are still listed and run."""

from __future__ import annotations

import json
import os
import subprocess
import sys

from tests.plugin_helpers import GOOD, install_fake_plugin

HEAVY = ("mujoco", "torch", "zarr", "matplotlib")
"""Libraries that each cost tens to hundreds of milliseconds to import and that no command listing needs."""

HELP_THEN_MODULES = """
import json, sys
from limmt.cli import main
sys.argv = ["limmt", "--help"]
try:
    main()
except SystemExit:
    pass
print(json.dumps(sorted(name for name in {heavy!r} if name in sys.modules)))
"""


def _help_in_a_child(env: dict[str, str] | None = None) -> subprocess.CompletedProcess[str]:
    """``limmt --help`` in a fresh interpreter, which then prints the heavy modules it has imported (last line)."""
    return subprocess.run([sys.executable, "-c", HELP_THEN_MODULES.format(heavy=HEAVY)], capture_output=True,
                          text=True, env={**os.environ, **(env or {})}, timeout=60)


def test_help_imports_no_heavy_library():
    result = _help_in_a_child()
    assert result.returncode == 0, result.stderr
    assert "corpus" in result.stdout and "score" in result.stdout
    assert json.loads(result.stdout.splitlines()[-1]) == []


def test_help_lists_a_plugins_command_without_importing_the_builtins(tmp_path):
    site = tmp_path / "site"
    install_fake_plugin(site, "limmt-toy", "limmt_toy", GOOD, version="1.2")
    env = {"PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    result = _help_in_a_child(env)
    assert result.returncode == 0, result.stderr
    assert "A command from a plugin." in result.stdout
    assert json.loads(result.stdout.splitlines()[-1]) == []

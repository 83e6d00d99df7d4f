"""`limmt plugins new`: a package for each kind of component that installs, is listed by `limmt plugins` and passes
its own tests; and `limmt plugins` showing each penalty term's default weight in S_phy (issue 19, item 5)."""

from __future__ import annotations

import importlib.util
import json
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from click.testing import CliRunner

from limmt.cli import cli
from limmt.plugins import get_registry
from limmt.plugins.scaffold import TEMPLATES
from tests.plugin_helpers import install_fake_plugin


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def load_module(path: Path):
    """The generated module at ``path``, imported without installing it."""
    spec = importlib.util.spec_from_file_location(path.stem, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize("kind", list(TEMPLATES))
def test_each_kind_writes_a_package_whose_module_registers_the_component(kind, tmp_path, limmt_plugin_manager):
    name = f"demo-{kind}"
    result = run("plugins", "new", kind, name, "--out", tmp_path / "pkg")
    assert result.exit_code == 0, result.output
    module = f"limmt_demo_{kind}"
    files = sorted(path.relative_to(tmp_path / "pkg").as_posix() for path in (tmp_path / "pkg").rglob("*")
                   if path.is_file())
    assert files == sorted(["README.md", "pyproject.toml", f"{module}.py", f"tests/test_{module}.py"])
    assert f"Wrote limmt-demo-{kind}" in result.stderr and "pip install -e" in result.stderr
    project = tomllib.loads((tmp_path / "pkg" / "pyproject.toml").read_text())
    assert project["project"]["name"] == f"limmt-demo-{kind}"
    assert project["project"]["entry-points"]["limmt"] == {name: module}
    assert project["tool"]["setuptools"]["py-modules"] == [module]
    test_text = (tmp_path / "pkg" / "tests" / f"test_{module}.py").read_text()
    assert f"import {module} as plugin" in test_text and "limmt_plugin_manager" in test_text
    limmt_plugin_manager.register(load_module(tmp_path / "pkg" / f"{module}.py"), name=name)
    component = get_registry().get(TEMPLATES[kind].kind, name)
    assert component.obj.__module__ == module and component.description  # a class, or a format's instance


def test_bad_names_and_folders_are_refused_and_nothing_is_written(tmp_path):
    for bad in ("Knee", "9lives", "knee height", "knee--height", "knee_", "limmt.knee"):
        result = run("plugins", "new", "term", bad, "--out", tmp_path / "pkg")
        assert result.exit_code == 2 and f"plugin name {bad!r} is not allowed" in result.stderr, bad
        assert "lower-case letters and digits" in result.stderr
    unknown = run("plugins", "new", "filter", "knee", "--out", tmp_path / "pkg")
    assert unknown.exit_code == 2 and "'format', 'term', 'scorer', 'embedder', 'sampler', 'tracker'" in unknown.stderr
    taken = run("plugins", "new", "term", "jerk", "--out", tmp_path / "pkg")
    assert taken.exit_code == 2 and "a penalty term named 'jerk' is already registered (by limmt)" in taken.stderr
    column = run("plugins", "new", "term", "s_phy", "--out", tmp_path / "pkg")
    assert column.exit_code == 2 and "writes scores/physics/s_phy itself" in column.stderr
    shadow = run("plugins", "new", "format", "motion", "--out", tmp_path / "pkg")
    assert shadow.exit_code == 2 and "makes the class MotionFormat, which the format module imports" in shadow.stderr
    assert not (tmp_path / "pkg").exists()
    (tmp_path / "full").mkdir()
    (tmp_path / "full" / "notes.txt").write_text("mine")
    full = run("plugins", "new", "sampler", "first", "--out", tmp_path / "full")
    assert full.exit_code == 2 and "is not empty" in full.stderr
    assert [path.name for path in (tmp_path / "full").iterdir()] == ["notes.txt"]
    (tmp_path / "file").write_text("")
    assert "is a file" in run("plugins", "new", "sampler", "first", "--out", tmp_path / "file").stderr
    (tmp_path / "empty").mkdir()
    assert run("plugins", "new", "sampler", "first", "--out", tmp_path / "empty").exit_code == 0
    assert (tmp_path / "empty" / "limmt_first.py").is_file()


def test_the_default_folder_is_named_after_the_package(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert run("plugins", "new", "tracker", "statue").exit_code == 0
    assert (tmp_path / "limmt-statue" / "limmt_statue.py").is_file()


BUILD = "import sys, setuptools.build_meta as backend; backend.build_wheel(sys.argv[1])"
"""Build the wheel of the package in the working folder into the folder the argument names."""


# The slow one (8 s on an idle 2-core machine, 14 s on a busy one): six packages built and installed by pip, their
# tests run and `limmt plugins` listing them, each in a child process.
def test_generated_packages_install_are_listed_and_pass_their_own_tests(tmp_path):
    if importlib.util.find_spec("pip") is None:
        pytest.skip("pip is not installed in this environment, so nothing can be installed with it")
    packages = {kind: tmp_path / f"limmt-first-{kind}" for kind in TEMPLATES}
    for kind, folder in packages.items():
        assert run("plugins", "new", kind, f"first_{kind}", "--out", folder).exit_code == 0
    ruff = shutil.which("ruff", path=str(Path(sys.executable).parent))
    if ruff:  # a package to start from should be lint-clean as it stands (limmt is third-party there)
        for folder in packages.values():
            lint = subprocess.run([ruff, "check", "--isolated", "--select", "F,I,E,W,B", "--line-length", "120", "."],
                                  cwd=folder, capture_output=True, text=True)
            assert lint.returncode == 0, lint.stdout
    wheels, site = tmp_path / "wheels", tmp_path / "site"
    # Each package built as pip builds it (its PEP 517 backend, setuptools), the six at once.
    builds = [subprocess.Popen([sys.executable, "-c", BUILD, str(wheels)], cwd=folder, stdout=subprocess.PIPE,
                               stderr=subprocess.STDOUT, text=True) for folder in packages.values()]
    for build in builds:
        output = build.communicate(timeout=300)[0]
        assert build.returncode == 0, output
    # No network: no index, no dependencies (limmt is here already).
    install = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-index", "--no-deps", "--target",
                              str(site), *map(str, sorted(wheels.glob("*.whl")))], capture_output=True, text=True,
                             timeout=300)
    assert install.returncode == 0, install.stdout + install.stderr
    installed = {**os.environ, "PYTHONPATH": pythonpath(site)}
    tests = [folder / "tests" for folder in packages.values()]
    count = sum(path.read_text().count("\ndef test_") for folder in tests for path in folder.glob("test_*.py"))
    # The suites import the installed modules; the listing runs meanwhile.
    suite = subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", *map(str, tests)],
                             stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, cwd=tmp_path, env=installed)
    try:
        listed = subprocess.run([sys.executable, "-m", "limmt", "plugins", "--json"], capture_output=True, text=True,
                                env=installed, cwd=tmp_path, timeout=120)
        report = suite.communicate(timeout=300)[0]
    finally:
        if suite.poll() is None:
            suite.kill()
            suite.wait()
    assert listed.returncode == 0 and "failed" not in listed.stderr, listed.stderr
    ours = {(row["kind"], row["name"], row["package"], row["plugin"]) for row in json.loads(listed.stdout)
            if row["package"].startswith("limmt-first-")}
    assert ours == {(template.kind, f"first_{kind}", f"limmt-first-{kind}", f"first_{kind}")
                    for kind, template in TEMPLATES.items()}
    assert suite.returncode == 0, report
    assert f"{count} passed" in report and count >= 3 * len(TEMPLATES)


def pythonpath(*folders: Path) -> str:
    """``PYTHONPATH`` with ``folders`` in front of the environment's own."""
    return os.pathsep.join([*map(str, folders), os.environ.get("PYTHONPATH", "")])


WEIGHTED_TERMS = """
    import limmt
    from limmt.plugin_api import PenaltyTerm, TermConfig
    from pydantic import Field

    class LeanConfig(TermConfig):
        weight: float = Field(5.0, ge=0)

    class Lean(PenaltyTerm):
        '''How far the torso leans.'''
        name = "lean"
        unit = "m"
        Config = LeanConfig

        def __call__(self, replay, robot):
            return 0.0

    class Quiet(Lean):
        '''Recorded only.'''
        name = "quiet"
        Config = TermConfig

    @limmt.hookimpl
    def register_penalties(register):
        register(Lean)
        register(Quiet)
"""


def test_plugins_shows_each_terms_weight_and_warns_of_a_plugin_term_that_changes_s_phy(tmp_path):
    site = tmp_path / "site"
    install_fake_plugin(site, "limmt-weighty", "limmt_weighty", WEIGHTED_TERMS, version="0.2")
    shown = subprocess.run([sys.executable, "-m", "limmt", "plugins"], capture_output=True, text=True, timeout=120,
                           env={**os.environ, "COLUMNS": "200", "PYTHONPATH": pythonpath(site)})
    assert shown.returncode == 0, shown.stderr
    header = next(line for line in shown.stdout.splitlines() if "┃" in line)
    assert [cell.strip() for cell in header.split("┃")[1:-1]] == [
        "kind", "name", "package", "version", "S_phy weight", "description"]
    weights = {cells[2].strip(): cells[5].strip() for line in shown.stdout.splitlines()
               if len(cells := line.split("│")) == 8}
    assert weights["floating"] == "24.19 per fraction" and weights["penetration"] == "216.62 per m"
    assert weights["lean"] == "5 per m" and weights["quiet"] == "0: recorded only"
    assert weights["physics"] == weights["pae"] == weights["unitree_csv"] == ""  # only penalty terms have a weight
    notes = [line for line in shown.stderr.splitlines() if line.startswith("Note:")]
    assert notes == ["Note: penalty term 'lean' of limmt-weighty 0.2 weighs 5 S_phy points per m by default: "
                     "installed here, it changes every physics score (S_phy, keep) scored in this environment; "
                     "`score: {type: physics, terms: {lean: {weight: 0}}}` in a spec leaves it out of S_phy"]


def test_plugins_json_gives_each_terms_unit_and_weight():
    rows = json.loads(run("plugins", "--json").output)
    terms = {row["name"]: row for row in rows if row["kind"] == "penalties"}
    assert {key: terms["jerk"][key] for key in ("unit", "weight", "changes_s_phy")} == {
        "unit": "100 rad/s³", "weight": 0.28, "changes_s_phy": True}
    assert all(row["weight"] > 0 for row in terms.values())  # limmt's own terms all count
    assert all("weight" not in row for row in rows if row["kind"] != "penalties")
    assert "new" in run("plugins", "--help").output

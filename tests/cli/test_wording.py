"""What the command line says: counts in the singular for one ("1 clip"), a steps line of ``limmt apply`` that reads
naturally whether all, some or none of the steps ran, and an apply failure that names its step."""

from __future__ import annotations

import errno
from pathlib import Path

import pytest
from click.testing import CliRunner

from limmt.cli import cli
from limmt.cli.apply import steps_done
from limmt.cli.common import counted
from limmt.errors import LimmtError
from limmt.pipeline import steps
from limmt.pipeline.lock import read_lock
from limmt.testing import make_clip, make_corpus

SPEC = "corpus:\n  source: {type: synthetic, clips: 3, seed: 1}\nsplit: {test: 0.3, by: clip}\n"
"""Two cheap steps (ingest, split): no scoring."""


def run(*args: object) -> object:
    return CliRunner().invoke(cli, [str(a) for a in args])


def test_counts_are_singular_for_one():
    assert counted(1, "clip") == "1 clip" and counted(0, "clip") == "0 clips"
    assert counted(1200, "clip") == "1,200 clips" and counted(2, "stretch", "stretches") == "2 stretches"


def test_one_clip_is_a_clip_in_the_corpus_commands(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # a short path, so that the table's rows fit any width
    make_corpus(Path("one.zarr"), [make_clip(frames=1, fps=30.0)])
    info = run("corpus", "info", "one.zarr")
    assert info.exit_code == 0 and "30 (1 clip)" in info.stdout and "1 clips" not in info.stdout
    sound = run("corpus", "validate", "one.zarr")
    assert sound.exit_code == 0 and "one.zarr: sound (1 clip, 1 frame)" in sound.stderr


@pytest.mark.parametrize("actions, line", [
    (["ran"], "its one step ran"),
    (["cached"], "its one step was up to date"),
    (["ran"] * 4, "all 4 steps ran"),
    (["cached"] * 4, "no step ran, all 4 were up to date"),
    (["ran", "cached", "cached"], "1 of 3 steps ran, 2 were up to date"),
    (["ran", "ran", "cached"], "2 of 3 steps ran, 1 was up to date"),
    (["ran", "shared", "cached"], "1 of 3 steps ran, 1 was copied from another run of the sweep, 1 was up to date"),
    (["shared", "shared"], "no step ran, all 2 were copied from another run of the sweep"),
])
def test_the_steps_line_reads_naturally(actions, line):
    assert steps_done(actions) == line


def test_apply_says_all_ran_then_none_ran(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("spec.yaml").write_text(SPEC)
    first = run("apply", "spec.yaml")
    assert first.exit_code == 0, first.output
    assert ": all 2 steps ran; results in runs/spec" in first.stderr
    again = run("apply", "spec.yaml")
    assert again.exit_code == 0 and ": no step ran, all 2 were up to date; results in" in again.stderr


def test_an_apply_failure_names_the_step(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    Path("spec.yaml").write_text(SPEC)

    def refused(*args: object) -> None:
        raise LimmtError("runs/spec/corpus.zarr holds no clip of the test split")

    monkeypatch.setitem(steps.RUNNERS, "split", refused)
    result = run("apply", "spec.yaml")
    assert result.exit_code == 2
    assert result.stderr.strip().splitlines()[-1] == (
        "Error: step split failed: runs/spec/corpus.zarr holds no clip of the test split")
    assert read_lock(Path("runs/spec"))["stages"]["split"]["status"] == "failed"

    def disk_full(*args: object) -> None:
        raise OSError(errno.ENOSPC, "No space left on device", "runs/spec/corpus.zarr/clips/split/c/0")

    monkeypatch.setitem(steps.RUNNERS, "split", disk_full)
    result = run("apply", "spec.yaml")
    assert result.exit_code == 1
    assert result.stderr.strip().splitlines()[-2:] == [
        "Error: cannot write runs/spec/corpus.zarr/clips/split/c/0: No space left on device; what was written "
        "before is kept: free some space and run the same command again", "in step split of limmt apply"]

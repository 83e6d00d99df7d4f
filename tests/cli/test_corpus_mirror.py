"""``limmt corpus mirror``, and ``ls`` / ``validate`` on the store it makes."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.testing import make_clip, make_corpus, make_human_motion


def run(*args: object) -> object:
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


def test_mirror_writes_the_store_and_ls_and_validate_know_its_columns(tmp_path: Path) -> None:
    make_corpus(tmp_path / "c.zarr", [make_clip(seed=i, frames=30 + i) for i in range(3)])
    result = run("corpus", "mirror", tmp_path / "c.zarr", "--out", tmp_path / "m.zarr", "--json")
    assert result.exit_code == 0, result.stderr
    assert json.loads(result.stdout) == {"store": str(tmp_path / "m.zarr"), "of": str(tmp_path / "c.zarr"),
                                         "clips": 6, "originals": 3, "mirrored": 3, "frames": 2 * (30 + 31 + 32)}
    rows = json.loads(run("corpus", "ls", tmp_path / "m.zarr", "--json").stdout)
    assert [row["mirrored"] for row in rows] == [False] * 3 + [True] * 3
    assert [row["parent"] for row in rows] == [row["clip_id"] for row in rows[:3]] * 2
    assert [row["name"] for row in rows[3:]] == ["clip_0~mirror", "clip_1~mirror", "clip_2~mirror"]
    table = run("corpus", "ls", tmp_path / "m.zarr")
    assert "mirrored" in table.stdout and "True" in table.stdout
    assert "mirrored" not in run("corpus", "ls", tmp_path / "c.zarr").stdout
    checked = run("corpus", "validate", tmp_path / "m.zarr", "--json")
    assert checked.exit_code == 0 and json.loads(checked.stdout)["ok"] is True

    plain = run("corpus", "mirror", tmp_path / "c.zarr", "--out", tmp_path / "m2.zarr")
    assert plain.exit_code == 0 and plain.stdout == ""
    assert f"Wrote 6 clips (3 of {tmp_path / 'c.zarr'} and 3 mirrored copies, 186 frames)" in plain.stderr


def test_mirror_errors_are_one_line(tmp_path: Path) -> None:
    make_corpus(tmp_path / "c.zarr", [make_clip()])
    (tmp_path / "taken.zarr").mkdir()
    taken = run("corpus", "mirror", tmp_path / "c.zarr", "--out", tmp_path / "taken.zarr")
    assert taken.exit_code == 2 and taken.stderr.count("\n") == 1
    assert "taken.zarr already exists; remove it or choose another --out" in taken.stderr
    Corpus.create_human(tmp_path / "h.zarr", make_human_motion().skeleton)
    human = run("corpus", "mirror", tmp_path / "h.zarr", "--out", tmp_path / "out.zarr")
    assert human.exit_code == 2 and "holds human motion; mirroring takes a robot store" in human.stderr
    assert not (tmp_path / "out.zarr").exists()

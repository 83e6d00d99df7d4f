from __future__ import annotations

import json
import pickle
from pathlib import Path

import numpy as np
import pytest
import yaml
from click.testing import CliRunner

import limmt
from limmt.cli import cli
from limmt.errors import LimmtError, UnknownChoiceError
from limmt.formats.base import MotionFormat
from limmt.formats.corpus import Corpus
from limmt.formats.gmr_pkl import GmrPkl
from limmt.formats.producer import Producer
from limmt.plugins import get_registry
from limmt.plugins.registry import Component, Registry
from limmt.robot.kinematics import body_names
from limmt.robot.spec import load_robot
from limmt.stages.export import MANIFEST, _file_name, export_clips
from limmt.testing import make_clip, make_corpus

ROBOT = load_robot()
FORMATS = ("gmr_pkl", "beyondmimic_npz", "unitree_csv", "phuma_npy")


@pytest.fixture
def corpus(tmp_path: Path) -> Corpus:
    clips = [make_clip(frames=40 + 10 * i, fps=30.0, seed=i, name=name, source="alpha" if i < 2 else "beta")
             for i, name in enumerate(["walk 1", "walk/1", "Run", "run", "jump"])]
    return make_corpus(tmp_path / "c.zarr", clips)


def _producer() -> Producer:
    return Producer(name="test", version="1")


@pytest.mark.parametrize("format_name", FORMATS)
def test_every_clip_round_trips_at_its_own_rate(corpus, tmp_path, format_name):
    run = export_clips(corpus, format_name, tmp_path / "out", options={"fps": 30.0})
    fmt = get_registry().get("formats", format_name).obj
    assert run.clips == 5 and run.manifest == tmp_path / "out" / MANIFEST
    for index, file in enumerate(run.files):
        (back,) = fmt.read(tmp_path / "out" / file, ROBOT)
        stored = corpus.read_clip(index)
        if format_name == "beyondmimic_npz":  # the default layout holds the full qpos, as stored
            np.testing.assert_array_equal(back.qpos, stored.qpos)
        np.testing.assert_allclose(back.qpos, stored.qpos, rtol=0, atol=2e-7)
        assert back.fps == 30.0


def test_the_manifest_describes_the_export(corpus, tmp_path):
    run = export_clips(corpus, "beyondmimic_npz", tmp_path / "out")
    manifest = json.loads(run.manifest.read_text())
    assert manifest["format"] == "beyondmimic_npz" and manifest["quaternion_order"] == "wxyz"
    assert manifest["fps"] == 50.0 and manifest["options"] == {"fps": None, "layout": "holosoma"}
    assert manifest["joint_names"] == list(ROBOT.joint_names)
    assert manifest["body_names"] == ["world", *body_names(ROBOT)]
    assert manifest["selection"] is None and manifest["chosen_by"] == "all"
    assert manifest["limmt_version"] == limmt.__version__ and manifest["store"] == str(corpus.path)
    files = [entry["file"] for entry in manifest["clips"]]
    assert files == list(run.files) == ["walk_1.npz", "walk_1-" + corpus.clip_column("clip_id")[1] + ".npz",
                                        "Run.npz", "run-" + corpus.clip_column("clip_id")[3] + ".npz", "jump.npz"]
    first = manifest["clips"][0]
    assert first == {"file": "walk_1.npz", "name": "walk 1", "clip_id": corpus.clip_column("clip_id")[0],
                     "source": "alpha", "fps": 50.0, "frames": 66, "missing_joints": []}  # 39 frames of 1/30 s
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == sorted([*files, MANIFEST])
    assert np.load(tmp_path / "out" / "walk_1.npz")["joint_pos"].shape == (66, 36)
    pkl = json.loads(export_clips(corpus, "gmr_pkl", tmp_path / "pkl").manifest.read_text())
    assert pkl["quaternion_order"] == "xyzw" and pkl["fps"] is None and pkl["clips"][0]["fps"] == 30.0
    assert pkl["library"] == ["motions.yaml"]
    csv = json.loads(export_clips(corpus, "unitree_csv", tmp_path / "csv").manifest.read_text())
    assert "body_names" not in csv and csv["fps"] == 30.0


def test_gmr_exports_write_twist2_s_motion_library(corpus, tmp_path):
    run = export_clips(corpus, "gmr_pkl", tmp_path / "out")
    index = yaml.safe_load((tmp_path / "out" / "motions.yaml").read_text())
    assert index["root_path"] == str((tmp_path / "out").absolute())
    assert [m["file"] for m in index["motions"]] == list(run.files)
    assert index["motions"][0] == {"file": "walk_1.pkl", "weight": 1.0, "description": "walk 1 (alpha)"}
    motion = pickle.loads((tmp_path / "out" / run.files[0]).read_bytes())
    np.testing.assert_allclose(motion["root_rot"][:, 3], corpus.read_clip(0).qpos[:, 3])  # x,y,z,w


def test_kept_clips_by_default_or_a_named_selection(corpus, tmp_path):
    corpus.write_column("scores/mine/keep", np.array([True, False, True, True, False]), _producer())
    kept = export_clips(corpus, "unitree_csv", tmp_path / "kept", keep="scores/mine/keep")
    assert kept.clips == 3 and json.loads(kept.manifest.read_text())["chosen_by"] == "scores/mine/keep"
    every = export_clips(corpus, "unitree_csv", tmp_path / "every")  # no keep column named: every clip
    assert every.clips == 5 and json.loads(every.manifest.read_text())["chosen_by"] == "all"
    corpus.write_selection("main", [4, 0], _producer())
    chosen = export_clips(corpus, "unitree_csv", tmp_path / "main", selection="main")
    manifest = json.loads(chosen.manifest.read_text())
    assert chosen.selection == "main" and manifest["selection"] == "main"
    assert [e["name"] for e in manifest["clips"]] == ["walk 1", "jump"]
    with pytest.raises(LimmtError, match="no selection 'other'"):
        export_clips(corpus, "unitree_csv", tmp_path / "x", selection="other")


def test_an_export_replaces_the_previous_one_whole_or_not_at_all(corpus, tmp_path, monkeypatch):
    out = tmp_path / "out"
    export_clips(corpus, "gmr_pkl", out, selection=None)
    (out / "stale.pkl").write_bytes(b"")
    corpus.write_selection("two", [0, 2], _producer())
    export_clips(corpus, "gmr_pkl", out, selection="two", force=True)
    assert sorted(p.name for p in out.iterdir()) == sorted([MANIFEST, "Run.pkl", "motions.yaml", "walk_1.pkl"])
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    written = []

    def failing(self, clip, path, robot, options=None):
        if written:
            raise RuntimeError("disk full")
        written.append(path)
        path.write_bytes(b"partial")

    monkeypatch.setattr(GmrPkl, "write", failing)
    with pytest.raises(RuntimeError, match="disk full"):
        export_clips(corpus, "gmr_pkl", out, selection="two")
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["c.zarr", "out"]  # no staging folder left


def test_a_folder_that_is_not_an_export_is_not_replaced(corpus, tmp_path):
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("keep me")
    with pytest.raises(LimmtError, match="not a limmt export"):
        export_clips(corpus, "gmr_pkl", tmp_path / "mine")
    (tmp_path / "file").write_text("")
    with pytest.raises(LimmtError, match="not a folder"):
        export_clips(corpus, "gmr_pkl", tmp_path / "file")
    (tmp_path / "empty").mkdir()
    assert export_clips(corpus, "gmr_pkl", tmp_path / "empty").clips == 5


def test_another_export_is_replaced_only_when_forced_and_the_same_one_is_updated(corpus, tmp_path):
    out = tmp_path / "out"
    corpus.write_selection("main", [0, 1], _producer())
    export_clips(corpus, "gmr_pkl", out, selection="main")
    corpus.write_selection("main", [0, 1, 4], _producer())  # the same export, its clips changed: an update
    assert export_clips(corpus, "gmr_pkl", out, selection="main").clips == 3
    for other in ({"format_name": "unitree_csv", "selection": "main"}, {"format_name": "gmr_pkl", "selection": None}):
        with pytest.raises(LimmtError) as refused:
            export_clips(corpus, out=out, **other)
        assert str(refused.value).startswith(f"{out} holds another export (gmr_pkl: selection 'main' of "
                                             f"{corpus.path}; this one: ")
        assert "replace it with --force" in str(refused.value)
        assert json.loads((out / MANIFEST).read_text())["selection"] == "main"  # untouched
    other_store = make_corpus(tmp_path / "d.zarr", [make_clip(seed=9)])
    other_store.write_selection("main", [0], _producer())
    with pytest.raises(LimmtError, match=f"this one: gmr_pkl: selection 'main' of {other_store.path}"):
        export_clips(other_store, "gmr_pkl", out, selection="main")
    assert export_clips(corpus, "unitree_csv", out, force=True).clips == 5
    (out / MANIFEST).write_text("{not json")
    with pytest.raises(LimmtError, match=f"its {MANIFEST} cannot be read; this one: unitree_csv: the kept clips"):
        export_clips(corpus, "unitree_csv", out)


class _ReadOnly(MotionFormat):
    name = "read_only"
    suffixes = (".ro",)

    def read(self, path, robot):
        return []


def test_unknown_formats_formats_without_writers_and_bad_options(corpus, tmp_path):
    with pytest.raises(UnknownChoiceError, match="unknown format 'bvh'; choose one of: amass_npz, beyondmimic_npz"):
        export_clips(corpus, "bvh", tmp_path / "out")
    registry = Registry([Component("formats", "read_only", _ReadOnly(), "test", "test", "0")])
    with pytest.raises(LimmtError, match="format 'read_only' reads files but has no writer"):
        export_clips(corpus, "read_only", tmp_path / "out", registry=registry)
    with pytest.raises(LimmtError, match="format 'gmr_pkl': layout: Extra inputs are not permitted"):
        export_clips(corpus, "gmr_pkl", tmp_path / "out", options={"layout": "holosoma"})
    with pytest.raises(LimmtError, match="fps: Input should be greater than 0"):
        export_clips(corpus, "gmr_pkl", tmp_path / "out", options={"fps": -1})
    assert not (tmp_path / "out").exists()


def test_file_names_are_safe_and_unique():
    taken: set[str] = set()
    assert _file_name("a/b c", "id1", ".pkl", taken) == "a_b_c.pkl"
    assert _file_name("a b/c", "id2", ".pkl", taken) == "a_b_c.pkl".replace(".pkl", "-id2.pkl")
    assert _file_name("A_B_C", "id3", ".pkl", taken) == "A_B_C-id3.pkl"  # case-insensitive filesystems
    assert _file_name("../..", "id4", ".pkl", taken) == "clip.pkl"
    assert _file_name("x" * 300, "id5", ".pkl", taken) == "x" * 100 + ".pkl"
    assert _file_name("a/b c", "id1", ".pkl", taken) == "a_b_c-id1.pkl"
    assert _file_name("a_b_c-id1", "id1", ".pkl", taken) == "a_b_c-id1-id1.pkl"


def test_cli_export(corpus, tmp_path):
    def run(*args):
        return CliRunner().invoke(cli, ["corpus", "export", *map(str, args)], catch_exceptions=False)

    result = run(corpus.path, "--format", "beyondmimic_npz", "--fps", "25", "--out", tmp_path / "out", "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["clips"] == 5 and report["format"] == "beyondmimic_npz" and len(report["files"]) == 5
    assert np.load(tmp_path / "out" / "jump.npz")["fps"].tolist() == [25]
    summary = run(corpus.path, "--format", "gmr_pkl", "--out", tmp_path / "pkl")
    assert summary.exit_code == 0 and f"Exported 5 clips as gmr_pkl to {tmp_path / 'pkl'}" in summary.stderr
    unknown = run(corpus.path, "--format", "bvh", "--out", tmp_path / "x")
    assert unknown.exit_code == 2 and "choose one of: amass_npz, beyondmimic_npz" in unknown.stderr
    csv = run(corpus.path, "--format", "unitree_csv", "--fps", "50", "--out", tmp_path / "x")
    assert csv.exit_code == 2 and "read as 30 fps" in csv.stderr
    layout = run(corpus.path, "--format", "beyondmimic_npz", "--set", "layout=beyondmimic", "--out", tmp_path / "bm")
    assert layout.exit_code == 0 and np.load(tmp_path / "bm" / "jump.npz")["joint_pos"].shape[1] == 29
    refused = run(corpus.path, "--format", "unitree_csv", "--out", tmp_path / "bm")
    assert refused.exit_code == 2
    assert f"Error: {tmp_path / 'bm'} holds another export (beyondmimic_npz" in refused.stderr
    forced = run(corpus.path, "--format", "unitree_csv", "--out", tmp_path / "bm", "--force", "--json")
    assert forced.exit_code == 0 and json.loads((tmp_path / "bm" / MANIFEST).read_text())["format"] == "unitree_csv"

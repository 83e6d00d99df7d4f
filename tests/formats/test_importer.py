from __future__ import annotations

import errno

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.corpus import Corpus
from limmt.formats.importer import import_files
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.plugins.manager import build_plugin_manager
from limmt.robot.spec import load_robot
from limmt.testing import make_clip

REGISTRY = build_plugin_manager(load_entrypoints=False).registry
ROBOT = load_robot()


def _import(paths, store, **kwargs):
    return import_files(paths, store, formats=REGISTRY.objects("formats"), robot=ROBOT, **kwargs)


def test_the_five_real_clips(shared_data, tmp_path):
    store = tmp_path / "x.zarr"
    report = _import([shared_data / "lafan1_g1_csv", shared_data / "holosoma",
                      shared_data / "phuma" / "kick_chunk_0000_g1.npy"], store)
    assert (report.files, report.clips_added, report.failures) == (5, 5, [])
    summary = Corpus.open(store).summary()
    assert summary["clips"] == 5 and summary["frames"] == 7840 + 3945 + 7135 + 325 + 120
    assert summary["fps"] == {"30": 4, "50": 1}
    assert summary["sources"] == {"beyondmimic_npz": 1, "phuma_npy": 1, "unitree_csv": 3}


def _write_clips(folder, count, seed=0):
    folder.mkdir(exist_ok=True)
    fmt = REGISTRY.get("formats", "unitree_csv").obj
    for i in range(count):
        fmt.write(make_clip(frames=30, seed=seed + i), folder / f"clip{seed + i}.csv", ROBOT)


def test_a_bad_file_is_reported_and_the_rest_imported(tmp_path):
    _write_clips(tmp_path / "in", 3)
    (tmp_path / "in" / "broken.csv").write_text("1,2,3\n")
    report = _import([tmp_path / "in"], tmp_path / "x.zarr", source="mine", split="val")
    assert report.clips_added == 3 and len(report.failures) == 1
    assert report.failures[0][0].endswith("broken.csv") and "3 columns per row" in report.failures[0][1]
    corpus = Corpus.open(tmp_path / "x.zarr")
    assert set(corpus.clip_column("source").tolist()) == {"mine"}
    assert set(corpus.clip_column("split").tolist()) == {"val"}


def test_appending_to_an_existing_store_never_rewrites_it(tmp_path):
    _write_clips(tmp_path / "a", 2)
    _import([tmp_path / "a"], tmp_path / "x.zarr")
    before = Corpus.open(tmp_path / "x.zarr")
    qpos_before = [before.read_clip(i).qpos for i in range(2)]
    _write_clips(tmp_path / "b", 2, seed=10)
    report = _import([tmp_path / "a", tmp_path / "b"], tmp_path / "x.zarr")
    assert (report.clips_added, report.clips_skipped) == (2, 2)  # a/ is already in the store
    after = Corpus.open(tmp_path / "x.zarr")
    assert after.n_clips == 4
    for i in range(2):
        np.testing.assert_array_equal(after.read_clip(i).qpos, qpos_before[i])
        assert after.clip_column("clip_id")[i] == before.clip_column("clip_id")[i]


def test_strict_stops_and_keeps_nothing_of_the_run(tmp_path):
    _write_clips(tmp_path / "a", 2)
    _import([tmp_path / "a"], tmp_path / "x.zarr")
    _write_clips(tmp_path / "b", 3, seed=10)
    (tmp_path / "b" / "clip11.csv").write_text("nan\n")
    with pytest.raises(MotionFileError, match="clip11.csv"):
        _import([tmp_path / "b"], tmp_path / "x.zarr", strict=True)
    assert Corpus.open(tmp_path / "x.zarr").n_clips == 2


def test_nothing_readable_creates_no_store(tmp_path):
    report = _import([tmp_path / "missing"], tmp_path / "x.zarr")
    assert report.files == 0 and report.failures and not (tmp_path / "x.zarr").exists()


def test_a_file_the_system_will_not_read_fails_alone_but_a_full_disk_stops_the_import(tmp_path, monkeypatch):
    _write_clips(tmp_path / "in", 3)
    read = UnitreeCsv.read

    def refusing(self, path, robot):
        if path.name == "clip1.csv":
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return read(self, path, robot)

    monkeypatch.setattr(UnitreeCsv, "read", refusing)
    report = _import([tmp_path / "in"], tmp_path / "x.zarr")
    assert report.clips_added == 2 and report.failures == [(str(tmp_path / "in" / "clip1.csv"),
                                                            "cannot read it: Permission denied")]
    calls = []

    def full(self, path, robot):  # a reader that writes a scratch file, on a full disk
        calls.append(path)
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(UnitreeCsv, "read", full)
    _write_clips(tmp_path / "more", 3, seed=10)
    with pytest.raises(OSError, match=r"No space left on device: '.*x\.zarr'"):
        _import([tmp_path / "more"], tmp_path / "x.zarr")
    assert len(calls) == 1 and Corpus.open(tmp_path / "x.zarr").n_clips == 2


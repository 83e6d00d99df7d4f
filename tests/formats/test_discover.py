from __future__ import annotations

import numpy as np
import pytest

import limmt
from limmt.errors import UnknownChoiceError
from limmt.formats.discover import discover
from limmt.plugins.manager import build_plugin_manager

FORMATS = build_plugin_manager(load_entrypoints=False).registry.objects("formats")


def test_folders_are_searched_recursively_and_formats_detected(shared_data):
    found = discover([shared_data / "lafan1_g1_csv", shared_data / "holosoma", shared_data / "phuma"], FORMATS)
    names = {path.name: fmt.name for path, fmt in found.files}
    assert names["walk1_subject1.csv"] == "unitree_csv"
    assert names["sub3_largebox_003_mj.npz"] == "beyondmimic_npz"
    assert names["kick_chunk_0000_g1.npy"] == "phuma_npy"
    assert len(found.files) == 8 and not found.problems


def test_missing_paths_unknown_suffixes_and_forced_formats(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "a.csv").write_text("1,2")
    (tmp_path / "sub" / "notes.txt").write_text("hi")
    (tmp_path / "b.fbx").write_text("Kaydara FBX")
    found = discover([tmp_path / "sub", tmp_path / "b.fbx", tmp_path / "nope.csv", tmp_path / "sub"], FORMATS)
    assert [p.name for p, _ in found.files] == ["a.csv"] and len(found.ignored) == 1
    reasons = {p.name: r for p, r in found.problems}
    assert reasons["nope.csv"] == "no such file or folder"
    assert "no format reads this file" in reasons["b.fbx"] and "unitree_csv (.csv)" in reasons["b.fbx"]
    forced = discover([tmp_path / "sub"], FORMATS, format_name="gmr_pkl")
    assert forced.files == [] and len(forced.ignored) == 2  # only the forced format's suffixes are picked from folders
    with pytest.raises(UnknownChoiceError, match="choose one of: amass_npz, beyondmimic_npz, gmr_pkl, lafan1_bvh, "
                                                 "phuma_npy, phuma_smplx_npy, unitree_csv"):
        discover([tmp_path], FORMATS, format_name="bvh")


def test_sniffing_decides_between_formats_that_share_a_suffix(tmp_path, shared_data):
    class OtherNpz:
        name = "other_npz"
        suffixes = (".npz",)

        def sniff(self, path):
            return "poses" in np.load(path).files

    class Plugin:
        @limmt.hookimpl
        def register_formats(self, register):
            register(OtherNpz())

    pm = build_plugin_manager(load_entrypoints=False)
    pm.register(Plugin(), name="other")
    np.savez(tmp_path / "amass.npz", poses=np.zeros((2, 3)))
    found = discover([tmp_path / "amass.npz", shared_data / "holosoma"], pm.registry.objects("formats"))
    assert [(p.name, f.name) for p, f in found.files] == [("amass.npz", "other_npz"),
                                                          ("sub3_largebox_003_mj.npz", "beyondmimic_npz")]


def test_glob_patterns_expand(tmp_path):
    (tmp_path / "a").mkdir()
    for name in ("a/x.csv", "a/y.csv", "a/z.npz"):
        (tmp_path / name).write_text("1")
    found = discover([str(tmp_path / "a" / "*.csv"), str(tmp_path / "b" / "*.csv")], FORMATS)
    assert [p.name for p, _ in found.files] == ["x.csv", "y.csv"]
    assert [(p.name, r) for p, r in found.problems] == [("*.csv", "no file or folder matches this pattern")]

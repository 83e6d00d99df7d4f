"""Issue 18, "Unclear or missing checks": a stray file fails alone, ranges are checked, and a file no format reads
is told what it lacks."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import zarr

from limmt.errors import LimmtError, MotionFileError, SpecError
from limmt.formats.corpus import Corpus
from limmt.formats.discover import discover
from limmt.formats.importer import import_files
from limmt.formats.producer import Producer
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.formats.validate import validate_corpus
from limmt.pipeline.spec import load_spec
from limmt.plugins import get_registry
from limmt.plugins.manager import build_plugin_manager
from limmt.robot.spec import load_robot
from limmt.testing import make_clip, make_corpus


def test_item_12_an_unreadable_bvh_among_robot_files_fails_alone(tmp_path):
    """12: "One unreadable `.bvh` in a folder of robot files refuses the whole import ("cannot import human motion and
    robot motion together") instead of failing that file"."""
    folder = tmp_path / "robot"
    folder.mkdir()
    for seed in range(2):
        UnitreeCsv().write(make_clip(frames=30, seed=seed), folder / f"m{seed}.csv", load_robot())
    (folder / "stray.bvh").write_text("not a BVH\n")
    formats = get_registry().objects("formats")
    report = import_files([folder], tmp_path / "r.zarr", formats=formats, robot=load_robot())
    assert report.clips_added == 2 and [Path(f).name for f, _ in report.failures] == ["stray.bvh"]
    assert "holds human motion (lafan1_bvh) among robot motion" in report.failures[0][1]
    with pytest.raises(LimmtError, match="stray.bvh: holds human motion"):
        import_files([folder], tmp_path / "s.zarr", formats=formats, robot=load_robot(), strict=True)


def test_item_13_a_threshold_no_clip_can_reach_and_an_export_out_of_the_run_are_refused(tmp_path):
    """13: "`score.threshold: 200` validates and runs (nothing can be kept); an export `out: ../../x` writes outside
    the run dir"."""
    path = tmp_path / "spec.yaml"
    path.write_text("corpus: {store: s}\nscore: {type: physics, threshold: 200}\nselect: {a: {type: all}}\n"
                    "export:\n  - {type: gmr_pkl, selection: a, out: ../../x}\n  - {type: gmr_pkl, out: /tmp/y}\n")
    with pytest.raises(SpecError) as refused:
        load_spec(path, build_plugin_manager(load_entrypoints=False).registry)
    messages = [text for *_, text in refused.value.problems]
    assert any("threshold" in text and "100" in text for text in messages)
    assert "out '../../x' must be a folder inside the run directory (relative, without '..')" in messages
    assert "out '/tmp/y' must be a folder inside the run directory (relative, without '..')" in messages


def test_item_13_an_npz_no_format_reads_is_told_the_closest_format_and_what_it_lacks(tmp_path):
    """13: "an npz missing keys gets "no format reads this file" without naming the closest format and its missing
    keys"."""
    np.savez(tmp_path / "no_joints.npz", fps=50, body_pos_w=np.zeros((2, 3, 3)))  # BeyondMimic's, without joint_pos
    np.savez(tmp_path / "poses.npz", poses=np.zeros((2, 156)), betas=np.zeros(16))  # half an AMASS file
    found = discover([tmp_path], get_registry().objects("formats"))
    reasons = {path.name: reason for path, reason in found.problems}
    assert not found.files and reasons == {
        "no_joints.npz": "no format reads this file; closest: beyondmimic_npz lacks joint_pos; or pass --format",
        "poses.npz": "no format reads this file; closest: beyondmimic_npz lacks joint_pos, fps; amass_npz lacks "
                     "trans, mocap_framerate (or mocap_frame_rate); or pass --format"}


def test_item_13_a_truncated_csv_is_told_its_line_and_columns_in_limmts_words(tmp_path):
    """13: "the truncated-CSV message carries numpy's `usecols` advice"."""
    path = tmp_path / "walk.csv"
    UnitreeCsv().write(make_clip(frames=5), path, load_robot())
    text = path.read_text()
    path.write_text(text[: text.rindex(",", 0, len(text) - 40)])  # cut inside the last row, as a copy that stopped
    with pytest.raises(MotionFileError) as refused:
        UnitreeCsv().read(path, load_robot())
    found = len(path.read_text().splitlines()[-1].split(","))
    assert str(refused.value) == (f"{path}: line 5 has {found} values where the lines before it have 36 (a truncated "
                                  f"or damaged file?)")


def test_item_13_n_clips_edited_down_is_not_blamed_on_clips_added(tmp_path):
    """13: "editing `n_clips` down is blamed on 'clips added after it was computed'"."""
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=30, seed=seed) for seed in range(3)])
    Corpus.open(corpus.path, writable=True).write_column("labels/x", np.arange(3.0), Producer(name="t", version="1"))
    zarr.open_group(corpus.path, mode="r+").attrs["n_clips"] = 2
    problems = validate_corpus(Corpus.open(corpus.path))
    assert ("column labels/x has 3 rows for 2 clips (the store's n_clips is smaller than when the column was "
            "computed)") in problems
    assert not any("added after" in problem for problem in problems)

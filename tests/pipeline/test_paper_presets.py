"""specs/paper-main.yaml end to end on a small AMASS-shaped tree: AMASS's official split from the import, the mirrored
copy, every Table 1 row as a selection of train clips, and a stand-in tracker trained on each and evaluated on the
held-out test clips."""

from __future__ import annotations

import json
import pickle
import sys
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.corpus import Corpus
from limmt.human.skeletons import Y_UP_TO_Z_UP
from limmt.pipeline.apply import apply
from limmt.quaternion import rotation_vector
from tests.plugins.builtin.test_command_tracker import FAKE

SPECS = Path(__file__).resolve().parents[2] / "specs"
ROWS = ("full", "random-3", "phc", "gqs-100", "gqs-10", "gqs-3")
"""Table 1's rows, as the preset's selections."""
TREE = {"CMU/01": 8, "KIT/3": 4, "Transitions/mazen_c3d": 3, "SFU/0005": 2}
"""AMASS-shaped folders and how many motions each holds: CMU and KIT are train, Transitions test, SFU valid."""


UPPER_BODY = (3, 6, 9, 12, 13, 14, 15, 16, 17, 18, 19, 20, 21)
"""SMPL's spine, neck, head, collar, shoulder, elbow and wrist joints: what the stand-in motions move."""


def write_motion(path: Path, seed: int, frames: int = 75) -> None:
    """An SMPL+H npz as AMASS ships it, 30 fps: a body standing on the spot, swinging its upper body its own way."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames)[:, None] / 30.0
    poses = np.zeros((frames, 156))
    poses[:, :3] = rotation_vector(Y_UP_TO_Z_UP)
    for joint in UPPER_BODY:
        poses[:, 3 * joint : 3 * joint + 3] = 0.3 * np.sin(2 * np.pi * rng.uniform(0.3, 1.0, 3) * t
                                                           + rng.uniform(0, 2 * np.pi, 3))
    trans = np.tile([0.0, 0.0, 0.93], (frames, 1))
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez(path, poses=poses, trans=trans, betas=np.zeros(16), gender=np.array("male"),
             mocap_framerate=np.array(30.0), dmpls=np.zeros((frames, 8)))


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    seed = 0
    for folder, count in TREE.items():
        for k in range(count):
            write_motion(tmp_path / "data" / "amass" / folder / f"{k:02d}_poses.npz", seed)
            seed += 1
    (tmp_path / "data" / "phc").mkdir(parents=True)
    (tmp_path / "data" / "phc" / "amass_exclusion.pkl").write_bytes(pickle.dumps(["0-CMU_01_00_poses",
                                                                                   "KIT/3/01_poses.npz"]))
    trackers = tmp_path / "trackers"
    trackers.mkdir()
    (trackers / "fake.py").write_text(FAKE)
    for stage in ("train", "evaluate"):  # the preset's two commands, standing in for Any2Track's
        (trackers / f"{stage}.py").write_text(
            f"import runpy, sys\nsys.argv.insert(1, {stage!r})\n"
            f"runpy.run_path(__file__.replace({stage + '.py'!r}, 'fake.py'), run_name='__main__')\n")
    return tmp_path


def test_paper_main_runs_every_table_1_row_on_an_amass_tree(workdir: Path) -> None:
    text = (SPECS / "paper-main.yaml").read_text()
    text = text.replace("  # phc:", "  phc:").replace("[python,", f"[{sys.executable},")
    text = text.replace("seeds: [0, 1, 2, 3, 4, 5, 6, 7, 8, 9]", "seeds: [0, 1]")
    text = text.replace("embed: {type: pae}", "embed: {type: pae, epochs: 1}")  # seconds, not minutes, here
    spec = workdir / "paper-main.yaml"
    spec.write_text(text)
    [run] = apply(spec)
    assert {step.action for step in run.steps} == {"ran"}
    corpus = Corpus.open(run.store)
    assert run.store == Path("runs/paper-main/mirrored.zarr") and corpus.n_clips == 2 * sum(TREE.values())
    split, mirrored, names = (corpus.clip_column(c) for c in ("split", "mirrored", "name"))
    assert (split == "test").sum() == 6 and (split == "valid").sum() == 4  # Transitions, SFU and their mirrors
    keep = corpus.read_column("scores/physics/keep")
    for row in ROWS:
        chosen = corpus.read_selection(row)
        assert chosen.size and (split[chosen] == "train").all(), row
        results = json.loads((run.run_dir / "track" / row / "metrics.json").read_text())
        assert results["test_clips"] == int((keep & (split == "test")).sum()) > 0
        assert len(results["seeds"]) == 2 and "success_rate" in results["summary"]
    full, phc = corpus.read_selection("full"), corpus.read_selection("phc")
    excluded = np.setdiff1d(full, phc)  # the two sequences the list names, and their mirrored copies
    assert sorted("/".join(Path(f).parts[-3:]) for f in corpus.clip_column("file")[excluded]) == [
        "CMU/01/00_poses.npz", "CMU/01/00_poses.npz", "KIT/3/01_poses.npz", "KIT/3/01_poses.npz"]
    assert mirrored[excluded].sum() == 2 and mirrored[full].sum() == full.size // 2
    assert names[full].size == (split == "train").sum()

from __future__ import annotations

import numpy as np
import zarr

from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.formats.validate import validate_corpus
from limmt.testing import make_clip, make_corpus


def test_a_fresh_corpus_is_sound(limmt_tiny_corpus):
    assert validate_corpus(limmt_tiny_corpus) == []


def _corrupt(path, edit):
    edit(zarr.open_group(path, mode="r+"))
    return validate_corpus(Corpus.open(path))


def test_each_kind_of_damage_is_found(tmp_path):
    path = tmp_path / "c.zarr"
    make_corpus(path, [make_clip(frames=20, seed=i, name=f"c{i}") for i in range(3)])

    def nan_and_bad_quaternion(root):
        frames = root["frames/qpos"]
        block = frames[:]
        block[25, 10] = np.nan
        block[45:47, 3:7] = [0.5, 0.5, 0.5, 0.0]
        frames[:] = block

    problems = _corrupt(path, nan_and_bad_quaternion)
    assert problems == ["clip 1 (c1): 1 frames with non-finite values",
                        "clip 2 (c2): 2 frames with non-unit root quaternions"]

    problems = _corrupt(path, lambda root: root["clips/length"].__setitem__(1, 25))
    assert any("start does not follow the previous clip" in p for p in problems)
    assert "the summary statistics in the root attributes do not match the clip table" in problems
    assert any("lengths sum to 65" in p for p in problems)

    problems = _corrupt(path, lambda root: root.attrs.update(n_frames=99))
    assert problems == ["the store says 99 frames but frames/qpos holds only 60"]


def test_joint_count_and_stale_columns(tmp_path):
    path = tmp_path / "c.zarr"
    corpus = make_corpus(path, [make_clip(seed=0)])
    corpus.write_column("scores/x/s", np.zeros(1), Producer(name="x", version="1"))
    with corpus.writer() as writer:
        writer.append(make_clip(seed=1))
    assert validate_corpus(Corpus.open(path)) == [
        "column scores/x/s has 1 rows for 2 clips (clips were added after it was computed)"]
    problems = _corrupt(path, lambda root: root.create_array("extra/thing", shape=(2,), dtype="f4"))
    assert problems[-1] == "array extra/thing is not in the corpus index (written without limmt?)"
    problems = _corrupt(path, lambda root: root.attrs.update(robot={"name": "g1", "joint_names": ["a"] * 28}))
    assert "joint names differ from the g1 spec" in problems
    assert "frames/qpos has 36 columns for 28 joint names" in problems

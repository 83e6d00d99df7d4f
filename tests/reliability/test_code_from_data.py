"""Issue 18, "Code run from data": motion pickles and spec files are read as data, never as code to run."""

from __future__ import annotations

import os
import pickle
import time
from pathlib import Path

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.gmr_pkl import GmrPkl
from limmt.formats.importer import import_files
from limmt.formats.phuma_npy import PhumaNpy
from limmt.formats.pickled import load_data_pickle, trusted_pickles
from limmt.pipeline.yamlpos import parse
from limmt.plugins import get_registry
from limmt.robot.spec import load_robot
from limmt.testing import make_clip


class Payload:
    """Pickles as a call of ``os.system``: what a hostile motion file holds."""

    def __init__(self, marker: Path) -> None:
        self.marker = marker

    def __reduce__(self):
        return os.system, (f"touch {self.marker}",)


def motion(extra: object = None) -> dict:
    """A GMR motion dict of 10 frames (root xyz in m, x,y,z,w quaternion, 29 joint angles in rad, fps), with
    ``extra`` under a key of its own when given."""
    frames = 10
    data = {"root_pos": np.zeros((frames, 3)), "root_rot": np.tile([0.0, 0.0, 0.0, 1.0], (frames, 1)),
            "dof_pos": np.zeros((frames, 29)), "fps": 30}
    if extra is not None:
        data["extra"] = extra
    return data


def test_item_3_a_pickle_that_would_run_code_is_refused_without_running_it(tmp_path):
    """3: "A `.pkl` or pickled `.npy` runs its code on a default import, with no warning"."""
    marker = tmp_path / "ran"
    path = tmp_path / "evil.pkl"
    path.write_bytes(pickle.dumps(motion(Payload(marker))))
    with pytest.raises(MotionFileError, match=r"evil\.pkl: the pickle holds more than plain data \(it refers to "
                                              r"(posix|os)\.system\).*--trust-pickles"):
        GmrPkl().read(path, load_robot())
    npy = tmp_path / "evil.npy"
    np.save(npy, np.array(motion(Payload(marker)), dtype=object), allow_pickle=True)
    with pytest.raises(MotionFileError, match="more than plain data"):
        PhumaNpy().read(npy, load_robot())
    assert not marker.exists()
    with pytest.raises(pickle.UnpicklingError):
        load_data_pickle(pickle.dumps(Payload(marker)))
    assert not marker.exists()


def test_item_3_an_import_reports_the_refused_pickle_and_trust_lets_it_through(tmp_path):
    """3: "A `.pkl` or pickled `.npy` runs its code on a default import, with no warning"."""
    robot = load_robot()
    folder = tmp_path / "motions"
    folder.mkdir()
    GmrPkl().write(make_clip(frames=20, seed=1), folder / "good.pkl", robot)
    (folder / "odd.pkl").write_bytes(pickle.dumps(motion(Payload(tmp_path / "ran"))))
    formats = get_registry().objects("formats")
    report = import_files([folder], tmp_path / "c.zarr", formats=formats, robot=robot)
    assert report.clips_added == 1 and [Path(f).name for f, _ in report.failures] == ["odd.pkl"]
    assert "--trust-pickles" in report.failures[0][1] and not (tmp_path / "ran").exists()
    (folder / "odd.pkl").write_bytes(pickle.dumps(motion(Path("anything"))))  # an object, but harmless
    trusted = import_files([folder], tmp_path / "c.zarr", formats=formats, robot=robot, trust_pickles=True)
    assert trusted.clips_added == 1 and not trusted.failures
    with trusted_pickles():
        assert isinstance(GmrPkl().read(folder / "odd.pkl", robot)[0].qpos, np.ndarray)


def test_item_4_a_yaml_alias_bomb_is_refused_before_it_fills_the_memory():
    """4: "A 471-byte YAML alias bomb makes `spec validate` grow past 1.4 GB within 20 s and never return"."""
    levels = ["a: &a [x, x, x, x, x, x, x, x, x]"] + [
        f"{chr(98 + i)}: &{chr(98 + i)} [{', '.join([f'*{chr(97 + i)}'] * 9)}]" for i in range(8)]
    text = "\n".join(levels) + "\n"
    assert len(text) < 600  # 9^9 values from a few hundred bytes
    started = time.perf_counter()
    doc = parse(text)
    assert time.perf_counter() - started < 10
    assert doc.data is None and len(doc.problems) == 1
    line, _, message = doc.problems[0]
    assert "expands to more than 100,000 values" in message and 1 <= line <= 9
    assert parse("a: &x {k: 1}\nb: *x\nc: [*x, *x]\n").data == {"a": {"k": 1}, "b": {"k": 1},
                                                                       "c": [{"k": 1}, {"k": 1}]}

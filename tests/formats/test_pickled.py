"""limmt.formats.pickled: motion pickles read as plain data by default, never running the code a file holds."""

from __future__ import annotations

import os
import pickle
from pathlib import Path

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.gmr_pkl import GmrPkl
from limmt.formats.importer import import_files
from limmt.formats.phuma_npy import PhumaNpy
from limmt.formats.pickled import load_data_pickle, load_npy_object, trusted_pickles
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
    frames = 10
    data = {"root_pos": np.zeros((frames, 3)), "root_rot": np.tile([0.0, 0.0, 0.0, 1.0], (frames, 1)),
            "dof_pos": np.zeros((frames, 29)), "fps": 30}
    if extra is not None:
        data["extra"] = extra
    return data


def test_a_plain_gmr_pickle_and_a_phuma_npy_read_as_data(tmp_path):
    robot = load_robot()
    GmrPkl().write(make_clip(frames=20), tmp_path / "a.pkl", robot)
    PhumaNpy().write(make_clip(frames=20), tmp_path / "b.npy", robot)
    assert GmrPkl().read(tmp_path / "a.pkl", robot)[0].length == 20
    assert PhumaNpy().read(tmp_path / "b.npy", robot)[0].length == 20
    assert load_npy_object(tmp_path / "b.npy").keys() >= {"root_trans", "root_ori", "dof_pos", "fps"}


def test_a_pickle_that_would_run_code_is_refused_without_running_it(tmp_path):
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


def test_an_import_reports_the_refused_file_and_trust_lets_it_through(tmp_path):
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

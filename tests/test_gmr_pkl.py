from __future__ import annotations

import pickle

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.gmr_pkl import GmrPkl
from limmt.robot import load_robot
from limmt.testing import make_clip

from .formats_helpers import assert_round_trip

FMT = GmrPkl()
ROBOT = load_robot()


def test_reads_scalar_last_root_rotations(tmp_path):
    clip = make_clip(frames=25, seed=5)
    motion = {"fps": 30.0, "root_pos": clip.qpos[:, :3], "root_rot": clip.qpos[:, [4, 5, 6, 3]],
              "dof_pos": clip.qpos[:, 7:], "local_body_pos": None, "link_body_list": None}
    path = tmp_path / "m.pkl"
    path.write_bytes(pickle.dumps(motion))
    (back,) = FMT.read(path, ROBOT)
    np.testing.assert_allclose(back.qpos, clip.qpos, atol=1e-7)


def test_round_trip_writes_x_y_z_w(tmp_path):
    clip = make_clip(frames=25, seed=6)
    assert_round_trip(FMT, clip, tmp_path)
    written = pickle.loads((tmp_path / "round_trip.pkl").read_bytes())
    np.testing.assert_allclose(written["root_rot"][:, 3], clip.qpos[:, 3])  # w last


def test_bad_pickles(tmp_path):
    path = tmp_path / "m.pkl"
    path.write_bytes(pickle.dumps([1, 2, 3]))
    with pytest.raises(MotionFileError, match="holds list, not a GMR motion dict"):
        FMT.read(path, ROBOT)
    path.write_bytes(pickle.dumps({"fps": 30, "root_pos": np.zeros((2, 3))})[:10])
    with pytest.raises(MotionFileError, match="truncated or corrupt"):
        FMT.read(path, ROBOT)

from __future__ import annotations

import pickle

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.gmr_pkl import GmrPkl
from limmt.quaternion import rotate
from limmt.robot.kinematics import body_names, body_poses
from limmt.robot.spec import load_robot
from limmt.testing import make_clip
from tests.formats_helpers import assert_round_trip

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


def test_writes_the_twist2_keys_with_root_frame_body_positions(tmp_path):
    clip = make_clip(frames=20, fps=29.88, seed=7)
    FMT.write(clip, tmp_path / "m.pkl", ROBOT)
    written = pickle.loads((tmp_path / "m.pkl").read_bytes())
    assert sorted(written) == ["dof_pos", "fps", "link_body_list", "local_body_pos", "root_pos", "root_rot"]
    assert type(written["fps"]) is float and written["fps"] == clip.fps  # the clip's own rate
    assert written["root_pos"].shape == (20, 3) and written["dof_pos"].shape == (20, 29)
    assert written["link_body_list"] == list(body_names(ROBOT)) and written["link_body_list"][0] == "pelvis"
    local = written["local_body_pos"]
    assert local.dtype == np.float32 and local.shape == (20, len(written["link_body_list"]), 3)
    np.testing.assert_array_equal(local[:, 0], 0.0)  # the root at the origin
    # The world-frame body positions brought into the root's frame: the same as FK with an identity root.
    world, _ = body_poses(clip.qpos, ROBOT)
    root_quat = clip.qpos[:, None, 3:7].astype(np.float64)
    inverse = root_quat * np.array([1.0, -1.0, -1.0, -1.0])
    in_root_frame = rotate(inverse, world - clip.qpos[:, None, :3].astype(np.float64))
    np.testing.assert_allclose(local, in_root_frame, atol=1e-6)


def test_resamples_when_asked(tmp_path):
    clip = make_clip(frames=31, fps=30.0, seed=8)
    FMT.write(clip, tmp_path / "m.pkl", ROBOT, FMT.write_options({"fps": 50}))
    written = pickle.loads((tmp_path / "m.pkl").read_bytes())
    assert written["fps"] == 50.0 and written["dof_pos"].shape == (51, 29) and written["local_body_pos"].shape[0] == 51
    np.testing.assert_allclose(written["dof_pos"][[0, -1]], clip.qpos[[0, -1], 7:], atol=1e-6)


def test_bad_pickles(tmp_path):
    path = tmp_path / "m.pkl"
    path.write_bytes(pickle.dumps([1, 2, 3]))
    with pytest.raises(MotionFileError, match="holds list, not a GMR motion dict"):
        FMT.read(path, ROBOT)
    path.write_bytes(pickle.dumps({"fps": 30, "root_pos": np.zeros((2, 3))})[:10])
    with pytest.raises(MotionFileError, match="truncated or corrupt"):
        FMT.read(path, ROBOT)

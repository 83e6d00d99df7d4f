from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.phuma_npy import PhumaNpy
from limmt.robot.spec import load_robot
from limmt.testing import make_clip
from tests.formats_helpers import assert_round_trip, assert_unit_continuous

FMT = PhumaNpy()
ROBOT = load_robot()


def test_reads_the_23dof_phuma_retarget(shared_data, tmp_path):
    path = shared_data / "phuma" / "kick_chunk_0000_g1.npy"
    assert FMT.sniff(path)
    (clip,) = FMT.read(path, ROBOT)
    raw = np.load(path, allow_pickle=True).item()
    assert clip.length == 120 and clip.fps == 30
    assert set(clip.missing_joints) == set(ROBOT.joint_names) - set(ROBOT.variant_joint_names("23dof"))
    index = ROBOT.joint_permutation(ROBOT.variant_joint_names("23dof"))
    np.testing.assert_allclose(clip.qpos[:, 7:][:, index], raw["dof_pos"], atol=1e-6)
    wrists = np.setdiff1d(np.arange(29), index)
    assert np.all(clip.qpos[:, 7 + wrists] == 0)
    root_ori_wxyz = raw["root_ori"][:, [3, 0, 1, 2]]
    np.testing.assert_allclose(np.abs(np.sum(clip.qpos[:, 3:7] * root_ori_wxyz, axis=1)), 1.0, atol=1e-6)
    assert_unit_continuous(clip.qpos)
    back = assert_round_trip(FMT, clip, tmp_path)
    # A 23-DoF clip is written back as 23 DoF, as PHUMA itself reads it.
    written = np.load(tmp_path / "round_trip.npy", allow_pickle=True).item()
    assert written["dof_pos"].shape == (120, 23) and back.missing_joints == clip.missing_joints


def test_full_29dof_round_trip(tmp_path):
    assert_round_trip(FMT, make_clip(frames=40, seed=4), tmp_path)
    assert np.load(tmp_path / "round_trip.npy", allow_pickle=True).item()["dof_pos"].shape == (40, 29)


def test_resampled_on_request_and_23dof_kept(shared_data, tmp_path):
    (clip,) = FMT.read(shared_data / "phuma" / "kick_chunk_0000_g1.npy", ROBOT)
    FMT.write(clip, tmp_path / "m.npy", ROBOT, FMT.write_options({"fps": 50}))
    written = np.load(tmp_path / "m.npy", allow_pickle=True).item()
    assert written["fps"] == 50 and written["dof_pos"].shape == (199, 23) and written["root_ori"].shape == (199, 4)
    np.testing.assert_allclose(np.linalg.norm(written["root_ori"], axis=1), 1.0, atol=1e-6)


def test_human_arrays_and_broken_dicts_are_refused(shared_data, tmp_path):
    with pytest.raises(MotionFileError, match="holds a float32 array of shape \\(146, 69\\)"):
        FMT.read(shared_data / "phuma" / "kick_human_smplx.npy", ROBOT)
    assert not FMT.sniff(shared_data / "phuma" / "kick_human_smplx.npy")
    path = tmp_path / "m.npy"
    np.save(path, np.array({"root_trans": np.zeros((3, 3)), "fps": 30}, dtype=object), allow_pickle=True)
    with pytest.raises(MotionFileError, match="missing keys \\['root_ori', 'dof_pos'\\]"):
        FMT.read(path, ROBOT)
    np.save(path, np.array({"root_trans": np.zeros((3, 3)), "root_ori": np.tile([0, 0, 0, 1.0], (3, 1)),
                            "dof_pos": np.zeros((3, 25)), "fps": 30}, dtype=object), allow_pickle=True)
    with pytest.raises(MotionFileError, match="25 joint values fit no g1 joint set"):
        FMT.read(path, ROBOT)
    np.save(path, np.array({"root_trans": np.zeros((4, 3)), "root_ori": np.tile([0, 0, 0, 1.0], (3, 1)),
                            "dof_pos": np.zeros((3, 29)), "fps": 30}, dtype=object), allow_pickle=True)
    with pytest.raises(MotionFileError, match="different frame counts \\(4, 3, 3\\)"):
        FMT.read(path, ROBOT)
    path.write_bytes(path.read_bytes()[:150])
    with pytest.raises(MotionFileError, match="truncated or corrupt"):
        FMT.read(path, ROBOT)

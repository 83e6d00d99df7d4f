from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.beyondmimic_npz import BeyondMimicNpz
from limmt.robot import load_robot
from limmt.testing import make_clip

from .formats_helpers import assert_round_trip, assert_unit_continuous

FMT = BeyondMimicNpz()
ROBOT = load_robot()


def test_reads_the_holosoma_clip(shared_data, tmp_path):
    path = shared_data / "holosoma" / "sub3_largebox_003_mj.npz"
    assert FMT.sniff(path)
    (clip,) = FMT.read(path, ROBOT)
    raw = np.load(path)
    assert clip.length == 325 and clip.fps == 50
    np.testing.assert_allclose(clip.qpos, raw["joint_pos"], atol=1e-6)  # already qpos with w,x,y,z
    assert_unit_continuous(clip.qpos)
    assert_round_trip(FMT, clip, tmp_path)


def _save(tmp_path, **arrays):
    path = tmp_path / "motion.npz"
    np.savez(path, **arrays)
    return path


def test_joint_columns_are_reordered_by_name(tmp_path):
    clip = make_clip(frames=20, seed=1)
    order = np.random.default_rng(0).permutation(29)
    names = np.array(ROBOT.joint_names)[order]
    qpos = np.concatenate([clip.qpos[:, :7], clip.qpos[:, 7:][:, order]], axis=1)
    (back,) = FMT.read(_save(tmp_path, joint_pos=qpos, fps=np.array([30]), joint_names=names), ROBOT)
    np.testing.assert_array_equal(back.qpos, clip.qpos)


def test_round_trip_of_a_generated_clip(tmp_path):
    assert_round_trip(FMT, make_clip(frames=33, fps=50, seed=2), tmp_path)


def test_bad_files(tmp_path):
    clip = make_clip(frames=10)
    names = np.array(ROBOT.joint_names)
    wrong = names.copy()
    wrong[3] = "left_toe_joint"
    with pytest.raises(MotionFileError, match="unknown joints \\['left_toe_joint'\\]"):
        FMT.read(_save(tmp_path, joint_pos=clip.qpos, fps=np.array([30]), joint_names=wrong), ROBOT)
    with pytest.raises(MotionFileError, match="no 'fps' array"):
        FMT.read(_save(tmp_path, joint_pos=clip.qpos), ROBOT)
    with pytest.raises(MotionFileError, match="28 joint_names for 29"):
        FMT.read(_save(tmp_path, joint_pos=clip.qpos, fps=np.array([30]), joint_names=names[:28]), ROBOT)
    bad = clip.qpos.copy()
    bad[4, 12] = np.nan
    with pytest.raises(MotionFileError, match="joint angles is not finite .* frame 4"):
        FMT.read(_save(tmp_path, joint_pos=bad, fps=np.array([30])), ROBOT)
    path = _save(tmp_path, joint_pos=clip.qpos, fps=np.array([30]))
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    with pytest.raises(MotionFileError, match="truncated or corrupt"):
        FMT.read(path, ROBOT)
    assert not FMT.sniff(path)
    path.write_bytes(b"")
    with pytest.raises(MotionFileError, match="empty file"):
        FMT.read(path, ROBOT)

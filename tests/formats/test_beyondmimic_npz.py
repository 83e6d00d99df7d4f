from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import LimmtError, MotionFileError
from limmt.formats.beyondmimic_npz import BeyondMimicNpz
from limmt.robot.kinematics import body_names
from limmt.robot.spec import load_robot
from limmt.testing import make_clip
from tests.formats_helpers import assert_round_trip, assert_unit_continuous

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


HOLOSOMA = ("holosoma", "sub3_largebox_003_mj.npz")


def test_a_written_file_is_laid_out_as_holosoma_s_own(shared_data, tmp_path):
    raw = np.load(shared_data.joinpath(*HOLOSOMA))
    (clip,) = FMT.read(shared_data.joinpath(*HOLOSOMA), ROBOT)
    FMT.write(clip, tmp_path / "ours.npz", ROBOT)
    ours = np.load(tmp_path / "ours.npz")
    assert sorted(ours.files) == sorted(raw.files)
    frames, bodies = clip.length, len(body_names(ROBOT)) + 1
    for key in raw.files:
        assert ours[key].dtype.kind == raw[key].dtype.kind, key
        if key.startswith("body_") and key != "body_names":  # (T, B, k): their model has 20 more (fixed) bodies
            assert ours[key].shape == (frames, bodies, raw[key].shape[2]), key
        elif key != "body_names":
            assert ours[key].shape == raw[key].shape, key
    assert ours["fps"].dtype == np.int64 and ours["fps"].tolist() == [50]
    np.testing.assert_array_equal(ours["joint_names"], raw["joint_names"])
    assert ours["body_names"][0] == raw["body_names"][0] == "world"
    assert ours["body_names"][1] == raw["body_names"][1] == "pelvis"
    # w,x,y,z: the world body is the identity (1, 0, 0, 0) and the pelvis is qpos[3:7], in both files.
    for data in (raw, ours):
        np.testing.assert_array_equal(data["body_quat_w"][:, 0], np.tile([1.0, 0, 0, 0], (frames, 1)))
        np.testing.assert_allclose(data["body_quat_w"][:, 1], data["joint_pos"][:, 3:7], atol=1e-7)
    shared = [list(raw["body_names"]).index(name) for name in ours["body_names"]]
    np.testing.assert_allclose(ours["body_quat_w"], raw["body_quat_w"][:, shared], atol=1e-6)
    np.testing.assert_allclose(ours["body_pos_w"], raw["body_pos_w"][:, shared], atol=1e-6)
    np.testing.assert_allclose(ours["joint_vel"][:, :3], raw["joint_vel"][:, :3], atol=1e-6)


def test_the_beyondmimic_layout_holds_joints_and_robot_bodies(tmp_path):
    clip = make_clip(frames=30, fps=50, seed=3)
    FMT.write(clip, tmp_path / "m.npz", ROBOT, FMT.write_options({"layout": "beyondmimic"}))
    data = np.load(tmp_path / "m.npz")
    names = list(body_names(ROBOT))
    assert data["joint_pos"].shape == (30, 29) and data["joint_vel"].shape == (30, 29)
    assert data["body_pos_w"].shape == (30, len(names), 3) and list(data["body_names"]) == names
    np.testing.assert_allclose(data["body_quat_w"][:, 0], clip.qpos[:, 3:7], atol=1e-7)
    # The root comes back from the pelvis body's pose, which MuJoCo normalised: equal to float32 precision.
    (back,) = FMT.read(tmp_path / "m.npz", ROBOT)
    np.testing.assert_allclose(back.qpos, clip.qpos, rtol=0, atol=2e-7)
    assert back.fps == clip.fps


def test_round_trip_at_the_clip_s_own_rate(tmp_path):
    assert_round_trip(FMT, make_clip(frames=33, fps=30, seed=4), tmp_path, fps=30)


def test_the_default_rate_is_50_fps(tmp_path):
    clip = make_clip(frames=31, fps=30, seed=5)  # 1 s
    FMT.write(clip, tmp_path / "m.npz", ROBOT)
    (back,) = FMT.read(tmp_path / "m.npz", ROBOT)
    assert back.fps == 50 and back.length == 51
    np.testing.assert_allclose(back.qpos[[0, -1]], clip.qpos[[0, -1]], atol=1e-6)
    with pytest.raises(LimmtError, match="layout: Input should be 'holosoma' or 'beyondmimic'"):
        FMT.write_options({"layout": "isaaclab"})


def test_joints_only_files_need_names_and_the_root_body(tmp_path):
    clip = make_clip(frames=10, fps=50)
    names = np.array(ROBOT.joint_names)
    with pytest.raises(MotionFileError, match="joints only, without joint_names and body_names"):
        FMT.read(_save(tmp_path, joint_pos=clip.qpos[:, 7:], fps=np.array([50])), ROBOT)
    with pytest.raises(MotionFileError, match="no body_names, body_pos_w, body_quat_w"):
        FMT.read(_save(tmp_path, joint_pos=clip.qpos[:, 7:], fps=np.array([50]), joint_names=names), ROBOT)
    bodies = dict(body_names=np.array(["torso_link"]), body_pos_w=np.zeros((10, 1, 3)),
                  body_quat_w=np.zeros((10, 1, 4)))
    with pytest.raises(MotionFileError, match="no 'pelvis' \\(the root body\\)"):
        FMT.read(_save(tmp_path, joint_pos=clip.qpos[:, 7:], fps=np.array([50]), joint_names=names, **bodies),
                 ROBOT)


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
    with pytest.raises(MotionFileError, match="28 joint_names for 29 joint columns"):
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

from __future__ import annotations

import numpy as np
import pytest

from limmt.formats.clip import Clip, resample_clip, robot_clip
from limmt.robot.spec import load_robot
from limmt.testing import make_clip

ROBOT = load_robot()


def test_content_id_is_stable_and_depends_on_motion_and_rate():
    clip = make_clip(seed=1)
    same = Clip(name="other name", fps=clip.fps, qpos=clip.qpos.copy())
    assert clip.content_id == same.content_id
    assert Clip(name="x", fps=50, qpos=clip.qpos).content_id != clip.content_id
    moved = clip.qpos.copy()
    moved[10, 0] += 1e-3
    assert Clip(name="x", fps=clip.fps, qpos=moved).content_id != clip.content_id


def test_clip_checks_its_shape_and_rate():
    with pytest.raises(ValueError, match="qpos must be"):
        Clip(name="x", fps=30, qpos=np.zeros((5, 7)))
    with pytest.raises(ValueError, match="fps must be positive"):
        Clip(name="x", fps=0, qpos=np.zeros((5, 36)))
    clip = Clip(name="x", fps=30, qpos=np.zeros((90, 36), dtype=np.float64))
    assert clip.qpos.dtype == np.float32 and clip.duration_s == 3.0


def test_robot_clip_assembles_normalises_and_names_missing_joints():
    frames = 4
    quat = np.tile([2.0, 0, 0, 0], (frames, 1))
    quat[2] *= -1
    clip = robot_clip(ROBOT, name="x", fps=30, root_pos=np.zeros((frames, 3)), root_quat_wxyz=quat,
                      joints=np.ones((frames, 23)), source="phuma")
    np.testing.assert_allclose(clip.qpos[:, 3], 1.0)
    assert clip.source == "phuma" and len(clip.missing_joints) == 6
    with pytest.raises(ValueError, match="no frames"):
        robot_clip(ROBOT, name="x", fps=30, root_pos=np.zeros((0, 3)), root_quat_wxyz=np.zeros((0, 4)),
                   joints=np.zeros((0, 29)))
    with pytest.raises(ValueError, match="root position must be \\(T, 3\\)"):
        robot_clip(ROBOT, name="x", fps=30, root_pos=np.zeros((2, 2)), root_quat_wxyz=quat[:2],
                   joints=np.zeros((2, 29)))


def test_a_stored_clip_equals_a_checked_one():
    clip = make_clip(seed=2)
    stored = Clip.stored(clip.name, clip.fps, clip.qpos, clip.source, clip.split, clip.file, clip.missing_joints)
    assert stored.__dict__.keys() == clip.__dict__.keys()
    assert all(np.array_equal(getattr(stored, k), getattr(clip, k)) for k in clip.__dict__)
    assert stored.content_id == clip.content_id


def test_resampling_keeps_the_clip_at_its_own_rate_and_its_labels():
    clip = make_clip(frames=31, fps=30.0, seed=2)
    assert resample_clip(clip, 30.0) is clip
    fast = resample_clip(clip, 50.0)
    assert fast.fps == 50.0 and fast.length == 51 and fast.name == clip.name and fast.source == clip.source
    np.testing.assert_allclose(fast.qpos[::5], clip.qpos[::3], atol=1e-6)  # every 0.1 s is a frame of both
    slow = resample_clip(clip, 10.0)
    np.testing.assert_array_equal(slow.qpos, clip.qpos[::3])  # a whole ratio picks source frames exactly
    assert resample_clip(make_clip(frames=1), 50.0).length == 1
    with pytest.raises(ValueError, match="fps must be positive"):
        resample_clip(clip, 0.0)


def test_resampling_interpolates_linearly_and_slerps_the_root():
    qpos = np.zeros((2, 36))
    qpos[:, 2] = (0.7, 0.8)
    qpos[:, 7] = (0.0, 0.4)
    angle = 2.4  # about z, from the identity
    qpos[:, 3:7] = ((1, 0, 0, 0), (np.cos(angle / 2), 0, 0, np.sin(angle / 2)))
    double = resample_clip(Clip(name="x", fps=10.0, qpos=qpos), 20.0)
    assert double.length == 3
    np.testing.assert_allclose(double.qpos[1, [2, 7]], (0.75, 0.2), atol=1e-6)
    np.testing.assert_allclose(double.qpos[1, 3:7], (np.cos(angle / 4), 0, 0, np.sin(angle / 4)), atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(double.qpos[:, 3:7], axis=1), 1.0, atol=1e-6)

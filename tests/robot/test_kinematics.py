from __future__ import annotations

import mujoco
import numpy as np
import pytest

from limmt.quaternion import multiply, rotate
from limmt.robot.kinematics import angular_velocity, body_names, forward_kinematics, linear_velocity, qpos_velocity
from limmt.robot.model import load_mujoco
from limmt.robot.spec import load_robot
from limmt.testing import make_clip

ROBOT = load_robot()


def test_fk_reproduces_the_holosoma_file(shared_data):
    """holosoma wrote its file with FK on a G1 model with 20 more (fixed, sensor and contact) bodies; the 30 bodies
    both models have are at the same offsets, so what may differ is round-off: measured 5e-16 m in position and
    7e-16 in any quaternion component. 1e-6 (a micrometre, a microradian) allows for other MuJoCo builds and is far
    below anything a tracker resolves."""
    raw = np.load(shared_data / "holosoma" / "sub3_largebox_003_mj.npz")
    motion = forward_kinematics(raw["joint_pos"], float(raw["fps"][0]), ROBOT)
    theirs = list(raw["body_names"])
    shared = [theirs.index(name) for name in motion.body_names]
    assert len(shared) == len(motion.body_names) == 30
    np.testing.assert_allclose(motion.body_pos, raw["body_pos_w"][:, shared], rtol=0, atol=1e-6)
    np.testing.assert_allclose(motion.body_quat, raw["body_quat_w"][:, shared], rtol=0, atol=1e-6)
    # Its joint_vel is qvel by central differences: the root's linear part and the joints' agree (measured 6e-8 and
    # 3e-7, the float32 of its source). Its root angular part is in the world frame, not MuJoCo's body frame, and
    # its body velocities come from that qvel, so those are not compared (holosoma's loader reads neither).
    np.testing.assert_allclose(motion.qvel[:, :3], raw["joint_vel"][:, :3], rtol=0, atol=1e-6)
    np.testing.assert_allclose(motion.qvel[:, 6:], raw["joint_vel"][:, 6:], rtol=0, atol=1e-6)


def test_qvel_is_mujoco_s_difference_of_neighbouring_frames():
    clip = make_clip(frames=20, fps=30, seed=2)
    qpos = clip.qpos.astype(np.float64)
    qvel = qpos_velocity(qpos, clip.fps)
    model = load_mujoco(scene=False)
    expected = np.empty((20, model.nv))
    for t in range(20):
        before, after = max(t - 1, 0), min(t + 1, 19)
        mujoco.mj_differentiatePos(model, expected[t], (after - before) / clip.fps, qpos[before], qpos[after])
    np.testing.assert_allclose(qvel, expected, atol=1e-9)


def test_body_velocities_agree_with_mujoco_s_for_that_qvel():
    """Finite differences of the body poses against MuJoCo's own body velocities given the finite-difference qvel,
    for a root that rolls while it turns: equal up to the O(dt²) error of central differences (measured 6e-4 rad/s
    and 4e-4 m/s at 400 fps). The root's angular velocity taken in the world frame instead is off by 1.8 rad/s."""
    clip = make_clip(frames=40, fps=400, seed=3)
    qpos = clip.qpos.astype(np.float64)
    roll = 0.3 + 0.5 * np.sin(2 * np.pi * np.arange(40) / clip.fps)
    qpos[:, 3:7] = multiply(qpos[:, 3:7], np.stack([np.cos(roll / 2), np.sin(roll / 2), 0 * roll, 0 * roll], axis=1))
    motion = forward_kinematics(qpos, clip.fps, ROBOT)
    model = load_mujoco(scene=False)
    data = mujoco.MjData(model)
    velocity = np.zeros(6)
    worst_lin = worst_ang = 0.0
    for t in range(1, 39):
        data.qpos[:], data.qvel[:] = qpos[t], motion.qvel[t]
        mujoco.mj_forward(model, data)
        for b in range(1, model.nbody):
            mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_XBODY, b, velocity, 0)
            worst_ang = max(worst_ang, np.abs(velocity[:3] - motion.body_ang_vel[t, b - 1]).max())
            worst_lin = max(worst_lin, np.abs(velocity[3:] - motion.body_lin_vel[t, b - 1]).max())
    assert worst_ang < 3e-3 and worst_lin < 3e-3


def test_fk_gives_the_robot_bodies_with_the_root_first():
    clip = make_clip(frames=5, seed=1)
    motion = forward_kinematics(clip.qpos, clip.fps, "g1")
    assert motion.body_names == body_names(ROBOT) and motion.body_names[0] == ROBOT.root_body
    assert "world" not in motion.body_names
    assert motion.body_pos.shape == (5, 30, 3) and motion.body_quat.shape == (5, 30, 4) and motion.length == 5
    np.testing.assert_allclose(motion.body_pos[:, 0], clip.qpos[:, :3], atol=1e-7)
    np.testing.assert_allclose(motion.body_quat[:, 0], clip.qpos[:, 3:7], atol=1e-7)
    with pytest.raises(ValueError, match="qpos must be \\(T, 36\\)"):
        forward_kinematics(clip.qpos[:, :30], 30.0)


def test_angular_velocity_frames():
    fps, rate = 100.0, np.array([0.3, -0.2, 1.1])  # rad/s about fixed world axes
    t = np.arange(50) / fps
    tilt = np.array([np.cos(0.4), np.sin(0.4), 0.0, 0.0])  # a body rolled 0.8 rad
    angle = np.linalg.norm(rate) * t
    axis = rate / np.linalg.norm(rate)
    spin = np.concatenate([np.cos(angle / 2)[:, None], np.sin(angle / 2)[:, None] * axis], axis=1)
    quat = multiply(spin, tilt)  # turning about the world axis
    np.testing.assert_allclose(angular_velocity(quat, fps), np.tile(rate, (50, 1)), atol=1e-9)
    local = angular_velocity(quat, fps, local=True)
    np.testing.assert_allclose(rotate(quat, local), np.tile(rate, (50, 1)), atol=1e-9)
    assert not np.allclose(local, rate)
    np.testing.assert_array_equal(angular_velocity(quat[:1], fps), np.zeros((1, 3)))
    np.testing.assert_array_equal(linear_velocity(np.ones((1, 4, 3)), fps), np.zeros((1, 4, 3)))

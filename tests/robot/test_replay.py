from __future__ import annotations

import mujoco
import numpy as np
import pytest

from limmt.formats.unitree_csv import UnitreeCsv
from limmt.robot.model import load_mujoco
from limmt.robot.replay import Replayer
from tests.poses import ROBOT, cross_forearms, joint_column, standing


@pytest.fixture(scope="module")
def replayer() -> Replayer:
    return Replayer()


def test_standing_still_touches_only_the_floor(replayer):
    result = replayer.replay(standing(30), 30)
    np.testing.assert_allclose(result.sole_height, 0.0, atol=1e-3)
    assert result.floor_penetration.max() < 1e-4 and result.self_contacts.shape == (0, 4)
    assert result.foot_names == ("left", "right") and result.body_pos.shape == (30, 30, 3)
    np.testing.assert_allclose(result.joint_vel, 0.0)


def test_a_clip_lifted_by_30_cm_has_soles_30_cm_higher(replayer):
    base = replayer.replay(standing(30), 30)
    lifted_qpos = standing(30)
    lifted_qpos[:, 2] += 0.3
    lifted = replayer.replay(lifted_qpos, 30)
    np.testing.assert_allclose(lifted.sole_height - base.sole_height, 0.3, atol=1e-9)
    np.testing.assert_allclose(lifted.body_pos[..., 2] - base.body_pos[..., 2], 0.3, atol=1e-9)
    assert lifted.floor_penetration.max() == 0.0


def test_a_pose_sunk_5_cm_penetrates_5_cm(replayer):
    sunk = standing(30)
    sunk[:, 2] -= 0.05
    result = replayer.replay(sunk, 30)
    np.testing.assert_allclose(result.floor_penetration, 0.05, atol=1e-3)
    np.testing.assert_allclose(result.sole_height, -0.05, atol=1e-3)


def test_crossed_forearms_are_a_self_contact_and_open_arms_are_not(replayer):
    crossed = cross_forearms(standing(5))
    result = replayer.replay(crossed, 30)
    assert np.all(result.self_penetration > 0.01)
    bodies = {frozenset((result.body_names[int(a)], result.body_names[int(b)])) for _, a, b, _ in result.self_contacts}
    assert frozenset(("left_wrist_yaw_link", "right_wrist_yaw_link")) in bodies
    opened = crossed.copy()
    for side, sign in (("left", 1), ("right", -1)):
        opened[:, joint_column(f"{side}_shoulder_roll_joint")] = 0.5 * sign
    assert replayer.replay(opened, 30).self_contacts.shape[0] == 0


def test_unitrees_lafan1_retargets_stand_on_the_floor(shared_data, replayer):
    for path in sorted((shared_data / "lafan1_g1_csv").glob("*.csv")):
        (clip,) = UnitreeCsv().read(path, ROBOT)
        result = replayer.replay(clip.qpos, clip.fps)
        median = float(np.median(result.lowest_sole))
        assert -0.002 < median < 0.008, f"{path.name}: median lowest sole {median * 1000:.1f} mm"
        joints = clip.qpos[:, 7:]
        limits = ROBOT.position_limits
        assert np.all((joints >= limits[:, 0] - 1e-6) & (joints <= limits[:, 1] + 1e-6)), path.name


def test_wrong_width_is_refused(replayer):
    with pytest.raises(ValueError, match="qpos must be"):
        replayer.replay(np.zeros((3, 30)), 30)


def test_floor_depth_matches_mujocos_own_plane_contacts(replayer):
    """Random poses, tilted and lowered into the floor: the replay's analytic floor depth against the deepest plane
    contact MuJoCo's collision pass finds on the robot's own scene model."""
    model = load_mujoco(scene=True)  # the shipped model: floor contacts through MuJoCo's own pipeline
    data = mujoco.MjData(model)
    floor = model.geom("floor").id
    rng = np.random.default_rng(3)
    frames = 300
    qpos = np.zeros((frames, model.nq))
    limits = ROBOT.position_limits
    qpos[:, 7:] = rng.uniform(limits[:, 0], limits[:, 1], (frames, ROBOT.ndof))
    turns = rng.normal(size=(frames, 4))
    qpos[:, 3:7] = turns / np.linalg.norm(turns, axis=1, keepdims=True)
    qpos[:, 2] = rng.uniform(0.0, 0.8, frames)  # from lying in the floor to standing over it
    expected = np.zeros(frames)
    for t in range(frames):
        data.qpos[:] = qpos[t]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_collision(model, data)
        contacts = data.contact
        on_floor = (contacts.geom == floor).any(axis=1)
        if on_floor.any():
            expected[t] = max(0.0, -contacts.dist[on_floor].min())
    depth = replayer.replay(qpos, 30.0).floor_penetration
    assert (expected > 0.05).sum() > 100  # most poses reach well into the floor
    np.testing.assert_allclose(depth, expected, atol=1e-9)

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


def _same(a, b) -> None:
    for field in ("body_pos", "foot_pos", "sole_pos", "lowest_point", "floor_penetration", "self_penetration",
                  "self_contacts", "joint_pos", "joint_vel", "joint_acc"):
        np.testing.assert_allclose(getattr(a, field), getattr(b, field), atol=1e-9, err_msg=field)


def test_a_raised_replay_is_the_replay_of_the_raised_clip(replayer):
    sunk = cross_forearms(standing(6))
    for side in ("left", "right"):
        sunk[:, joint_column(f"{side}_elbow_joint")] = 1.2
    sunk[:, 2] -= 0.05  # in the floor and in itself: every field moves but the self contacts
    raised = sunk.copy()
    raised[:, 2] += 0.08
    _same(replayer.replay(sunk, 30).raised(0.08), replayer.replay(raised, 30))


def test_an_updated_replay_is_the_replay_of_the_changed_clip(replayer):
    before = standing(20)
    after = before.copy()
    frames = np.array([3, 4, 5, 11])
    after[frames] = cross_forearms(after[frames])
    for side in ("left", "right"):
        after[frames, joint_column(f"{side}_elbow_joint")] = 1.2
    after[frames, 2] -= 0.02
    updated = replayer.update(replayer.replay(before, 30), after, frames)
    fresh = replayer.replay(after, 30)
    assert fresh.self_contacts.shape[0] > 0
    _same(updated, fresh)
    back = replayer.update(fresh, before, frames)  # and contacts that end are dropped
    assert back.self_contacts.shape == (0, 4)
    _same(back, replayer.replay(before, 30))


def test_a_pose_sunk_5_cm_penetrates_5_cm(replayer):
    sunk = standing(30)
    sunk[:, 2] -= 0.05
    result = replayer.replay(sunk, 30)
    np.testing.assert_allclose(result.floor_penetration, 0.05, atol=1e-3)
    np.testing.assert_allclose(result.sole_height, -0.05, atol=1e-3)


def test_crossed_forearms_are_a_self_contact_and_open_arms_are_not(replayer):
    crossed = cross_forearms(standing(5))
    for side in ("left", "right"):  # elbows opened a little, so the wrists cross (the hands are out of self collision)
        crossed[:, joint_column(f"{side}_elbow_joint")] = 1.2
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

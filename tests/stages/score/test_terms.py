"""The penalty-term interface and the built-in terms, each on an analytic case with a known answer."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from limmt.formats.synthetic import Synthesizer
from limmt.plugins.manager import build_plugin_manager
from limmt.robot.replay import Replayer
from limmt.stages.score.terms import (
    Floating,
    FloatingConfig,
    FootSliding,
    Jerk,
    Penetration,
    SelfCollision,
    VelocityViolation,
)
from limmt.timeseries import resample
from tests.poses import ROBOT, cross_forearms, joint_column, lying_on_back, standing


@pytest.fixture(scope="module")
def replayer() -> Replayer:
    return Replayer()


def standing_for(seconds: float, fps: float = 30.0) -> np.ndarray:
    return standing(int(round(seconds * fps)))


def test_builtin_terms_are_registered_plugins():
    registry = build_plugin_manager(load_entrypoints=False).registry
    assert set(registry.names("penalties")) >= {"floating", "penetration", "velocity", "foot_sliding", "self_collision",
                                                "jerk"}
    assert registry.get("penalties", "penetration").package == "limmt"


def test_floating_a_clip_lifted_30_cm_for_1_s_of_4(replayer):
    qpos = standing_for(4.0)
    qpos[30:60, 2] += 0.3
    replay = replayer.replay(qpos, 30.0)
    assert Floating()(replay, ROBOT) == pytest.approx(0.25)
    assert Floating(FloatingConfig(window_s=1.5))(replay, ROBOT) == 0.0  # a stretch shorter than the window is free
    hop = standing_for(4.0)
    hop[30:39, 2] += 0.3  # 0.3 s in the air: a jump's flight
    assert Floating()(replayer.replay(hop, 30.0), ROBOT) == 0.0


def test_a_real_jump_is_not_floating(replayer):
    clip = Synthesizer().clip(1, 0, behaviour="jump", artifact_share=0.0).clip
    replay = replayer.replay(clip.qpos, clip.fps)
    assert (replay.lowest_sole > 0.05).any()  # it does leave the floor
    assert Floating()(replay, ROBOT) == 0.0


def test_lying_on_the_back_with_the_legs_waving_is_supported_not_floating(replayer):
    """The soles are high up, but the back rests on the floor: support, not flight. The same pose 30 cm up is."""
    floating = Floating()
    on_floor = replayer.replay(lying_on_back(240), 30.0)
    assert on_floor.sole_height.min() > 0.3  # the soles alone would call it airborne
    assert floating(on_floor, ROBOT) == 0.0
    assert floating(replayer.replay(lying_on_back(240, lift=0.3), 30.0), ROBOT) == 1.0


def test_penetration_of_a_pose_sunk_2_cm(replayer):
    sunk = standing_for(2.0)
    sunk[:, 2] -= 0.02
    assert Penetration()(replayer.replay(sunk, 30.0), ROBOT) == pytest.approx(0.02, abs=1e-4)
    half = standing_for(2.0)
    half[:30, 2] -= 0.02
    assert Penetration()(replayer.replay(half, 30.0), ROBOT) == pytest.approx(0.01, abs=1e-4)
    assert Penetration()(replayer.replay(standing_for(1.0), 30.0), ROBOT) < 1e-4


def test_velocity_a_joint_moving_10_percent_over_its_limit(replayer):
    fps = 500.0
    column = joint_column("left_hip_yaw_joint")
    limit = ROBOT.velocity_limits[column - 7]
    qpos = standing_for(0.1, fps)
    t = np.arange(qpos.shape[0]) / fps
    qpos[:, column] = -1.5 + 1.1 * limit * t  # stays inside the ±2.76 rad range for the 0.1 s
    assert VelocityViolation()(replayer.replay(qpos, fps), ROBOT) == pytest.approx(0.1 * limit, rel=1e-6)
    qpos[:, column] = -1.5 + 0.9 * limit * t
    assert VelocityViolation()(replayer.replay(qpos, fps), ROBOT) == 0.0


def test_self_collision_of_two_links_pushed_together(replayer):
    crossed = cross_forearms(standing(30))
    # The depths MuJoCo reports for the geom pairs that touch in this pose (the shoulder-roll motors grazing the two
    # torso capsules; the hands are out of self collision, as in Unitree's model), each computed on its own.
    model = replayer.model
    data = mujoco.MjData(model)
    data.qpos[:] = crossed[0]
    mujoco.mj_kinematics(model, data)
    pairs = [("torso_left", "left_shoulder_roll"), ("torso_right", "right_shoulder_roll")]
    depth = sum(-mujoco.mj_geomDistance(model, data, model.geom(a).id, model.geom(b).id, 0.1, None) for a, b in pairs)
    assert depth > 0.005
    term = SelfCollision()(replayer.replay(crossed, 30.0), ROBOT)
    assert term == pytest.approx(depth * 100, rel=1e-6)  # the only self contacts of the pose, in cm
    assert SelfCollision()(replayer.replay(standing_for(1.0), 30.0), ROBOT) == 0.0


def test_foot_sliding_of_feet_dragged_at_half_a_metre_a_second_1_cm_up(replayer):
    dragged = standing_for(2.0)
    dragged[:, 2] += 0.01
    dragged[:, 0] = 0.5 * np.arange(dragged.shape[0]) / 30.0
    assert FootSliding()(replayer.replay(dragged, 30.0), ROBOT) == pytest.approx(5.0, rel=1e-6)  # dm/s
    assert FootSliding()(replayer.replay(standing_for(2.0), 30.0), ROBOT) == 0.0
    lifted = dragged.copy()
    lifted[:, 2] += 0.1  # the same drag 11 cm up: nothing is planted, so nothing slides
    assert FootSliding()(replayer.replay(lifted, 30.0), ROBOT) == 0.0


def test_a_foot_turning_on_the_spot_does_not_slip(replayer):
    turning = standing_for(2.0)
    yaw = np.linspace(0.0, 1.0, turning.shape[0])  # 0.5 rad/s about the vertical through the pelvis
    turning[:, 3], turning[:, 6] = np.cos(yaw / 2), np.sin(yaw / 2)
    replay = replayer.replay(turning, 30.0)
    sole_speed = np.linalg.norm(np.gradient(replay.sole_pos[..., :2], 1 / 30.0, axis=0), axis=-1)
    assert sole_speed.min() > 0.02  # every sole point moves: the whole robot turns about the pelvis
    assert FootSliding()(replay, ROBOT) == pytest.approx(sole_speed.min(axis=2).mean() * 10, rel=0.05)
    assert FootSliding()(replay, ROBOT) < 0.6  # its slowest point is what counts, well under the 5.9 dm/s boundary


def test_foot_sliding_tells_planted_real_feet_from_injected_drift(shared_data, replayer):
    from limmt.formats.unitree_csv import UnitreeCsv

    term = FootSliding()
    boundary = 10.0 / term.weight  # where a toxic term alone drops a clip
    for path in sorted((shared_data / "lafan1_g1_csv").glob("*.csv")):
        (clip,) = UnitreeCsv().read(path, ROBOT)
        assert term(replayer.replay(clip.qpos, clip.fps), ROBOT) < boundary / 5, path.name
    drifting = Synthesizer().clip(1, 3000, artifact="foot_sliding")
    assert term(replayer.replay(drifting.clip.qpos, drifting.clip.fps), ROBOT) > boundary


def cubic(frames: int, fps: float, c: float) -> np.ndarray:
    """The standing pose with every joint but the first on q = c·t³ (t from -1 s), clipped nowhere: small c."""
    qpos = standing(frames)
    t = np.arange(frames) / fps - 1.0
    qpos[:, 7:] = c * t[:, None] ** 3
    return qpos


def test_jerk_of_a_cubic_trajectory(replayer):
    c = 0.05  # rad/s³ per unit: jerk 6c = 0.3 rad/s³ on every joint
    for fps in (30.0, 120.0, 50.0):
        replay = replayer.replay(cubic(int(2 * fps), fps, c), fps)
        assert Jerk()(replay, ROBOT) * 100 == pytest.approx(6 * c, rel=1e-6), fps  # unit: 100 rad/s³
    assert Jerk()(replayer.replay(standing_for(1.0), 30.0), ROBOT) == 0.0


def test_jerk_of_noise_does_not_depend_on_the_recording_rate(replayer):
    rng = np.random.default_rng(0)
    at_30 = standing_for(4.0, 30.0)
    at_30[:, 7:] += rng.normal(0.0, 0.01, at_30[:, 7:].shape)
    between = resample(at_30[:, 7:], 30.0, 120.0)  # the same samples every 30th of a second, more in between
    at_120 = standing(between.shape[0])
    at_120[:, 7:] = between
    jerk_30, jerk_120 = (Jerk()(replayer.replay(q, fps), ROBOT) for q, fps in ((at_30, 30.0), (at_120, 120.0)))
    assert jerk_120 == pytest.approx(jerk_30, rel=1e-6)
    # White noise of σ: the third difference has standard deviation √20·σ, mean magnitude √(2/π)·√20·σ.
    assert jerk_30 * 100 == pytest.approx(np.sqrt(2 / np.pi) * np.sqrt(20) * 0.01 * 30.0**3, rel=0.05)


@pytest.mark.parametrize("artifact", ["floating", "penetration", "foot_sliding", "jitter", "none"])
def test_every_term_scores_its_windows_as_it_scores_clips(replayer, artifact):
    """A term's vectorised windows agree with the term of each window cut out as a clip of its own: exactly where the
    term reads per-frame values, and to the edge frames (whose derivatives the whole clip gives) for the others."""
    from limmt.stages.score.penalty import PenaltyTerm

    clip = Synthesizer().clip(7, 0, behaviour="walk", artifact=artifact).clip
    replay = replayer.replay(clip.qpos, clip.fps)
    length = 60
    starts = np.append(np.arange(0, replay.length - length + 1, 25), replay.length - length)
    for term in (Floating(), Penetration(), VelocityViolation(), FootSliding(), SelfCollision(), Jerk()):
        whole = term.windows(replay, ROBOT, np.zeros(1, dtype=np.int64), replay.length)
        assert whole[0] == pytest.approx(term(replay, ROBOT), rel=1e-9, abs=1e-12), term.name
        fast = term.windows(replay, ROBOT, starts, length)
        cut = PenaltyTerm.windows(term, replay, ROBOT, starts, length)
        if term.name in ("foot_sliding", "jerk"):
            np.testing.assert_allclose(fast, cut, rtol=0.15, atol=0.05, err_msg=term.name)
        else:
            np.testing.assert_allclose(fast, cut, rtol=1e-9, atol=1e-12, err_msg=term.name)

"""The penalty-term interface and the built-in terms, each on an analytic case with a known answer."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from limmt.plugins.builtin.penalties import (
    Floating,
    FloatingConfig,
    FootSliding,
    Penetration,
    SelfCollision,
    VelocityViolation,
)
from limmt.plugins.manager import build_plugin_manager
from limmt.replay import Replayer
from limmt.synthetic import Synthesizer

from .poses import ROBOT, cross_forearms, joint_column, standing


@pytest.fixture(scope="module")
def replayer() -> Replayer:
    return Replayer()


def standing_for(seconds: float, fps: float = 30.0) -> np.ndarray:
    return standing(int(round(seconds * fps)))


def test_builtin_terms_are_registered_plugins():
    registry = build_plugin_manager(load_entrypoints=False).registry
    assert set(registry.names("penalties")) >= {"floating", "penetration", "velocity", "foot_sliding", "self_collision"}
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
    # The depth MuJoCo reports for the two hands, computed on its own.
    model = replayer.model
    data = mujoco.MjData(model)
    data.qpos[:] = crossed[0]
    mujoco.mj_kinematics(model, data)
    depth = -mujoco.mj_geomDistance(model, data, model.geom("left_hand").id, model.geom("right_hand").id, 0.1, None)
    assert depth > 0.01
    term = SelfCollision()(replayer.replay(crossed, 30.0), ROBOT)
    assert term == pytest.approx(depth * 100, rel=1e-6)  # the only self contact of the pose, in cm
    assert SelfCollision()(replayer.replay(standing_for(1.0), 30.0), ROBOT) == 0.0


def test_foot_sliding_of_feet_dragged_at_half_a_metre_a_second_1_cm_up(replayer):
    dragged = standing_for(2.0)
    dragged[:, 2] += 0.01
    dragged[:, 0] = 0.5 * np.arange(dragged.shape[0]) / 30.0
    assert FootSliding()(replayer.replay(dragged, 30.0), ROBOT) == pytest.approx(50.0, rel=1e-6)
    assert FootSliding()(replayer.replay(standing_for(2.0), 30.0), ROBOT) == 0.0
    lifted = dragged.copy()
    lifted[:, 2] += 0.1  # the same drag 11 cm up: nothing is planted, so nothing slides
    assert FootSliding()(replayer.replay(lifted, 30.0), ROBOT) == 0.0


def test_foot_sliding_tells_planted_real_feet_from_injected_drift(shared_data, replayer):
    from limmt.formats.unitree_csv import UnitreeCsv

    term = FootSliding()
    (walk,) = UnitreeCsv().read(shared_data / "lafan1_g1_csv" / "walk1_subject1.csv", ROBOT)
    real = term(replayer.replay(walk.qpos, walk.fps), ROBOT)
    drifting = Synthesizer().clip(1, 3000, artifact="foot_sliding")
    injected = term(replayer.replay(drifting.clip.qpos, drifting.clip.fps), ROBOT)
    assert real < 10.0 and injected > 2 * real

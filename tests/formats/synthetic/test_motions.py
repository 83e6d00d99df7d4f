"""The behaviours: clean clips stay in their joint ranges, stand on the floor without sliding, contacts or fast
joints, and walk, turn and jump as named."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.formats.synthetic import BEHAVIOURS, DOWN_HEIGHT, Synthesizer, SyntheticClip
from limmt.robot.replay import Replay, Replayer
from limmt.robot.spec import ROOT_DIM
from tests.formats.synthetic.conftest import stance_foot_speed

CLIPS_PER_BEHAVIOUR = 4


@pytest.fixture(scope="module")
def clean(synthesizer: Synthesizer, replayer: Replayer) -> list[tuple[SyntheticClip, Replay]]:
    clips = [synthesizer.clip(7, i, behaviour=b, artifact="none")
             for b in BEHAVIOURS for i in range(CLIPS_PER_BEHAVIOUR)]
    return [(c, replayer.replay(c.clip.qpos, c.clip.fps)) for c in clips]


def test_joints_stay_inside_their_ranges(clean: list[tuple[SyntheticClip, Replay]], synthesizer: Synthesizer) -> None:
    limits = synthesizer.robot.position_limits
    for item, _ in clean:
        joints = item.clip.qpos[:, ROOT_DIM:]
        assert (joints >= limits[:, 0]).all() and (joints <= limits[:, 1]).all(), item.clip.name


def test_clean_clips_stand_on_the_floor_without_contacts_or_fast_joints(
        clean: list[tuple[SyntheticClip, Replay]], synthesizer: Synthesizer) -> None:
    for item, replay in clean:
        name = item.clip.name
        assert 2.0 <= item.clip.duration_s <= 10.0, name
        down = replay.lowest_sole < DOWN_HEIGHT
        assert abs(np.median(replay.lowest_sole[down])) < 0.005, name
        assert replay.floor_penetration.max() < 0.005, name
        assert replay.self_contacts.size == 0, name
        assert (np.abs(replay.joint_vel) < 0.6 * synthesizer.robot.velocity_limits).all(), name


def test_planted_feet_do_not_slide_and_walks_move_forward(clean: list[tuple[SyntheticClip, Replay]]) -> None:
    for item, replay in clean:
        speed = np.linalg.norm(np.gradient(replay.foot_pos[:, :, :2], 1 / replay.fps, axis=0), axis=2)
        assert np.median(speed[replay.sole_height < DOWN_HEIGHT]) < 0.05, item.clip.name
        assert np.median(stance_foot_speed(replay)) < 0.01, item.clip.name
        if item.behaviour == "walk":
            travelled = np.linalg.norm(item.clip.qpos[-1, :2] - item.clip.qpos[0, :2]) / item.clip.duration_s
            assert 0.2 < travelled < 1.5, item.clip.name


def test_turns_change_heading(clean: list[tuple[SyntheticClip, Replay]]) -> None:
    for item, _ in clean:
        if item.behaviour == "turn":
            w, z = item.clip.qpos[:, 3], item.clip.qpos[:, 6]
            yaw = np.unwrap(2 * np.arctan2(z, w))
            assert abs(yaw[-1] - yaw[0]) > 0.3 * item.clip.duration_s, item.clip.name


def test_jumps_have_a_flight_phase(clean: list[tuple[SyntheticClip, Replay]]) -> None:
    for item, replay in clean:
        if item.behaviour == "jump":
            airborne = (replay.sole_height > 0.02).all(axis=1)
            longest = max(len(run) for run in np.split(airborne, np.flatnonzero(np.diff(airborne)) + 1) if run[0])
            assert longest / replay.fps >= 0.15, item.clip.name

"""The synthetic dataset: deterministic, physically clean where unlabelled, and each artifact visible in a replay as
its label says."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.replay import Replay, Replayer
from limmt.robot import ROOT_DIM
from limmt.synthetic import (
    ARTIFACT_SHARE,
    ARTIFACTS,
    BEHAVIOURS,
    BURIED_DEPTH,
    DOWN_HEIGHT,
    JITTER_BRUSH,
    Synthesizer,
    SyntheticClip,
    has_artifact,
    synthesize,
)

CLIPS_PER_BEHAVIOUR = 4


@pytest.fixture(scope="module")
def synthesizer() -> Synthesizer:
    return Synthesizer(30.0)


@pytest.fixture(scope="module")
def replayer() -> Replayer:
    return Replayer()


@pytest.fixture(scope="module")
def clean(synthesizer: Synthesizer, replayer: Replayer) -> list[tuple[SyntheticClip, Replay]]:
    clips = [synthesizer.clip(7, i, behaviour=b, artifact="none")
             for b in BEHAVIOURS for i in range(CLIPS_PER_BEHAVIOUR)]
    return [(c, replayer.replay(c.clip.qpos, c.clip.fps)) for c in clips]


def _stance_foot_speed(replay: Replay) -> np.ndarray:
    """(T,) horizontal speed of the lower foot, m/s."""
    speed = np.linalg.norm(np.gradient(replay.foot_pos[:, :, :2], 1 / replay.fps, axis=0), axis=2)
    return speed[np.arange(replay.length), replay.sole_height.argmin(axis=1)]


def test_same_seed_same_clips_and_clip_i_does_not_depend_on_the_count() -> None:
    first = list(synthesize(6, seed=3))
    again = list(synthesize(9, seed=3))[:6]
    other = list(synthesize(6, seed=4))
    for a, b in zip(first, again):
        assert a.clip.qpos.tobytes() == b.clip.qpos.tobytes()
        assert (a.behaviour, a.artifact, a.magnitude) == (b.behaviour, b.artifact, b.magnitude)
        assert a.clip.name == b.clip.name
    assert all(a.clip.qpos.tobytes() != b.clip.qpos.tobytes() for a, b in zip(first, other))


def test_clips_are_named_sourced_and_labelled() -> None:
    for item in synthesize(8, seed=0):
        assert item.clip.source == "synthetic"
        assert item.clip.name == f"synth_{int(item.clip.name.split('_')[1]):06d}_{item.behaviour}"
        assert item.behaviour in BEHAVIOURS
        assert (item.artifact == "none") == (item.magnitude == 0.0)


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
        assert np.median(_stance_foot_speed(replay)) < 0.01, item.clip.name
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


@pytest.mark.parametrize("artifact", ARTIFACTS)
def test_each_artifact_shows_in_the_replay_as_labelled(artifact: str, synthesizer: Synthesizer,
                                                       replayer: Replayer) -> None:
    limits = synthesizer.robot.velocity_limits
    for index, behaviour in enumerate(BEHAVIOURS):
        item = synthesizer.clip(11, index, behaviour=behaviour, artifact=artifact)
        base = synthesizer.clip(11, index, behaviour=behaviour, artifact="none")
        replay, clean = replayer.replay(item.clip.qpos, 30.0), replayer.replay(base.clip.qpos, 30.0)
        stretch, m, name = slice(*item.stretch), item.magnitude, item.clip.name
        assert item.artifact == artifact and m > 0, name
        if artifact not in ("velocity_spike", "too_short"):  # the clip-wide artifacts cover most of the clip
            assert item.stretch[1] - item.stretch[0] >= ARTIFACT_SHARE * item.clip.length, name
        if artifact == "floating":
            assert 0.1 <= m <= 0.5, name
            assert replay.lowest_sole[stretch].min() == pytest.approx(m, abs=0.002), name
        elif artifact == "penetration":
            assert replay.floor_penetration[stretch].max() == pytest.approx(m, abs=0.002), name
        elif artifact == "foot_sliding":
            down = np.zeros(replay.length, dtype=bool)
            down[stretch] = clean.lowest_sole[stretch] < DOWN_HEIGHT
            assert np.median(_stance_foot_speed(replay)[down]) == pytest.approx(m, rel=0.05), name
        elif artifact == "velocity_spike":
            excess = (np.abs(replay.joint_vel) - limits).max()
            assert excess == pytest.approx(m, abs=1e-3) and excess > 0, name
            assert (np.abs(clean.joint_vel) < limits).all(), name
        elif artifact == "jitter":
            noise = (replay.joint_pos - clean.joint_pos)[stretch]
            shaken = np.abs(noise).max(axis=0) > 0
            assert shaken[12:].sum() == 13 and not shaken[:12].any(), name  # waist and arms; the legs stay put
            # Clipping at the joint limits trims the noise a little, never adds to it.
            assert 0.7 * m < noise[:, shaken].std() <= 1.02 * m, name
        elif artifact == "self_collision":
            assert (replay.self_penetration[stretch] >= BURIED_DEPTH).all(), name
            assert replay.self_penetration[stretch].max() == pytest.approx(m), name
        elif artifact == "too_short":
            assert item.clip.duration_s < 0.5 and item.clip.duration_s == pytest.approx(m), name
        if artifact not in ("penetration", "self_collision"):  # one artifact each: nothing else goes wrong
            assert replay.floor_penetration.max() < 0.005, name
            brush = JITTER_BRUSH if artifact == "jitter" else 0.0  # shaken hands may brush the thighs
            assert replay.self_penetration.mean() <= brush, name


def test_artifact_share_is_met_for_any_prefix() -> None:
    for share in (0.0, 0.3, 0.5, 1.0):
        for n in (10, 101, 1000):
            count = sum(has_artifact(i, share) for i in range(n))
            assert abs(count - n * share) <= 1


def test_cli_writes_a_labelled_store(tmp_path: Path) -> None:
    store = tmp_path / "synth.zarr"
    runner = CliRunner()
    result = runner.invoke(cli, ["corpus", "synth", "--clips", "40", "--seed", "1", "--out", str(store),
                                 "--artifact-share", "0.25"])
    assert result.exit_code == 0, result.output
    info = runner.invoke(cli, ["corpus", "info", str(store), "--json"])
    columns = {c["path"] for c in json.loads(info.output)["columns"]}
    assert {"labels/artifact", "labels/artifact_magnitude", "labels/behaviour"} <= columns
    corpus = Corpus.open(store)
    artifacts = corpus.read_column("labels/artifact")
    assert corpus.n_clips == 40 and (artifacts != "none").sum() == 10
    assert set(Counter(corpus.read_column("labels/behaviour").tolist())) <= set(BEHAVIOURS)
    magnitude = corpus.read_column("labels/artifact_magnitude")
    assert ((magnitude == 0) == (artifacts == "none")).all()
    assert {c.producer["name"] for c in corpus.columns()} == {"synthetic"}

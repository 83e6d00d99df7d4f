"""The artifacts: each one visible in a replay as its label says, and nothing else wrong with the clip."""

from __future__ import annotations

import numpy as np
import pytest

from limmt.formats.synthetic import (
    ARTIFACT_SHARE,
    ARTIFACTS,
    BEHAVIOURS,
    BURIED_DEPTH,
    DOWN_HEIGHT,
    JITTER_BRUSH,
    Synthesizer,
)
from limmt.robot.replay import Replayer
from tests.formats.synthetic.conftest import stance_foot_speed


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
            assert np.median(stance_foot_speed(replay)[down]) == pytest.approx(m, rel=0.05), name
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

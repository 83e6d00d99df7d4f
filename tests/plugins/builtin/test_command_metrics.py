"""The metrics file of the ``command`` tracker: read into rollouts, clip means repeated over frames and bodies,
every problem reported with the file and the entry's place; README's example is a valid file."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.plugins.builtin.command_metrics import read_metrics
from limmt.robot.spec import load_robot

ROBOT = load_robot()
K = len(ROBOT.key_bodies)


EXPORTED = [{"file": "walk.pkl", "name": "walk", "frames": 10}, {"file": "run.pkl", "name": "run", "frames": 8},
            {"file": "run-abc.pkl", "name": "run", "frames": 6}]


def entry(name: str, frames: int, **fields) -> dict:
    return {"name": name, "frames": frames, "tracked": frames, "failed": False, "joint_error": 0.1,
            "body_error": 0.05, **fields}


def write_metrics(tmp_path: Path, data) -> Path:
    path = tmp_path / "metrics.json"
    path.write_text(data if isinstance(data, str) else json.dumps(data))
    return path


def test_clip_means_are_repeated_over_frames_and_bodies(tmp_path):
    path = write_metrics(tmp_path, {"bodies": ["a", "b"], "clips": [
        entry("run", 6, file="run-abc.pkl", tracked=4, failed=True, height_error=[[0.1, 0.2]] * 4),
        entry("walk", 10, body_error_local=0.2, info={"assist": 3}),
        entry("run", 8, file="run.pkl")]})
    walk, run, other = read_metrics(path, EXPORTED, ROBOT.key_bodies)
    assert [r.clip for r in (walk, run, other)] == ["walk", "run", "run"] and walk.bodies == ("a", "b")
    np.testing.assert_array_equal(walk.joint_error, np.full(10, 0.1))
    np.testing.assert_array_equal(walk.body_error_local, np.full((10, 2), 0.2))
    assert walk.info == {"assist": 3, "clip_means": ["joint_error", "body_error", "body_error_local"]}
    assert (other.frames, other.tracked, other.failed_at) == (6, 4, 4)  # failed without failed_at: at `tracked`
    np.testing.assert_array_equal(other.height_error, [[0.1, 0.2]] * 4)


@pytest.mark.parametrize(("data", "problems"), [
    ("{\n  \"clips\": [,]\n}", [":2:13: not JSON: Expecting value"]),
    ({"clips": [entry("walk", 10)], "bodies": [], "extra": 1},
     ["bodies: List should have at least 1 item", "extra: Extra inputs are not permitted"]),
    ({"clips": [entry("walk", 10), entry("run", 8, file="run.pkl")]}, ["no entry for 1 test clip(s): run-abc.pkl"]),
    ({"clips": [entry("walk", 9), entry("run", 8), entry("jump", 3), entry("run", 6, file="run.pkl")]},
     ["clips.0: frames is 9, but walk.pkl holds 10 frames",
      "clips.1: 2 test clips are named 'run' (files run.pkl, run-abc.pkl); give `file` to tell them apart",
      "clips.2: no test clip is named 'jump'", "clips.3: frames is 6, but run.pkl holds 8 frames"]),
    ({"clips": [entry("walk", 10), entry("walk", 10), entry("run", 8, file="run.pkl", tracked=2, failed_at=1),
                entry("run", 6, file="walk.pkl", body_error=[[0.1] * 3] * 6)]},
     ["clips.1: test clip 'walk' (walk.pkl) already has an entry, clips.0",
      "clips.2: failed_at is 1 but failed is false", "clips.3: body_error has per-body rows of 3 values; there are "
                                                       f"{K} bodies", "clips.3: no test clip 'run' was exported as "
                                                                      "'walk.pkl'"]),
])
def test_metrics_problems_are_all_reported_with_the_file(tmp_path, data, problems):
    path = write_metrics(tmp_path, data)
    with pytest.raises(LimmtError) as caught:
        read_metrics(path, EXPORTED, ROBOT.key_bodies)
    assert str(caught.value).startswith(str(path))
    for problem in problems:
        assert problem in str(caught.value)


def test_the_readme_example_of_a_metrics_file_is_valid(tmp_path):
    readme = (Path(__file__).resolve().parents[3] / "README.md").read_text()
    section = readme.split("### The command tracker", 1)[1]
    example = section.split("```json\n", 1)[1].split("```", 1)[0]
    exported = [{"file": "walk_01.pkl", "name": "walk_01", "frames": 4},
                {"file": "run_02-3f2a9c0d1e4b5a6f.pkl", "name": "run_02", "frames": 120}]
    walk, run = read_metrics(write_metrics(tmp_path, example), exported, ROBOT.key_bodies)
    assert walk.bodies == ("pelvis", "left_ankle_roll_link") and walk.body_error.shape == (4, 2)
    assert run.failed_at == 61 and run.info["episode_return"] == 12.5

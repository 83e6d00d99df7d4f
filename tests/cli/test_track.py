"""``limmt track`` without --tracker runs pd-replay, and its table shows the root assistance a rollout needed."""

from __future__ import annotations

import json

from limmt.testing import invoke, make_clip, make_corpus


def test_track_defaults_to_pd_replay_and_shows_the_root_assists_force_and_torque(tmp_path):
    store = make_corpus(tmp_path / "c.zarr", [make_clip(frames=30, seed=i) for i in range(2)]).path
    assisted = invoke(["track", store, "--allow-overlap", "--set", "root_assist=true", "--workdir", tmp_path / "a"])
    assert assisted.exit_code == 0, assisted.output
    assert "Tracking with pd-replay" in assisted.stderr and "pd-replay on 2 test clips" in assisted.stdout
    header = next(line for line in assisted.stdout.splitlines() if line.startswith("┃"))
    assert [cell.strip() for cell in header.split("┃")[-3:-1]] == ["assist force N", "assist torque N·m"]
    clips = json.loads((tmp_path / "a" / "metrics.json").read_text())["seeds"][0]["clips"]
    rows = [line for line in assisted.stdout.splitlines() if line.startswith("│")]
    for clip, row in zip(clips, rows, strict=True):
        info = clip["info"]
        assert info["assist_force_mean_n"] > 0
        assert [cell.strip() for cell in row.split("│")[-3:-1]] == [
            f"{info['assist_force_mean_n']:.1f} / {info['assist_force_max_n']:.1f}",
            f"{info['assist_torque_mean_nm']:.1f} / {info['assist_torque_max_nm']:.1f}"]
    assert f"the robot weighs {clips[0]['info']['robot_weight_n']:.0f} N" in assisted.stdout
    alone = invoke(["track", store, "--allow-overlap", "--workdir", tmp_path / "b"])
    assert alone.exit_code == 0, alone.output
    assert "assist" not in alone.stdout and "pd-replay on 2 test clips" in alone.stdout

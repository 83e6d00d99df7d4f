"""The built-in ``command`` tracker: it exports clips, runs the user's train and evaluate commands and reads the
metrics JSON they write. A small Python script written here stands in for a trainer and an evaluator."""

from __future__ import annotations

import json
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest
import yaml
from pydantic import ValidationError

from limmt.errors import LimmtError, SpecError
from limmt.pipeline.spec import parse_spec
from limmt.plugins import get_registry
from limmt.plugins.builtin.command_tracker import CommandConfig, CommandTracker
from limmt.robot.spec import load_robot
from limmt.stages.track.tracker import make_tracker
from limmt.testing import make_clip

REGISTRY = get_registry()

ROBOT = load_robot()
K = len(ROBOT.key_bodies)

FAKE = textwrap.dedent('''
    """A stand-in trainer and evaluator: `train MOTION_DIR MOTION_YAML WORKDIR SEED` and
    `evaluate TRAIN_DIR TEST_DIR TEST_YAML METRICS`. FAKE_MODE=fail exits 3; FAKE_MODE=malformed writes a bad file."""
    import json, os, sys
    from pathlib import Path

    import yaml

    def listed(folder):
        """The clips of an export, each file checked to exist, and its library index."""
        folder = Path(folder)
        clips = json.loads((folder / "export.json").read_text())["clips"]
        assert all((folder / clip["file"]).is_file() for clip in clips)
        return clips

    mode = os.environ.get("FAKE_MODE", "")
    stage, *args = sys.argv[1:]
    print(f"{stage} starting with {len(args)} arguments")
    if mode == "fail":
        print("CUDA out of memory (pretend)", file=sys.stderr)
        sys.exit(3)
    if stage == "train":
        motion_dir, motion_yaml, workdir, seed = args
        clips = listed(motion_dir)
        library = yaml.safe_load(Path(motion_yaml).read_text())
        checkpoint = {"argv": sys.argv[1:], "files": [c["file"] for c in clips], "root_path": library["root_path"],
                      "yaml_files": [m["file"] for m in library["motions"]], "seed": int(seed),
                      "env": os.environ.get("FAKE_TAG")}
        Path(workdir, "checkpoint.json").write_text(json.dumps(checkpoint))
        print(f"trained on {len(clips)} clips")
    else:
        train_dir, test_dir, test_yaml, metrics = args
        checkpoint = json.loads(Path(train_dir, "checkpoint.json").read_text())
        clips = listed(test_dir)
        entries = []
        for number, clip in enumerate(clips):
            frames = clip["frames"]
            failed = number == 1
            tracked = frames // 2 if failed else frames
            entry = {"name": clip["name"], "frames": frames, "tracked": tracked, "failed": failed,
                     "joint_error": [0.01 * (t % 7) + 0.001 * len(checkpoint["files"]) for t in range(tracked)],
                     "body_error": [[0.001 * (t + b) for b in range(14)] for t in range(tracked)],
                     "body_error_local": [0.002 * t for t in range(tracked)],
                     "info": {"argv": sys.argv[1:], "test_yaml": Path(test_yaml).name}}
            if failed:
                entry["failed_at"] = tracked
            entries.append(entry)
        if mode == "malformed":
            del entries[0]["tracked"]
            entries[-1]["joint_error"] = -1
        Path(metrics).write_text(json.dumps({"version": 1, "clips": entries}))
        print(f"evaluated {len(clips)} clips")
''')


@pytest.fixture
def fake(tmp_path: Path) -> Path:
    script = tmp_path / "fake_tracker.py"
    script.write_text(FAKE)
    return script


def tracker_for(script: Path, **settings) -> CommandTracker:
    config = {"train": [sys.executable, str(script), "train", "{motion_dir}", "{motion_yaml}", "{workdir}", "{seed}"],
              # A string is split into arguments before the placeholders are filled, so paths with spaces survive.
              "evaluate": f"{sys.executable} {script} evaluate {{train_dir}} {{test_dir}} {{test_yaml}} {{metrics}}",
              **settings}
    return CommandTracker(CommandConfig(**config))


def clips(count: int, offset: int = 0) -> list:
    return [make_clip(frames=20 + 5 * i, seed=offset + i, name=f"clip {offset + i}") for i in range(count)]


def test_the_command_tracker_is_a_built_in():
    component = REGISTRY.get("trackers", "command")
    assert component.package == "limmt" and component.obj.learns
    tracker = make_tracker(REGISTRY, {"type": "command", "train": "true", "evaluate": "true", "options": {"fps": 50}})
    assert isinstance(tracker, CommandTracker) and tracker.config.options == {"fps": 50}


def test_train_and_evaluate_run_the_commands_on_the_exported_clips(fake, tmp_path):
    tracker = tracker_for(fake, seed=7, env={"FAKE_TAG": "run in {workdir}"})
    workdir = tmp_path / "train dir"
    artifact = tracker.train(clips(3), workdir)
    assert artifact == workdir
    checkpoint = json.loads((workdir / "checkpoint.json").read_text())
    manifest = json.loads((workdir / "motions" / "export.json").read_text())
    assert checkpoint["argv"] == ["train", str(workdir / "motions"), str(workdir / "motions" / "motions.yaml"),
                                  str(workdir), "7"]
    assert checkpoint["env"] == f"run in {workdir}"
    assert checkpoint["files"] == checkpoint["yaml_files"] == ["clip_0.pkl", "clip_1.pkl", "clip_2.pkl"]
    assert checkpoint["root_path"] == str(workdir / "motions")
    assert manifest["chosen_by"] == "clips" and [c["name"] for c in manifest["clips"]] == ["clip 0", "clip 1",
                                                                                           "clip 2"]
    log = (workdir / "train.log").read_text()
    assert log.startswith("$ ") and "trained on 3 clips" in log

    test = clips(2, offset=10)
    rollouts = tracker.evaluate(artifact, test, tmp_path / "eval")
    metrics = json.loads((tmp_path / "eval" / "metrics.json").read_text())["clips"]
    assert [r.clip for r in rollouts] == ["clip 10", "clip 11"]
    assert metrics[0]["info"]["argv"] == ["evaluate", str(workdir), str(tmp_path / "eval" / "test_motions"),
                                          str(tmp_path / "eval" / "test_motions" / "motions.yaml"),
                                          str(tmp_path / "eval" / "metrics.json")]
    for rollout, entry, clip in zip(rollouts, metrics, test):
        assert rollout.frames == entry["frames"] == clip.length  # gmr_pkl writes each clip at its own rate
        assert rollout.tracked == entry["tracked"] and rollout.bodies == ROBOT.key_bodies
        np.testing.assert_array_equal(rollout.joint_error, entry["joint_error"])
        np.testing.assert_array_equal(rollout.body_error, entry["body_error"])
        # A per-frame number stands for every body; an error not given is NaN.
        np.testing.assert_array_equal(rollout.body_error_local, np.repeat(np.array(entry["body_error_local"])[:, None],
                                                                          K, axis=1))
        assert rollout.height_error.shape == (entry["tracked"], K) and np.isnan(rollout.height_error).all()
        assert rollout.info["test_yaml"] == "motions.yaml"
    assert rollouts[0].failed_at is None and rollouts[1].failed_at == rollouts[1].tracked == test[1].length // 2
    assert rollouts[0].joint_error[0] == pytest.approx(0.003)  # the evaluator read the 3-clip checkpoint


def test_write_options_resample_the_export_and_the_metrics_must_match_it(fake, tmp_path):
    tracker = tracker_for(fake, format="beyondmimic_npz", options={"fps": 60},
                          train=[sys.executable, "-c", "pass"],
                          evaluate=[sys.executable, str(fake), "evaluate", str(tmp_path / "ckpt"), "{test_dir}",
                                    "{test_dir}", "{metrics}"])
    (tmp_path / "ckpt").mkdir()
    (tmp_path / "ckpt" / "checkpoint.json").write_text('{"files": []}')
    artifact = tracker.train(clips(1), tmp_path / "train")
    assert sorted(p.name for p in (tmp_path / "train" / "motions").iterdir()) == ["clip_0.npz", "export.json"]
    (rollout,) = tracker.evaluate(artifact, clips(1), tmp_path / "eval")
    assert rollout.frames == 39  # 20 frames at 30 fps span 19/30 s: 39 frames at 60 fps


def test_motion_yaml_of_a_format_without_an_index_is_an_error(tmp_path):
    tracker = CommandTracker(CommandConfig(format="unitree_csv", train=["echo", "{motion_yaml}"], evaluate="true"))
    with pytest.raises(LimmtError, match=r"uses \{motion_yaml\}, but the export format writes no motion-library"):
        tracker.train(clips(1), tmp_path)


def test_a_failing_command_names_the_command_its_exit_code_and_the_end_of_its_log(fake, tmp_path):
    tracker = tracker_for(fake, env={"FAKE_MODE": "fail"})
    with pytest.raises(LimmtError) as caught:
        tracker.train(clips(1), tmp_path / "w")
    message = str(caught.value)
    assert f"the train command `{sys.executable} {fake} train" in message and "exited with code 3" in message
    assert str(tmp_path / "w" / "train.log") in message and "CUDA out of memory (pretend)" in message


def test_a_command_that_cannot_start_or_runs_too_long(tmp_path):
    missing = CommandTracker(CommandConfig(train=["no-such-trainer-xyz", "{workdir}"], evaluate="true"))
    with pytest.raises(LimmtError, match=r"the train command `no-such-trainer-xyz .*` could not start: No such file"):
        missing.train(clips(1), tmp_path / "a")
    slow = CommandTracker(CommandConfig(train=[sys.executable, "-c", "import time; print('working', flush=True); "
                                                                     "time.sleep(60)"],
                                        evaluate="true", timeout_s=1.0))
    with pytest.raises(LimmtError, match=r"ran past timeout_s = 1 s and was stopped(.|\n)*working"):
        slow.train(clips(1), tmp_path / "b")


def test_a_malformed_metrics_file_is_reported_with_its_path_and_every_problem(fake, tmp_path):
    tracker = tracker_for(fake, env={"FAKE_MODE": "malformed"})
    artifact = tracker.train(clips(1), tmp_path / "t")  # the stand-in's training ignores the mode
    with pytest.raises(LimmtError) as caught:
        tracker.evaluate(artifact, clips(2), tmp_path / "e")
    message = str(caught.value)
    assert message.startswith(f"{tmp_path / 'e' / 'metrics.json'}: the metrics file does not match")
    assert "clips.0.tracked: Field required" in message
    assert "clips.1.joint_error: expected a non-negative finite number, got -1" in message


def test_evaluate_needs_the_training_workdir(tmp_path):
    tracker = CommandTracker(CommandConfig(train="true", evaluate="true"))
    with pytest.raises(LimmtError, match=r"holds no training export \(motions/export.json\); evaluate the workdir"):
        tracker.evaluate(tmp_path, clips(1), tmp_path / "e")
    with pytest.raises(LimmtError, match="evaluates the training workdir that train\\(\\) returned; got None"):
        tracker.evaluate(None, clips(1), tmp_path / "e")


def test_an_evaluate_command_that_writes_no_metrics(tmp_path):
    tracker = CommandTracker(CommandConfig(train="true", evaluate="true"))
    (tmp_path / "e").mkdir()
    (tmp_path / "e" / "metrics.json").write_text("{}")  # an earlier run's file does not count
    with pytest.raises(LimmtError, match=r"the evaluate command wrote no metrics file at .*metrics\.json"):
        tracker.evaluate(tracker.train(clips(1), tmp_path / "t"), clips(1), tmp_path / "e")


@pytest.mark.parametrize(("settings", "message"), [
    ({"train": "train.py --out {test_dir}"}, "the train command uses {test_dir}; it can use: {motion_dir}, "
                                             "{motion_yaml}, {seed}, {workdir}"),
    ({"evaluate": ["eval.py", "{metric}"]}, "uses {metric}; it can use: {metrics}"),
    ({"evaluate": "eval.py '--x"}, "cannot split \"eval.py '--x\" into arguments"),
    ({"train": []}, "the train command is empty"),
    ({"env": {"X": "{test_dir}"}}, "env X uses {test_dir}"),
    ({"train": "t.py {workdir!r}"}, "write a placeholder as {workdir}"),
    ({"format": "amass_npz"}, "format 'amass_npz' is not a format with a writer; choose one of: "),
    ({"options": {"layout": "x"}}, "format 'gmr_pkl': layout: Extra inputs are not permitted"),
])
def test_config_problems_are_found_before_anything_runs(settings, message):
    with pytest.raises(ValidationError) as caught:
        CommandConfig(**{"train": "t.py", "evaluate": "e.py {metrics}", **settings})
    assert message in str(caught.value)


def test_a_spec_validates_its_track_block():
    spec = yaml.safe_dump({"corpus": {"store": "c.zarr"},
                           "track": {"type": "command", "format": "beyondmimic_npz", "options": {"fps": 50},
                                     "train": ["python", "train.py", "--motions", "{motion_dir}"],
                                     "evaluate": "python eval.py --out {metrics}", "timeout_s": 3600}})
    assert parse_spec(spec).track.train[3] == "{motion_dir}"
    with pytest.raises(SpecError, match=r"spec.yaml:5:13: track.evaluate: the evaluate command uses \{metric\}"):
        parse_spec("corpus: {store: c.zarr}\ntrack:\n  type: command\n  train: t\n  evaluate: e {metric}\n",
                   "spec.yaml")

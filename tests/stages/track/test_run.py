"""Running a tracker on clips of a store: the checked job :func:`prepare_track` makes of a store, its selections and
settings, and ``limmt track`` over it, which trains a tracker on a selection, evaluates it on test clips and prints
per-clip results and SR, MPJPE and MPKPE."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest
import zarr
from click.testing import CliRunner

from limmt.cli import cli
from limmt.errors import LimmtError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.plugins import get_registry
from limmt.stages.track.metrics import termination_rule
from limmt.stages.track.run import prepare_track
from limmt.stages.track.tracker import Rollout, Tracker
from limmt.testing import make_clip, make_corpus
from tests.plugins.builtin.test_command_tracker import FAKE


def run(*args):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False)


@pytest.fixture
def store(tmp_path: Path) -> Path:
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(frames=30 + 10 * i, seed=i, name=f"m{i}") for i in range(4)])
    corpus.write_selection("main", [0, 1], Producer(name="test", version="1"))
    corpus.write_selection("held_out", [2, 3], Producer(name="test", version="1"))
    return corpus.path


@pytest.fixture
def commands(tmp_path: Path) -> list[str]:
    script = tmp_path / "fake_tracker.py"
    script.write_text(FAKE)
    python = f"{sys.executable} {script}"
    return ["--set", f"train={python} train {{motion_dir}} {{motion_yaml}} {{workdir}} {{seed}}",
            "--set", f"evaluate={python} evaluate {{train_dir}} {{test_dir}} {{test_yaml}} {{metrics}}"]


def test_track_trains_on_a_selection_and_evaluates_on_another(store, commands, tmp_path):
    result = run("track", store, "--tracker", "command", "--selection", "main", "--test", "held_out", *commands,
                 "--seed", 5, "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    workdir = tmp_path / "c.zarr.track" / "command"
    assert report == json.loads((workdir / "metrics.json").read_text())  # what the results file holds
    assert report["workdir"] == str(workdir) and report["figures"] == "policy" and report["rule"] == "phc"
    assert report["train"]["chosen_by"] == "selections/main" and report["train_clips"] == 2
    assert report["test"]["chosen_by"] == "selections/held_out" and report["test_clips"] == 2
    checkpoint = json.loads((workdir / "seed-5" / "train" / "checkpoint.json").read_text())
    assert checkpoint["files"] == ["m0.pkl", "m1.pkl"] and checkpoint["seed"] == 5
    (seed,) = report["seeds"]
    # The stand-in evaluator ends the second test clip half-way.
    assert [(c["clip"], c["frames"], c["tracked"], c["failed"]) for c in seed["clips"]] == [
        ("m2", 50, 50, False), ("m3", 60, 30, True)]
    metrics = json.loads((workdir / "seed-5" / "evaluate" / "metrics.json").read_text())["clips"]
    assert seed["clips"][0]["mpjpe"] == pytest.approx(np.mean(metrics[0]["joint_error"]))
    assert seed["clips"][0]["mpkpe_global"] == pytest.approx(np.mean(metrics[0]["body_error"]) * 1000)
    total = seed["aggregate"]
    assert seed["seed"] == 5 and total["success_rate"] == 0.5 and total["clips"] == 2
    assert total["mpjpe_success"] == seed["clips"][0]["mpjpe"]


def test_track_prints_a_table_and_defaults_to_the_kept_clips(store, commands, tmp_path):
    result = run("track", store, "--tracker", "command", *commands, "--workdir", tmp_path / "w", "--allow-overlap")
    assert result.exit_code == 0, result.output
    assert "training on 4 clips (all, train split)" in result.stderr  # an unscored store: every clip
    for text in ("m0", "m3", "at 20", "SR 0.750 (3/4; termination rule phc, threshold 0.5 m)",
                 "over successful rollouts: MPJPE"):
        assert text in result.stdout
    assert "feasibility probe" not in result.stdout
    assert (tmp_path / "w" / "seed-0" / "train" / "train.log").is_file() and (tmp_path / "w" / "metrics.json").is_file()


def test_track_evaluates_on_another_store(store, commands, tmp_path):
    other = make_corpus(tmp_path / "other.zarr", [make_clip(frames=25, seed=9, name="x")])
    result = run("track", store, "--tracker", "command", "--selection", "main", "--test", other.path, *commands,
                 "--json")
    assert result.exit_code == 0, result.output
    report = json.loads(result.stdout)
    assert report["test"]["store"] == str(other.path) and [c["clip"] for c in report["seeds"][0]["clips"]] == ["x"]


class Probe(Tracker):
    """Replays the reference exactly: no learning, zero error."""

    name = "probe"
    learns = False

    def train(self, clips, workdir):
        return None

    def evaluate(self, artifact, clips, workdir):
        bodies = self.robot.key_bodies
        zeros = [np.zeros((c.length, len(bodies))) for c in clips]
        return [Rollout(clip=c.name, frames=c.length, bodies=bodies, joint_error=np.zeros(c.length), body_error=z,
                        body_error_local=z, height_error=z) for c, z in zip(clips, zeros)]


class ProbePlugin:
    import limmt

    @limmt.hookimpl
    def register_trackers(self, register):
        register(Probe)


def test_a_tracker_that_does_not_learn_is_labelled_a_probe(limmt_plugin_manager, store):
    limmt_plugin_manager.register(ProbePlugin(), name="probe-plugin")
    result = run("track", store, "--tracker", "probe", "--allow-overlap")
    assert result.exit_code == 0, result.output
    assert "probe does not learn: these figures are a feasibility probe" in result.stdout
    assert "SR 1.000 (4/4" in result.stdout
    report = json.loads(run("track", store, "--tracker", "probe", "--allow-overlap", "--json").stdout)
    assert report["learns"] is False and report["figures"] == "feasibility probe"


@pytest.mark.parametrize(("args", "message"), [
    (("--tracker", "nope"), "unknown tracker 'nope'; choose one of: command"),
    (("--tracker", "command", "--set", "train=t", "--set", "evaluate=e {metric}"),
     "tracker 'command': evaluate: the evaluate command uses {metric}"),
    (("--tracker", "command", "--set", "train=t", "--set", "evaluate=e", "--test", "nothing"),
     "--test 'nothing' is neither a selection of"),
    (("--tracker", "command", "--set", "train=t", "--set", "evaluate=e", "--selection", "other"),
     "has no selection 'other'; selections: held_out, main"),
    (("--tracker", "command", "--rule", "loose"), "unknown termination rule 'loose'"),
])
def test_track_reports_user_errors_in_one_line(store, args, message):
    result = run("track", store, *args)
    assert result.exit_code == 2 and message in result.stderr, result.output


def test_a_seed_for_a_tracker_without_one(limmt_plugin_manager, store):
    limmt_plugin_manager.register(ProbePlugin(), name="probe-plugin")
    result = run("track", store, "--tracker", "probe", "--seed", 1)
    assert result.exit_code == 2 and "tracker 'probe' has no seed setting" in result.stderr


@pytest.fixture
def probe(limmt_plugin_manager):
    """The registry, with the probe tracker registered."""
    limmt_plugin_manager.register(ProbePlugin(), name="probe-plugin")
    return get_registry()


def test_a_job_trains_on_a_selection_and_tests_on_another_with_its_labels(probe, store):
    job = prepare_track(probe, store, "probe", keep=None, selection="main", test="held_out")
    assert [c.name for c in job.train] == ["m0", "m1"] and [c.name for c in job.test] == ["m2", "m3"]
    assert (job.train_by, job.test_by, job.test_store, job.seed) == ("selections/main", "selections/held_out",
                                                                     store, 0)
    assert job.workdir == store.with_name("c.zarr.track") / "probe" and job.settings == {"type": "probe"}
    assert job.rule == termination_rule("phc")
    package = probe.get("trackers", "probe").package
    assert job.labels == {"store": str(store), "workdir": str(job.workdir), "package": package,
                          "figures": "feasibility probe",
                          "train": {"store": str(store), "chosen_by": "selections/main"},
                          "test": {"store": str(store), "chosen_by": "selections/held_out"},
                          "threshold_m": termination_rule("phc").threshold}
    run = job.run()
    assert (run.tracker, run.learns, run.train_clips, run.test_clips) == ("probe", False, 2, 2)
    results = json.loads(run.results.read_text())
    assert run.results == job.workdir / "metrics.json" and results["figures"] == "feasibility probe"
    assert results["seeds"][0]["aggregate"]["success_rate"] == 1.0


def test_without_test_clips_a_job_tests_on_its_training_clips_only_when_allowed(probe, store, tmp_path):
    with pytest.raises(LimmtError, match=r"no 'test' clips to evaluate on \(clips per split: train 4\).*corpus "
                                         r"split.*--allow-overlap"):
        prepare_track(probe, store, "probe", keep=None)
    job = prepare_track(probe, store, "probe", keep=None, rule="beyondmimic", workdir=tmp_path / "w",
                        allow_overlap=True)
    assert job.train_by == "all, train split" and job.test_by == "the training clips (allow_overlap)"
    assert [c.name for c in job.test] == ["m0", "m1", "m2", "m3"]
    assert job.workdir == tmp_path / "w" and job.rule.name == "beyondmimic"
    assert job.labels["threshold_m"] == termination_rule("beyondmimic").threshold


def test_a_job_tests_on_the_kept_clips_of_another_store_of_the_same_robot(probe, store, tmp_path):
    other = make_corpus(tmp_path / "other.zarr", [make_clip(frames=25, seed=9 + i, name=f"x{i}") for i in range(3)])
    other.write_column("scores/test/keep", np.array([True, False, True]), Producer(name="test", version="1"))
    job = prepare_track(probe, store, "probe", keep="scores/test/keep", selection="main", test=str(other.path))
    assert [c.name for c in job.test] == ["x0", "x2"] and job.test_store == other.path
    assert job.test_by == f"{other.path}: scores/test/keep" and job.labels["test"]["store"] == str(other.path)
    zarr.open_group(other.path, mode="r+").attrs["robot"] = {**other.attrs["robot"], "name": "h1"}
    with pytest.raises(LimmtError, match=f"--test {other.path} holds h1 clips; .*c.zarr holds g1 clips"):
        prepare_track(probe, store, "probe", keep=None, test=str(other.path))


@pytest.mark.parametrize(("arguments", "error", "message"), [
    ({"rule": "loose"}, UnknownChoiceError, "unknown termination rule 'loose'"),
    ({"seed": 3}, LimmtError, "tracker 'probe' has no seed setting"),
    ({"settings": {"speed": 2}}, LimmtError, "tracker 'probe': speed: Extra inputs are not permitted"),
    ({"test": "nothing"}, LimmtError, r"--test 'nothing' is neither a selection of .* \(selections: held_out, main, "
                                      r"none\) nor a store"),
    ({"selection": "none"}, LimmtError, r"no clips to train on \(selections/none\)"),
])
def test_a_job_that_cannot_run_fails_before_anything_trains(probe, store, arguments, error, message):
    Corpus.open(store, writable=True).write_selection("none", [], Producer(name="test", version="1"))
    with pytest.raises(error, match=message):
        prepare_track(probe, store, "probe", keep=None, **arguments)


def test_by_default_a_job_trains_on_train_clips_and_evaluates_on_the_kept_test_clips(probe, tmp_path):
    from limmt.formats.splits import split_corpus

    clips = [make_clip(frames=30, seed=i, name=f"m{i}") for i in range(10)]
    corpus = make_corpus(tmp_path / "s.zarr", clips)
    split_corpus(corpus, 0.3, by="clip", seed=2)
    corpus = Corpus.open(corpus.path, writable=True)
    keep = np.arange(10) != 9
    corpus.write_column("scores/test/keep", keep, Producer(name="test", version="1"))
    split = corpus.clip_column("split")
    job = prepare_track(probe, corpus.path, "probe", keep="scores/test/keep")
    names = corpus.clip_column("name")
    assert [c.name for c in job.train] == names[keep & (split == "train")].tolist()
    assert [c.name for c in job.test] == names[keep & (split == "test")].tolist()
    assert job.test_by == "scores/test/keep, test split" and job.train_by == "scores/test/keep, train split"
    corpus.write_selection("everything", range(10), Producer(name="test", version="1"))
    with pytest.raises(LimmtError, match=r"\d+ of the \d+ test clips \(scores/test/keep, test split\) are training "
                                         r"clips too.*--allow-overlap"):
        prepare_track(probe, corpus.path, "probe", keep="scores/test/keep", selection="everything")
    overlapping = prepare_track(probe, corpus.path, "probe", keep="scores/test/keep", selection="everything",
                                allow_overlap=True)
    assert len(overlapping.test) == len(job.test)


def test_another_store_with_a_test_split_is_evaluated_on_it(probe, store, tmp_path):
    from limmt.formats.splits import split_corpus

    other = make_corpus(tmp_path / "other.zarr", [make_clip(frames=25, seed=20 + i, name=f"x{i}") for i in range(6)])
    split_corpus(other, 0.5, by="clip", seed=0)
    held = Corpus.open(other.path).clip_column("split") == "test"
    job = prepare_track(probe, store, "probe", keep=None, selection="main", test=str(other.path))
    assert [c.name for c in job.test] == Corpus.open(other.path).clip_column("name")[held].tolist()
    assert job.test_by == f"{other.path}: all, test split"

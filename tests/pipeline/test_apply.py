"""limmt.pipeline.apply: what `limmt apply` runs, caches, shares across a sweep and records in limmt.lock."""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError, StepError, UnknownChoiceError
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer, config_hash
from limmt.formats.segments import fixed_segments
from limmt.pipeline import steps
from limmt.pipeline.apply import RunOutcome, apply
from limmt.pipeline.lock import LOCK_NAME, read_lock
from limmt.stages.export import MANIFEST, export_clips
from limmt.testing import make_clip, make_corpus

SPEC = """\
    corpus:
      source: {type: synthetic, clips: 40, seed: 3}
    executor: {type: local, workers: 1}
    score: {type: physics}
    embed: {type: stats}
    select:
      main: {type: wfps, embedding: stats, ratio: 0.25}
      few: {type: random, embedding: stats, count: 3}
    export:
      - {type: unitree_csv, selection: main}
    """
WITH_REPORT = SPEC.rstrip(" ") + "    report: {}\n"
"""The report costs seconds (plots, renders), so only the tests about it carry one."""


def write_spec(folder: Path, text: str = SPEC, name: str = "spec.yaml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text))
    return path


def actions(outcomes: list[RunOutcome]) -> dict[str, str]:
    return {(f"{o.label}:" if o.label else "") + step.name: step.action for o in outcomes for step in o.steps}


@pytest.fixture
def workdir(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_first_run_runs_every_step_and_writes_the_lock(workdir: Path) -> None:
    spec = write_spec(workdir, WITH_REPORT)
    [run] = apply(spec)
    assert run.run_dir == Path("runs/spec") and run.store == Path("runs/spec/corpus.zarr")
    assert actions([run]) == dict.fromkeys(
        ["ingest", "score", "embed", "select.main", "select.few", "export.0", "report"], "ran")
    lock = read_lock(run.run_dir)
    assert lock["spec"]["sha256"] and lock["limmt_version"]
    assert {p["plugin"] for p in lock["plugins"]} >= {"limmt.plugins.builtin.scorers"}
    stages = lock["stages"]
    assert all(record["status"] == "done" and record["seconds"] >= 0 for record in stages.values())
    assert stages["score"]["inputs"] == {"ingest": stages["ingest"]["key"]}
    assert stages["select.main"]["inputs"] == {"score": stages["score"]["key"], "embed": stages["embed"]["key"]}
    corpus = Corpus.open(run.store)
    assert corpus.read_selection("main").size == stages["select.main"]["outputs"]["size"] == round(
        0.25 * corpus.read_column("scores/physics/keep").sum())
    assert (run.run_dir / "exports/main-unitree_csv/export.json").exists()
    assert (run.run_dir / "report.html").exists()


def test_rerun_does_nothing_and_a_changed_ratio_reruns_only_what_reads_it(workdir: Path) -> None:
    spec = write_spec(workdir, WITH_REPORT)
    apply(spec)
    assert set(actions(apply(spec)).values()) == {"cached"}
    figures = Path("runs/spec/report.figures")
    before = {path.name: path.stat().st_mtime_ns for path in figures.iterdir()}
    write_spec(workdir, WITH_REPORT.replace("ratio: 0.25", "ratio: 0.5"))
    changed = actions(apply(spec))
    assert [name for name, action in changed.items() if action == "ran"] == ["select.main", "export.0", "report"]
    # The report drew again only the figures that show the selection; Stage I's it read back, untouched.
    after = {path.name: path.stat().st_mtime_ns for path in figures.iterdir()}
    kept = before.keys() & after.keys()
    assert len(kept) >= 4 and after.keys() - before.keys() and all(after[name] == before[name] for name in kept)
    corpus = Corpus.open("runs/spec/corpus.zarr")
    assert corpus.read_selection("main").size == round(0.5 * corpus.read_column("scores/physics/keep").sum())


def test_changed_threshold_reruns_score_and_everything_after_it(workdir: Path) -> None:
    spec = write_spec(workdir)
    apply(spec)
    write_spec(workdir, SPEC.replace("score: {type: physics}", "score: {type: physics, threshold: 95}"))
    ran = [name for name, action in actions(apply(spec)).items() if action == "ran"]
    assert ran == ["score", "embed", "select.main", "select.few", "export.0"]


def test_dry_run_plans_without_running_or_writing(workdir: Path) -> None:
    spec = write_spec(workdir)
    planned = apply(spec, dry_run=True)
    assert set(actions(planned).values()) == {"would run"}
    assert not Path("runs").exists()
    apply(spec)
    write_spec(workdir, SPEC.replace("count: 3", "count: 4"))
    plan = actions(apply(spec, dry_run=True))
    assert plan["select.few"] == "would run" and plan["select.main"] == plan["export.0"] == "cached"
    assert read_lock(Path("runs/spec"))["stages"]["select.few"]["config_hash"] == config_hash(
        {"type": "random", **_sampler_defaults("random"), "embedding": "stats", "count": 3})


def _sampler_defaults(name: str) -> dict:
    from limmt.plugins import get_registry

    component = get_registry().get("samplers", name)
    return component.obj.Config().model_dump(mode="json")


def test_force_and_from(workdir: Path) -> None:
    spec = write_spec(workdir)
    apply(spec)
    assert set(actions(apply(spec, force=True)).values()) == {"ran"}
    again = actions(apply(spec, from_stage="select"))
    assert [n for n, a in again.items() if a == "ran"] == ["select.main", "select.few", "export.0"]
    only = actions(apply(spec, from_stage="select.few"))
    assert [n for n, a in only.items() if a == "ran"] == ["select.few", "export.0"]
    with pytest.raises(UnknownChoiceError, match="choose one of: embed, export, ingest"):
        apply(spec, from_stage="scoring")
    write_spec(workdir, SPEC.replace("      few: {type: random, embedding: stats, count: 3}\n", ""))
    with pytest.raises(LimmtError, match="no such step"):
        apply(spec, from_stage="select.few")


def test_outputs_changed_behind_its_back_are_redone(workdir: Path) -> None:
    spec = write_spec(workdir, WITH_REPORT)
    [run] = apply(spec)
    corpus = Corpus.open(run.store, writable=True)
    corpus.write_selection("main", [0, 1], Producer(name="by-hand", version="1"))
    (run.run_dir / "report.html").unlink()
    redone = actions(apply(spec))
    assert redone["select.main"] == "ran" and redone["report"] == "ran" and redone["score"] == "cached"
    assert Corpus.open(run.store).read_selection("main").size > 2


def test_interrupted_step_is_recorded_and_the_next_run_goes_on(workdir: Path,
                                                              monkeypatch: pytest.MonkeyPatch) -> None:
    spec = write_spec(workdir)
    real = steps.RUNNERS["embed"]

    def interrupted(*args: object) -> None:
        raise KeyboardInterrupt

    monkeypatch.setitem(steps.RUNNERS, "embed", interrupted)
    with pytest.raises(KeyboardInterrupt):
        apply(spec)
    stages = read_lock(Path("runs/spec"))["stages"]
    assert stages["score"]["status"] == "done" and stages["embed"]["status"] == "interrupted"
    monkeypatch.setitem(steps.RUNNERS, "embed", real)
    resumed = actions(apply(spec))
    assert resumed["ingest"] == resumed["score"] == "cached"
    assert resumed["embed"] == "ran"


def test_sweep_shares_the_corpus_and_the_unswept_stages(workdir: Path) -> None:
    spec = write_spec(workdir, WITH_REPORT + "    sweep:\n      select.main.ratio: [0.25, 0.5]\n")
    outcomes = apply(spec)
    got = actions(outcomes)
    assert got["ingest"] == "ran"
    assert got["ratio=0.25:score"] == got["ratio=0.25:embed"] == "ran"
    assert got["ratio=0.5:score"] == got["ratio=0.5:embed"] == got["ratio=0.5:select.few"] == "shared"
    assert got["ratio=0.5:select.main"] == "ran"
    top = Path("runs/spec")
    assert [r["label"] for r in read_lock(top)["sweep"]["runs"]] == ["ratio=0.25", "ratio=0.5"]
    for label, ratio in (("ratio=0.25", 0.25), ("ratio=0.5", 0.5)):
        store = top / label / "corpus.zarr"
        assert (store / "frames").is_symlink()
        corpus = Corpus.open(store)
        assert corpus.read_selection("main").size == round(ratio * corpus.read_column("scores/physics/keep").sum())
        assert (top / label / "report.html").exists()
    a, b = (Corpus.open(top / label / "corpus.zarr") for label in ("ratio=0.25", "ratio=0.5"))
    assert np.array_equal(a.read_column("embeddings/stats"), b.read_column("embeddings/stats"))
    assert set(actions(apply(spec)).values()) == {"cached"}


def test_files_source_sees_a_new_file(workdir: Path) -> None:
    from limmt.formats.unitree_csv import UnitreeCsv
    from limmt.robot.spec import load_robot

    robot = load_robot()
    motions = workdir / "motions"
    motions.mkdir()
    for seed in range(3):
        UnitreeCsv().write(make_clip(robot, frames=60, seed=seed), motions / f"m{seed}.csv", robot)
    spec = write_spec(workdir, """\
        corpus:
          source: {type: files, paths: [motions/], source: mine}
        executor: {type: local, workers: 1}
        score: {type: physics}
        """)
    assert actions(apply(spec)) == {"ingest": "ran", "score": "ran"}
    assert actions(apply(spec)) == {"ingest": "cached", "score": "cached"}
    UnitreeCsv().write(make_clip(robot, frames=60, seed=7), motions / "m7.csv", robot)
    assert actions(apply(spec)) == {"ingest": "ran", "score": "ran"}
    corpus = Corpus.open("runs/spec/corpus.zarr")
    assert corpus.n_clips == 4 and set(corpus.clip_column("source")) == {"mine"}


@pytest.mark.parametrize("text, message", [
    ("corpus: {store: nowhere.zarr}\nscore: {type: physics}\n", "nowhere.zarr does not exist"),
    ("corpus:\n  source: {type: synthetic, clips: 5}\nembed: {type: stats}\n", "needs a 'score' stage"),
])
def test_errors_say_what_to_add(workdir: Path, text: str, message: str) -> None:
    with pytest.raises(LimmtError, match=message):
        apply(write_spec(workdir, text))


def test_a_store_the_synthetic_source_did_not_make_is_never_replaced(workdir: Path) -> None:
    store = workdir / "mine.zarr"
    from limmt.robot.spec import load_robot

    corpus = Corpus.create(store, load_robot())
    with corpus.writer() as writer:
        writer.append(make_clip(frames=40))
    spec = write_spec(workdir, f"corpus:\n  store: {store}\n  source: {{type: synthetic, clips: 5}}\n")
    with pytest.raises(LimmtError, match="was not generated by the synthetic source"):
        apply(spec)
    assert Corpus.open(store).n_clips == 1


def test_lock_is_json_rewritten_whole(workdir: Path) -> None:
    [run] = apply(write_spec(workdir, "corpus:\n  source: {type: synthetic, clips: 5}\n"))
    text = (run.run_dir / LOCK_NAME).read_text()
    assert json.loads(text)["stages"]["ingest"]["outputs"]["clips"] == 5
    assert not list(run.run_dir.glob("*.tmp"))


def test_human_files_are_retargeted_before_stage_one(workdir: Path) -> None:
    from limmt.testing import make_human_motion, write_bvh

    motions = workdir / "motions"
    motions.mkdir()
    for seed in range(2):
        write_bvh(motions / f"take{seed}_subject1.bvh", make_human_motion(frames=60, fps=30.0, seed=seed))
    text = """\
        corpus:
          source: {type: files, paths: [motions/], source: lafan1}
        executor: {type: local, workers: 1}
        retarget: {fps: 30}
        score: {type: physics}
        """
    spec = write_spec(workdir, text)
    assert actions(apply(spec)) == {"ingest": "ran", "retarget": "ran", "score": "ran"}
    assert Corpus.open("runs/spec/human.zarr").kind == "human"
    robot = Corpus.open("runs/spec/corpus.zarr")
    assert robot.kind == "robot" and robot.n_clips == 2
    assert np.isfinite(robot.read_column("retarget/key_error_mean")).all()
    write_spec(workdir, text.replace("fps: 30", "fps: 25"))
    assert actions(apply(spec)) == {"ingest": "cached", "retarget": "ran", "score": "ran"}
    assert set(Corpus.open("runs/spec/corpus.zarr").clip_column("fps").tolist()) == {25.0}


TRACKED = """\
    corpus:
      source: {type: synthetic, clips: 30, seed: 2}
    executor: {type: local, workers: 1}
    split: {test: 0.3, by: clip}
    score: {type: physics}
    embed: {type: stats}
    select:
      gqs: {type: wfps, embedding: stats, count: 3}
      test: {type: random, embedding: stats, count: 2, split: test}
    track: {type: pd-replay, root_assist: true, selections: [gqs], test: test}
    """


def test_the_track_stage_trains_on_a_selection_and_tests_on_another(workdir: Path) -> None:
    spec = write_spec(workdir, TRACKED)
    got = actions(apply(spec))
    assert got["track.gqs"] == "ran" and "track.test" not in got
    results = json.loads(Path("runs/spec/track/gqs/metrics.json").read_text())
    assert (results["selection"], results["test"], results["tracker"]) == ("gqs", "test", "pd-replay")
    assert results["learns"] is False and results["test_clips"] == 2
    record = read_lock(Path("runs/spec"))["stages"]["track.gqs"]
    assert record["outputs"]["success_rate"] == results["summary"]["success_rate"]["mean"]
    write_spec(workdir, TRACKED.replace("count: 2", "count: 3"))
    assert [n for n, a in actions(apply(spec)).items() if a == "ran"] == ["select.test", "track.gqs"]


def test_a_tracked_ratio_sweep_writes_the_sweep_page(workdir: Path) -> None:
    text = TRACKED.replace("count: 3}", "ratio: 0.1}").rstrip(" ") + (
        "    sweep:\n      select.gqs.ratio: [0.1, 0.2]\n    report: {}\n")
    apply(write_spec(workdir, text))
    summary = json.loads(Path("runs/spec/sweep.json").read_text())
    assert [row["select.gqs.ratio"] for row in summary["rows"]] == [0.1, 0.2]
    assert all(row["selection"] == "gqs" for row in summary["rows"])
    assert "<img" in Path("runs/spec/sweep.html").read_text()
    assert json.loads(Path("runs/spec/ratio=0.1/report.json").read_text())["tracking"]["table"]["rows"]


def test_a_command_tracker_runs_from_a_spec_and_its_metrics_reach_the_report(workdir: Path) -> None:
    import sys

    from tests.plugins.builtin.test_command_tracker import FAKE

    script = workdir / "trainer.py"
    script.write_text(FAKE)
    text = TRACKED.replace(
        "track: {type: pd-replay, root_assist: true, selections: [gqs], test: test}",
        f"track:\n      type: command\n      selections: [gqs]\n      test: test\n"
        f"      train: [{sys.executable}, {script}, train, '{{motion_dir}}', '{{motion_yaml}}', '{{workdir}}', "
        f"'{{seed}}']\n"
        f"      evaluate: [{sys.executable}, {script}, evaluate, '{{train_dir}}', '{{test_dir}}', '{{test_yaml}}', "
        f"'{{metrics}}']\n").rstrip(" ") + "    report: {}\n"
    [run] = apply(write_spec(workdir, text))
    assert run.ran[-2:] == ["track.gqs", "report"]
    summary = json.loads(Path("runs/spec/report.json").read_text())
    [row] = summary["tracking"]["table"]["rows"]
    # The stand-in evaluator fails the second of the two test clips, so half succeed.
    assert row["name"] == "gqs" and row["success_rate"]["mean"] == 0.5
    assert summary["tracking"]["runs"]["gqs"]["learns"] is True
    assert "Tracking" in Path("runs/spec/report.html").read_text()


SEGMENTED = """\
    corpus:
      source: {type: synthetic, clips: 12, seed: 5}
    executor: {type: local, workers: 1}
    transform:
      - {type: segment, frames: 90}
    score: {type: physics}
    embed: {type: stats}
    select:
      few: {type: random, embedding: stats, count: 3}
    """


def test_a_segment_transform_cuts_the_clips_before_stage_one(workdir: Path) -> None:
    spec = write_spec(workdir, SEGMENTED)
    [run] = apply(spec)
    assert actions([run]) == dict.fromkeys(["ingest", "transform.0", "score", "embed", "select.few"], "ran")
    assert run.store == Path("runs/spec/segments.zarr")
    parent, segments = Corpus.open("runs/spec/corpus.zarr"), Corpus.open(run.store)
    assert segments.is_segments and (run.store / "frames").is_symlink()
    assert segments.n_clips == len(fixed_segments(parent, 90)) > parent.n_clips
    assert set(segments.clip_column("parent").tolist()) <= set(parent.clip_column("clip_id").tolist())
    assert segments.read_column("scores/physics/keep").shape == (segments.n_clips,)
    assert "scores/physics/keep" not in {info.path for info in parent.columns()}
    lock = read_lock(run.run_dir)["stages"]
    assert lock["score"]["inputs"] == {"transform.0": lock["transform.0"]["key"]}
    assert lock["transform.0"]["outputs"]["clips"] == segments.n_clips
    assert set(actions(apply(spec)).values()) == {"cached"}
    write_spec(workdir, SEGMENTED.replace("frames: 90", "frames: 60"))
    again = actions(apply(spec))
    assert again["ingest"] == "cached" and again["transform.0"] == again["score"] == "ran"
    assert Corpus.open(run.store).clip_column("length").max() == 60


def test_a_sweep_over_the_segment_length_shares_the_ingest(workdir: Path) -> None:
    spec = write_spec(workdir, SEGMENTED.rstrip(" ") + "    sweep:\n      transform.0.frames: [60, 90]\n")
    outcomes = apply(spec)
    got = actions(outcomes)
    assert got["ingest"] == "ran" and "transform.0" not in got  # the base run makes no transform
    assert got["frames=60:transform.0"] == got["frames=90:transform.0"] == "ran"
    for frames in (60, 90):
        run = next(o for o in outcomes if o.label == f"frames={frames}")
        assert run.store == Path(f"runs/spec/frames={frames}/segments.zarr")
        corpus = Corpus.open(run.store)
        assert corpus.clip_column("length").max() == frames and corpus.read_selection("few").size == 3
    assert set(actions(apply(spec)).values()) == {"cached"}


def test_an_unswept_transform_is_made_once_for_the_sweep(workdir: Path) -> None:
    spec = write_spec(workdir, SEGMENTED.rstrip(" ") + "    sweep:\n      select.few.count: [2, 3]\n")
    got = actions(apply(spec))
    assert got["transform.0"] == "ran" and got["count=3:score"] == "shared"
    view = Corpus.open("runs/spec/count=2/corpus.zarr")
    assert view.is_segments and view.n_clips == Corpus.open("runs/spec/segments.zarr").n_clips


def test_a_random_selection_of_all_clips_runs_without_stage_one(workdir: Path) -> None:
    """The paper's "Random 3 %" of the raw set: no score stage, so no Stage I column is read or written."""
    spec = write_spec(workdir, "corpus:\n  source: {type: synthetic, clips: 20}\n"
                               "select:\n  raw: {type: random, ratio: 0.1, candidates: all}\n")
    [run] = apply(spec)
    assert actions([run]) == {"ingest": "ran", "select.raw": "ran"}
    corpus = Corpus.open(run.store)
    assert corpus.read_selection("raw").size == 2 and not [info for info in corpus.columns()
                                                            if info.path.startswith("scores/")]
    assert read_lock(run.run_dir)["stages"]["select.raw"]["outputs"]["candidates"] == 20
    assert set(actions(apply(spec)).values()) == {"cached"}


def test_an_export_folder_holding_another_export_is_replaced_only_with_force(workdir: Path) -> None:
    corpus = make_corpus(workdir / "c.zarr", [make_clip(frames=30, seed=i) for i in range(3)])
    folder = workdir / "runs" / "spec" / "exports" / "kept-unitree_csv"
    export_clips(corpus, "gmr_pkl", folder)  # another format, in the folder the spec's export writes
    text = ("corpus: {store: c.zarr}\nexecutor: {type: local, workers: 1}\nscore: {type: physics}\n"
            "export:\n  - {type: unitree_csv%s}\n")
    with pytest.raises(StepError, match=r"^step export\.0 failed: .*kept-unitree_csv holds another export "
                                         r"\(gmr_pkl: the kept clips"):
        apply(write_spec(workdir, text % ""))
    assert json.loads((folder / MANIFEST).read_text())["format"] == "gmr_pkl"
    assert actions(apply(write_spec(workdir, text % ", force: true")))["export.0"] == "ran"
    assert json.loads((folder / MANIFEST).read_text())["format"] == "unitree_csv"

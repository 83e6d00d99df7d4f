from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

import limmt
from limmt.cli import cli
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.testing import make_clip, make_corpus
from tests.plugin_helpers import BROKEN_IMPORT, GOOD, install_fake_plugin


def run(*args, **kwargs):
    return CliRunner().invoke(cli, [str(a) for a in args], catch_exceptions=False, **kwargs)


def limmt_process(*args, env=None):
    """The real console entry point in a child process, as a user runs it."""
    return subprocess.run([sys.executable, "-m", "limmt", *map(str, args)], capture_output=True, text=True,
                          env={**os.environ, **(env or {})}, timeout=120)


def test_version_and_bare_groups_list_their_commands():
    assert run("--version").output.strip() == f"limmt, version {limmt.__version__}"
    result = run("corpus")
    assert result.exit_code == 0
    for command in ("import", "info", "ls", "validate"):
        assert command in result.output


def test_import_then_info_of_the_real_files(shared_data, tmp_path):
    store = tmp_path / "x.zarr"
    result = limmt_process("corpus", "import", shared_data / "lafan1_g1_csv", shared_data / "holosoma",
                           shared_data / "phuma" / "kick_chunk_0000_g1.npy", "--out", store)
    assert result.returncode == 0, result.stderr
    assert "Imported 5 clips (19,365 frames) from 5 files" in result.stderr
    info = json.loads(limmt_process("corpus", "info", store, "--json").stdout)
    assert info["clips"] == 5 and info["frames"] == 7840 + 3945 + 7135 + 325 + 120
    assert info["fps"] == {"30": 4, "50": 1} and info["kind"] == "robot" and info["robot"] == "g1"
    assert info["format_version"] == "1.2" and info["columns"] == [] and info["selections"] == []
    assert info["duration_s"] == pytest.approx((7840 + 3945 + 7135 + 120) / 30 + 325 / 50)
    again = run("corpus", "import", shared_data / "holosoma", "--out", store, "--json")
    assert json.loads(again.output)["clips_skipped"] == 1 and Corpus.open(store).n_clips == 5


def test_bad_files_are_listed_and_the_rest_imported(tmp_path):
    (tmp_path / "in").mkdir()
    fmt = limmt.plugins.get_registry().get("formats", "unitree_csv").obj
    fmt.write(make_clip(frames=30), tmp_path / "in" / "good.csv", limmt.robot.spec.load_robot())
    (tmp_path / "in" / "empty.csv").write_text("")
    result = run("corpus", "import", tmp_path / "in", "--out", tmp_path / "x.zarr")
    assert result.exit_code == 1
    assert "Imported 1 clip (30 frames) from 2 files" in result.stderr and "empty.csv: empty file" in result.stderr
    assert "1 file failed" in result.stderr
    strict = run("corpus", "import", tmp_path / "in", "--out", tmp_path / "y.zarr", "--strict")
    assert strict.exit_code == 2 and "empty.csv: empty file" in strict.stderr
    assert not (tmp_path / "y.zarr").exists() or Corpus.open(tmp_path / "y.zarr").n_clips == 0


def test_user_errors_are_one_line_and_debug_shows_the_traceback(tmp_path):
    result = run("corpus", "info", tmp_path / "none.zarr")
    assert result.exit_code == 2 and result.stderr.count("\n") == 1
    assert result.stderr.startswith("Error: ") and "none.zarr does not exist" in result.stderr
    unknown = run("corpus", "import", tmp_path, "--out", tmp_path / "x.zarr", "--format", "bvh")
    assert unknown.exit_code == 2 and "choose one of: amass_npz, beyondmimic_npz, gmr_pkl" in unknown.stderr
    debug = limmt_process("--debug", "corpus", "info", tmp_path / "none.zarr")
    assert "Traceback" in debug.stderr and "CorpusError" in debug.stderr


def test_ls_lists_clips_with_their_scalar_columns(tmp_path):
    corpus = make_corpus(tmp_path / "c.zarr", [make_clip(seed=i, frames=30 + i) for i in range(3)])
    corpus.write_column("scores/physics/s_phy", np.array([95.5, 80.0, 99.0]), Producer(name="p", version="1"))
    corpus.write_column("embeddings/pae", np.zeros((3, 16)), Producer(name="e", version="1"))
    rows = json.loads(run("corpus", "ls", tmp_path / "c.zarr", "--json").output)
    assert [r["length"] for r in rows] == [30, 31, 32]
    assert rows[0]["scores/physics/s_phy"] == 95.5 and "embeddings/pae" not in rows[0]
    assert set(rows[0]) == {"clip_id", "name", "source", "fps", "length", "scores/physics/s_phy"}
    table = run("corpus", "ls", tmp_path / "c.zarr", "--limit", "2")
    assert "clip_0" in table.output and "clip_2" not in table.output and "2 of 3 clips shown" in table.stderr


def test_validate_exit_codes(tmp_path):
    make_corpus(tmp_path / "c.zarr", [make_clip(seed=0)])
    assert run("corpus", "validate", tmp_path / "c.zarr").exit_code == 0
    import zarr

    zarr.open_group(tmp_path / "c.zarr", mode="r+").attrs["n_frames"] = 1000
    result = run("corpus", "validate", tmp_path / "c.zarr", "--json")
    report = json.loads(result.output)
    assert result.exit_code == 1 and report["ok"] is False
    assert report["problems"] == ["the store says 1000 frames but frames/qpos holds only 60"]


def test_plugins_json_lists_the_builtin_formats():
    rows = json.loads(run("plugins", "--json").output)
    formats = {r["name"] for r in rows if r["kind"] == "formats" and r["package"] == "limmt"}
    assert formats == {"unitree_csv", "beyondmimic_npz", "phuma_npy", "gmr_pkl", "amass_npz", "lafan1_bvh",
                       "phuma_smplx_npy"}


def test_a_broken_entry_point_plugin_is_reported_and_the_cli_keeps_working(tmp_path):
    site = tmp_path / "site"
    install_fake_plugin(site, "limmt-toy", "limmt_toy", GOOD, version="1.2")
    install_fake_plugin(site, "limmt-broken", "limmt_broken", BROKEN_IMPORT, version="0.3")
    env = {"PYTHONPATH": os.pathsep.join([str(site), os.environ.get("PYTHONPATH", "")])}
    result = limmt_process("plugins", "--json", env=env)
    assert result.returncode == 0
    assert "plugin 'limmt_broken' (limmt-broken 0.3) failed: ModuleNotFoundError" in result.stderr
    rows = json.loads(result.stdout)
    assert {"name": "toy", "kind": "scorers", "plugin": "limmt_toy", "package": "limmt-toy", "version": "1.2",
            "description": "Scores every clip 100."} in rows
    assert limmt_process("toy", env=env).stdout.strip() == "toy command ran"


def test_spec_validate_and_schema(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("corpus:\n  store: out.zarr\n  source: {type: files, paths: [data], format: unitree_csv}\n")
    result = run("spec", "validate", good)
    assert result.exit_code == 0 and "valid" in result.stderr
    bad = tmp_path / "bad.yaml"
    bad.write_text("corpus:\n  stor: out.zarr\n  source: {type: files, paths: [data], format: csv}\nscore: 3\n")
    result = run("spec", "validate", bad)
    assert result.exit_code == 2
    lines = result.stderr.splitlines()
    assert lines[0].startswith(f"{bad}:2:3: unknown key 'stor' (did you mean 'store'?)")
    assert any(line.startswith(f"{bad}:3:") and "unknown format 'csv'" in line for line in lines)
    assert any(line.startswith(f"{bad}:4:") and "naming the scorer; choose one of: physics" in line for line in lines)
    schema = json.loads(run("spec", "schema").output)
    assert "corpus" in schema["properties"] and "corpus" in schema["required"]


def test_robot_info_json():
    info = json.loads(run("robot", "info", "g1", "--json").output)
    assert info["name"] == "g1" and info["mjcf"].endswith("robots/g1/g1.xml") and os.path.isabs(info["mjcf"])
    assert os.path.isfile(info["mjcf"]) and info["mass"] == pytest.approx(35.11, abs=0.01)
    knee = next(j for j in info["joints"] if j["name"] == "left_knee_joint")
    assert knee == {"name": "left_knee_joint", "range": [-0.087267, 2.8798], "velocity_limit": 20.0,
                    "effort_limit": 139.0}
    assert len(info["joints"]) == 29 and "pelvis" in info["bodies"] and len(info["bodies"]) == 30
    reduced = json.loads(run("robot", "info", "--variant", "23dof", "--json").output)
    assert len(reduced["joints"]) == 23 and reduced["nq"] == 30
    assert run("robot", "info", "h1").exit_code == 2


def synthetic_store(tmp_path, clips=30):
    store = tmp_path / "synth.zarr"
    assert run("corpus", "synth", "--clips", clips, "--seed", 2, "--out", store).exit_code == 0
    return store


def test_score_prints_a_summary_and_json(tmp_path):
    store = synthetic_store(tmp_path)
    result = run("score", store, "--workers", 1)
    assert result.exit_code == 0, result.output
    assert "Scored 30 clips" in result.stderr
    for word in ("kept", "penalty terms", "foot_sliding", "worst clips"):
        assert word in result.stdout
    again = json.loads(run("score", store, "--json", "--workers", 1).stdout)
    assert again["run"]["scored"] == 0 and again["run"]["reused"] == 30  # nothing to redo
    corpus = Corpus.open(store)
    artifact = corpus.read_column("labels/artifact")
    assert again["counts"]["kept"] == int((artifact == "none").sum())  # 9 clips of 30 carry an artifact
    assert {row["term"] for row in again["terms"]} == {"floating", "penetration", "velocity", "foot_sliding",
                                                      "self_collision", "jerk"}
    worst = again["worst"]
    assert len(worst) == min(10, again["counts"]["dropped"]) and all(row["reason"] for row in worst)


def test_score_with_a_config_file(tmp_path):
    store = synthetic_store(tmp_path, clips=10)
    config = tmp_path / "score.yaml"
    config.write_text("score:\n  type: physics\n  threshold: 101\n")
    refused = run("score", store, "--config", config)
    assert refused.exit_code == 2 and "score.threshold: Input should be less than or equal to 100" in refused.stderr
    config.write_text("score:\n  type: physics\n  threshold: 100\n")
    summary = json.loads(run("score", store, "--config", config, "--json", "--workers", 1).stdout)
    counts = summary["counts"]
    assert summary["threshold"] == 100 and counts["kept"] + counts["below_threshold"] + counts["invalid"] == 10
    assert counts["below_threshold"] > 0  # a clip at 100 has not one artifact, which synthetic motion never lacks
    config.write_text("score:\n  type: physics\n  terms:\n    floating: {windw_s: 1}\n")
    result = run("score", store, "--config", config)
    assert result.exit_code == 2
    assert result.stderr.startswith(f"{config}:4:16: unknown key 'windw_s'")  # at the key, not at `terms:`


def test_score_errors_are_one_line(tmp_path):
    result = run("score", tmp_path / "missing.zarr")
    assert result.exit_code == 2 and result.stderr.startswith("Error:") and "does not exist" in result.stderr
    result = run("score", synthetic_store(tmp_path, clips=5), "--executor", "dask")
    assert result.exit_code == 2 and "--address" in result.stderr


def test_analyze_calibrate_prints_weights_and_writes_selections(tmp_path):
    import yaml

    store = synthetic_store(tmp_path)
    run("score", store, "--workers", 1)
    result = run("analyze", "calibrate", store, "--clusters", 3)
    assert result.exit_code == 0, result.output
    block = yaml.safe_load(result.stdout[result.stdout.index("score:"):])
    assert block["score"]["type"] == "physics" and set(block["score"]["terms"]) >= {"floating", "jerk"}
    names = {s.name for s in Corpus.open(store).selections()}
    assert {"calib-floating-best90", "sphy-slice-00-10", "sphy-slice-90-100"} <= names
    data = json.loads(run("analyze", "calibrate", store, "--json", "--no-selections").stdout)
    assert data["percentile"] == 95.0 and data["selections"] == {}
    assert run("analyze", "calibrate", store, "--role", "jerk").exit_code == 2


def test_analyze_calibrate_per_window_replays_the_valid_clips(tmp_path):
    store = synthetic_store(tmp_path, clips=8)
    run("score", store, "--workers", 1)
    per_clip = json.loads(run("analyze", "calibrate", store, "--json", "--no-selections").stdout)
    assert (per_clip["per"], per_clip["windows"]) == ("clip", None)
    data = json.loads(run("analyze", "calibrate", store, "--per", "window", "--json", "--no-selections").stdout)
    assert data["per"] == "window" and data["windows"] > data["valid"] == per_clip["valid"] > 0
    population = f"{data['windows']:,} windows of {data['valid']:,} valid clips"
    assert data["weights_block"].startswith(f"# physics weights calibrated from {population} of {store}:")
    assert all(row["count"] == data["windows"] for row in data["terms"].values())
    table = run("analyze", "calibrate", store, "--per", "window", "--no-selections")
    assert table.exit_code == 0 and f"penalty terms over {population}" in table.stdout
    bad = run("analyze", "calibrate", store, "--per", "frame")
    assert bad.exit_code == 2 and "'frame' is not one of 'clip', 'window'" in bad.stderr


def test_an_interrupted_score_says_how_to_resume(tmp_path, monkeypatch):
    import limmt.stages.score.run

    store = synthetic_store(tmp_path, clips=40)  # about 7,000 frames: tasks of 2,000
    real = limmt.stages.score.run._run_task
    calls = []

    def interrupt_on_the_second_task(task):  # noqa: ANN001, ANN202
        calls.append(task)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(limmt.stages.score.run, "_run_task", interrupt_on_the_second_task)
    result = CliRunner().invoke(cli, ["score", str(store), "--workers", "1"])
    assert result.exit_code == 130
    assert "run the same command with --resume" in result.stderr
    monkeypatch.setattr(limmt.stages.score.run, "_run_task", real)
    resumed = json.loads(run("score", store, "--workers", 1, "--resume", "--json").stdout)
    assert resumed["run"]["reused"] > 0 and resumed["run"]["scored"] + resumed["run"]["reused"] == 40


def test_score_runs_on_the_executor_a_spec_names(tmp_path):
    distributed = pytest.importorskip("distributed")
    store = synthetic_store(tmp_path, clips=8)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        spec = tmp_path / "spec.yaml"
        spec.write_text(f"corpus: {{store: {store}}}\nexecutor: {{type: dask, address: {cluster.scheduler_address}}}\n"
                        f"score: {{type: physics}}\n")
        summary = json.loads(run("score", store, "--config", spec, "--json").stdout)
    assert summary["run"]["scored"] == 8 and summary["run"]["workers"] == 1


def test_embed_trains_then_reuses_and_prints_a_summary(tmp_path):
    store = synthetic_store(tmp_path, clips=20)
    result = run("embed", store)
    assert result.exit_code == 2 and "run `limmt score" in result.stderr  # Stage I first
    run("score", store, "--workers", 1)
    config = tmp_path / "embed.yaml"
    config.write_text("embed: {type: pae, epochs: 1, rate_hz: 10, window_s: 2, kernel_s: 1, channels: 4}\n")
    result = run("embed", store, "--config", config)
    assert result.exit_code == 0, result.output
    assert "Embedded 20 clips into embeddings/pae" in result.stderr and "final loss" in result.stdout
    summary = json.loads(run("embed", store, "--config", config, "--json").stdout)
    assert summary["run"]["trained"] is False and summary["embedding"]["dimension"] == 8
    assert summary["run"]["trained_on"] == int(Corpus.open(store).read_column("scores/physics/keep").sum())
    model = tmp_path / "mine.pt"
    assert json.loads(run("embed", store, "--config", config, "--checkpoint", model, "--json").stdout)["run"]["trained"]
    assert model.exists()


def test_select_and_ars(tmp_path):
    store = synthetic_store(tmp_path, clips=40)
    result = run("select", store)
    assert result.exit_code == 2 and "run `limmt score" in result.stderr
    run("score", store, "--workers", 1)
    assert "run `limmt embed" in run("select", store).stderr
    run("embed", store, "--config", _stats_config(tmp_path))
    result = run("select", store, "--embedding", "stats", "--count", 5, "--name", "five")
    assert result.exit_code == 0, result.output
    assert "selections/five: 5 of" in result.stderr and "by behaviour" in result.stdout
    assert "score (chosen)" in result.stdout and "s_phy" not in result.stdout  # the scorer's score, by its role
    assert len(Corpus.open(store).read_selection("five")) == 5
    report = json.loads(run("select", store, "--embedding", "stats", "--sampler", "random", "--set", "seed=2",
                            "--ratio", "0.5", "--json").stdout)["random"]
    assert report["chosen"] == round(0.5 * report["candidates"])
    assert set(report["score"]) == set(report["complexity"]) == {"chosen", "candidates"} and "s_phy" not in report
    assert sum(row["chosen"] for row in report["by_behaviour"].values()) == report["chosen"]
    assert run("select", store, "--embedding", "stats", "--set", "alpha=2").exit_code == 2
    ars = json.loads(run("analyze", "ars", store, "--embedding", "stats", "--json").stdout)
    assert ars["dimension"] == 16 and 1 <= ars["d_eff"] <= 16 and ars["ratio"] == pytest.approx(0.5 * ars["edr"] ** 2)
    auto = json.loads(run("select", store, "--embedding", "stats", "--ratio", "auto", "--json").stdout)["wfps"]
    assert auto["chosen"] == ars["count"] and auto["ars"]["d_eff"] == ars["d_eff"]
    spec = tmp_path / "spec.yaml"
    spec.write_text(f"corpus: {{store: {store}}}\nselect:\n  a: {{type: fps, embedding: stats, count: 3}}\n"
                    f"  b: {{type: all, embedding: stats}}\n")
    both = json.loads(run("select", store, "--config", spec, "--json").stdout)
    assert both["a"]["chosen"] == 3 and both["b"]["chosen"] == both["b"]["candidates"]


def test_select_and_ars_use_the_stores_only_embedding(tmp_path):
    store = synthetic_store(tmp_path, clips=20)
    run("score", store, "--workers", 1)
    run("embed", store, "--config", _stats_config(tmp_path))
    report = json.loads(run("select", store, "--count", 4, "--name", "four", "--json").stdout)["four"]
    assert report["chosen"] == 4
    producer = next(info.producer for info in Corpus.open(store).selections() if info.name == "four")
    assert producer["config"]["embedding"] == "stats"
    ars = json.loads(run("analyze", "ars", store, "--json").stdout)
    assert ars == json.loads(run("analyze", "ars", store, "--embedding", "stats", "--json").stdout)
    Corpus.open(store, writable=True).write_column("embeddings/other", np.zeros((20, 4)),
                                                   Producer(name="other", version="1"))
    for command in (["select"], ["analyze", "ars"]):
        result = run(*command, store)
        assert result.exit_code == 2 and "holds several embeddings; choose one of: " in result.stderr, command
        assert "stats" in result.stderr and "other" in result.stderr


def test_an_unknown_scorer_is_an_error_listing_the_scorers(tmp_path):
    store = synthetic_store(tmp_path, clips=5)
    for command in (["select"], ["embed"], ["analyze", "ars"], ["analyze", "calibrate"], ["report"]):
        result = run(*command, store, "--scorer", "nope")
        assert result.exit_code == 2, command
        assert result.stderr.startswith("Error: unknown scorer 'nope'; choose one of: ") and "physics" in result.stderr
    assert not Corpus.open(store).selections()


def test_report_of_a_store_before_stage_one_says_what_to_run(tmp_path):
    store = synthetic_store(tmp_path, clips=5)
    result = run("report", store, "--json")
    assert result.exit_code == 0, result.output
    assert f"run `limmt score {store}`" in json.loads(result.stdout)["skipped"]["physics"]


def test_select_embed_and_ars_read_the_scorer_named_by_its_roles(tmp_path, limmt_plugin_manager):
    from limmt.stages.score.scorer import Scorer

    class KeepEven(Scorer):
        """Keeps every other clip, and has no score."""

        name = "keep-even"
        roles = {"keep": "scores/keep-even/keep"}

        def columns(self):
            return {"scores/keep-even/keep": bool}

        def score(self, clip):
            raise NotImplementedError  # its column is written by hand below

    class Plugin:
        @limmt.hookimpl
        def register_scorers(self, register):
            register(KeepEven)

    limmt_plugin_manager.register(Plugin(), name="keep-even")
    store = synthetic_store(tmp_path, clips=12)
    Corpus.open(store, writable=True).write_column("scores/keep-even/keep", np.arange(12) % 2 == 0,
                                                   Producer(name="keep-even", version="1"))
    embedded = json.loads(run("embed", store, "--config", _stats_config(tmp_path), "--scorer", "keep-even",
                              "--json").stdout)
    assert embedded["run"]["trained_on"] == 6
    result = run("select", store, "--scorer", "keep-even", "--sampler", "random", "--count", 3)
    assert result.exit_code == 0, result.output
    assert "3 of 6 candidates" in result.stderr and "complexity (chosen)" in result.stdout
    assert "score (" not in result.stdout  # a scorer without a score role: no score figure
    chosen = Corpus.open(store).read_selection("random")
    assert len(chosen) == 3 and all(index % 2 == 0 for index in chosen)
    assert json.loads(run("analyze", "ars", store, "--scorer", "keep-even", "--json").stdout)["dimension"] == 16
    ranked = run("select", store, "--scorer", "keep-even", "--sampler", "physics-top")
    assert ranked.exit_code == 2 and "declares no 'score' column" in ranked.stderr
    assert "run `limmt score" in run("select", store).stderr  # the physics scorer has not scored this store


def _stats_config(tmp_path):
    config = tmp_path / "stats.yaml"
    config.write_text("embed: {type: stats}\n")
    return config


APPLY_SPEC = """\
corpus:
  source: {type: synthetic, clips: 20, seed: 1}
executor: {type: local, workers: 1}
score: {type: physics}
embed: {type: stats}
select:
  main: {type: wfps, embedding: stats, ratio: 0.5}
"""


def test_apply_runs_then_reports_up_to_date(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.yaml").write_text(APPLY_SPEC)
    first = run("apply", "tiny.yaml", "--json")
    assert first.exit_code == 0, first.output
    steps = json.loads(first.stdout)["runs"][0]["steps"]
    assert [(s["name"], s["action"]) for s in steps] == [
        ("ingest", "ran"), ("score", "ran"), ("embed", "ran"), ("select.main", "ran")]
    again = run("apply", "tiny.yaml")
    assert again.exit_code == 0
    assert "no step ran, all 4 were up to date" in again.stderr and "select.main" in again.stderr
    plan = run("apply", "tiny.yaml", "--dry-run", "--from", "embed")
    assert plan.exit_code == 0
    assert "would run" in plan.stdout and "forced" in plan.stdout


def test_apply_reports_spec_problems_and_interruptions(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "bad.yaml").write_text("corpus:\n  source: {type: synthetic, clips: 0}\n")
    bad = run("apply", "bad.yaml")
    assert bad.exit_code == 2 and "bad.yaml:2:" in bad.stderr and "clips" in bad.stderr

    import limmt.pipeline.steps

    def interrupted(*args):
        raise KeyboardInterrupt

    monkeypatch.setitem(limmt.pipeline.steps.RUNNERS, "score", interrupted)
    (tmp_path / "tiny.yaml").write_text(APPLY_SPEC)
    stopped = run("apply", "tiny.yaml")
    assert stopped.exit_code == 130
    assert "Interrupted during score" in stopped.stderr and "run the same command again" in stopped.stderr.lower()


def test_human_import_reports_each_bad_file_and_converts_the_rest(tmp_path):
    from limmt.testing import make_human_motion, write_bvh

    folder = tmp_path / "mocap"
    folder.mkdir()
    write_bvh(folder / "good_subject1.bvh", make_human_motion(frames=40, fps=30.0, seed=1))
    (folder / "corrupt.npz").write_bytes(b"PK\x03\x04 not really a zip archive")
    nan = np.zeros((30, 69), dtype=np.float32)
    nan[5, 10] = np.nan
    np.save(folder / "nan_pose.npy", nan)
    np.save(folder / "no_frames.npy", np.zeros((0, 69), dtype=np.float32))
    result = run("corpus", "import", folder, "--out", tmp_path / "human.zarr", "--json")
    assert result.exit_code == 1
    report = json.loads(result.stdout)
    failed = {Path(row["path"]).name: row["reason"] for row in report["failures"]}
    assert set(failed) == {"corrupt.npz", "nan_pose.npy", "no_frames.npy"}, failed
    assert report["clips_added"] == 1
    assert Corpus.open(tmp_path / "human.zarr").kind == "human"


def test_body_model_gives_each_subject_its_own_shape(tmp_path):
    from limmt.human.fk import rest_positions
    from limmt.human.skeletons import SMPL, SMPL_PARENTS, Y_UP_TO_Z_UP
    from limmt.quaternion import conjugate, rotate
    from limmt.testing import write_body_model

    rest = rotate(conjugate(Y_UP_TO_Z_UP), rest_positions(SMPL))[:22]  # native y-up
    parents = np.concatenate([SMPL_PARENTS[:22], np.full(15, 20), np.full(15, 21)])
    joints = np.concatenate([rest, np.zeros((30, 3))])
    shapedirs = np.zeros((52, 3, 16))
    shapedirs[[7, 8, 10, 11], 1, 0] = -0.1  # betas[0] lowers ankles and feet by 10 cm per unit (native y)
    (tmp_path / "models" / "smplh" / "male").mkdir(parents=True)
    write_body_model(tmp_path / "models" / "smplh" / "male" / "model.npz", joints, parents, shapedirs)
    motion = {"poses": np.zeros((12, 156)), "trans": np.zeros((12, 3)), "betas": np.eye(16)[0],
              "gender": np.array("male"), "mocap_framerate": np.array(120.0)}
    np.savez(tmp_path / "subject_poses.npz", **motion)
    legs = {}  # pelvis-to-ankle distance, whatever way the zero pose faces
    for label, extra in (("mean", []), ("model", ["--body-model", tmp_path / "models"])):
        result = run("corpus", "import", tmp_path / "subject_poses.npz", "--out", tmp_path / f"{label}.zarr", *extra)
        assert result.exit_code == 0, result.output
        clip = Corpus.open(tmp_path / f"{label}.zarr").read_human(0)
        legs[label] = np.linalg.norm(clip.positions[0, SMPL.index("left_ankle")] - clip.positions[0, 0])
    assert legs["model"] > legs["mean"] + 0.09


def test_corpus_segment_writes_a_store_of_segments_and_lists_their_parents(tmp_path):
    parent = tmp_path / "p.zarr"
    assert run("corpus", "synth", "--clips", 3, "--seed", 1, "--out", parent).exit_code == 0
    result = run("corpus", "segment", parent, "--frames", 100, "--overlap", 20, "--out", tmp_path / "s.zarr", "--json")
    assert result.exit_code == 0
    summary = json.loads(result.output)
    segments = Corpus.open(tmp_path / "s.zarr")
    assert summary["segments"] == segments.n_clips > 3
    assert summary["frames"] == int(segments.clip_column("length").sum())
    listed = json.loads(run("corpus", "ls", tmp_path / "s.zarr", "--json").output)
    assert listed[1]["parent"] == Corpus.open(parent).clip_column("clip_id")[0] and listed[1]["parent_start"] == 80
    assert "sound" in run("corpus", "validate", tmp_path / "s.zarr").output
    refused = CliRunner().invoke(cli, ["corpus", "segment", str(parent), "--frames", "100", "--overlap", "100",
                                       "--out", str(tmp_path / "t.zarr")])
    assert refused.exit_code != 0 and "overlap must be at least 0 and below frames=100, got 100" in refused.output


def test_corpus_trim_keeps_the_good_stretches(tmp_path):
    from limmt.formats.clip import Clip
    from tests.poses import ROBOT, standing

    qpos = standing(900)
    qpos[400:520, 2] += 0.3
    store = Corpus.create(tmp_path / "c.zarr", ROBOT)
    with store.writer() as writer:
        writer.append(Clip(name="hover", fps=30.0, qpos=qpos, source="test"))
    result = run("corpus", "trim", tmp_path / "c.zarr", "--out", tmp_path / "t.zarr", "--json")
    assert result.exit_code == 0
    summary = json.loads(result.output)
    assert summary["stretches"] == 2 and summary["frames"] < 900 and summary["of_frames"] == 900


def test_select_among_all_clips_of_an_unscored_store_with_an_exclusion_list(tmp_path):
    store = synthetic_store(tmp_path, clips=12)
    names = Corpus.open(store).clip_column("name").tolist()
    listed = tmp_path / "out.txt"
    listed.write_text(f"# not these\n{names[0]}\n{names[1]}\nnowhere_poses\n")
    result = run("select", store, "--sampler", "all", "--candidates", "all", "--set",
                 f"exclude={{names_file: {listed}}}", "--name", "full")
    assert result.exit_code == 0, result.output
    assert "selections/full: 10 of 10 candidates (all train clips) by all" in result.stderr
    assert f"excluded 2 clips named in {listed} (3 names; 1 name no clip, e.g. nowhere)" in result.stderr
    assert "score (" not in result.stdout  # no Stage I, no score figures
    assert Corpus.open(store).read_selection("full").tolist() == list(range(2, 12))
    assert "run `limmt score" in run("select", store, "--sampler", "random", "--candidates", "valid").stderr
    assert run("select", store, "--candidates", "raw").exit_code == 2

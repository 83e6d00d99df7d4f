"""limmt.retarget.run: a human store to a robot store through an executor, with quality columns, resumable."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from limmt.cli import cli
from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.human.skeletons import LAFAN1
from limmt.pipeline.executor import InlineExecutor, LocalExecutor
from limmt.retarget import run as retargeting
from limmt.retarget.retargeter import QUALITY_UNITS
from limmt.robot.spec import load_robot
from limmt.testing import make_human_motion

ROBOT = load_robot()


@pytest.fixture
def human_store(tmp_path: Path) -> Path:
    path = tmp_path / "human.zarr"
    corpus = Corpus.create_human(path, LAFAN1)
    with corpus.writer() as writer:
        for seed in range(4):
            writer.append(make_human_motion(frames=45 + 10 * seed, fps=60.0, seed=seed, name=f"take{seed}"))
    return path


def test_every_clip_is_retargeted_with_its_quality(human_store: Path, tmp_path: Path) -> None:
    out = tmp_path / "g1.zarr"
    run = retargeting.retarget_corpus(Corpus.open(human_store), out, ROBOT, InlineExecutor())
    assert (run.clips, run.retargeted, run.resumed, run.failures) == (4, 4, 0, [])
    robot = Corpus.open(out)
    assert robot.kind == "robot" and robot.n_clips == 4
    assert sorted(robot.clip_column("name").tolist()) == [f"take{i}" for i in range(4)]
    assert set(robot.clip_column("fps").tolist()) == {30.0}
    lengths = dict(zip(robot.clip_column("name").tolist(), robot.clip_column("length").tolist(), strict=True))
    assert lengths == {f"take{i}": (45 + 10 * i - 1) // 2 + 1 for i in range(4)}  # 60 → 30 fps
    for figure in QUALITY_UNITS:
        assert np.isfinite(robot.read_column(f"retarget/{figure}")).all()
    human_ids = Corpus.open(human_store).clip_column("clip_id").tolist()
    assert sorted(robot.read_column("retarget/human_clip_id").tolist()) == sorted(human_ids)
    assert not retargeting.journal_path(out).parent.exists()
    with pytest.raises(LimmtError, match="exists; add --resume"):
        retargeting.retarget_corpus(Corpus.open(human_store), out, ROBOT, InlineExecutor())


def test_an_interrupted_run_resumes_with_the_rest(human_store: Path, tmp_path: Path,
                                                  monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "g1.zarr"
    real = retargeting._run_task
    calls = {"n": 0}

    def flaky(task: retargeting._Task) -> list:
        calls["n"] += 1
        if calls["n"] == 3:
            raise KeyboardInterrupt
        return real(task)

    monkeypatch.setattr(retargeting, "_run_task", flaky)
    executor = InlineExecutor()
    monkeypatch.setattr(retargeting, "split_tasks", lambda lengths, n: [np.array([i]) for i in range(len(lengths))])
    with pytest.raises(KeyboardInterrupt):
        retargeting.retarget_corpus(Corpus.open(human_store), out, ROBOT, executor)
    assert Corpus.open(out).n_clips == 2
    monkeypatch.setattr(retargeting, "_run_task", real)
    run = retargeting.retarget_corpus(Corpus.open(human_store), out, ROBOT, executor, resume=True)
    assert (run.resumed, run.retargeted, run.clips) == (2, 2, 4)
    robot = Corpus.open(out)
    assert np.isfinite(robot.read_column("retarget/key_error_mean")).all()


def test_a_clip_that_fails_is_reported_and_the_rest_written(human_store: Path, tmp_path: Path,
                                                            monkeypatch: pytest.MonkeyPatch) -> None:
    real = retargeting.retarget

    def failing(motion, *args, **kwargs):
        if motion.name == "take2":
            raise LimmtError("take2.bvh: 3 of 65 frames have non-finite joint positions")
        return real(motion, *args, **kwargs)

    monkeypatch.setattr(retargeting, "retarget", failing)
    run = retargeting.retarget_corpus(Corpus.open(human_store), tmp_path / "g1.zarr", ROBOT, InlineExecutor())
    assert run.retargeted == 3
    assert [(name, reason) for _, name, reason in run.failures] == [
        ("take2", "take2.bvh: 3 of 65 frames have non-finite joint positions")]
    assert "take2" not in Corpus.open(tmp_path / "g1.zarr").clip_column("name").tolist()


def test_two_workers_write_what_one_does(human_store: Path, tmp_path: Path) -> None:
    retargeting.retarget_corpus(Corpus.open(human_store), tmp_path / "one.zarr", ROBOT, InlineExecutor())
    with LocalExecutor(2) as pool:
        retargeting.retarget_corpus(Corpus.open(human_store), tmp_path / "two.zarr", ROBOT, pool)
    one, two = Corpus.open(tmp_path / "one.zarr"), Corpus.open(tmp_path / "two.zarr")
    assert one.clip_column("name").tolist() == two.clip_column("name").tolist()
    # Equal to float32 rounding, not bit for bit: where the self-collision constraint is on, placo's QP result
    # differs in the last bits between processes that did different work before (1e-9 rad measured), and a clip's
    # id hashes its float32 frames.
    np.testing.assert_allclose(one.read_frames(0, one.n_frames), two.read_frames(0, two.n_frames), rtol=0, atol=1e-6)


def test_a_robot_store_is_not_a_human_one(tmp_path: Path) -> None:
    from limmt.testing import make_clip, make_corpus

    robot_store = make_corpus(tmp_path / "robot.zarr", [make_clip(ROBOT, frames=30)])
    with pytest.raises(LimmtError, match="reads a human store"):
        retargeting.retarget_corpus(robot_store, tmp_path / "out.zarr", ROBOT, InlineExecutor())


def test_cli_prints_the_quality_table_and_json(human_store: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(cli, ["retarget", str(human_store), "--out", str(tmp_path / "g1.zarr"),
                                      "--workers", "1", "--json"], catch_exceptions=False)
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert summary["run"]["retargeted"] == 4
    assert set(summary["quality"]) == set(QUALITY_UNITS)
    again = CliRunner().invoke(cli, ["retarget", str(human_store), "--out", str(tmp_path / "g1.zarr")])
    assert again.exit_code == 2 and "--resume" in again.stderr


def test_quality_is_the_percentiles_of_each_figure_over_the_clips_that_have_it(tmp_path: Path) -> None:
    from limmt.formats.producer import Producer
    from limmt.testing import make_clip, make_corpus

    corpus = make_corpus(tmp_path / "robot.zarr", [make_clip(ROBOT, frames=20, seed=i) for i in range(5)])
    values = {f"retarget/{figure}": np.full(5, np.nan) for figure in QUALITY_UNITS}
    values["retarget/key_error_mean"] = np.array([0.01, 0.02, np.nan, 0.04, 0.1])  # a clip from elsewhere: NaN
    values["retarget/leg_ratio"] = np.ones(5)
    corpus.write_columns(values, Producer(name="retarget", version="1"))
    quality = retargeting.retarget_quality(corpus)
    assert list(quality) == ["key_error_mean", "leg_ratio"]  # a figure no clip has is left out
    finite = [0.01, 0.02, 0.04, 0.1]
    assert quality["key_error_mean"] == pytest.approx({"unit": "m", "p50": np.percentile(finite, 50),
                                                       "p90": np.percentile(finite, 90), "max": 0.1})
    assert quality["leg_ratio"] == {"unit": "robot/human", "p50": 1.0, "p90": 1.0, "max": 1.0}
    run = retargeting.RetargetRun(clips=5, retargeted=4, resumed=1, failures=[("f.bvh", "take", "no frames")])
    summary = retargeting.retarget_summary(corpus, run)
    assert summary["quality"] == quality and summary["run"]["failures"] == [("f.bvh", "take", "no frames")]
    assert summary["run"]["retargeted"] == 4 and summary["run"]["resumed"] == 1

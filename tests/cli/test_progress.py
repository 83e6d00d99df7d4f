"""Progress on every long step (issue 19, item 3): a rich bar on a terminal, and off one (Click's runner, a log) a
plain line at most every LIMMT_PROGRESS_INTERVAL seconds plus one at the end, counted here in captured stderr."""

from __future__ import annotations

import io
import re
from pathlib import Path

import numpy as np
import pytest
from rich.console import Console

from limmt.cli.common import StepProgress, clock, compact
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.testing import invoke, make_clip, make_corpus

LINE = re.compile(r"^(?P<name>[\w ()-]+): (?:(?P<what>[^,]+), )?(?P<done>[\d,]+)/(?P<total>[\d,]+) (?P<unit>[a-z ]+?), "
                  r"(?P<percent>\d+) %, [\d.]+[kMG]? (?P=unit)/s, (?:ETA|in) \d+:\d\d")
"""A plain progress line: name, what (optional), done/total unit, percent, rate in unit/s, ETA (or the time taken)."""


def progress_lines(stderr: str, name: str) -> list[re.Match[str]]:
    return [match for line in stderr.splitlines() if (match := LINE.match(line)) and match["name"] == name]


@pytest.fixture
def every_update(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("LIMMT_PROGRESS_INTERVAL", "0")


@pytest.fixture
def store(tmp_path: Path) -> Path:
    """Six 4 s clips, all kept by Stage I (written directly: scoring is not what these tests are about)."""
    path = tmp_path / "c.zarr"
    make_corpus(path, [make_clip(frames=120, seed=seed) for seed in range(6)])
    Corpus.open(path, writable=True).write_column("scores/physics/keep", np.ones(6, dtype=bool),
                                                  Producer(name="physics", version="1"))
    return path


def test_a_plain_line_says_what_how_far_how_fast_and_how_long_yet_at_most_every_interval() -> None:
    now = [0.0]
    console = Console(file=io.StringIO(), width=80)
    with StepProgress("embed", "clips", console=console, interval=10, clock=lambda: now[0]) as progress:
        progress.update(0, None, what="starting")  # nothing done of nothing known: never a line
        for clip in range(1, 5):  # a clip a second: no line before 10 s
            now[0] += 1
            progress.update(clip, 4, what="cutting windows")
        for batch in range(1, 9):  # a new phase from the last clip (t = 4 s): 100 windows every 2 s
            now[0] += 2
            progress.update(100 * batch, 800, what=f"epoch {(batch + 1) // 2}/4", unit="windows", note="loss 0.5")
        now[0] += 0.5
        progress.update(6, 6, what="embedding", unit="clips")  # written at the end, 0.5 s after the last line
    assert console.file.getvalue().splitlines() == [
        "embed: epoch 2/4, 300/800 windows, 37 %, 50 windows/s, ETA 0:10, loss 0.5",  # t = 10 s
        "embed: epoch 4/4, 800/800 windows, 100 %, 50 windows/s, in 0:16, loss 0.5",  # t = 20 s
        "embed: embedding, 6/6 clips, 100 %, 12 clips/s, in 0:00",
    ]


def test_a_step_that_fails_ends_with_its_error_not_a_progress_line() -> None:
    console = Console(file=io.StringIO())
    with pytest.raises(ValueError), StepProgress("export", "clips", console=console, interval=60) as progress:
        progress.update(1, 6)
        raise ValueError("disk full")
    assert console.file.getvalue() == ""


@pytest.mark.parametrize(("value", "text"), [(0.042, "0.042"), (7.5, "7.5"), (512.3, "512"), (2134, "2.1k"),
                                             (38_000, "38k"), (1.25e6, "1.2M")])
def test_rates_are_compact(value: float, text: str) -> None:
    assert compact(value) == text


@pytest.mark.parametrize(("seconds", "text"), [(4.6, "0:05"), (80, "1:20"), (3723, "1:02:03")])
def test_times_read_as_a_clock(seconds: float, text: str) -> None:
    assert clock(seconds) == text


def test_on_a_terminal_a_bar_shows_the_rate_and_the_time_left() -> None:
    console = Console(file=io.StringIO(), force_terminal=True, width=160)
    now = [0.0]
    with StepProgress("track", "rollouts", console=console, interval=10, clock=lambda: now[0]) as progress:
        now[0] = 4.0
        progress.update(2, 6, what="evaluate")
    shown = console.file.getvalue()
    assert "track: evaluate" in shown and "2/6 rollouts" in shown and "0.5 rollouts/s" in shown
    assert "ETA 0:08" in shown


def test_embed_reports_cutting_every_epoch_and_embedding(store, tmp_path, every_update):
    config = tmp_path / "embed.yaml"
    config.write_text("embed: {type: pae, epochs: 2, rate_hz: 10, window_s: 2, kernel_s: 1, channels: 4}\n")
    result = invoke(["embed", store, "--config", config])
    assert result.exit_code == 0, result.output
    lines = progress_lines(result.stderr, "embed")
    assert [line["what"] for line in lines] == ["cutting windows"] * 6 + ["epoch 1/2", "epoch 2/2", "embedding"]
    epochs = [line for line in lines if line["unit"] == "windows"]
    assert epochs[-1]["done"] == epochs[-1]["total"] == f"{2 * int(epochs[0]['done']):,}"  # windows of both epochs
    assert (lines[-1]["done"], lines[-1]["total"], lines[-1]["percent"]) == ("6", "6", "100")


def test_corpus_show_reports_every_frame_of_a_gif(store, tmp_path, every_update):
    from limmt.report import render
    from limmt.robot.model import load_mujoco

    try:
        next(render.render_frames(load_mujoco("g1").qpos0[None], width=8, height=8))
    except render.RenderError as error:
        pytest.skip(f"no OpenGL backend: {error}")
    result = invoke(["corpus", "show", store, "0", "--out", tmp_path / "a.gif", "--fps", 2, "--width", 64,
                     "--height", 48])
    assert result.exit_code == 0, result.output
    lines = progress_lines(result.stderr, "show")
    assert [(line["done"], line["total"]) for line in lines] == [(str(n), "8") for n in range(1, 9)]
    assert lines[-1]["percent"] == "100" and "in 0:" in lines[-1].string


def test_corpus_export_reports_each_clip_and_every_10_s_by_default(store, tmp_path, every_update, monkeypatch):
    result = invoke(["corpus", "export", store, "--format", "unitree_csv", "--out", tmp_path / "csv"])
    assert result.exit_code == 0, result.output
    assert [line["done"] for line in progress_lines(result.stderr, "export")] == ["1", "2", "3", "4", "5", "6"]
    monkeypatch.delenv("LIMMT_PROGRESS_INTERVAL")  # every 10 s: a second's work writes no line, not even the last
    result = invoke(["corpus", "export", store, "--format", "unitree_csv", "--out", tmp_path / "csv"])
    assert result.exit_code == 0 and result.stderr.startswith("Exported 6 clips"), result.stderr
    monkeypatch.setenv("LIMMT_PROGRESS_INTERVAL", "soon")
    result = invoke(["corpus", "export", store, "--format", "unitree_csv", "--out", tmp_path / "csv"])
    assert result.exit_code == 2 and "LIMMT_PROGRESS_INTERVAL must be a number of seconds" in result.stderr


def test_track_reports_each_rollout(store, every_update):
    result = invoke(["track", store, "--tracker", "pd-replay", "--allow-overlap"])
    assert result.exit_code == 0, result.output
    lines = progress_lines(result.stderr, "track")
    assert [(line["what"], line["done"], line["unit"]) for line in lines] == [
        ("evaluate", str(n), "rollouts") for n in range(1, 7)]


def test_report_reports_each_section_as_it_begins(store, every_update):
    result = invoke(["report", store])
    assert result.exit_code == 0, result.output
    lines = progress_lines(result.stderr, "report")
    total = int(lines[-1]["total"])
    assert [int(line["done"]) for line in lines] == list(range(1, total + 1))  # (at 0 done, no rate yet)
    assert lines[0]["what"] == "Kept and dropped" and lines[-1]["what"] is None  # the section begun; then done


def test_retarget_reports_source_frames_and_clips(tmp_path, every_update):
    from limmt.human.skeletons import LAFAN1
    from limmt.testing import make_human_motion

    human = Corpus.create_human(tmp_path / "human.zarr", LAFAN1)
    with human.writer() as writer:
        for seed in range(2):
            writer.append(make_human_motion(frames=40, fps=60.0, seed=seed, name=f"take{seed}"))
    result = invoke(["retarget", human.path, "--out", tmp_path / "g1.zarr", "--executor", "inline"])
    assert result.exit_code == 0, result.output
    (line,) = progress_lines(result.stderr, "retarget")  # one task holds both clips; before it, no rate yet
    assert line.string.startswith("retarget: 80/80 source frames, 100 %, ") and line.string.endswith(", 2/2 clips")

"""The per-frame Stage I traces of ``limmt view``: what they read on clips built to show one thing (a root lifted
for a second, a joint driven past its speed limit), the endpoint on a scored, an unscored and a human store, and the
plots in a browser where one is here."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.corpus import Corpus
from limmt.human.skeletons import LAFAN1
from limmt.robot.spec import load_robot
from limmt.stages.score.physics import PhysicsScorer
from limmt.testing import invoke, make_clip, make_corpus, make_human_motion
from limmt.view.api import ViewData
from limmt.view.traces import clip_traces
from tests.browser import WEBGL_ARGS, launched, watch
from tests.view.conftest import serving
from tests.view.test_server import get

FPS = 30.0


@pytest.fixture(scope="module")
def scorer() -> PhysicsScorer:
    return PhysicsScorer()


def by_name(traces) -> dict[str, np.ndarray]:
    return {series.name: series.values for series in traces.series}


def test_every_series_has_a_value_per_frame_and_its_unit(scorer):
    clip = make_clip(frames=45, seed=3)
    traces = clip_traces(scorer, clip.qpos, clip.fps)
    names = [series.name for series in traces.series]
    assert names == ["sole_height/left", "sole_height/right", "lowest_point", "floor_penetration", "slip/left",
                     "slip/right", "self_penetration", "joint_speed_over_limit"]
    assert all(series.values.shape == (45,) for series in traces.series)
    units = {series.name: series.unit for series in traces.series}
    assert (units["slip/left"], units["self_penetration"], units["joint_speed_over_limit"]) == ("dm/s", "cm", "rad/s")
    limits = {series.name: series.limit for series in traces.series}
    assert limits["joint_speed_over_limit"] == scorer.config.velocity_margin
    assert limits["lowest_point"] == scorer.config.terms["floating"]["contact_height"]
    assert (traces.window, traces.drop) == (None, None)


def test_a_root_lifted_for_one_second_reads_0_3_m_higher_over_exactly_those_frames(scorer):
    qpos = make_clip(frames=90, seed=1).qpos
    lifted = qpos.copy()
    lifted[30:60, 2] += 0.3  # 30 frames at 30 fps
    before, after = by_name(clip_traces(scorer, qpos, FPS)), by_name(clip_traces(scorer, lifted, FPS))
    expected = np.where((np.arange(90) >= 30) & (np.arange(90) < 60), 0.3, 0.0)
    for name in ("lowest_point", "sole_height/left", "sole_height/right"):
        np.testing.assert_allclose(after[name] - before[name], expected, atol=1e-6, err_msg=name)


def test_joint_speed_over_limit_is_positive_exactly_where_a_joint_outruns_its_limit(scorer):
    qpos = make_clip(frames=60, seed=2).qpos
    qpos[:, 7:] = qpos[0, 7:]  # joints still: no speed anywhere
    joint = 3
    limit = load_robot().velocity_limits[joint]
    # A ramp at 1.5 times the limit over frames 20 to 30: central differences read 1.5x inside, 0.75x at its ends.
    ramp = np.clip(np.arange(60) - 20, 0, 10) * 1.5 * limit / FPS
    qpos[:, 7 + joint] += ramp
    traces = clip_traces(scorer, qpos, FPS, dropped=True)
    over = by_name(traces)["joint_speed_over_limit"]
    np.testing.assert_array_equal(np.flatnonzero(over > 0), np.arange(21, 30))
    np.testing.assert_allclose(over[21:30], 0.5 * limit, rtol=1e-5)  # the excess of the one joint past its limit
    assert (traces.drop.rule, traces.drop.term) == ("velocity", "velocity")  # the hard constraint decided
    np.testing.assert_array_equal(traces.drop.frames, np.arange(21, 30))
    assert traces.drop.series == ("joint_speed_over_limit",)


def test_a_clip_sunk_into_the_floor_is_dropped_by_penetration_at_exactly_the_sunk_frames(scorer):
    qpos = make_clip(frames=90, seed=0).qpos
    qpos[30:60, 2] -= 2.0  # the whole robot under the floor for a second: the largest loss by far
    traces = clip_traces(scorer, qpos, FPS, dropped=True)
    assert (traces.drop.rule, traces.drop.term, traces.drop.series) == ("clip", "penetration", ("floor_penetration",))
    np.testing.assert_array_equal(traces.drop.frames, np.arange(30, 60))


def test_under_the_window_rule_the_worst_window_decides_and_its_frames_are_marked():
    clip = make_clip(frames=300, seed=0)  # 10 s
    clip.qpos[150:165, 2] -= 2.0  # half a second under the floor
    value = PhysicsScorer().score(clip)["scores/physics/penetration"]
    # Penetration alone, weighed to cost the clip 7 points: under the threshold's 10, but not over a 4 s window.
    terms = {name: {"weight": 0.0} for name in PhysicsScorer().config.terms} | {"penetration": {"weight": 7 / value}}
    windowed = PhysicsScorer(PhysicsScorer.Config(keep_rule="window", terms=terms))
    row = windowed.score(clip)
    assert not row["scores/physics/keep"] and row["scores/physics/reason"].startswith("window ")
    traces = clip_traces(windowed, clip.qpos, clip.fps, dropped=True,
                         worst_window_start_s=row["scores/physics/worst_window_start_s"])
    assert traces.window.length == 120 and traces.window.start <= 150 and traces.window.start + 120 >= 165
    assert (traces.drop.rule, traces.drop.term) == ("window", "penetration")
    np.testing.assert_array_equal(traces.drop.frames, np.arange(150, 165))


@pytest.fixture(scope="module")
def scored(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Two 5 s clips scored by ``limmt score``: longer than a 4 s window, so the worst window is one of two."""
    path = tmp_path_factory.mktemp("traces") / "scored.zarr"
    make_corpus(path, [make_clip(frames=150, seed=i) for i in range(2)])
    result = invoke(["score", path])
    assert result.exit_code == 0, result.output
    return path


def test_the_endpoint_answers_the_traces_with_the_worst_window_and_the_drop(scored):
    corpus = Corpus.open(scored)
    start_s = corpus.read_column("scores/physics/worst_window_start_s")
    keep, reason = corpus.read_column("scores/physics/keep"), corpus.read_column("scores/physics/reason")
    with serving(ViewData.open(scored)) as server:
        status, headers, body = get(server, "/api/clip/1/traces")
        assert (status, headers["Content-Type"]) == (200, "application/json")
        answer = json.loads(body)
        assert (answer["name"], answer["frames"], answer["fps"]) == ("clip_1", 150, 30.0)
        assert all(len(series["values"]) == 150 for series in answer["series"])
        assert answer["window"] == {"start": round(start_s[1] * 30), "length": 120, "start_s": start_s[1],
                                    "length_s": 4.0}
        # The clip is dropped on S_phy; the term its reason names first (the largest loss) is the deciding one.
        assert not keep[1] and reason[1].startswith("S_phy")
        drop = answer["drop"]
        assert drop["rule"] == "clip" and reason[1].split(": ")[1].startswith(drop["term"] + " ")
        assert drop["frames"] and all(0 <= frame < 150 for frame in drop["frames"])
        status, _, body = get(server, "/api/clip/2/traces")
        assert status == 404 and json.loads(body)["message"] == "no clip 2: scored.zarr has clips 0 to 1"


def test_an_unscored_store_has_traces_without_a_window_and_a_human_store_none(tmp_path):
    make_corpus(tmp_path / "raw.zarr", [make_clip(frames=30)])
    answer = ViewData.open(tmp_path / "raw.zarr").traces(0)
    assert len(answer["series"][0]["values"]) == 30 and (answer["window"], answer["drop"]) == (None, None)
    human = Corpus.create_human(tmp_path / "human.zarr", LAFAN1)
    with human.writer() as writer:
        writer.append(make_human_motion(frames=12, name="walk"))
    with serving(ViewData.open(human.path)) as server:
        status, _, body = get(server, "/api/clip/0/traces")
    assert status == 400 and json.loads(body)["message"].startswith("human.zarr holds human motion: Stage I's")


def test_a_browser_draws_the_traces_and_a_click_seeks(scored):
    problems: list[str] = []
    # With WebGL: the click sends the player to the frame, and the cursor follows the frame the player shows.
    with serving(ViewData.open(scored)) as server, launched(WEBGL_ARGS) as browser:
        from playwright.sync_api import expect

        page = browser.new_page(viewport={"width": 1200, "height": 900})
        # Only this page's own problems: the player beside it is another module, with tests of its own.
        watch(page, problems, console=lambda message: message.type == "error" and "traces" in message.text,
              error=lambda error: "traces.js" in (error.stack or ""))
        page.goto(server.url)
        page.locator("#clips tbody tr").nth(1).click()
        canvases = page.locator("#traces canvas")
        expect(canvases).to_have_count(8)
        expect(page.locator("#traces-status")).to_contain_text("worst window")
        box = canvases.first.bounding_box()
        # 90 % across a plot of frames 0 to 149 is frame 134.1: 134.
        canvases.first.click(position={"x": 0.9 * box["width"], "y": box["height"] / 2})
        # limmt:seek went out with the frame, the player went there and announced it (limmt:frame), held.
        expect(page.locator("#traces-status")).to_contain_text("Frame 134 (4.47 s)")
    assert problems == []

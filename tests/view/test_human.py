"""Human motion in ``limmt view``: a human store's joints and skeleton, a robot clip's human source ``--beside`` it
on the robot clip's timeline (or a 404 saying there is none), ``--beside``'s errors, and both drawn in a browser
where one is here."""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from limmt.formats.corpus import Corpus
from limmt.human.skeletons import LAFAN1
from limmt.testing import invoke, make_clip, make_corpus, make_human_motion
from limmt.view.api import ViewData
from limmt.view.human import on_timeline
from limmt.view.server import ViewServer
from tests.browser import WEBGL_ARGS, launched, watch
from tests.view.conftest import serving
from tests.view.test_server import get, get_json

JOINTS = len(LAFAN1.joints)


@pytest.fixture(scope="module")
def stores(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, Path]:
    """A human store of two clips (``walk`` from walk.bvh at 60 fps, 30 frames; ``run`` from run.bvh at 30 fps) and
    a robot store of three 30 fps clips: ``walk`` from walk.bvh (20 frames: retargeted from the human ``walk``),
    ``walk`` from other.bvh and ``jump`` from jump.bvh (no human source)."""
    folder = tmp_path_factory.mktemp("human-view")
    human = Corpus.create_human(folder / "human.zarr", LAFAN1)
    with human.writer() as writer:
        writer.append(dataclasses.replace(make_human_motion(frames=30, fps=60.0, seed=1, name="walk"),
                                          file="walk.bvh"))
        writer.append(dataclasses.replace(make_human_motion(frames=16, seed=2, name="run"), file="run.bvh"))
    robot = make_corpus(folder / "robot.zarr", [
        dataclasses.replace(make_clip(frames=20, seed=0, name="walk"), file="walk.bvh"),
        dataclasses.replace(make_clip(frames=20, seed=1, name="walk"), file="other.bvh"),
        dataclasses.replace(make_clip(frames=20, seed=2, name="jump"), file="jump.bvh"),
    ])
    return human.path, robot.path


@pytest.fixture(scope="module")
def human_server(stores: tuple[Path, Path]) -> Iterator[ViewServer]:
    with serving(ViewData.open(stores[0])) as running:
        yield running


@pytest.fixture(scope="module")
def beside_server(stores: tuple[Path, Path]) -> Iterator[ViewServer]:
    with serving(ViewData.open(stores[1], beside=stores[0])) as running:
        yield running


def frames_of(server: ViewServer, path: str) -> tuple[np.ndarray, float]:
    """The (T, J, 3) float32 array a joints or beside endpoint sends, by its shape header, and its fps."""
    status, headers, body = get(server, path)
    assert (status, headers["Content-Type"]) == (200, "application/octet-stream"), body
    shape = tuple(int(n) for n in headers["X-Limmt-Shape"].split(","))
    return np.frombuffer(body, "<f4").reshape(shape), float(headers["X-Limmt-Fps"])


def test_the_joints_are_exactly_the_stored_positions(human_server, stores):
    for index in (0, 1):
        joints, fps = frames_of(human_server, f"/api/clip/{index}/joints")
        motion = Corpus.open(stores[0]).read_human(index)
        assert joints.shape == (motion.length, JOINTS, 3) and fps == motion.fps
        assert np.array_equal(joints, motion.positions)
    status, body = get_json(human_server, "/api/clip/2/joints")
    assert status == 404 and body["message"] == "no clip 2: human.zarr has clips 0 to 1"


def test_a_robot_store_has_no_joints(beside_server):
    status, body = get_json(beside_server, "/api/clip/0/joints")
    assert status == 400 and body["message"].startswith("robot.zarr holds robot clips (qpos), not joint positions")


def test_corpus_info_carries_the_skeleton_of_the_store_and_of_the_beside_one(human_server, beside_server):
    skeleton = {"name": LAFAN1.name, "joints": list(LAFAN1.joints), "parents": LAFAN1.parents.tolist()}
    assert skeleton["parents"][0] == -1 and len(skeleton["parents"]) == JOINTS
    info = get_json(human_server, "/api/corpus")[1]
    assert (info["kind"], info["skeleton"], info["beside"]) == ("human", skeleton, None)
    info = get_json(beside_server, "/api/corpus")[1]
    assert (info["kind"], info["skeleton"]) == ("robot", None)
    assert info["beside"] == {"name": "human.zarr", "path": info["beside"]["path"], "skeleton": skeleton}
    assert info["beside"]["path"].endswith("human.zarr")


def test_beside_is_the_human_clip_of_the_same_name_and_file_on_the_robot_timeline(beside_server, stores):
    joints, fps = frames_of(beside_server, "/api/clip/0/beside")
    source = Corpus.open(stores[0]).read_human("walk").positions  # 60 fps; the robot clip is at 30
    assert joints.shape == (20, JOINTS, 3) and fps == 30.0
    np.testing.assert_allclose(joints[:15], source[0:30:2], atol=1e-6)  # robot frame k is at human frame 2k
    np.testing.assert_allclose(joints[15:], source[[29] * 5], atol=1e-6)  # past the human clip's 0.5 s: held


def test_on_timeline_interpolates_by_time_and_holds_the_last_frame():
    positions = np.arange(4, dtype=np.float64)[:, None, None] * np.array([1.0, 2.0, -1.0])  # moves 1 unit a frame
    moved = on_timeline(positions, fps=30.0, rate=50.0, frames=8)  # 0, 0.6, 1.2, ... frames of the 30 fps clip
    np.testing.assert_allclose(moved[:5, 0, 0], [0.0, 0.6, 1.2, 1.8, 2.4])
    np.testing.assert_allclose(moved[5:, 0], [positions[3, 0]] * 3)  # past 3/30 s: the last frame held
    np.testing.assert_allclose(moved[:, 0, 1], 2 * moved[:, 0, 0])


def test_a_robot_clip_without_a_human_source_is_a_404_saying_so(beside_server, stores):
    for index, name, file in ((1, "walk", "other.bvh"), (2, "jump", "jump.bvh")):
        status, body = get_json(beside_server, f"/api/clip/{index}/beside")
        assert status == 404
        assert body["message"] == (f"robot clip {index} ({name!r} from file {file!r}) has no human source in "
                                   f"human.zarr: no clip there has that name and file")
    with serving(ViewData.open(stores[1])) as alone:
        status, body = get_json(alone, "/api/clip/0/beside")
    assert status == 404 and "start `limmt view` with --beside HUMAN_STORE" in body["message"]


def test_beside_on_the_command_line(stores, monkeypatch):
    human, robot = stores
    made: list[ViewServer] = []

    def interrupted(self: ViewServer, poll_interval: float = 0.5) -> None:
        made.append(self)
        raise KeyboardInterrupt  # as if Ctrl-C were pressed at once

    monkeypatch.setattr(ViewServer, "serve_forever", interrupted)
    result = invoke(["view", robot, "--beside", human, "--port", "0", "--no-browser"])
    assert result.exit_code == 0, result.output
    assert made[0].data.corpus_info()["beside"]["name"] == "human.zarr"
    result = invoke(["view", robot, "--beside", robot, "--port", "0", "--no-browser"])
    assert result.exit_code == 2
    assert f"--beside {robot} holds robot clips; give the human store the robot clips were retargeted from" \
           in result.stderr
    result = invoke(["view", human, "--beside", human, "--port", "0", "--no-browser"])
    assert result.exit_code == 2 and f"but {human} holds human motion; give the robot store as STORE" in result.stderr
    assert len(made) == 1  # neither error started a server


def test_a_browser_draws_a_human_clip_and_a_robot_clip_beside_its_source(human_server, beside_server):
    problems: list[str] = []
    with launched(WEBGL_ARGS) as browser:
        from playwright.sync_api import expect

        page = browser.new_page(viewport={"width": 1400, "height": 900})
        # A human store has no Stage I traces: that answer's 400 is the traces pane's note, not a problem.
        watch(page, problems, console=lambda message: message.type == "error" and not message.location.get(
            "url", "").endswith("/traces"))
        page.goto(human_server.url)
        page.locator("#clips tbody tr").nth(1).click()
        expect(page.locator("#player")).to_be_visible()
        expect(page.locator("#player-play")).to_have_text("Pause")
        page.click("#player-play")
        page.focus("#player-scrub")
        page.keyboard.press("Home")
        expect(page.locator("#player-frame")).to_have_text("frame 0 / 15 \u00b7 0.00 s")
        human = page.evaluate(READ_CANVAS)
        expect(page.locator("#player-message")).to_be_hidden()

        page.goto(beside_server.url)
        page.locator("#clips tbody tr").nth(0).click()
        expect(page.locator("#player-note")).to_contain_text("Beside it, 1 m to the side (\u2212y): the human clip")
        page.click("#player-play")
        beside = page.evaluate(READ_CANVAS)
        page.locator("#clips tbody tr").nth(2).click()
        expect(page.locator("#player-note")).to_have_text(
            "robot clip 2 ('jump' from file 'jump.bvh') has no human source in human.zarr: no clip there has "
            "that name and file")
        expect(page.locator("#player-frame")).to_contain_text("/ 19")
        page.click("#player-play")
        alone = page.evaluate(READ_CANVAS)
    # The beside endpoint's 404 for clip 2 is logged by the browser as a failed load; it is the note above.
    assert [text for text in problems if "404" not in text] == []
    assert human["blue"] > 500 and human["grey"] == 0  # the skeleton's bones and joints, and no robot
    assert beside["blue"] > 500 and beside["grey"] > 1000  # the robot and its human source
    assert alone["blue"] == 0 and alone["grey"] > 1000  # the robot alone


# Read in the next animation frame: the skeleton's blue pixels (blue well above red) and the robot's shaded grey
# (dark, red about blue), the floor and the grid being lighter than either.
READ_CANVAS = """() => new Promise((resolve) => requestAnimationFrame(() => {
  const canvas = document.getElementById("player-canvas");
  const gl = canvas.getContext("webgl2") || canvas.getContext("webgl");
  const pixels = new Uint8Array(canvas.width * canvas.height * 4);
  gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  let blue = 0, grey = 0;
  for (let i = 0; i < pixels.length; i += 4) {
    const [r, g, b] = [pixels[i], pixels[i + 1], pixels[i + 2]];
    if (b > r + 30) blue++;
    else if (r < 150 && Math.abs(b - r) < 25) grey++;
  }
  resolve({blue, grey});
}))"""

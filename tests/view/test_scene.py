"""The 3D player of ``limmt view``: the robot's meshes per body (limmt.view.scene) checked against MuJoCo's own
placement of the geoms, the clip poses against ``mj_kinematics`` run here directly, their endpoints, and the player in
a browser where one is here."""

from __future__ import annotations

import json

import mujoco
import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.corpus import Corpus
from limmt.human.skeletons import LAFAN1
from limmt.robot.kinematics import body_names
from limmt.robot.model import load_mujoco
from limmt.robot.spec import load_robot
from limmt.testing import make_human_motion
from limmt.view.api import ViewData
from limmt.view.scene import MESH_FORMAT, body_meshes, encode_meshes
from tests.browser import WEBGL_ARGS, launched, watch
from tests.view.test_server import get

# A cube as a mesh (8 vertices, 12 faces) on a body away from the origin and turned, beside primitives, a geom in
# group 3 (collision only: not drawn) and a body with nothing drawn.
MODEL = """
<mujoco>
  <asset>
    <mesh name="cube" scale="0.1 0.2 0.3"
          vertex="-1 -1 -1  1 -1 -1  -1 1 -1  1 1 -1  -1 -1 1  1 -1 1  -1 1 1  1 1 1"/>
  </asset>
  <worldbody>
    <body name="base" pos="0.3 -0.2 1.0" quat="0.9 0.1 0.3 0.2">
      <freejoint/>
      <geom type="mesh" mesh="cube" pos="0.05 0 0" euler="0.3 0.2 0.1" rgba="1 0 0 1"/>
      <geom type="sphere" size="0.07" pos="0 0.2 0"/>
      <body name="arm" pos="0 0 0.4" euler="0.5 0 0">
        <joint type="hinge" axis="0 1 0"/>
        <geom type="capsule" size="0.03" fromto="0 0 0 0.2 0.1 0.3"/>
        <geom type="box" size="0.1 0.2 0.3" group="3"/>
      </body>
      <body name="empty" pos="0 0 -0.3">
        <joint type="hinge" axis="1 0 0"/>
        <geom type="box" size="0.05 0.05 0.05" group="3"/>
      </body>
    </body>
  </worldbody>
</mujoco>
"""


def parse_meshes(body: bytes) -> dict[str, dict[str, np.ndarray]]:
    """The mesh answer read back by the layout limmt.view.scene documents: body name -> its four arrays."""
    length = int.from_bytes(body[:4], "little")
    assert length % 4 == 0
    header = json.loads(body[4:4 + length])
    assert header["format"] == MESH_FORMAT
    data = memoryview(body)[4 + length:]
    meshes = {}
    for entry in header["bodies"]:
        vertices, triangles = entry["vertices"], entry["triangles"]
        for key in ("position", "normal", "color", "index"):
            assert entry[key] % 4 == 0  # the page views each array in place
        meshes[entry["name"]] = {
            "position": np.frombuffer(data, "<f4", vertices * 3, entry["position"]).reshape(vertices, 3),
            "normal": np.frombuffer(data, "<f4", vertices * 3, entry["normal"]).reshape(vertices, 3),
            "color": np.frombuffer(data, "u1", vertices * 4, entry["color"]).reshape(vertices, 4),
            "index": np.frombuffer(data, "<u4", triangles * 3, entry["index"]).reshape(triangles, 3),
        }
    return meshes


def in_body(data: mujoco.MjData, body: int, world: np.ndarray) -> np.ndarray:
    """(N, 3) world points in the frame of ``body``, as MuJoCo placed it."""
    return (world - data.xpos[body]) @ data.xmat[body].reshape(3, 3)


def test_meshes_are_the_model_geoms_placed_in_their_body_frames():
    model = mujoco.MjModel.from_xml_string(MODEL)
    data = mujoco.MjData(model)
    data.qpos[7:] = [0.4, -0.6]
    mujoco.mj_kinematics(model, data)
    meshes = parse_meshes(encode_meshes(body_meshes(model)))
    assert list(meshes) == ["base", "arm", "empty"]
    base, arm, empty = meshes.values()
    cube, sphere, capsule = 0, 1, 2  # geom ids in the file's order

    # The cube: MuJoCo's own vertices (8, not 3 a face), where MuJoCo puts the geom in the body.
    vertices = model.mesh_vertnum[0]
    assert vertices == 8 and len(base["position"]) >= vertices
    world = data.geom_xpos[cube] + model.mesh_vert[:vertices] @ data.geom_xmat[cube].reshape(3, 3).T
    np.testing.assert_allclose(base["position"][:vertices], in_body(data, 1, world), atol=1e-6)
    assert (base["color"][:vertices] == [255, 0, 0, 255]).all()
    assert sorted(np.unique(base["index"][:12])) == list(range(8))  # 12 faces over the cube's own vertices
    # Averaged over a corner's three faces, each normal points out of the cube's centre along its diagonal.
    centre = in_body(data, 1, data.geom_xpos[cube][None])[0]
    outward = base["position"][:vertices] - centre
    cosine = np.sum(outward * base["normal"][:vertices], axis=1) / np.linalg.norm(outward, axis=1)
    assert cosine.min() > 0.5

    # The sphere and the capsule: every vertex on the surface, every normal unit and outward.
    ball = base["position"][vertices:]
    centre = in_body(data, 1, data.geom_xpos[sphere][None])[0]
    np.testing.assert_allclose(np.linalg.norm(ball - centre, axis=1), 0.07, atol=1e-6)
    ends = in_body(data, 2, data.geom_xpos[capsule] + np.outer([-1, 1], data.geom_xmat[capsule].reshape(3, 3)[:, 2])
                   * model.geom_size[capsule, 1])
    axis = ends[1] - ends[0]
    along = np.clip((arm["position"] - ends[0]) @ axis / (axis @ axis), 0, 1)
    nearest = ends[0] + along[:, None] * axis
    np.testing.assert_allclose(np.linalg.norm(arm["position"] - nearest, axis=1), 0.03, atol=1e-6)
    np.testing.assert_allclose(np.linalg.norm(arm["normal"], axis=1), 1, atol=1e-6)
    assert (np.sum((arm["position"] - nearest) * arm["normal"], axis=1) > 0.029).all()

    # The group-3 boxes are not drawn; indices stay within each body's own vertices.
    assert len(arm["position"]) == len(np.unique(arm["index"])) and len(empty["position"]) == 0
    assert base["index"].max() == len(base["position"]) - 1


def test_the_g1_mesh_answer_has_every_body_of_the_poses_and_is_small(server):
    status, headers, body = get(server, "/api/robot/mesh")
    assert (status, headers["Content-Type"]) == (200, "application/octet-stream")
    meshes = parse_meshes(body)
    assert tuple(meshes) == body_names("g1")
    model = load_mujoco("g1", scene=False)
    shaped = {model.body(b).name for b in model.geom_bodyid}  # limmt's G1 draws every geom it has
    assert {name for name, mesh in meshes.items() if len(mesh["index"])} == shaped
    assert len(shaped) > 25  # all but the two waist links, which have no geom
    orange = np.array([217, 84, 51, 255])  # the sole spheres' rgba "0.85 0.33 0.2 1"
    assert (meshes["left_ankle_roll_link"]["color"] == orange).all(axis=1).any()
    assert len(body) < 2_000_000  # a few hundred kB: the page gets it at once on loopback


def test_poses_are_mujoco_kinematics_of_the_clip_qpos(server, store):
    status, headers, body = get(server, "/api/clip/4/poses")
    assert (status, headers["Content-Type"]) == (200, "application/octet-stream")
    qpos = Corpus.open(store).read_clip(4).qpos
    robot = load_robot("g1")
    model = mujoco.MjModel.from_xml_path(str(robot.folder / robot.mjcf))
    bodies = model.nbody - 1
    assert headers["X-Limmt-Shape"] == f"40,{bodies},7" and float(headers["X-Limmt-Fps"]) == 30.0
    poses = np.frombuffer(body, "<f4").reshape(40, bodies, 7)
    state = mujoco.MjData(model)
    for frame in (0, 27):
        state.qpos[:] = qpos[frame]
        mujoco.mj_kinematics(model, state)
        np.testing.assert_allclose(poses[frame, :, :3], state.xpos[1:], atol=1e-5)
        np.testing.assert_allclose(poses[frame, :, 3:], state.xquat[1:], atol=1e-5)
    assert np.ptp(poses[:, 0, 0]) > 0.5  # the root walks: frames differ


def test_a_bad_clip_is_404_and_a_human_store_has_no_robot(server, tmp_path):
    status, _, body = get(server, "/api/clip/6/poses")
    assert status == 404 and json.loads(body)["message"] == "no clip 6: six.zarr has clips 0 to 5"
    assert get(server, "/api/robot/meshes")[0] == 404
    human = Corpus.create_human(tmp_path / "human.zarr", LAFAN1)
    with human.writer() as writer:
        writer.append(make_human_motion(frames=12, name="walk"))
    data = ViewData.open(human.path)
    with pytest.raises(LimmtError, match="has no robot to draw"):
        data.robot_mesh  # noqa: B018 (a property that raises)
    with pytest.raises(LimmtError, match="not robot qpos"):
        data.poses(0)


def test_a_browser_plays_scrubs_and_seeks_the_chosen_clip(server):
    problems: list[str] = []
    with launched(WEBGL_ARGS) as browser:
        from playwright.sync_api import expect

        page = browser.new_page(viewport={"width": 1400, "height": 900})
        watch(page, problems)
        page.goto(server.url)
        page.locator("#clips tbody tr").nth(2).click()
        expect(page.locator("#player")).to_be_visible()
        expect(page.locator("#player-play")).to_have_text("Pause")  # a clip opens playing
        expect(page.locator("#player-frame")).not_to_have_text("frame 0 / 39 \u00b7 0.00 s")  # and it moves
        page.click("#player-play")
        expect(page.locator("#player-play")).to_have_text("Play")
        page.focus("#player-scrub")
        page.keyboard.press("Home")
        expect(page.locator("#player-frame")).to_have_text("frame 0 / 39 \u00b7 0.00 s")
        first = page.evaluate(READ_CANVAS)
        page.keyboard.press("End")
        expect(page.locator("#player-frame")).to_have_text("frame 39 / 39 \u00b7 1.30 s")
        last = page.evaluate(READ_CANVAS)
        box = page.locator("#player-canvas").bounding_box()
        page.mouse.move(box["x"] + 100, box["y"] + 100)
        page.mouse.down()
        page.mouse.move(box["x"] + 250, box["y"] + 140)
        page.mouse.up()
        expect(page.locator("#player-frame")).to_have_text("frame 39 / 39 \u00b7 1.30 s")  # still held there
        turned = page.evaluate(READ_CANVAS)
        page.evaluate("document.dispatchEvent(new CustomEvent('limmt:seek', {detail: {frame: 12}}))")
        expect(page.locator("#player-frame")).to_have_text("frame 12 / 39 \u00b7 0.40 s")
        expect(page.locator("#player-scrub")).to_have_value("12")
    assert problems == []
    for shot in (first, last):
        assert shot["robot"] > 1000  # the robot's shaded grey, darker than floor and grid, covers the middle
        assert shot["shades"] > 20  # Lambert shading: many tones, not a flat silhouette
    assert first["hash"] != last["hash"]  # the last frame's pose is drawn, not the first one's again
    assert turned["hash"] != last["hash"] and turned["robot"] > 1000  # a drag turns the camera about the robot


# Read in the next animation frame, after the player's own callback asked for by the last seek or drag has drawn.
READ_CANVAS = """() => new Promise((resolve) => requestAnimationFrame(() => {
  const canvas = document.getElementById("player-canvas");
  const gl = canvas.getContext("webgl2") || canvas.getContext("webgl");
  const pixels = new Uint8Array(canvas.width * canvas.height * 4);
  gl.readPixels(0, 0, canvas.width, canvas.height, gl.RGBA, gl.UNSIGNED_BYTE, pixels);
  let robot = 0, hash = 0;
  const shades = new Set();
  for (let i = 0; i < pixels.length; i += 4) {
    if (pixels[i] < 150) { robot++; shades.add(pixels[i]); }
    hash = (hash * 31 + pixels[i] + pixels[i + 1] * 7 + pixels[i + 2] * 13) | 0;
  }
  resolve({robot, shades: shades.size, hash});
}))"""

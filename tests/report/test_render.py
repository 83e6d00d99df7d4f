"""Rendering clips offscreen: frames, contact sheets and videos, mostly through ``limmt corpus show``."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import imageio_ffmpeg
import numpy as np
import pytest
from click.testing import CliRunner
from PIL import Image, ImageColor, ImageSequence

from limmt.cli import cli
from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.human.fk import rest_positions
from limmt.human.motion import HumanMotion
from limmt.human.skeletons import LAFAN1
from limmt.report import render
from limmt.robot.model import load_mujoco
from limmt.testing import make_clip, make_corpus, make_human_motion


def run(*args: object) -> object:
    return CliRunner().invoke(cli, [str(a) for a in args])


@pytest.fixture(scope="module")
def gl() -> None:
    """Skip the rendering tests where no OpenGL backend can be created at all."""
    try:
        next(render.render_frames(load_mujoco("g1").qpos0[None], width=8, height=8))
    except render.RenderError as error:
        pytest.skip(f"no OpenGL backend: {error}")


@pytest.fixture(scope="module")
def store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """Clip 0 "walk": 2 s at 30 fps, feet near the floor; clip 1 "hidden": the same motion 50 m under the floor, so
    the follow camera (which tracks the pelvis horizontally only) sees the empty scene from the very same places."""
    walk = make_clip(frames=60, fps=30.0, name="walk")
    qpos = walk.qpos.copy()
    qpos[:, 2] = 0.79
    hidden = qpos.copy()
    hidden[:, 2] = -50.0
    path = tmp_path_factory.mktemp("render") / "store.zarr"
    make_corpus(path, [Clip(name="walk", fps=30.0, qpos=qpos), Clip(name="hidden", fps=30.0, qpos=hidden)])
    return path


def test_a_contact_sheet_shows_the_robot_moving_in_every_cell(gl, store, tmp_path):
    sheets = {}
    for clip in ("walk", "1"):  # by name and by index
        out = tmp_path / f"{clip}.png"
        result = run("corpus", "show", store, clip, "--out", out, "--width", 160, "--height", 120)
        assert result.exit_code == 0, result.output
        assert str(out) in result.stderr
        sheets[clip] = np.asarray(Image.open(out).convert("RGB"), dtype=np.int16)
    walk, empty = sheets["walk"], sheets["1"]
    assert walk.shape == (2 * 120, 4 * 160, 3)  # 8 frames, 4 columns
    assert walk.std() > 20  # not one flat colour
    # Same times, so the labels and the floor cancel out; what is left is the robot and its shadow.
    robot = np.abs(walk - empty).sum(axis=2) > 40
    cells = [robot[r * 120:(r + 1) * 120, c * 160:(c + 1) * 160] for r in range(2) for c in range(4)]
    for cell in cells:
        assert 0.02 < cell.mean() < 0.3  # a robot-sized figure, not the whole picture
        # The camera follows the pelvis: the robot stays in the middle though it walks 1 m (a fixed camera, or
        # poses that do not move the robot, shift it by 30 px or more).
        assert abs(np.nonzero(cell)[1].mean() - 80) < 12
    overlap = (cells[0] & cells[-1]).sum() / (cells[0] | cells[-1]).sum()
    assert overlap < 0.7  # the frames show different poses


def test_a_gif_samples_the_clip_at_its_default_rate(gl, store, tmp_path):
    out = tmp_path / "walk.gif"
    result = run("corpus", "show", store, "walk", "--out", out, "--width", 96, "--height", 64)
    assert result.exit_code == 0, result.output
    with Image.open(out) as gif:
        assert gif.size == (96, 64)
        frames = [np.asarray(frame.convert("RGB"), dtype=np.int16) for frame in ImageSequence.Iterator(gif)]
    assert len(frames) == 30  # 15 fps: 0, 1/15, ..., 29/15 s of a clip whose last frame is at 59/30 s
    assert np.abs(frames[0] - frames[-1]).mean() > 1


def test_an_mp4_has_one_frame_per_step_of_the_asked_rate(gl, store, tmp_path):
    out = tmp_path / "walk.mp4"
    result = run("corpus", "show", store, "0", "--out", out, "--fps", 10, "--width", 64, "--height", 48)
    assert result.exit_code == 0, result.output
    frames, seconds = imageio_ffmpeg.count_frames_and_secs(str(out))
    assert frames == 20 and seconds == pytest.approx(2.0, abs=0.1)


def test_frames_are_height_by_width_rgb_from_any_scene_camera(gl):
    qpos = np.tile(load_mujoco("g1").qpos0, (2, 1))
    qpos[:, 2] = 0.79
    for camera in (None, "track", render.Follow(distance=2.0, vertical=True)):
        images = list(render.render_frames(qpos, width=48, height=32, camera=camera))
        assert len(images) == 2
        assert images[0].shape == (32, 48, 3) and images[0].dtype == np.uint8
    with pytest.raises(LimmtError, match="no camera 'side'.*track"):
        render.render_frames(qpos, camera="side")
    with pytest.raises(LimmtError, match="1280x720"):
        render.render_frames(qpos, width=4000)


def jump(frames: int = 60, apex: int = 37) -> Clip:
    """A clip standing still but for its root, which rises 0.4 m to its highest at frame ``apex`` and lands."""
    qpos = make_clip(frames=frames, fps=30.0, name="jump").qpos.copy()
    qpos[:, 7:] = qpos[0, 7:]
    qpos[:, 2] = 0.79 + 0.4 * np.clip(1 - ((np.arange(frames) - apex) / 8.0) ** 2, 0, None)
    return Clip(name="jump", fps=30.0, qpos=qpos)


def test_a_sheet_at_the_motion_s_extremes_shows_a_jump_s_apex():
    clip = jump()
    assert 37 not in render._even_indices(clip.length, 6)  # evenly spaced frames miss it
    # On the ground from the start, joints still: the first frame is the lowest, fastest and farthest from the median
    # pose too; the frames left over go to the middle of the longest gaps, in turn.
    assert render.extreme_frames(clip, 6) == [(0, "start, lowest, fastest, extreme pose"), (18, ""), (27, ""),
                                              (37, "highest"), (48, ""), (59, "end")]
    assert dict(render.extreme_frames(clip, 3)) == {0: "start, lowest, fastest, extreme pose", 37: "highest",
                                                    59: "end"}
    assert render.extreme_frames(Clip(name="one", fps=30.0, qpos=clip.qpos[:1]), 6) == [
        (0, "start, end, fastest, extreme pose")]


def test_a_level_clip_has_no_highest_or_lowest_frame():
    clip = make_clip(frames=40, fps=30.0)
    qpos = clip.qpos.copy()
    qpos[:, 2] = 0.79 + 0.01 * np.sin(np.arange(40))  # 2 cm of bob: noise, not a jump
    labels = " ".join(why for _, why in render.extreme_frames(Clip(name="level", fps=30.0, qpos=qpos), 6))
    assert "highest" not in labels and "lowest" not in labels and "fastest" in labels


def test_a_contact_sheet_renders_the_extremes_labelled(tmp_path, monkeypatch):
    shown = {}

    def frames(qpos: np.ndarray, *, width: int, height: int, camera: object, robot: str) -> object:
        shown.update(heights=qpos[:, 2].copy(), camera=camera)
        return (np.full((height, width, 3), 128, np.uint8) for _ in qpos)

    monkeypatch.setattr(render, "render_frames", frames)
    out = tmp_path / "jump.png"
    follow = render.Follow(distance=2.5, vertical=True)
    render.contact_sheet(jump(), out, frames=4, columns=4, width=64, height=48, camera=follow, extremes=True)
    assert shown["camera"] == follow and shown["heights"].max() == pytest.approx(1.19)  # the apex is among them
    assert Image.open(out).size == (4 * 64, 48)


def test_the_vertical_follow_camera_rises_with_the_root():
    pose = np.zeros(36)
    pose[:3] = (1.0, 2.0, 0.79 + 0.5)
    assert render.Follow().lookat(pose) == pytest.approx((1.0, 2.0, 0.55))  # a video's floor does not bob
    assert render.Follow(vertical=True).lookat(pose) == pytest.approx((1.0, 2.0, 1.05))


def test_rendering_picks_egl_even_when_mujoco_was_imported_first(gl, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = ("import mujoco, limmt.robot.model, limmt.report.render as r; "
            "next(r.render_frames(limmt.robot.model.load_mujoco('g1').qpos0[None], width=8, height=8)); "
            "import os; print(os.environ['MUJOCO_GL'])")
    result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=60,
                            check=False)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "egl"


def test_an_unknown_suffix_or_clip_is_a_one_line_error(store, tmp_path):
    result = run("corpus", "show", store, "walk", "--out", tmp_path / "walk.avi")
    assert result.exit_code == 2
    assert ".png" in result.stderr and ".gif" in result.stderr and ".mp4" in result.stderr
    result = run("corpus", "show", store, "7", "--out", tmp_path / "walk.png")
    assert result.exit_code == 2 and "out of range" in result.stderr
    result = run("corpus", "show", store, "run", "--out", tmp_path / "walk.png")
    assert result.exit_code == 2 and "no clip" in result.stderr


# ---------------------------------------------------------------------------------------------- human motion


def colour_mask(image: np.ndarray, colour: str) -> np.ndarray:
    """Pixels within a small distance of ``colour`` (anti-aliased edges blend into the floor, so not exact)."""
    rgb = np.array(ImageColor.getrgb(colour), dtype=np.int16)
    return np.abs(image.astype(np.int16) - rgb).sum(axis=2) < 60


def t_pose(frames: int = 2) -> HumanMotion:
    """LaFAN1's rest pose, standing with its lowest joint on the floor, facing +x, arms out sideways."""
    rest = rest_positions(LAFAN1)
    rest[:, 2] -= rest[:, 2].min()
    positions = np.repeat(rest[None], frames, axis=0)
    rotations = np.tile([1.0, 0.0, 0.0, 0.0], (frames, len(LAFAN1.joints), 1))
    return HumanMotion(skeleton=LAFAN1, positions=positions, rotations=rotations, fps=30.0, name="tpose")


def test_joint_sides_are_told_by_name():
    assert [render.joint_side(n) for n in ("LeftUpLeg", "left_hip", "L_Hip", "RightHand", "r_wrist", "Hips",
                                           "spine1", "head")] == ["left"] * 3 + ["right"] * 2 + ["centre"] * 3


def test_the_human_camera_uses_the_robot_scene_field_of_view():
    assert render._FOVY == load_mujoco("g1", scene=True).vis.global_.fovy


def test_a_t_pose_stick_figure_stands_in_the_middle_left_arm_on_the_right(tmp_path):
    out = tmp_path / "tpose.png"
    render.human_sheet(t_pose(), out, frames=1, width=200, height=200)
    image = np.asarray(Image.open(out).convert("RGB"))
    assert image.shape == (200, 200, 3)
    left, right = (colour_mask(image, render._SIDE_COLOURS[side]) for side in ("left", "right"))
    centre = colour_mask(image, render._SIDE_COLOURS["centre"])
    centre[:30] = False  # the time label's dark box
    assert left.sum() > 100 and right.sum() > 100 and centre.sum() > 30
    rows, columns = np.nonzero(left | right | centre)
    # The camera looks at the root from the front-right (as at the robot): the figure stands around the middle, its
    # left side (+y) on the picture's right, its head (centre) on top, and its feet low in the picture.
    assert abs(columns.mean() - 100) < 20
    left_columns, right_columns = np.nonzero(left)[1], np.nonzero(right)[1]
    assert left_columns.max() > right_columns.max() + 20 and right_columns.min() < left_columns.min() - 20
    assert np.nonzero(centre)[0].min() < min(np.nonzero(left)[0].min(), np.nonzero(right)[0].min())
    assert rows.max() > 120
    # The floor and its grid fill the lower half; the sky the top corners.
    assert (image[-1] != image[0, -1]).any() and image[-20:].std() > 2


def test_a_human_sheet_is_a_grid_of_evenly_spaced_frames(tmp_path):
    out = tmp_path / "walk.png"
    motion = make_human_motion(frames=30)
    render.human_sheet(motion, out, frames=6, columns=3, width=64, height=48)
    image = np.asarray(Image.open(out).convert("RGB"), dtype=np.int16)
    assert image.shape == (2 * 48, 3 * 64, 3)
    cells = [image[r * 48:(r + 1) * 48, c * 64:(c + 1) * 64] for r in range(2) for c in range(3)]
    assert np.abs(cells[0] - cells[-1]).mean() > 1  # the figure moves and the grid slides under it
    with pytest.raises(LimmtError, match="at least one frame"):
        render.human_sheet(motion, out, frames=0)


def test_side_by_side_pairs_the_robot_frames_nearest_the_same_times(tmp_path, monkeypatch):
    shown = []

    def frames(qpos: np.ndarray, *, width: int, height: int, robot: str) -> object:
        shown.append(qpos[:, 0].copy())
        return (np.full((height, width, 3), 128, np.uint8) for _ in qpos)

    monkeypatch.setattr(render, "render_frames", frames)
    human = make_human_motion(frames=61, fps=30.0)  # 2 s
    qpos = np.tile(load_mujoco("g1").qpos0, (151, 1))
    qpos[:, 0] = np.arange(151)  # frame numbers, to see which frames were shown
    out = tmp_path / "pair.png"
    render.side_by_side(human, Clip(name="human", fps=50.0, qpos=qpos), out, frames=5, width=64, height=48)  # 3 s
    np.testing.assert_array_equal(shown[0], [0, 25, 50, 75, 100])  # 0, 0.5, ..., 2 s: the shorter clip's span
    image = np.asarray(Image.open(out).convert("RGB"))
    assert image.shape == (2 * 48, 5 * 64, 3)
    top, bottom = image[:48, :, :], image[48:, :, :]
    for side in ("left", "right"):
        assert colour_mask(top, render._SIDE_COLOURS[side]).sum() > 20
        assert colour_mask(bottom, render._SIDE_COLOURS[side]).sum() == 0


@pytest.fixture(scope="module")
def human_store(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A human store of one clip "walk" and a robot store holding a clip of the same name and file."""
    folder = tmp_path_factory.mktemp("human")
    corpus = Corpus.create_human(folder / "human.zarr", LAFAN1)
    with corpus.writer() as writer:
        writer.append(make_human_motion(frames=30, name="walk"))
    clip = make_clip(frames=20, fps=30.0, name="walk")
    make_corpus(folder / "robot.zarr", [clip, make_clip(frames=20, fps=30.0, name="other")])
    make_corpus(folder / "unrelated.zarr", [make_clip(frames=20, fps=30.0, name="other")])
    return folder / "human.zarr"


def test_show_draws_a_human_clip_as_a_png_sheet_only(human_store, tmp_path):
    out = tmp_path / "walk.png"
    result = run("corpus", "show", human_store, "walk", "--out", out, "--frames", 4, "--width", 64, "--height", 48)
    assert result.exit_code == 0, result.output
    assert str(out) in result.stderr
    assert Image.open(out).size == (4 * 64, 48)
    result = run("corpus", "show", human_store, "walk", "--out", tmp_path / "walk.gif")
    assert result.exit_code == 2 and ".png contact sheet only" in result.stderr


def test_show_beside_draws_the_human_clip_above_its_robot_clip(gl, human_store, tmp_path):
    out = tmp_path / "pair.png"
    robots = human_store.parent / "robot.zarr"
    result = run("corpus", "show", human_store, "0", "--beside", robots, "--out", out, "--frames", 3,
                 "--width", 64, "--height", 48)
    assert result.exit_code == 0, result.output
    image = np.asarray(Image.open(out).convert("RGB"))
    assert image.shape == (2 * 48, 3 * 64, 3)
    assert colour_mask(image[:48], render._SIDE_COLOURS["left"]).any()
    assert not colour_mask(image[48:], render._SIDE_COLOURS["left"]).any()


def test_show_beside_names_what_is_missing(human_store, tmp_path):
    out = tmp_path / "pair.png"
    result = run("corpus", "show", human_store, "walk", "--beside", human_store.parent / "unrelated.zarr",
                 "--out", out)
    assert result.exit_code == 2 and "no robot clip named 'walk'" in result.stderr
    result = run("corpus", "show", human_store, "walk", "--beside", human_store, "--out", out)
    assert result.exit_code == 2 and "holds human motion" in result.stderr
    result = run("corpus", "show", human_store.parent / "robot.zarr", "walk", "--beside", human_store, "--out", out)
    assert result.exit_code == 2 and "holds robot clips" in result.stderr
    assert not out.exists()

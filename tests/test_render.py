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
from PIL import Image, ImageSequence

from limmt import render
from limmt.cli import cli
from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.robot_model import load_mujoco
from limmt.testing import make_clip, make_corpus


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
    for camera in (None, "track"):
        images = list(render.render_frames(qpos, width=48, height=32, camera=camera))
        assert len(images) == 2
        assert images[0].shape == (32, 48, 3) and images[0].dtype == np.uint8
    with pytest.raises(LimmtError, match="no camera 'side'.*track"):
        render.render_frames(qpos, camera="side")
    with pytest.raises(LimmtError, match="1280x720"):
        render.render_frames(qpos, width=4000)


def test_rendering_picks_egl_even_when_mujoco_was_imported_first(gl, tmp_path):
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    code = ("import mujoco, limmt.robot_model, limmt.render as r; "
            "next(r.render_frames(limmt.robot_model.load_mujoco('g1').qpos0[None], width=8, height=8)); "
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

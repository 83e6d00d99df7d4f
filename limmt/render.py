"""Offscreen pictures of clips: frames, GIF and MP4 videos, and PNG contact sheets, rendered with MuJoCo.

Poses are set with forward kinematics only (no physics), on the robot's scene (floor, light, sky). By default the
camera follows the root body (the G1's pelvis) horizontally, from the front-right and slightly above, at a fixed
look-at height, so walking does not make the floor bob.

OpenGL backend: MuJoCo picks it from ``MUJOCO_GL`` (``egl``, ``osmesa`` or ``glfw``). When that is unset this
module uses ``egl``, which renders headless (on a GPU, or on the CPU with Mesa); ``osmesa`` is the pure-software
fallback (``apt-get install libosmesa6``); ``glfw`` needs a display.
"""

from __future__ import annotations

import functools
import importlib
import math
import os
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from limmt.errors import LimmtError
from limmt.formats.clip import Clip

_BACKENDS_HINT = ("set MUJOCO_GL to egl (headless; needs libEGL, e.g. Mesa's libegl1), osmesa (software; "
                  "apt-get install libosmesa6) or glfw (needs a display)")


class RenderError(LimmtError):
    """No OpenGL context can be created for offscreen rendering."""


try:
    import mujoco
except (ImportError, AttributeError, RuntimeError) as _error:
    # mujoco binds the backend MUJOCO_GL names while it is imported, so a missing osmesa or EGL library (an
    # AttributeError from PyOpenGL) or an unknown name (RuntimeError) fails there, before any context is asked for.
    raise RenderError(f"cannot load MuJoCo's OpenGL backend MUJOCO_GL={os.environ.get('MUJOCO_GL', '')!r} "
                      f"({_error}); {_BACKENDS_HINT}") from _error

from limmt.robot_model import load_mujoco  # after the guard: it imports mujoco too

VIDEO_SUFFIXES = (".gif", ".mp4")
"""Video file types :func:`write_video` writes."""

DEFAULT_FPS = {".mp4": 30.0, ".gif": 15.0}
"""Default output frame rate (frames per second) of each video type: GIFs are larger per frame and their frame
delays are counted in hundredths of a second, so they get fewer frames."""

# The follow camera. 45° of vertical view (the model's fovy) at 3 m spans about 2.5 m: the whole 1.3 m robot with
# a stride of floor around it, even with an arm raised or a leg kicked out.
_FOLLOW_DISTANCE = 3.0  # m from the look-at point
_FOLLOW_AZIMUTH = 135.0  # deg; the same side as scene.xml's track camera: front-right of a robot facing +x
_FOLLOW_ELEVATION = -18.0  # deg; looking slightly down, so the floor, the feet and their shadows show
_FOLLOW_HEIGHT = 0.55  # m; the look-at point's height: about the middle of the standing robot


@functools.cache
def _select_gl_backend() -> str:
    """Make MuJoCo use EGL unless the user chose a backend with ``MUJOCO_GL``; return the backend in force."""
    if not os.environ.get("MUJOCO_GL"):
        os.environ["MUJOCO_GL"] = "egl"
        # MuJoCo reads MUJOCO_GL once, when mujoco is imported (mujoco.rendering.classic.gl_context), and importing
        # limmt.robot_model or anything else that uses mujoco does that long before a first render, so setting the
        # variable now is not enough: the module that binds the backend has to read it again.
        importlib.reload(importlib.import_module("mujoco.rendering.classic.gl_context"))
    return os.environ["MUJOCO_GL"]


def _open_renderer(model: mujoco.MjModel, width: int, height: int) -> mujoco.Renderer:
    backend = _select_gl_backend()
    try:
        return mujoco.Renderer(model, height=height, width=width)
    except Exception as error:  # ImportError, mujoco.FatalError, EGL errors...: whatever the backend raises
        raise RenderError(f"cannot create an OpenGL context with MUJOCO_GL={backend!r} ({error}); "
                          f"{_BACKENDS_HINT}") from error


def _check_size(model: mujoco.MjModel, width: int, height: int) -> None:
    most_w, most_h = model.vis.global_.offwidth, model.vis.global_.offheight
    if not (1 <= width <= most_w and 1 <= height <= most_h):
        raise LimmtError(f"image size {width}x{height} is outside 1x1 to {most_w}x{most_h}, the largest the robot's "
                         f"scene renders (its <visual><global offwidth offheight>)")


def render_frames(qpos: np.ndarray, *, width: int = 640, height: int = 480, camera: str | None = None,
                  robot: str = "g1") -> Iterator[np.ndarray]:
    """Render poses one after another.

    Args:
        qpos: (T, nq) MuJoCo qpos per frame: root position (m), root quaternion (w, x, y, z), joint angles (rad).
        width, height: image size in pixels, at most the scene's offscreen buffer (1280 x 720 for the G1).
        camera: ``None`` for a camera that follows the root body (pelvis) at 3 m from the front-right, or the name
            of a camera in the robot's scene, e.g. ``"track"`` (scene.xml's camera that follows the centre of mass).
        robot: the robot whose scene is rendered.

    Returns:
        An iterator of T (height, width, 3) uint8 RGB images. Sizes, shapes and the camera are checked at once; the
        OpenGL context is made at the first frame (:class:`RenderError` if no backend works) and freed when the
        iterator is exhausted or closed.
    """
    model = load_mujoco(robot, scene=True)
    qpos = np.asarray(qpos, dtype=np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise LimmtError(f"qpos must be (T, {model.nq}) for robot {robot!r}, got shape {qpos.shape}")
    _check_size(model, width, height)
    if camera is None:
        view: mujoco.MjvCamera | int = mujoco.MjvCamera()
        view.type = mujoco.mjtCamera.mjCAMERA_FREE  # moved by hand each frame, see below
        view.distance, view.azimuth, view.elevation = _FOLLOW_DISTANCE, _FOLLOW_AZIMUTH, _FOLLOW_ELEVATION
    else:
        view = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if view < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise LimmtError(f"robot {robot!r}'s scene has no camera {camera!r}; choose one of: "
                             f"{', '.join(names) or '(none)'}")
    return _frames(model, qpos, width, height, view)


def _frames(model: mujoco.MjModel, qpos: np.ndarray, width: int, height: int,
            view: mujoco.MjvCamera | int) -> Iterator[np.ndarray]:
    data = mujoco.MjData(model)
    with _open_renderer(model, width, height) as renderer:
        for q in qpos:
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            # Kinematics alone leaves cameras and lights where they were; these place them (trackcom cameras need
            # the centre of mass first).
            mujoco.mj_comPos(model, data)
            mujoco.mj_camlight(model, data)
            if isinstance(view, mujoco.MjvCamera):
                # Follow the root's horizontal position only: a MuJoCo tracking camera would also follow its
                # height, and the floor would bob with every step.
                view.lookat[:] = (q[0], q[1], _FOLLOW_HEIGHT)
            renderer.update_scene(data, view)
            yield renderer.render()


def _resample(clip: Clip, fps: float) -> np.ndarray:
    """Indices of the clip frames nearest to times 0, 1/fps, 2/fps, ... up to the clip's last frame."""
    count = math.floor((clip.length - 1) * fps / clip.fps + 1e-9) + 1
    return np.minimum(np.rint(np.arange(count) * clip.fps / fps).astype(np.int64), clip.length - 1)


def write_video(clip: Clip, path: str | Path, *, fps: float | None = None, width: int = 640, height: int = 480,
                camera: str | None = None, robot: str = "g1",
                progress: Callable[[int, int], None] | None = None) -> int:
    """Render a clip to a GIF or MP4 video (chosen by the suffix of ``path``).

    Only the frames shown are rendered: the clip is sampled at the output rate, the source frame nearest each
    output time.

    Args:
        clip: the motion; its qpos must fit ``robot``.
        path: a ``.gif`` (written with Pillow; every frame is held in memory until the end, ~width*height bytes
            each) or ``.mp4`` (H.264 through imageio-ffmpeg, streamed; width and height must be even).
        fps: output frames per second; default 30 for MP4, 15 for GIF; never more than the clip's rate.
        width, height: frame size in pixels.
        camera, robot: as for :func:`render_frames`.
        progress: called as ``progress(done, total)`` after each frame.

    Returns:
        The number of frames written.
    """
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in VIDEO_SUFFIXES:
        raise LimmtError(f"{path}: unknown video type {suffix or '(no suffix)'!r}; choose one of: "
                         f"{', '.join(VIDEO_SUFFIXES)}")
    if fps is not None and not fps > 0:
        raise LimmtError(f"fps must be positive, got {fps}")
    if suffix == ".mp4" and (width % 2 or height % 2):
        raise LimmtError(f"{path}: an MP4 needs an even width and height (H.264 4:2:0), got {width}x{height}")
    rate = min(fps or DEFAULT_FPS[suffix], clip.fps)
    indices = _resample(clip, rate)
    frames = render_frames(clip.qpos[indices], width=width, height=height, camera=camera, robot=robot)
    path.parent.mkdir(parents=True, exist_ok=True)

    def counted(images: Iterator[np.ndarray]) -> Iterator[np.ndarray]:
        for done, image in enumerate(images, 1):
            yield image
            if progress is not None:
                progress(done, len(indices))

    if suffix == ".gif":
        _write_gif(counted(frames), path, rate)
    else:
        _write_mp4(counted(frames), path, rate, width, height)
    return len(indices)


def _write_gif(frames: Iterator[np.ndarray], path: Path, fps: float) -> None:
    # Each frame gets its own 256-colour palette: one palette for the whole clip bands the sky and floor gradients.
    images = [Image.fromarray(frame).quantize(colors=256, method=Image.Quantize.MEDIANCUT) for frame in frames]
    images[0].save(path, save_all=True, append_images=images[1:], duration=1000 / fps, loop=0, optimize=False)


def _write_mp4(frames: Iterator[np.ndarray], path: Path, fps: float, width: int, height: int) -> None:
    import imageio_ffmpeg

    # macro_block_size=2: H.264 needs even sizes only; the default 16 would rescale e.g. 640x360 to 640x368.
    writer = imageio_ffmpeg.write_frames(str(path), (width, height), fps=fps, macro_block_size=2,
                                         ffmpeg_log_level="error")
    writer.send(None)  # start ffmpeg
    try:
        for frame in frames:
            writer.send(np.ascontiguousarray(frame))
    except BaseException:
        writer.close()
        path.unlink(missing_ok=True)  # a truncated MP4 has no index and plays nowhere
        raise
    writer.close()


def contact_sheet(clip: Clip, path: str | Path, *, frames: int = 8, columns: int = 4, width: int = 320,
                  height: int = 320, camera: str | None = None, robot: str = "g1") -> None:
    """Write a PNG grid of evenly spaced frames of a clip, each labelled with its time.

    Args:
        clip: the motion; its qpos must fit ``robot``.
        path: the PNG to write.
        frames: how many frames to show, first and last included (at most the clip's length).
        columns: frames per row; the sheet is ``columns * width`` pixels wide and ``ceil(frames / columns) * height``
            high (fewer columns if there are fewer frames).
        width, height: size of each frame in pixels.
        camera, robot: as for :func:`render_frames`.
    """
    if frames < 1 or columns < 1:
        raise LimmtError(f"a contact sheet needs at least one frame and one column, got {frames} and {columns}")
    count = min(frames, clip.length)
    indices = np.rint(np.linspace(0, clip.length - 1, count)).astype(np.int64)
    columns = min(columns, count)
    rows = math.ceil(count / columns)
    sheet = Image.new("RGB", (columns * width, rows * height), "white")
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=max(10, height // 20))
    images = render_frames(clip.qpos[indices], width=width, height=height, camera=camera, robot=robot)
    for cell, (index, image) in enumerate(zip(indices, images)):
        x, y = (cell % columns) * width, (cell // columns) * height
        sheet.paste(Image.fromarray(image), (x, y))
        label = f"{index / clip.fps:.2f} s"
        # White on a dark box: readable over the pale sky and floor as well as over the robot.
        left, top, right, bottom = draw.textbbox((x + 6, y + 4), label, font=font)
        draw.rectangle((left - 4, top - 3, right + 4, bottom + 3), fill=(40, 40, 48))
        draw.text((x + 6, y + 4), label, font=font, fill="white")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path, format="PNG")

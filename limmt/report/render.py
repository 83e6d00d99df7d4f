"""Offscreen pictures of clips: frames, GIF and MP4 videos, and PNG contact sheets, rendered with MuJoCo; human
clips as stick figures drawn with matplotlib, alone or above their robot clip (:func:`side_by_side`).

Poses are set with forward kinematics only (no physics), on the robot's scene (floor, light, sky). By default the
camera follows the root body (the G1's pelvis) horizontally, from the front-right and slightly above, at a fixed
look-at height, so walking does not make the floor bob (:class:`Follow` sets its distance, and makes it rise and fall
with the root as well). Human stick figures are seen from the same direction, the
camera following their root (pelvis or hips) the same way.

OpenGL backend: MuJoCo picks it from ``MUJOCO_GL`` (``egl``, ``osmesa`` or ``glfw``). When that is unset this
module uses ``egl``, which renders headless (on a GPU, or on the CPU with Mesa); ``osmesa`` is the pure-software
fallback (``apt-get install libosmesa6``); ``glfw`` needs a display.
"""

from __future__ import annotations

import functools
import importlib
import itertools
import math
import os
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.human.motion import HumanMotion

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

from limmt.robot.model import load_mujoco  # after the guard: it imports mujoco too
from limmt.robot.spec import ROOT_DIM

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
_STANDING_ROOT = 0.79  # m; the G1's pelvis standing: a camera that follows it vertically looks at _FOLLOW_HEIGHT there


@dataclass(frozen=True)
class Follow:
    """The camera that follows the root body from the front-right and slightly above.

    Attributes:
        distance: m from the look-at point.
        vertical: whether the look-at point rises and falls with the root (standing, it is at the usual height),
            so that a jump's apex stays in a close picture; otherwise it stays at a fixed height, so that walking
            does not make the floor bob in a video.
    """

    distance: float = _FOLLOW_DISTANCE
    vertical: bool = False

    def lookat(self, q: np.ndarray) -> tuple[float, float, float]:
        """The look-at point for the pose ``q`` (a qpos row): above the root, at ``_FOLLOW_HEIGHT`` plus, when
        ``vertical``, the root's rise above its standing height."""
        rise = float(q[2]) - _STANDING_ROOT if self.vertical else 0.0
        return float(q[0]), float(q[1]), _FOLLOW_HEIGHT + rise


@functools.cache
def _select_gl_backend() -> str:
    """Make MuJoCo use EGL unless the user chose a backend with ``MUJOCO_GL``; return the backend in force."""
    if not os.environ.get("MUJOCO_GL"):
        os.environ["MUJOCO_GL"] = "egl"
        # MuJoCo reads MUJOCO_GL once, when mujoco is imported (mujoco.rendering.classic.gl_context), and importing
        # limmt.robot.model or anything else that uses mujoco does that long before a first render, so setting the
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


def render_frames(qpos: np.ndarray, *, width: int = 640, height: int = 480, camera: str | Follow | None = None,
                  robot: str = "g1") -> Iterator[np.ndarray]:
    """Render poses one after another.

    Args:
        qpos: (T, nq) MuJoCo qpos per frame: root position (m), root quaternion (w, x, y, z), joint angles (rad).
        width, height: image size in pixels, at most the scene's offscreen buffer (1280 x 720 for the G1).
        camera: ``None`` for a camera that follows the root body (pelvis) at 3 m from the front-right, a
            :class:`Follow` for one at another distance or following the root vertically too, or the name of a
            camera in the robot's scene, e.g. ``"track"`` (scene.xml's camera that follows the centre of mass).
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
    follow = None if isinstance(camera, str) else camera or Follow()
    if follow is not None:
        view: mujoco.MjvCamera | int = mujoco.MjvCamera()
        view.type = mujoco.mjtCamera.mjCAMERA_FREE  # moved by hand each frame, see _frames
        view.distance, view.azimuth, view.elevation = follow.distance, _FOLLOW_AZIMUTH, _FOLLOW_ELEVATION
    else:
        view = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, camera)
        if view < 0:
            names = [model.camera(i).name for i in range(model.ncam)]
            raise LimmtError(f"robot {robot!r}'s scene has no camera {camera!r}; choose one of: "
                             f"{', '.join(names) or '(none)'}")
    return _frames(model, qpos, width, height, view, follow)


def _frames(model: mujoco.MjModel, qpos: np.ndarray, width: int, height: int, view: mujoco.MjvCamera | int,
            follow: Follow | None) -> Iterator[np.ndarray]:
    data = mujoco.MjData(model)
    with _open_renderer(model, width, height) as renderer:
        for q in qpos:
            data.qpos[:] = q
            mujoco.mj_kinematics(model, data)
            # Kinematics alone leaves cameras and lights where they were; these place them (trackcom cameras need
            # the centre of mass first).
            mujoco.mj_comPos(model, data)
            mujoco.mj_camlight(model, data)
            if follow is not None:
                view.lookat[:] = follow.lookat(q)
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


def _check_grid(frames: int, columns: int) -> None:
    if frames < 1 or columns < 1:
        raise LimmtError(f"a contact sheet needs at least one frame and one column, got {frames} and {columns}")


def _even_indices(length: int, frames: int) -> np.ndarray:
    """``min(frames, length)`` evenly spaced frame indices of a clip of ``length`` frames, first and last
    included."""
    return np.rint(np.linspace(0, length - 1, min(frames, length))).astype(np.int64)


_HEIGHT_SPAN = 0.05
"""m: a root that rises and falls less than this over a clip has no highest and lowest frame worth showing."""


def extreme_frames(clip: Clip, frames: int) -> list[tuple[int, str]]:
    """Up to ``frames`` frames of a clip (index, what it is the extreme of), in time order, so that a few frames show
    what a clip does (evenly spaced ones miss a jump's apex): its start and end, the root's highest and lowest, the
    fastest joint motion (largest ‖Δq‖ over the joints) and the pose farthest from the clip's median pose, in that
    order of precedence (highest and lowest only where the root's height spans ``_HEIGHT_SPAN`` or more); a frame
    that is several of these is labelled with all (``start, lowest``). Frames left over go to the middle of the
    longest stretch between chosen frames, and are labelled ``""``."""
    qpos = clip.qpos.astype(np.float64)
    joints = qpos[:, ROOT_DIM:]
    speed = np.linalg.norm(np.gradient(joints, axis=0), axis=1) if clip.length > 1 else np.zeros(1)
    excursion = np.linalg.norm(joints - np.median(joints, axis=0), axis=1)
    height = qpos[:, 2]
    extremes = [("start", 0), ("end", clip.length - 1)]
    if np.ptp(height) >= _HEIGHT_SPAN:
        extremes += [("highest", int(np.argmax(height))), ("lowest", int(np.argmin(height)))]
    extremes += [("fastest", int(np.argmax(speed))), ("extreme pose", int(np.argmax(excursion)))]
    why: dict[int, list[str]] = {}
    for name, index in extremes:
        if index in why or len(why) < frames:
            why.setdefault(index, []).append(name)
    while len(why) < min(frames, clip.length):  # start and end are in: the longest gap is at least 2 frames
        taken = np.array(sorted(why))
        widest = int(np.argmax(np.diff(taken)))
        why[int(taken[widest] + (taken[widest + 1] - taken[widest]) // 2)] = []
    return [(index, ", ".join(why[index])) for index in sorted(why)]


def _grid(images: Iterable[np.ndarray], labels: Sequence[str], columns: int, width: int, height: int) -> Image.Image:
    """Paste ``width`` x ``height`` images row by row, ``columns`` to a row, each with its label at the top left."""
    columns = min(columns, len(labels))
    rows = math.ceil(len(labels) / columns)
    sheet = Image.new("RGB", (columns * width, rows * height), "white")
    draw = ImageDraw.Draw(sheet)
    font = ImageFont.load_default(size=max(10, height // 20))
    for cell, (label, image) in enumerate(zip(labels, images)):
        x, y = (cell % columns) * width, (cell // columns) * height
        sheet.paste(Image.fromarray(image), (x, y))
        # White on a dark box: readable over the pale sky and floor as well as over the figure.
        left, top, right, bottom = draw.textbbox((x + 6, y + 4), label, font=font)
        draw.rectangle((left - 4, top - 3, right + 4, bottom + 3), fill=(40, 40, 48))
        draw.text((x + 6, y + 4), label, font=font, fill="white")
    return sheet


def _save_png(sheet: Image.Image, path: str | Path) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    sheet.save(path, format="PNG")


def contact_sheet(clip: Clip, path: str | Path, *, frames: int = 8, columns: int = 4, width: int = 320,
                  height: int = 320, camera: str | Follow | None = None, robot: str = "g1",
                  extremes: bool = False) -> None:
    """Write a PNG grid of frames of a clip, each labelled with its time.

    Args:
        clip: the motion; its qpos must fit ``robot``.
        path: the PNG to write.
        frames: how many frames to show, first and last included (at most the clip's length).
        columns: frames per row; the sheet is ``columns * width`` pixels wide and ``ceil(frames / columns) * height``
            high (fewer columns if there are fewer frames).
        width, height: size of each frame in pixels.
        camera, robot: as for :func:`render_frames`.
        extremes: show the frames at the motion's extremes, each labelled with what it is the extreme of
            (:func:`extreme_frames`), rather than evenly spaced frames.
    """
    _check_grid(frames, columns)
    if extremes:
        chosen = extreme_frames(clip, frames)
    else:
        chosen = [(int(index), "") for index in _even_indices(clip.length, frames)]
    indices = np.array([index for index, _ in chosen], dtype=np.int64)
    labels = [f"{index / clip.fps:.2f} s {why}".rstrip() for index, why in chosen]
    images = render_frames(clip.qpos[indices], width=width, height=height, camera=camera, robot=robot)
    _save_png(_grid(images, labels, columns, width, height), path)


# ---------------------------------------------------------------------------------------------- human motion

# A human is drawn from the robot's follow camera scaled by 4/3, about a 1.7 m human's height over the G1's 1.3 m:
# the camera looks from the same direction, and a human appears as large in its panel as the robot in its own, so
# the two rows of a side-by-side sheet compare pose for pose.
_HUMAN_SCALE = 4.0 / 3.0
_FOVY = 45.0  # deg; the vertical view of the G1 scene's free camera (its <visual><global fovy>)
_NEAR = 0.05  # m; the near plane: floor lines behind it are cut there, not projected through the eye

_SKY = "#e9eef4"
_FLOOR = "#d6d2c8"
_GRID = "#b3ada0"
_SHADOW = "#a49e92"
_SIDE_COLOURS = {"left": "#1f6fd1", "right": "#d9480f", "centre": "#3a3a44"}
"""Bone colours: each bone takes the side of its child joint, told by the joint's name (``left...``, ``L_...``)."""
_GRID_STEP = 0.5  # m between floor lines
_GRID_REACH = 3.0  # m from the root to the last floor line drawn


def joint_side(name: str) -> str:
    """``left``, ``right`` or ``centre``, from a joint name such as ``LeftUpLeg``, ``left_hip`` or ``L_Hip``."""
    lowered = name.lower()
    for side, prefixes in (("left", ("left", "l_")), ("right", ("right", "r_"))):
        if lowered.startswith(prefixes):
            return side
    return "centre"


class _FollowView:
    """The pinhole camera of :func:`render_frames`'s follow view (MuJoCo's free camera: azimuth, elevation and
    distance about a look-at point), for drawing the same view with matplotlib."""

    def __init__(self, lookat: np.ndarray, width: int, height: int, scale: float) -> None:
        azimuth, elevation = math.radians(_FOLLOW_AZIMUTH), math.radians(_FOLLOW_ELEVATION)
        self.forward = np.array([math.cos(elevation) * math.cos(azimuth), math.cos(elevation) * math.sin(azimuth),
                                 math.sin(elevation)])
        self.right = np.cross(self.forward, [0.0, 0.0, 1.0])
        self.right /= np.linalg.norm(self.right)
        self.up = np.cross(self.right, self.forward)
        self.eye = lookat - _FOLLOW_DISTANCE * scale * self.forward
        self.focal = height / 2 / math.tan(math.radians(_FOVY) / 2)
        self.centre = np.array([width / 2, height / 2])

    def depth(self, points: np.ndarray) -> np.ndarray:
        """(...,) distance of (..., 3) world points along the view direction."""
        return (points - self.eye) @ self.forward

    def project(self, points: np.ndarray) -> np.ndarray:
        """(..., 2) pixel coordinates (x right, y down) of (..., 3) world points in front of the camera."""
        relative = points - self.eye
        depth = relative @ self.forward
        return self.centre + self.focal * np.stack([relative @ self.right, -(relative @ self.up)], axis=-1) \
            / depth[..., None]

    def clip_segments(self, segments: np.ndarray) -> np.ndarray:
        """(S', 2, 3) the parts of (S, 2, 3) world segments in front of the near plane."""
        depth = self.depth(segments)
        seen = (depth > _NEAR).any(axis=1)
        segments, depth = segments[seen].copy(), depth[seen]
        for end in (0, 1):
            behind = depth[:, end] <= _NEAR
            t = (_NEAR - depth[behind, end]) / (depth[behind, 1 - end] - depth[behind, end])
            segments[behind, end] += t[:, None] * (segments[behind, 1 - end] - segments[behind, end])
        return segments

    def clip_polygon(self, corners: np.ndarray) -> np.ndarray:
        """(K', 3) the part of a convex (K, 3) world polygon in front of the near plane (Sutherland-Hodgman)."""
        kept = []
        depth = self.depth(corners)
        for i in range(len(corners)):
            j = (i + 1) % len(corners)
            if depth[i] > _NEAR:
                kept.append(corners[i])
            if (depth[i] > _NEAR) != (depth[j] > _NEAR):
                t = (_NEAR - depth[i]) / (depth[j] - depth[i])
                kept.append(corners[i] + t * (corners[j] - corners[i]))
        return np.array(kept).reshape(-1, 3)


def render_human_frames(motion: HumanMotion, indices: Sequence[int] | np.ndarray, *, width: int = 320,
                        height: int = 320) -> Iterator[np.ndarray]:
    """Draw frames of a human clip as stick figures with matplotlib (Agg; no OpenGL needed).

    Each frame shows the bones (joint to parent; left side blue, right side orange, spine and head dark grey), their
    shadow straight below on the floor, and a floor with a 0.5 m grid fixed in the world (so travel shows as the grid
    sliding), seen from the robot's follow camera (see :func:`render_frames`) scaled for a human's size.

    Args:
        motion: the clip; positions in metres, z up.
        indices: the frames to draw.
        width, height: image size in pixels.

    Returns:
        An iterator of (height, width, 3) uint8 RGB images, one per index.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.collections import LineCollection, PolyCollection
    from matplotlib.figure import Figure

    if width < 1 or height < 1:
        raise LimmtError(f"image size must be at least 1x1, got {width}x{height}")
    skeleton = motion.skeleton
    children = np.flatnonzero(np.asarray(skeleton.parents) >= 0)
    parents = np.asarray(skeleton.parents)[children]
    colours = np.array([_SIDE_COLOURS[joint_side(skeleton.joints[child])] for child in children])
    figure = Figure(figsize=(width / 100, height / 100), dpi=100, facecolor=_SKY)
    canvas = FigureCanvasAgg(figure)
    axes = figure.add_axes((0, 0, 1, 1))
    bone_width = max(2.0, height / 64) * 72 / 100  # points at 100 dpi
    steps = np.arange(-_GRID_REACH, _GRID_REACH + 1e-9, _GRID_STEP)
    for index in indices:
        pose = np.asarray(motion.positions[index], dtype=np.float64)
        root = pose[0]
        view = _FollowView(np.array([root[0], root[1], _FOLLOW_HEIGHT * _HUMAN_SCALE]), width, height, _HUMAN_SCALE)
        axes.clear()
        axes.set_axis_off()
        axes.set_xlim(0, width)
        axes.set_ylim(height, 0)
        # A floor far wider than the view, so its edge is the horizon; grid lines at world multiples of 0.5 m.
        floor = view.clip_polygon(np.array([[root[0] + dx, root[1] + dy, 0.0]
                                            for dx, dy in ((-1e3, -1e3), (1e3, -1e3), (1e3, 1e3), (-1e3, 1e3))]))
        axes.add_collection(PolyCollection([view.project(floor)], facecolors=_FLOOR, edgecolors="none"))
        base = np.round(root[:2] / _GRID_STEP) * _GRID_STEP
        lines = [[(base[0] + a, base[1] - _GRID_REACH, 0), (base[0] + a, base[1] + _GRID_REACH, 0)] for a in steps]
        lines += [[(base[0] - _GRID_REACH, base[1] + a, 0), (base[0] + _GRID_REACH, base[1] + a, 0)] for a in steps]
        grid = view.clip_segments(np.array(lines, dtype=np.float64))
        axes.add_collection(LineCollection(view.project(grid), colors=_GRID, linewidths=0.6))
        bones = np.stack([pose[parents], pose[children]], axis=1)
        shadow = bones * [1.0, 1.0, 0.0]
        axes.add_collection(LineCollection(view.project(view.clip_segments(shadow)), colors=_SHADOW,
                                           linewidths=bone_width, capstyle="round"))
        # Far bones first, so a limb in front of the body covers it.
        visible = (view.depth(bones) > _NEAR).all(axis=1)
        order = np.argsort(-view.depth(bones).mean(axis=1)[visible])
        axes.add_collection(LineCollection(view.project(bones[visible][order]), colors=colours[visible][order],
                                           linewidths=bone_width, capstyle="round"))
        canvas.draw()
        # figsize in inches can round a pixel off; the image is resized to exactly width x height then.
        image = np.asarray(canvas.buffer_rgba())[..., :3]
        if image.shape[:2] != (height, width):
            image = np.asarray(Image.fromarray(image).resize((width, height)))
        yield image.copy()


def _label(seconds: float, row: str = "") -> str:
    return f"{row} {seconds:.2f} s" if row else f"{seconds:.2f} s"


def human_sheet(motion: HumanMotion, path: str | Path, *, frames: int = 8, columns: int = 4, width: int = 320,
                height: int = 320) -> None:
    """Write a PNG grid of evenly spaced frames of a human clip as stick figures, each labelled with its time.

    Args:
        motion: the clip.
        path: the PNG to write.
        frames, columns, width, height: as for :func:`contact_sheet`.
    """
    _check_grid(frames, columns)
    indices = _even_indices(motion.length, frames)
    images = render_human_frames(motion, indices, width=width, height=height)
    _save_png(_grid(images, [_label(i / motion.fps) for i in indices], columns, width, height), path)


def side_by_side(motion: HumanMotion, clip: Clip, path: str | Path, *, frames: int = 6, width: int = 320,
                 height: int = 320, robot: str = "g1") -> None:
    """Write a PNG of a human clip (top row, stick figures) above its robot clip (bottom row, rendered) at the same
    times, to judge a retarget by eye.

    The times are evenly spaced over the shorter of the two clips, first and last included; each row shows its own
    frame nearest each time (the clips may have different rates), labelled with that frame's time.

    Args:
        motion: the human clip.
        clip: the robot clip, e.g. ``motion`` retargeted; its qpos must fit ``robot``.
        path: the PNG to write: ``frames * width`` pixels wide, ``2 * height`` high.
        frames: how many times to show (at most either clip's length).
        width, height: size of each panel in pixels.
        robot: the robot whose scene is rendered.
    """
    _check_grid(frames, 1)
    count = min(frames, motion.length, clip.length)
    duration = min((motion.length - 1) / motion.fps, (clip.length - 1) / clip.fps)
    times = np.linspace(0.0, duration, count)
    human = np.minimum(np.rint(times * motion.fps).astype(np.int64), motion.length - 1)
    robot_frames = np.minimum(np.rint(times * clip.fps).astype(np.int64), clip.length - 1)
    images = itertools.chain(render_human_frames(motion, human, width=width, height=height),
                             render_frames(clip.qpos[robot_frames], width=width, height=height, robot=robot))
    labels = [_label(i / motion.fps, "human") for i in human] + [_label(i / clip.fps, robot) for i in robot_frames]
    _save_png(_grid(images, labels, count, width, height), path)

"""A motion clip of a robot: one qpos track at one frame rate, with the labels the corpus keeps per clip."""

from __future__ import annotations

import dataclasses
import hashlib
import math
from dataclasses import dataclass, field

import numpy as np

from limmt.quaternion import normalize_continuous, slerp
from limmt.robot.spec import ROOT_DIM, RobotSpec
from limmt.timeseries import linear_samples


@dataclass(frozen=True, eq=False)
class Clip:
    """A robot motion.

    Attributes:
        name: human-readable name, usually the file stem.
        fps: frame rate, frames per second.
        qpos: (T, 7 + ndof) float32 MuJoCo qpos per frame: root position (m), root quaternion (w, x, y, z),
            joint angles (rad) in the robot's joint order.
        source: the dataset or format the clip came from (``lafan1``, ``unitree_csv``, ...).
        split: ``train``, ``val``, ``test`` or any label the user chooses.
        file: the path it was read from, or ``""``.
        missing_joints: joints the source did not have, stored as 0 (e.g. the wrists of a 23-DoF PHUMA clip).
    """

    name: str
    fps: float
    qpos: np.ndarray
    source: str = ""
    split: str = "train"
    file: str = ""
    missing_joints: tuple[str, ...] = field(default=())

    def __post_init__(self) -> None:
        qpos = np.ascontiguousarray(self.qpos, dtype=np.float32)
        if qpos.ndim != 2 or qpos.shape[1] <= ROOT_DIM:
            raise ValueError(f"clip {self.name!r}: qpos must be (T, 7 + ndof), got shape {qpos.shape}")
        if not (math.isfinite(self.fps) and self.fps > 0):
            raise ValueError(f"clip {self.name!r}: fps must be positive, got {self.fps}")
        object.__setattr__(self, "qpos", qpos)
        object.__setattr__(self, "fps", float(self.fps))

    @classmethod
    def stored(cls, name: str, fps: float, qpos: np.ndarray, source: str, split: str, file: str,
               missing_joints: tuple[str, ...]) -> Clip:
        """A clip read back from a corpus, whose fields were checked when it was written: built without checking
        again, which matters when a pass hands out a million clips. ``qpos`` must be C-contiguous float32."""
        clip = object.__new__(cls)
        clip.__dict__.update(name=name, fps=fps, qpos=qpos, source=source, split=split, file=file,
                             missing_joints=missing_joints)
        return clip

    @property
    def length(self) -> int:
        """Number of frames."""
        return int(self.qpos.shape[0])

    @property
    def duration_s(self) -> float:
        return self.length / self.fps

    @property
    def content_id(self) -> str:
        """A stable id from the motion itself (fps and float32 qpos bytes): the same motion always gets the same id."""
        return motion_id(self.fps, self.qpos)


def motion_id(fps: float, frames: np.ndarray) -> str:
    """The ``clip_id`` of a motion: a 16-hex-digit hash of its fps and the bytes of its stored frames.

    Args:
        fps: frames per second.
        frames: (T, W) C-contiguous float32, the rows the corpus stores (a robot's qpos, a human's joints).
    """
    digest = hashlib.blake2b(digest_size=8)
    digest.update(np.float64(fps).tobytes())
    digest.update(frames.tobytes())
    return digest.hexdigest()


def robot_clip(
    robot: RobotSpec,
    *,
    name: str,
    fps: float,
    root_pos: np.ndarray,
    root_quat_wxyz: np.ndarray,
    joints: np.ndarray,
    joint_names: list[str] | tuple[str, ...] | None = None,
    **labels: str,
) -> Clip:
    """Assemble a clip from its parts, checking and cleaning what every importer must.

    Args:
        robot: the robot the clip drives.
        root_pos: (T, 3) root position, m.
        root_quat_wxyz: (T, 4) root orientation; normalised and made sign-continuous here.
        joints: (T, k) joint angles, rad, in the order of ``joint_names`` (the robot's order when omitted); joints the
            source lacks are filled with 0 and listed in ``Clip.missing_joints``.
        labels: ``source``, ``split`` and ``file`` for the clip.

    Raises:
        ValueError: on mismatched lengths, no frames, or a non-finite value (the message names the first one).
    """
    root_pos = np.asarray(root_pos, dtype=np.float64)
    quat = np.asarray(root_quat_wxyz, dtype=np.float64)
    joints = np.asarray(joints, dtype=np.float64)
    if root_pos.ndim != 2 or root_pos.shape[1] != 3:
        raise ValueError(f"root position must be (T, 3), got shape {root_pos.shape}")
    if quat.ndim != 2 or quat.shape[1] != 4:
        raise ValueError(f"root quaternion must be (T, 4), got shape {quat.shape}")
    if joints.ndim != 2:
        raise ValueError(f"joint angles must be (T, k), got shape {joints.shape}")
    lengths = {root_pos.shape[0], quat.shape[0], joints.shape[0]}
    if len(lengths) != 1:
        raise ValueError(
            f"root position, root quaternion and joints have different frame counts "
            f"({root_pos.shape[0]}, {quat.shape[0]}, {joints.shape[0]})"
        )
    if root_pos.shape[0] == 0:
        raise ValueError("the motion has no frames")
    for what, values in (("root position", root_pos), ("root quaternion", quat), ("joint angles", joints)):
        bad = np.argwhere(~np.isfinite(values))
        if bad.size:
            frame, column = (int(v) for v in bad[0])
            raise ValueError(f"{what} is not finite ({values[frame, column]}) at frame {frame}, column {column}")
    if joint_names is None:
        variant = robot.variant_for_dof(joints.shape[1])
        joint_names = robot.joint_names if variant is None else robot.variant_joint_names(variant)
    full = robot.expand_joints(joints, joint_names)
    given = set(joint_names) | {n + "_joint" for n in joint_names}
    missing = tuple(n for n in robot.joint_names if n not in given)
    qpos = np.concatenate([root_pos, normalize_continuous(quat), full], axis=1)
    return Clip(name=name, fps=fps, qpos=qpos, missing_joints=missing, **labels)


def resample_clip(clip: Clip, fps: float) -> Clip:
    """The clip sampled at ``fps`` at times 0, 1/fps, 2/fps, ... up to its last frame (the clip itself when the rates
    agree), with its labels.

    Root position and joint angles are interpolated linearly between the two neighbouring frames, the root quaternion
    by slerp along the shorter arc (unit norm, sign-continuous), as the trackers' own converters resample (BeyondMimic
    ``csv_to_npz.py``: lerp and slerp).

    Raises:
        ValueError: when ``fps`` is not a positive number.
    """
    if not (math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be positive, got {fps}")
    frames = clip.length
    if fps == clip.fps:
        return clip
    if frames == 1:
        return dataclasses.replace(clip, fps=fps)
    before, after, share = linear_samples(frames, clip.fps, fps)
    qpos = clip.qpos.astype(np.float64)
    linear = qpos[before] * (1.0 - share[:, None]) + qpos[after] * share[:, None]
    linear[:, 3:7] = normalize_continuous(slerp(qpos[before, 3:7], qpos[after, 3:7], share))
    return dataclasses.replace(clip, fps=fps, qpos=linear)

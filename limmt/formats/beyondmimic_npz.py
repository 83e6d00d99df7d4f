"""BeyondMimic / holosoma / mjlab motion npz: ``joint_pos`` (T, 7 + ndof) MuJoCo qpos with a w,x,y,z root quaternion,
``fps``, and ``joint_names`` (the order of the joint columns; reordered here to the robot's order)."""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np

from limmt.errors import MotionFileError
from limmt.formats.base import MotionFormat, clip_from_file
from limmt.formats.clip import Clip
from limmt.robot import ROOT_DIM, RobotSpec


class BeyondMimicNpz(MotionFormat):
    name = "beyondmimic_npz"
    suffixes = (".npz",)
    description = "BeyondMimic/holosoma/mjlab npz: joint_pos = qpos (w,x,y,z), fps, joint_names"

    def sniff(self, path: Path) -> bool:
        try:
            with zipfile.ZipFile(path) as archive:
                return "joint_pos.npy" in archive.namelist()
        except (zipfile.BadZipFile, OSError):
            return False

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        if path.stat().st_size == 0:
            raise MotionFileError(path, "empty file")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (zipfile.BadZipFile, EOFError, ValueError, OSError) as error:
            raise MotionFileError(path, f"not a readable npz archive (truncated or corrupt?): {error}") from None
        for key in ("joint_pos", "fps"):
            if key not in arrays:
                raise MotionFileError(path, f"no {key!r} array; found {sorted(arrays)}")
        qpos = arrays["joint_pos"]
        if qpos.ndim != 2 or qpos.shape[1] <= ROOT_DIM:
            raise MotionFileError(path, f"joint_pos must be (T, 7 + joints), got shape {qpos.shape}")
        fps = np.asarray(arrays["fps"]).reshape(-1)
        if fps.size != 1 or not np.isfinite(fps[0]) or fps[0] <= 0:
            raise MotionFileError(path, f"fps must be one positive number, got {arrays['fps']!r}")
        names = [str(n) for n in arrays["joint_names"]] if "joint_names" in arrays else None
        if names is not None and len(names) != qpos.shape[1] - ROOT_DIM:
            raise MotionFileError(path, f"{len(names)} joint_names for {qpos.shape[1] - ROOT_DIM} joint columns")
        return [clip_from_file(path, robot, fps=float(fps[0]), root_pos=qpos[:, :3],
                           root_quat_wxyz=qpos[:, 3:7], joints=qpos[:, 7:], joint_names=names)]

    def write(self, clip: Clip, path: Path, robot: RobotSpec) -> None:
        fps = int(clip.fps) if clip.fps.is_integer() else clip.fps
        np.savez(path, fps=np.array([fps]), joint_pos=clip.qpos.astype(np.float64),
                 joint_names=np.array(robot.joint_names))

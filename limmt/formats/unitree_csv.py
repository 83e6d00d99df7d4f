"""Unitree's G1 CSV motions (the LaFAN1 G1 retargets): no header, 30 fps, one row per frame of
``root x, y, z (m), root quaternion x, y, z, w, joint angles (rad)`` in the robot's joint order."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from pydantic import Field, field_validator

from limmt.errors import LimmtError, MotionFileError
from limmt.formats.base import MotionFormat, WriteOptions, clip_from_file
from limmt.formats.clip import Clip
from limmt.quaternion import wxyz_to_xyzw, xyzw_to_wxyz
from limmt.robot.spec import ROOT_DIM, RobotSpec

FPS = 30.0


class CsvWriteOptions(WriteOptions):
    """The CSV writer's options: the file has no header to carry a rate, so every file is 30 fps."""

    fps: float | None = Field(default=None, gt=0, description="frames per second: 30, the format's only rate (clips "
                                                              "are resampled to it)")

    @field_validator("fps")
    @classmethod
    def _thirty(cls, value: float | None) -> float | None:
        if value is not None and value != FPS:
            raise ValueError(f"a Unitree CSV has no header to carry a rate and is read as {FPS:g} fps; got {value:g}")
        return value


class UnitreeCsv(MotionFormat):
    name = "unitree_csv"
    suffixes = (".csv",)
    description = "Unitree G1 CSV: root xyz, quaternion x,y,z,w, joints; 30 fps, no header"
    WriteOptions = CsvWriteOptions
    default_fps = FPS
    quaternion_order = "xyzw"

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        if path.stat().st_size == 0:
            raise MotionFileError(path, "empty file")
        try:
            rows = np.loadtxt(path, delimiter=",", dtype=np.float64, ndmin=2)
        except ValueError as error:  # numpy's text counts rows two ways and advises its `usecols`: say it ourselves
            raise MotionFileError(path, _first_bad_line(path, error)) from None
        if rows.shape[0] == 0:
            raise MotionFileError(path, "no rows")
        joints = rows.shape[1] - ROOT_DIM
        try:
            robot.variant_for_dof(joints)
        except LimmtError:
            raise MotionFileError(
                path, f"{rows.shape[1]} columns per row; expected {robot.nq} (root xyz, quaternion x,y,z,w, "
                      f"{robot.ndof} joints) or a reduced joint set"
            ) from None
        return [clip_from_file(path, robot, fps=FPS, root_pos=rows[:, :3], root_quat_wxyz=xyzw_to_wxyz(rows[:, 3:7]),
                               joints=rows[:, 7:])]

    def write(self, clip: Clip, path: Path, robot: RobotSpec, options: WriteOptions | None = None) -> None:
        """Write the clip resampled to 30 fps: one row per frame, root xyz (m), quaternion x,y,z,w, joints (rad)."""
        clip, _ = self.prepare(clip, options)
        rows = np.concatenate([clip.qpos[:, :3], wxyz_to_xyzw(clip.qpos[:, 3:7]), clip.qpos[:, 7:]], axis=1)
        # 9 significant digits round-trip every float32 exactly.
        np.savetxt(path, rows, delimiter=",", fmt="%.9g")


def _first_bad_line(path: Path, error: ValueError) -> str:
    """Where and how ``path``, which ``np.loadtxt`` refused with ``error``, stops being a table of numbers: the first
    line (1-based, as an editor shows it) with another count of values than the lines before it, or with a value that
    is no number; ``error`` itself where no line is at fault."""
    width = None
    with path.open(encoding="utf-8", errors="replace") as file:
        for number, line in enumerate(file, start=1):
            text = line.split("#", 1)[0]  # loadtxt's comments
            if not text.strip():
                continue
            values = text.split(",")
            if width is None:
                width = len(values)
            elif len(values) != width:
                return (f"line {number} has {len(values)} values where the lines before it have {width} (a truncated "
                        f"or damaged file?)")
            for column, value in enumerate(values, start=1):
                if not value.strip():
                    return f"line {number}, value {column} is empty (a truncated or damaged file?)"
                try:
                    float(value)
                except ValueError:
                    return f"line {number}, value {column}: {value.strip()!r} is not a number"
    return f"not a table of numbers: {error}"

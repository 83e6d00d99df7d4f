"""An example limmt plugin: the ``motion_json`` format, a JSON file of MuJoCo qpos rows with joint names.

A format is a ``MotionFormat`` subclass (name, suffixes, ``read``, optionally ``sniff`` and ``write``) registered
from a ``register_formats`` hook; like everything a plugin needs, it comes from ``limmt.plugin_api``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from limmt.plugin_api import Clip, MotionFileError, MotionFormat, RobotSpec, WriteOptions, clip_from_file, hookimpl


class MotionJson(MotionFormat):
    name = "motion_json"
    suffixes = (".json",)
    description = "JSON motion: fps, joint_names, qpos rows (root xyz, quaternion w,x,y,z, joints)"
    version = "0.1.0"

    def sniff(self, path: Path) -> bool:
        # Other tools write .json files too: claim only objects that have our keys.
        with path.open("rb") as f:
            head = f.read(4096)
        return b'"qpos"' in head or b'"joint_names"' in head

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        try:
            data = json.loads(path.read_text())
        except (UnicodeDecodeError, ValueError) as error:
            raise MotionFileError(path, f"not JSON: {error}") from None
        missing = [key for key in ("fps", "joint_names", "qpos") if key not in data]
        if missing:
            raise MotionFileError(path, f"missing keys {missing}")
        qpos = np.asarray(data["qpos"], dtype=np.float64)
        if qpos.ndim != 2 or qpos.shape[1] != 7 + len(data["joint_names"]):
            raise MotionFileError(path, f"qpos must be (T, 7 + {len(data['joint_names'])}), got {qpos.shape}")
        return [clip_from_file(path, robot, fps=float(data["fps"]), root_pos=qpos[:, :3],
                               root_quat_wxyz=qpos[:, 3:7], joints=qpos[:, 7:], joint_names=data["joint_names"])]

    def write(self, clip: Clip, path: Path, robot: RobotSpec, options: WriteOptions | None = None) -> None:
        clip, _ = self.prepare(clip, options)  # checked options; the clip resampled when options.fps asks
        # repr of a float32 widened to float64 round-trips it exactly.
        path.write_text(json.dumps({"fps": clip.fps, "joint_names": list(robot.joint_names),
                                    "qpos": clip.qpos.astype(np.float64).tolist()}))


@hookimpl
def register_formats(register):
    register(MotionJson())

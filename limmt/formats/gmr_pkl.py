"""GMR / TWIST2 motion pickles: a dict with ``root_pos`` (T, 3), ``root_rot`` (T, 4) x,y,z,w, ``dof_pos`` (T, ndof) in
MJCF joint order and ``fps``; ``local_body_pos`` and ``link_body_list`` (forward kinematics) are optional.

TWIST2 (``pose/utils/motion_lib_pkl.py``) reads a library of these through a YAML index, ``root_path`` and
``motions: [{file, weight, description}]``, which :meth:`GmrPkl.write_library` writes beside an export.
"""

from __future__ import annotations

import pickle
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import yaml

from limmt.formats.base import ExportEntry, MotionFormat, WriteOptions, clip_from_file
from limmt.formats.clip import Clip
from limmt.formats.pickled import load_pickle_file, read_pickled_motion
from limmt.quaternion import wxyz_to_xyzw, xyzw_to_wxyz
from limmt.robot.spec import RobotSpec

KEYS = ("root_pos", "root_rot", "dof_pos", "fps")

LIBRARY_FILE = "motions.yaml"


class GmrPkl(MotionFormat):
    name = "gmr_pkl"
    suffixes = (".pkl", ".pickle")
    description = "GMR/TWIST2 pkl: root_pos, root_rot (x,y,z,w), dof_pos, fps"
    quaternion_order = "xyzw"

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        data = read_pickled_motion(path, load_pickle_file, "GMR motion", KEYS)
        return [clip_from_file(path, robot, fps=float(data["fps"]), root_pos=data["root_pos"],
                           root_quat_wxyz=xyzw_to_wxyz(np.asarray(data["root_rot"])),
                           joints=np.asarray(data["dof_pos"]))]

    def write(self, clip: Clip, path: Path, robot: RobotSpec, options: WriteOptions | None = None) -> None:
        """Write the GMR dict at the clip's own rate by default: ``fps`` (float), ``root_pos`` (T, 3) m,
        ``root_rot`` (T, 4) x,y,z,w, ``dof_pos`` (T, ndof) rad (float64), ``local_body_pos`` (T, B, 3) float32 m, the
        bodies' positions with the root at the origin and unrotated (GMR's convention), and ``link_body_list``
        (B names: the robot's bodies in MuJoCo order, no world body)."""
        from limmt.robot import kinematics  # MuJoCo loads when a file is written, not when plugins are listed

        clip, _ = self.prepare(clip, options)
        qpos = clip.qpos.astype(np.float64)
        at_origin = qpos.copy()
        at_origin[:, :3] = 0.0
        at_origin[:, 3:7] = (1.0, 0.0, 0.0, 0.0)
        local_body_pos, _ = kinematics.body_poses(at_origin, robot)
        motion = {
            "fps": clip.fps,
            "root_pos": qpos[:, :3],
            "root_rot": wxyz_to_xyzw(qpos[:, 3:7]),
            "dof_pos": qpos[:, 7:],
            "local_body_pos": local_body_pos.astype(np.float32),
            "link_body_list": list(kinematics.body_names(robot)),
        }
        with path.open("wb") as f:
            pickle.dump(motion, f)

    def body_names(self, robot: RobotSpec, options: WriteOptions) -> list[str]:
        from limmt.robot import kinematics
        return list(kinematics.body_names(robot))

    def write_library(self, folder: Path, root: Path, entries: Sequence[ExportEntry]) -> list[str]:
        """TWIST2's motion-library YAML, ``motions.yaml``: ``root_path`` (the export folder, absolute) and one
        ``{file, weight: 1.0, description: "<clip name> (<source>)"}`` per clip (TWIST2 normalises the weights)."""
        index = {"root_path": str(root.absolute()),
                 "motions": [{"file": entry.file, "weight": 1.0, "description": f"{entry.name} ({entry.source})"}
                             for entry in entries]}
        (folder / LIBRARY_FILE).write_text(yaml.safe_dump(index, sort_keys=False, allow_unicode=True))
        return [LIBRARY_FILE]

"""GMR / TWIST2 motion pickles: a dict with ``root_pos`` (T, 3), ``root_rot`` (T, 4) x,y,z,w, ``dof_pos`` (T, ndof) in
MJCF joint order and ``fps``; ``local_body_pos`` and ``link_body_list`` (forward kinematics) are optional."""

from __future__ import annotations

import pickle
from pathlib import Path

import numpy as np

from limmt.formats.base import MotionFormat, clip_from_file
from limmt.formats.clip import Clip
from limmt.formats.pickled import read_pickled_motion
from limmt.quaternion import wxyz_to_xyzw, xyzw_to_wxyz
from limmt.robot import RobotSpec

KEYS = ("root_pos", "root_rot", "dof_pos", "fps")


def _load_pickle(path: Path) -> object:
    with path.open("rb") as f:
        return pickle.load(f)


class GmrPkl(MotionFormat):
    name = "gmr_pkl"
    suffixes = (".pkl", ".pickle")
    description = "GMR/TWIST2 pkl: root_pos, root_rot (x,y,z,w), dof_pos, fps"

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        data = read_pickled_motion(path, _load_pickle, "GMR motion", KEYS)
        return [clip_from_file(path, robot, fps=float(data["fps"]), root_pos=data["root_pos"],
                           root_quat_wxyz=xyzw_to_wxyz(np.asarray(data["root_rot"])),
                           joints=np.asarray(data["dof_pos"]))]

    def write(self, clip: Clip, path: Path, robot: RobotSpec) -> None:
        motion = {
            "fps": clip.fps,
            "root_pos": clip.qpos[:, :3].astype(np.float64),
            "root_rot": wxyz_to_xyzw(clip.qpos[:, 3:7]).astype(np.float64),
            "dof_pos": clip.qpos[:, 7:].astype(np.float64),
            "local_body_pos": None,
            "link_body_list": None,
        }
        with path.open("wb") as f:
            pickle.dump(motion, f)

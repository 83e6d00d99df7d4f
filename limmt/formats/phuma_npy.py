"""PHUMA's G1 motions: a pickled dict in an ``.npy`` file with ``root_trans`` (T, 3), ``root_ori`` (T, 4) x,y,z,w,
``dof_pos`` (T, 23 or 29) and ``fps``. The public PHUMA code retargets a 23-DoF G1 (no wrists): those clips are placed
in the 29-DoF order with the wrist joints at 0 and listed as missing."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from limmt.formats.base import MotionFormat, WriteOptions, clip_from_file
from limmt.formats.clip import Clip
from limmt.formats.pickled import load_npy_object, read_pickled_motion
from limmt.quaternion import wxyz_to_xyzw, xyzw_to_wxyz
from limmt.robot.spec import RobotSpec

REDUCED_VARIANT = "23dof"

KEYS = ("root_trans", "root_ori", "dof_pos", "fps")


class PhumaNpy(MotionFormat):
    name = "phuma_npy"
    suffixes = (".npy",)
    description = "PHUMA G1 npy: pickled dict root_trans, root_ori (x,y,z,w), dof_pos (23 or 29), fps"
    quaternion_order = "xyzw"

    def sniff(self, path: Path) -> bool:
        try:
            with path.open("rb") as f:
                major, _ = np.lib.format.read_magic(f)
                read_header = np.lib.format.read_array_header_1_0 if major == 1 else np.lib.format.read_array_header_2_0
                header = read_header(f)
        except (ValueError, OSError):
            return False
        return header[2] == np.dtype(object)

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        data = read_pickled_motion(path, load_npy_object, "PHUMA G1 motion", KEYS)
        return [clip_from_file(path, robot, fps=float(data["fps"]), root_pos=data["root_trans"],
                               root_quat_wxyz=xyzw_to_wxyz(np.asarray(data["root_ori"])),
                               joints=np.asarray(data["dof_pos"]))]

    def write(self, clip: Clip, path: Path, robot: RobotSpec, options: WriteOptions | None = None) -> None:
        """Write the dict at the clip's own rate by default: ``root_trans`` (T, 3) m, ``root_ori`` (T, 4) x,y,z,w,
        ``dof_pos`` (T, 23) rad for a clip without wrist joints (PHUMA's 23-DoF G1), else (T, 29), and ``fps``."""
        clip, _ = self.prepare(clip, options)
        reduced = robot.variant_joint_names(REDUCED_VARIANT)
        names = reduced if set(clip.missing_joints) >= set(robot.joint_names) - set(reduced) else robot.joint_names
        index = robot.joint_permutation(names)
        motion = {
            "root_trans": clip.qpos[:, :3].astype(np.float64),
            "root_ori": wxyz_to_xyzw(clip.qpos[:, 3:7]).astype(np.float64),
            "dof_pos": clip.qpos[:, 7:][:, index].astype(np.float64),
            "fps": int(clip.fps) if clip.fps.is_integer() else clip.fps,
        }
        with path.open("wb") as f:
            np.save(f, np.array(motion, dtype=object), allow_pickle=True)

"""BeyondMimic / holosoma / mjlab motion npz: ``fps``, ``joint_pos``, ``joint_vel``, ``body_pos_w``, ``body_quat_w``
(w,x,y,z), ``body_lin_vel_w``, ``body_ang_vel_w``, and (holosoma, and limmt's files) ``joint_names``, ``body_names``.

Two layouts are in use. holosoma's files hold the full MuJoCo state: ``joint_pos`` = qpos (T, 7 + ndof), ``joint_vel``
= qvel (T, 6 + ndof), and every MuJoCo body, the world body first; its loader drops the 7 and 6 root columns and
looks bodies and joints up by name. BeyondMimic and mjlab hold joints only, ``joint_pos``/``joint_vel`` (T, ndof), and
the robot's bodies; the root is the floating base body's pose.
"""

from __future__ import annotations

import zipfile
from pathlib import Path
from typing import Literal

import numpy as np
from pydantic import Field

from limmt.errors import MotionFileError
from limmt.formats.base import MotionFormat, WriteOptions, clip_from_file, npz_names
from limmt.formats.clip import Clip
from limmt.robot.spec import ROOT_DIM, RobotSpec

DEFAULT_FPS = 50.0
WORLD_BODY = "world"
REQUIRED = ("joint_pos", "fps")
"""The arrays every file of either layout holds."""


class NpzWriteOptions(WriteOptions):
    """Options of the BeyondMimic/holosoma npz writer."""

    layout: Literal["holosoma", "beyondmimic"] = Field(
        default="holosoma",
        description="holosoma: joint_pos = MuJoCo qpos (T, 7 + ndof), joint_vel = qvel (T, 6 + ndof), bodies with "
                    "MuJoCo's world body first, as holosoma's own files; beyondmimic (BeyondMimic, mjlab): joint_pos "
                    "and joint_vel (T, ndof), the robot's bodies without the world body")


class BeyondMimicNpz(MotionFormat):
    name = "beyondmimic_npz"
    suffixes = (".npz",)
    description = "BeyondMimic/holosoma/mjlab npz: joint_pos (qpos or joints), body poses (w,x,y,z), fps, names"
    WriteOptions = NpzWriteOptions
    default_fps = DEFAULT_FPS
    quaternion_order = "wxyz"

    def sniff(self, path: Path) -> bool:
        return "joint_pos" in (npz_names(path) or ())

    def missing_keys(self, path: Path) -> list[str] | None:
        names = npz_names(path)
        return None if names is None else [key for key in REQUIRED if key not in names]

    def read(self, path: Path, robot: RobotSpec) -> list[Clip]:
        """The clip of a file of either layout. A joints-only ``joint_pos`` needs ``joint_names`` and ``body_names``:
        the root is the pose of the robot's floating base body in ``body_pos_w``/``body_quat_w``, found by name
        (BeyondMimic's own files, without names, order joints and bodies as Isaac Lab does, which a reader cannot
        tell from the file)."""
        if path.stat().st_size == 0:
            raise MotionFileError(path, "empty file")
        try:
            with np.load(path, allow_pickle=False) as data:
                arrays = {key: data[key] for key in data.files}
        except (zipfile.BadZipFile, EOFError, ValueError, OSError) as error:
            raise MotionFileError(path, f"not a readable npz archive (truncated or corrupt?): {error}") from None
        for key in REQUIRED:
            if key not in arrays:
                raise MotionFileError(path, f"no {key!r} array; found {sorted(arrays)}")
        joint_pos = arrays["joint_pos"]
        fps = np.asarray(arrays["fps"]).reshape(-1)
        if fps.size != 1 or not np.isfinite(fps[0]) or fps[0] <= 0:
            raise MotionFileError(path, f"fps must be one positive number, got {arrays['fps']!r}")
        names = [str(n) for n in arrays["joint_names"]] if "joint_names" in arrays else None
        columns = joint_pos.shape[1] if joint_pos.ndim == 2 else 0
        if names is not None and columns == len(names):
            root_pos, root_quat = self._root_from_bodies(path, arrays, robot)
            joints = joint_pos
        else:
            if names is None and columns == robot.ndof:
                raise MotionFileError(path, f"joint_pos {joint_pos.shape} holds joints only, without joint_names and "
                                            f"body_names: their order (Isaac Lab's, in BeyondMimic's own files) and "
                                            f"the root body cannot be told from the file")
            if joint_pos.ndim != 2 or columns <= ROOT_DIM:
                raise MotionFileError(path, f"joint_pos must be (T, 7 + joints) or, with joint_names, (T, joints); "
                                            f"got shape {joint_pos.shape}")
            if names is not None and len(names) != columns - ROOT_DIM:
                raise MotionFileError(path, f"{len(names)} joint_names for {columns - ROOT_DIM} joint columns "
                                            f"(joint_pos {joint_pos.shape}: 7 root columns and joints, or joints only)")
            root_pos, root_quat, joints = joint_pos[:, :3], joint_pos[:, 3:7], joint_pos[:, 7:]
        return [clip_from_file(path, robot, fps=float(fps[0]), root_pos=root_pos, root_quat_wxyz=root_quat,
                               joints=joints, joint_names=names)]

    @staticmethod
    def _root_from_bodies(path: Path, arrays: dict[str, np.ndarray],
                          robot: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
        """(T, 3) position and (T, 4) w,x,y,z orientation of the robot's root body, from the body arrays."""
        missing = [key for key in ("body_names", "body_pos_w", "body_quat_w") if key not in arrays]
        if missing:
            raise MotionFileError(path, f"joint_pos holds joints only, so the root comes from the root body's pose; "
                                        f"but the file has no {', '.join(missing)}")
        bodies = [str(n) for n in arrays["body_names"]]
        if robot.root_body not in bodies:
            raise MotionFileError(path, f"no {robot.root_body!r} (the root body) among body_names {bodies}")
        pos, quat = arrays["body_pos_w"], arrays["body_quat_w"]
        if pos.ndim != 3 or pos.shape[1:] != (len(bodies), 3) or quat.shape != (*pos.shape[:2], 4):
            raise MotionFileError(path, f"body_pos_w {pos.shape} and body_quat_w {quat.shape} do not fit "
                                        f"{len(bodies)} body_names as (T, B, 3) and (T, B, 4)")
        root = bodies.index(robot.root_body)
        return pos[:, root], quat[:, root]

    def write(self, clip: Clip, path: Path, robot: RobotSpec, options: WriteOptions | None = None) -> None:
        """Write the clip resampled to 50 fps by default, float64 arrays as holosoma's files hold them.

        ``fps`` (1,) (an integer array when the rate is whole); ``joint_pos``/``joint_vel`` by ``layout`` (qpos and
        qvel, or joints only; rad, rad/s, the root in m, m/s and rad/s, its angular velocity in the root body's
        frame as MuJoCo's qvel); ``body_pos_w`` (T, B, 3) m, ``body_quat_w`` (T, B, 4) w,x,y,z, ``body_lin_vel_w`` and
        ``body_ang_vel_w`` (T, B, 3) m/s and rad/s in the world frame (central differences); ``joint_names`` (ndof,)
        and ``body_names`` (B,).

        Bodies are in MuJoCo's depth-first order (mjlab's). Isaac Lab orders an articulation's bodies breadth-first,
        so BeyondMimic's own files list them differently; ``body_names`` is written so that loaders index bodies by
        name rather than position.
        """
        from limmt.robot import kinematics  # MuJoCo loads when a file is written, not when plugins are listed

        clip, checked = self.prepare(clip, options)
        motion = kinematics.forward_kinematics(clip.qpos, clip.fps, robot)
        qpos = clip.qpos.astype(np.float64)
        arrays = {"body_pos_w": motion.body_pos, "body_quat_w": motion.body_quat,
                  "body_lin_vel_w": motion.body_lin_vel, "body_ang_vel_w": motion.body_ang_vel}
        if checked.layout == "holosoma":
            joint_pos, joint_vel = qpos, motion.qvel
            # MuJoCo's world body: at the origin, unrotated, at rest.
            world = {"body_pos_w": (0.0, 0.0, 0.0), "body_quat_w": (1.0, 0.0, 0.0, 0.0),
                     "body_lin_vel_w": (0.0, 0.0, 0.0), "body_ang_vel_w": (0.0, 0.0, 0.0)}
            arrays = {key: np.concatenate([np.broadcast_to(world[key], (clip.length, 1, len(world[key]))), value],
                                          axis=1) for key, value in arrays.items()}
        else:
            joint_pos, joint_vel = qpos[:, ROOT_DIM:], motion.qvel[:, 6:]  # qvel's root: 3 linear, 3 angular
        fps = int(clip.fps) if clip.fps.is_integer() else clip.fps
        with path.open("wb") as f:
            np.savez(f, fps=np.array([fps]), joint_pos=joint_pos, joint_vel=joint_vel, **arrays,
                     joint_names=np.array(robot.joint_names), body_names=np.array(self.body_names(robot, checked)))

    def body_names(self, robot: RobotSpec, options: WriteOptions) -> list[str]:
        from limmt.robot import kinematics
        names = list(kinematics.body_names(robot))
        return [WORLD_BODY, *names] if self.write_options(options).layout == "holosoma" else names

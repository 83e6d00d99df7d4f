"""The human-motion formats as format plugins: how ``discover`` tells them from the robot formats that share their
suffixes, and which reader in :mod:`limmt.retarget` reads each."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from limmt.formats.amass import is_amass_npz, missing_amass_arrays, read_amass
from limmt.formats.base import HumanFormat, npz_names
from limmt.formats.bvh import read_bvh
from limmt.formats.phuma_smplx import read_phuma_smplx
from limmt.human.body_model import BodyModels
from limmt.human.motion import HumanMotion


class AmassNpz(HumanFormat):
    name = "amass_npz"
    suffixes = (".npz",)
    description = "AMASS SMPL+H / SMPL-X npz: poses or root_orient + pose_body (axis-angle), trans, betas, gender"

    def sniff(self, path: Path) -> bool:
        # BeyondMimic's npz has joint_pos instead.
        return is_amass_npz(path)

    def missing_keys(self, path: Path) -> list[str] | None:
        names = npz_names(path)
        return None if names is None else missing_amass_arrays(names)

    def read_human(self, path: Path, body_models: BodyModels | None = None) -> list[HumanMotion]:
        return read_amass(path, body_models)


class Lafan1Bvh(HumanFormat):
    name = "lafan1_bvh"
    suffixes = (".bvh",)
    description = "BVH on a LaFAN1-like skeleton (LaFAN1, mixamo, Xsens names): y up, cm, Euler channels"

    def read_human(self, path: Path, body_models: BodyModels | None = None) -> list[HumanMotion]:
        return read_bvh(path)


class PhumaSmplxNpy(HumanFormat):
    name = "phuma_smplx_npy"
    suffixes = (".npy",)
    description = "PHUMA human npy: SMPL-X (T, 69) transl, global_orient, body_pose, y up, 30 fps; or (T, 73)"

    def sniff(self, path: Path) -> bool:
        """Any npy of numbers: PHUMA's G1 files (format ``phuma_npy``) are pickled dicts, so a numeric array can only
        be this format, and its reader says what is wrong with one of another shape."""
        try:
            np.load(path, mmap_mode="r", allow_pickle=False)  # maps the header only; refuses pickled objects
        except (ValueError, OSError, EOFError):
            return False
        return True

    def read_human(self, path: Path, body_models: BodyModels | None = None) -> list[HumanMotion]:
        return read_phuma_smplx(path, body_models)

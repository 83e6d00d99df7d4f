"""AMASS motion files (npz) and the official AMASS split of a folder tree.

Two layouts (research notes §3):

- SMPL+H ("SMPL+H G"): ``poses (T, 156)`` = 52 joints × axis-angle (root 0:3, 21 body joints 3:66, 30 hand joints),
  ``trans (T, 3)`` m, ``betas (16,)``, ``gender``, ``mocap_framerate``.
- SMPL-X ("SMPL-X N/G", ``*_stageii.npz``): ``mocap_frame_rate``, ``surface_model_type``, ``root_orient (T, 3)``,
  ``pose_body (T, 63)`` (and hands, jaw, eyes), or ``poses (T, 165)`` = 55 joints; ``trans``, ``betas``, ``gender``.

AMASS's world is z up already. Clips read without body models use the built-in mean-shape skeletons (SMPL's for SMPL+H,
SMPL-X's template for SMPL-X); :class:`~limmt.human.body_model.BodyModels` gives each subject's exact one.
"""

from __future__ import annotations

import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from limmt.errors import MotionFileError
from limmt.formats.base import npz_names
from limmt.human.body_model import BodyModels
from limmt.human.motion import HumanMotion
from limmt.human.skeletons import (
    SMPL,
    SMPL_ANKLES,
    SMPL_BODY_JOINTS,
    SMPL_HEAD,
    SMPLX,
    smplx_height,
    standing_height,
)
from limmt.human.smpl_pose import smpl_pose_kinematics

SOURCE = "amass"
AMASS_WORLD = np.array([1.0, 0.0, 0.0, 0.0])
"""AMASS's world is limmt's (z up, m)."""

# PHC's split of AMASS (ZhengyiLuo/PHC @2446e74 : scripts/data_process/process_amass_db.py), every other sub-dataset
# being train. Each name is the SMPL+H release's folder name and the SMPL-X release's (HDM05, MoSh, Transitions,
# SSM: download names as HumanML3D-SMPL's README pairs them with the SMPL+H folders).
SPLITS = {
    "valid": ("HumanEva", "MPI_HDM05", "HDM05", "SFU", "MPI_mosh", "MoSh"),
    "test": ("Transitions_mocap", "Transitions", "SSM_synced", "SSM"),
}
_SPLIT_OF = {name.lower(): split for split, names in SPLITS.items() for name in names}


@dataclass(frozen=True)
class AmassFile:
    """A motion file of an AMASS tree: its path, sub-dataset (e.g. ``CMU``) and split (train, valid or test)."""

    path: Path
    dataset: str
    split: str


def amass_split(dataset: str) -> str:
    """The official split (``train``, ``valid`` or ``test``) of an AMASS sub-dataset, by its folder name in either
    release (case-insensitive)."""
    return _SPLIT_OF.get(dataset.lower(), "train")


def split_of_path(path: Path) -> str:
    """The official split of a file inside an AMASS tree, from the first folder on its path that names a valid or
    test sub-dataset; "" when none does (the importer's ``--split``, train by default, then applies)."""
    return next((_SPLIT_OF[part.lower()] for part in Path(path).parts[:-1] if part.lower() in _SPLIT_OF), "")


def is_amass_npz(path: Path) -> bool:
    """Whether ``path`` is an npz archive with AMASS's motion arrays: ``trans`` and ``poses`` or ``pose_body``
    (AMASS's per-subject ``shape.npz`` files hold betas only and are not)."""
    names = npz_names(path) or set()
    return "trans" in names and bool(names & {"poses", "pose_body"})


def missing_amass_arrays(names: set[str]) -> list[str]:
    """The arrays an AMASS motion needs that an npz of arrays ``names`` lacks, each with its alternatives."""
    needs = {"trans": "trans" in names,
             "poses (or root_orient and pose_body)": "poses" in names or {"root_orient", "pose_body"} <= names,
             "mocap_framerate (or mocap_frame_rate)": bool(names & {"mocap_framerate", "mocap_frame_rate"})}
    return [need for need, met in needs.items() if not met]


def find_amass_files(root: str | Path) -> list[AmassFile]:
    """Every AMASS motion file under ``root`` (recursively, sorted), with its sub-dataset and split.

    AMASS unpacks as ``<dataset>/<subject>/<clip>.npz``, so a file's sub-dataset is the folder two above it; ``root``
    may be the AMASS folder, one sub-dataset's or one subject's. Files that are not AMASS motions are left out.
    """
    root = Path(root).resolve()
    files = []
    for path in sorted(root.rglob("*.npz")):
        if not is_amass_npz(path):
            continue
        dataset = path.parts[-3]
        files.append(AmassFile(path=path, dataset=dataset, split=amass_split(dataset)))
    return files


def read_amass(path: Path, body_models: BodyModels | None = None) -> list[HumanMotion]:
    """The clip of an AMASS SMPL+H or SMPL-X npz file, on the SMPL skeleton, in limmt's world (z up, m).

    Args:
        path: the file.
        body_models: licensed model files to compute the subject's rest joints from its betas and gender; None uses
            the built-in mean-shape skeletons.

    Returns:
        One :class:`HumanMotion` at the file's mocap rate, named after the file. Its ``height`` is the rest skeleton's
        (:func:`~limmt.human.skeletons.standing_height`) with body models, else SMPL-X's ``1.66 + 0.1·betas[0]``
        for SMPL-X clips and the SMPL mean shape's for SMPL+H clips.

    Raises:
        MotionFileError: naming the file and what is wrong with it.
    """
    arrays = _load(path)
    fps = _fps(path, arrays)
    model = _model_type(path, arrays)
    root_orient, body_pose, hand_pose = _pose(path, arrays)
    trans = arrays["trans"].astype(np.float64) if "trans" in arrays else None
    if trans is None or trans.shape != (root_orient.shape[0], 3):
        raise MotionFileError(path, f"trans must be (T, 3) for the {root_orient.shape[0]} pose frames; got "
                                    f"{None if trans is None else trans.shape}")
    frames = root_orient.shape[0]
    if frames == 0:
        raise MotionFileError(path, "the clip has no frames")
    hands = [] if hand_pose is None else [hand_pose.reshape(frames, -1)]
    pose = np.concatenate([root_orient, body_pose.reshape(frames, -1), *hands], axis=1)
    for name, values in (("poses", pose), ("trans", trans)):
        bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
        if bad.size:
            raise MotionFileError(path, f"{name} holds NaN or infinite values (first at frame {int(bad[0])})")
    betas = arrays["betas"].astype(np.float64).reshape(-1) if "betas" in arrays else np.zeros(0)
    gender = _text(arrays.get("gender", "")).lower()
    if body_models is not None:
        skeleton = body_models.skeleton(model, gender or "neutral", betas)
        height = standing_height(skeleton, SMPL_HEAD, SMPL_ANKLES)
    elif model == "smplx":
        skeleton, height = SMPLX, smplx_height(betas)
    else:
        skeleton, height = SMPL, standing_height(SMPL, SMPL_HEAD, SMPL_ANKLES)
    positions, rotations = smpl_pose_kinematics(skeleton, root_orient, body_pose, trans, AMASS_WORLD, hand_pose)
    return [HumanMotion(skeleton=skeleton, positions=positions, rotations=rotations, fps=fps, name=path.stem,
                        source=SOURCE, file=str(path), height=height, betas=betas, gender=gender,
                        split=split_of_path(path))]


_KEYS = {"poses", "root_orient", "pose_body", "trans", "betas", "gender", "mocap_framerate", "mocap_frame_rate",
         "surface_model_type"}


def _load(path: Path) -> dict[str, np.ndarray]:
    if path.stat().st_size == 0:
        raise MotionFileError(path, "empty file")
    try:
        with np.load(path, allow_pickle=False) as npz:
            # Only the arrays a clip needs: AMASS files also carry markers and labels, some as pickled objects.
            return {key: npz[key] for key in npz.files if key in _KEYS}
    except (zipfile.BadZipFile, EOFError, ValueError, OSError) as error:
        raise MotionFileError(path, f"not a readable npz archive (truncated or corrupt?): {error}") from None


def _text(value: object) -> str:
    item = np.asarray(value).reshape(-1)[0] if np.size(value) else ""
    return (item.decode() if isinstance(item, bytes) else str(item)).strip()


def _fps(path: Path, arrays: dict[str, np.ndarray]) -> float:
    key = next((k for k in ("mocap_framerate", "mocap_frame_rate") if k in arrays), None)
    if key is None:
        raise MotionFileError(path, "no mocap_framerate (SMPL+H) or mocap_frame_rate (SMPL-X): not an AMASS motion")
    rate = np.asarray(arrays[key], dtype=np.float64).reshape(-1)
    if rate.size != 1 or not np.isfinite(rate[0]) or rate[0] <= 0:
        raise MotionFileError(path, f"{key} must be one positive number, got {arrays[key]!r}")
    return float(rate[0])


def _model_type(path: Path, arrays: dict[str, np.ndarray]) -> str:
    """``smplx``, ``smplh`` or ``smpl``: the surface model the clip was fitted with."""
    if "surface_model_type" in arrays:
        stated = _text(arrays["surface_model_type"]).lower()
        for model in ("smplx", "smplh", "smpl"):
            if stated.startswith(model):
                return model
        raise MotionFileError(path, f"surface_model_type {stated!r} is none of smpl, smplh, smplx")
    if "mocap_frame_rate" in arrays or "pose_body" in arrays:
        return "smplx"
    width = arrays["poses"].shape[-1] if "poses" in arrays else 0
    return {72: "smpl", 156: "smplh", 165: "smplx"}.get(width, "smplh")


def _pose(path: Path, arrays: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """(T, 3) root orientation, (T, 21, 3) body joints and, for SMPL's 72-value poses, (T, 2, 3) hand joints."""
    body_values = 3 * (SMPL_BODY_JOINTS - 1)
    if "root_orient" in arrays and "pose_body" in arrays:
        root, body = arrays["root_orient"], arrays["pose_body"]
        if root.ndim != 2 or root.shape[1] != 3 or body.shape != (root.shape[0], body_values):
            raise MotionFileError(path, f"root_orient {root.shape} and pose_body {body.shape} must be (T, 3) and "
                                        f"(T, {body_values})")
        return root.astype(np.float64), body.reshape(-1, SMPL_BODY_JOINTS - 1, 3).astype(np.float64), None
    if "poses" not in arrays:
        raise MotionFileError(path, "no poses (or root_orient and pose_body): not an AMASS motion")
    poses = arrays["poses"]
    if poses.ndim != 2 or poses.shape[1] < 3 + body_values:
        raise MotionFileError(path, f"poses must be (T, 72), (T, 156) or (T, 165) axis-angle values; got "
                                    f"{poses.shape}")
    poses = poses.astype(np.float64)
    hands = poses[:, 66:72].reshape(-1, 2, 3) if poses.shape[1] == 72 else None
    return poses[:, :3], poses[:, 3:66].reshape(-1, SMPL_BODY_JOINTS - 1, 3), hands

"""Exact rest joints of SMPL-family subjects from licensed body-model files (``--body-model DIR``), with numpy only.

A model file (npz, or a pkl of plain numpy arrays) holds ``v_template`` (V, 3), ``shapedirs`` (V, 3, S),
``J_regressor`` (J, V) and ``kintree_table`` (2, J). A subject's rest joints are
``J_regressor @ (v_template + shapedirs[..., :B] @ betas)``, in the model's native y-up axes. The skeleton of a clip
is SMPL's tree on those joints (:func:`limmt.human.skeletons.smpl_skeleton`).

Model files are looked for in the folder under the two layouts the models ship in:
``<dir>/<type>/<gender>/model.npz`` (AMASS's, human_body_prior's) and ``<dir>[/<type>]/<TYPE>_<GENDER>.npz`` (the
smplx package's, e.g. ``models/smplx/SMPLX_NEUTRAL.npz``), ``.pkl`` as well, names in any case. Types are ``smpl``,
``smplh`` and ``smplx``; a gender without its own file falls back to ``neutral``.
"""

from __future__ import annotations

import pickle
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from limmt.errors import LimmtError
from limmt.human.motion import Skeleton
from limmt.human.skeletons import SMPL_BODY_JOINTS, SMPL_JOINTS, SMPL_PARENTS, smpl_skeleton

MODEL_TYPES = ("smpl", "smplh", "smplx")
MODEL_KEYS = ("v_template", "shapedirs", "J_regressor", "kintree_table")
SUFFIXES = (".npz", ".pkl")


@dataclass(frozen=True)
class BodyModel:
    """The parts of an SMPL-family model that fix its rest joints.

    Attributes:
        path: the file it was read from.
        v_template: (V, 3) mean-shape vertices, m, native y-up axes.
        shapedirs: (V, 3, S) vertex displacement per unit of each shape coefficient.
        J_regressor: (J, V) joints as weighted sums of vertices.
        parents: (J,) parent of each joint, -1 for the root.
    """

    path: Path
    v_template: np.ndarray
    shapedirs: np.ndarray
    J_regressor: np.ndarray
    parents: np.ndarray

    def rest_joints(self, betas: np.ndarray) -> np.ndarray:
        """(J, 3) rest joint positions (m, native y-up axes) of the subject with shape ``betas`` (B,); the model's
        first min(B, S) shape directions are used (SMPL-X's shapedirs also hold expression directions after its
        shape ones, which shape coefficients never reach)."""
        betas = np.asarray(betas, dtype=np.float64).reshape(-1)
        count = min(betas.size, self.shapedirs.shape[-1])
        vertices = self.v_template + self.shapedirs[..., :count] @ betas[:count]
        return self.J_regressor @ vertices

    def skeleton(self, betas: np.ndarray) -> Skeleton:
        """The SMPL-tree skeleton of the subject with shape ``betas``."""
        joints = self.rest_joints(betas)
        # An SMPL model's joints 22 and 23 are its palms; SMPL+H's and SMPL-X's are finger (or jaw) joints.
        body = joints if len(joints) == len(SMPL_JOINTS) else joints[:SMPL_BODY_JOINTS]
        return smpl_skeleton(body)


class _ArraysOnly(pickle.Unpickler):
    """Unpickles numpy arrays and plain containers only: model pkl files come from outside, and the chumpy or scipy
    objects of some releases cannot be rebuilt without those packages anyway."""

    _ARRAY_PARTS = {"_reconstruct", "ndarray", "dtype", "scalar"}

    def find_class(self, module: str, name: str) -> type:
        if module.split(".")[0] == "numpy" and name in self._ARRAY_PARTS:
            return super().find_class(module, name)
        raise pickle.UnpicklingError(f"it holds {module}.{name} objects; use the model's npz release (or save its "
                                     f"arrays with numpy.savez)")


def load_body_model(path: Path) -> BodyModel:
    """Read an SMPL, SMPL+H or SMPL-X model file (npz, or pkl of numpy arrays).

    Raises:
        LimmtError: naming the file and what is wrong with it.
    """
    try:
        if path.suffix.lower() == ".pkl":
            with path.open("rb") as f:
                data = _ArraysOnly(f, encoding="latin1").load()
            if not isinstance(data, dict):
                raise ValueError(f"it holds a {type(data).__name__}, not a dict of arrays")
        else:
            with np.load(path, allow_pickle=False) as npz:
                data = {key: npz[key] for key in npz.files if key in MODEL_KEYS}
    except (OSError, ValueError, EOFError, zipfile.BadZipFile, pickle.UnpicklingError) as error:
        raise LimmtError(f"body model {path}: cannot be read: {error}") from None
    missing = [key for key in MODEL_KEYS if key not in data]
    if missing:
        raise LimmtError(f"body model {path}: no {', '.join(missing)}")
    v_template = np.asarray(data["v_template"], dtype=np.float64)
    shapedirs = np.asarray(data["shapedirs"], dtype=np.float64)
    regressor = np.asarray(data["J_regressor"], dtype=np.float64)
    kintree = np.asarray(data["kintree_table"]).astype(np.int64)
    vertices = v_template.shape[0]
    if (v_template.shape != (vertices, 3) or shapedirs.shape[:2] != (vertices, 3) or shapedirs.ndim != 3
            or regressor.shape[1:] != (vertices,) or kintree.shape != (2, regressor.shape[0])):
        raise LimmtError(f"body model {path}: shapes do not fit together: v_template {v_template.shape}, shapedirs "
                         f"{shapedirs.shape}, J_regressor {regressor.shape}, kintree_table {kintree.shape}")
    # kintree_table's first row holds the parents, the root's as -1 or as 2**32 - 1 (an unsigned -1).
    parents = np.where((kintree[0] < 0) | (kintree[0] >= kintree.shape[1]), -1, kintree[0])
    body = len(SMPL_JOINTS) if len(parents) == len(SMPL_JOINTS) else SMPL_BODY_JOINTS
    if len(parents) < SMPL_BODY_JOINTS or not np.array_equal(parents[:body], SMPL_PARENTS[:body]):
        raise LimmtError(f"body model {path}: its joint tree {parents[:SMPL_BODY_JOINTS].tolist()} is not SMPL's "
                         f"{SMPL_PARENTS[:SMPL_BODY_JOINTS].tolist()}")
    return BodyModel(path=path, v_template=v_template, shapedirs=shapedirs, J_regressor=regressor, parents=parents)


class BodyModels:
    """The body-model files of one folder, each read once when first needed."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder)
        if not self.folder.is_dir():
            raise LimmtError(f"body-model folder {self.folder} does not exist")
        self._files = {p.relative_to(self.folder): p for p in self.folder.rglob("*")
                       if p.is_file() and p.suffix.lower() in SUFFIXES}
        self._loaded: dict[Path, BodyModel] = {}

    def find(self, model_type: str, gender: str) -> Path:
        """The file of ``model_type`` (``smpl``, ``smplh``, ``smplx``) and ``gender`` (``male``, ``female``,
        ``neutral``), or of the neutral model when that gender has none.

        Raises:
            LimmtError: when neither is in the folder, saying which names were looked for.
        """
        for wanted in dict.fromkeys([gender or "neutral", "neutral"]):
            found = sorted(path for rel, path in self._files.items() if _names(rel, model_type, wanted))
            if found:
                return found[0]
        raise LimmtError(f"no {model_type} model for gender {gender!r} (or neutral) in {self.folder}: looked for "
                         f"{model_type}/{gender}/model.npz and {model_type.upper()}_{gender.upper()}.npz (or .pkl)")

    def model(self, model_type: str, gender: str) -> BodyModel:
        path = self.find(model_type, gender)
        if path not in self._loaded:
            self._loaded[path] = load_body_model(path)
        return self._loaded[path]

    def skeleton(self, model_type: str, gender: str, betas: np.ndarray) -> Skeleton:
        """The subject's exact rest skeleton: the model of its type and gender, shaped by ``betas``."""
        return self.model(model_type, gender).skeleton(betas)


def _names(relative: Path, model_type: str, gender: str) -> bool:
    """Whether a file at ``relative`` (inside the folder) is the model of that type and gender."""
    parts = [p.lower() for p in relative.parts]
    stem = relative.stem.lower()
    nested = len(parts) >= 3 and parts[-3:-1] == [model_type, gender] and stem == "model"
    return nested or stem == f"{model_type}_{gender}"

"""PHUMA's human motions: SMPL-X parameters in an ``.npy`` float array, y up, 30 fps (research notes §2.1).

``(T, 69)`` = ``transl`` (3, m), ``global_orient`` (3), ``body_pose`` (63 = 21 joints × axis-angle), or PHUMA's
preprocessed chunks ``(T, 73)``: the same 69 and four foot-contact scores (left toe, left heel, right toe, right
heel), which are not read. The world is y up (PHUMA's code maps it to z up by x←z, y←x, z←y, the turn
``Y_UP_TO_Z_UP``); the files hold no shape, so the subject is SMPL-X's neutral template.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from limmt.errors import MotionFileError
from limmt.human.body_model import BodyModels
from limmt.human.motion import HumanMotion
from limmt.human.skeletons import (
    SMPL_ANKLES,
    SMPL_BODY_JOINTS,
    SMPL_HEAD,
    SMPLX,
    Y_UP_TO_Z_UP,
    smplx_height,
    standing_height,
)
from limmt.human.smpl_pose import smpl_pose_kinematics

SOURCE = "phuma"
FPS = 30.0
COLUMNS = 69
"""transl 3 + global_orient 3 + body_pose 63."""
CONTACT_COLUMNS = 4


def read_phuma_smplx(path: Path, body_models: BodyModels | None = None) -> list[HumanMotion]:
    """The clip of a PHUMA human-motion file, on the SMPL skeleton, in limmt's world (z up, m).

    Args:
        path: a ``(T, 69)`` or ``(T, 73)`` float ``.npy`` file.
        body_models: licensed model files; the neutral SMPL-X model then gives the rest joints, else the built-in
            SMPL-X template skeleton. Height is the rest skeleton's with body models, else 1.66 m (SMPL-X's rule at
            zero shape).

    Raises:
        MotionFileError: naming the file and what is wrong with it.
    """
    try:
        data = np.load(path, allow_pickle=False)
    except ValueError as error:
        reason = ("it holds a pickled object, not a float array (PHUMA's G1 retargets are pickled dicts: format "
                  "phuma_npy)") if "allow_pickle" in str(error) else f"not a readable npy file: {error}"
        raise MotionFileError(path, reason) from None
    except (OSError, EOFError) as error:
        raise MotionFileError(path, f"not a readable npy file: {error}") from None
    if not isinstance(data, np.ndarray):
        raise MotionFileError(path, "an npz archive, not an npy array")
    widths = (COLUMNS, COLUMNS + CONTACT_COLUMNS)
    if data.ndim != 2 or data.shape[1] not in widths or not np.issubdtype(data.dtype, np.floating):
        raise MotionFileError(path, f"a PHUMA SMPL-X motion is a float (T, 69) or (T, 73) array; this is "
                                    f"{data.dtype} {data.shape}")
    if data.shape[0] == 0:
        raise MotionFileError(path, "the clip has no frames")
    params = data[:, :COLUMNS].astype(np.float64)
    bad = np.flatnonzero(~np.isfinite(params).all(axis=1))
    if bad.size:
        raise MotionFileError(path, f"NaN or infinite values (first at frame {int(bad[0])})")
    betas = np.zeros(0)
    if body_models is not None:
        skeleton = body_models.skeleton("smplx", "neutral", betas)
        height = standing_height(skeleton, SMPL_HEAD, SMPL_ANKLES)
    else:
        skeleton, height = SMPLX, smplx_height(betas)
    body_pose = params[:, 6:].reshape(-1, SMPL_BODY_JOINTS - 1, 3)
    positions, rotations = smpl_pose_kinematics(skeleton, params[:, 3:6], body_pose, params[:, :3], Y_UP_TO_Z_UP)
    return [HumanMotion(skeleton=skeleton, positions=positions, rotations=rotations, fps=FPS, name=path.stem,
                        source=SOURCE, file=str(path), height=height, betas=betas, gender="neutral")]

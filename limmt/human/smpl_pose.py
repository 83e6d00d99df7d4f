"""SMPL-family pose parameters (axis-angle per joint, a translation) to global joint positions and orientations.

SMPL rotates the body about its pelvis joint and translates it by ``transl``: in the file's world, the pelvis is at
``transl + J_pelvis`` (J_pelvis the rest pelvis in the model's native coordinates, added unrotated), and a joint's
global rotation is the product of ``root_orient`` and the local rotations down the chain, all in native y-up body
axes. limmt's skeletons hold the same bones in z-up axes (``Y_UP_TO_Z_UP``, C below), so each local rotation q is
re-expressed as C q C⁻¹ and the root's as W q C⁻¹, W the turn from the file's world axes to limmt's (identity for
AMASS, which is z-up already; C for PHUMA's y-up files). A resulting global orientation is then the native one times
C⁻¹: the identity for a subject in the T-pose facing +x.
"""

from __future__ import annotations

import numpy as np

from limmt.human.fk import forward_kinematics
from limmt.human.motion import Skeleton
from limmt.human.skeletons import SMPL_BODY_JOINTS, Y_UP_TO_Z_UP
from limmt.quaternion import conjugate, from_rotation_vector, multiply, rotate


def smpl_pose_kinematics(skeleton: Skeleton, root_orient: np.ndarray, body_pose: np.ndarray, transl: np.ndarray,
                         world: np.ndarray, hand_pose: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions and orientations of SMPL-family pose parameters, in limmt's axes.

    Args:
        skeleton: an SMPL-tree skeleton (24 joints, z-up offsets; its root offset is the rest pelvis).
        root_orient: (T, 3) axis-angle of the pelvis, rad, native body axes to the file's world.
        body_pose: (T, 21, 3) axis-angle of joints 1–21 relative to their parents, rad.
        transl: (T, 3) the model's translation in the file's world, m.
        world: (4,) w,x,y,z rotation from the file's world axes to limmt's.
        hand_pose: (T, 2, 3) axis-angle of SMPL's two hand joints; None holds them at rest (SMPL+H's and SMPL-X's
            fingers are not part of the skeleton).

    Returns:
        positions (T, 24, 3) m and rotations (T, 24, 4) w,x,y,z, global, z up.
    """
    frames = root_orient.shape[0]
    to_native = conjugate(Y_UP_TO_Z_UP)
    local = np.zeros((frames, len(skeleton.joints), 4))
    local[..., 0] = 1.0
    local[:, 0] = multiply(multiply(world, from_rotation_vector(root_orient)), to_native)
    turned = slice(1, SMPL_BODY_JOINTS + (0 if hand_pose is None else hand_pose.shape[1]))
    pose = body_pose if hand_pose is None else np.concatenate([body_pose, hand_pose], axis=1)
    local[:, turned] = multiply(multiply(Y_UP_TO_Z_UP, from_rotation_vector(pose)), to_native)
    pelvis = rotate(world, transl + rotate(to_native, skeleton.offsets[0]))
    return forward_kinematics(skeleton, local, pelvis)

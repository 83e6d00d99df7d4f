"""Forward kinematics of a human skeleton: local joint rotations and the root's position to every joint's global
position and orientation, vectorised over frames (the loop runs over joints only)."""

from __future__ import annotations

import numpy as np

from limmt.human.motion import Skeleton
from limmt.quaternion import conjugate, from_rotation_vector, multiply, rotate


def forward_kinematics(skeleton: Skeleton, local_rotations: np.ndarray, root_position: np.ndarray,
                       offsets: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Global joint positions and orientations.

    A joint's global orientation is its parent's times its local rotation; its position is its parent's plus its
    offset turned by the parent's global orientation. The root's local rotation is its global one.

    Args:
        skeleton: the tree and its rest offsets (J, 3), m, each in its parent's rest frame.
        local_rotations: (T, J, 3) axis-angle vectors (rad) or (T, J, 4) unit quaternions w,x,y,z, each joint's
            rotation relative to its parent (the root's relative to the world), in the skeleton's axes.
        root_position: (T, 3) the root joint's world position, m.
        offsets: (J, 3) or (T, J, 3) to use instead of the skeleton's (BVH joints with position channels move
            their offsets per frame); the root's row is not used.

    Returns:
        positions (T, J, 3) in m and rotations (T, J, 4) unit quaternions w,x,y,z, both global.
    """
    local = np.asarray(local_rotations, dtype=np.float64)
    if local.shape[-1] == 3:
        local = from_rotation_vector(local)
    frames, count = local.shape[:2]
    if count != len(skeleton.joints) or local.shape[-1] != 4:
        raise ValueError(f"local rotations {local_rotations.shape} do not fit the {len(skeleton.joints)} joints of "
                         f"skeleton {skeleton.name!r} as (T, J, 3) or (T, J, 4)")
    offsets = np.broadcast_to(skeleton.offsets if offsets is None else offsets, (frames, count, 3))
    positions = np.empty((frames, count, 3))
    rotations = np.empty((frames, count, 4))
    positions[:, 0] = root_position
    rotations[:, 0] = local[:, 0]
    for j in range(1, count):
        parent = skeleton.parents[j]
        rotations[:, j] = multiply(rotations[:, parent], local[:, j])
        positions[:, j] = positions[:, parent] + rotate(rotations[:, parent], offsets[:, j])
    return positions, rotations


def to_local(skeleton: Skeleton, global_rotations: np.ndarray) -> np.ndarray:
    """(T, J, 4) local rotations (each relative to its parent; the root's its global one) of global orientations
    (T, J, 4) w,x,y,z: the inverse of :func:`forward_kinematics`'s rotation chain."""
    local = np.array(global_rotations, dtype=np.float64)
    parents = skeleton.parents[1:]
    local[:, 1:] = multiply(conjugate(global_rotations[:, parents]), global_rotations[:, 1:])
    return local


def rest_positions(skeleton: Skeleton) -> np.ndarray:
    """(J, 3) joint positions at the rest pose (every local rotation the identity), m, the root at its rest
    position."""
    rest = np.empty((len(skeleton.joints), 3))
    rest[0] = skeleton.offsets[0]
    for j in range(1, len(skeleton.joints)):
        rest[j] = rest[skeleton.parents[j]] + skeleton.offsets[j]
    return rest

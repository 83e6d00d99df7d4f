"""Human motion as the retargeter reads it: a named skeleton and, per frame, each joint's global position and
orientation in limmt's world frame (z up, metres, x forward at the rest pose)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Skeleton:
    """A kinematic tree of named joints.

    Attributes:
        name: the skeleton's name, which picks the mapping table (``robots/<robot>/retarget/<name>.yaml``), e.g.
            ``smpl`` or ``lafan1``.
        joints: joint names; a parent comes before its children.
        parents: (J,) index of each joint's parent, -1 for the root.
        offsets: (J, 3) rest offset of each joint from its parent, metres, in the world frame (z up); the root's is
            its rest position. The rest pose (every local rotation the identity) stands upright facing +x, as the
            robot's zero pose does: the retargeter measures orientations from it.
    """

    name: str
    joints: tuple[str, ...]
    parents: np.ndarray
    offsets: np.ndarray

    def index(self, joint: str) -> int:
        return self.joints.index(joint)


@dataclass
class HumanMotion:
    """One clip of human motion.

    Attributes:
        skeleton: the joints the arrays follow.
        positions: (T, J, 3) global joint positions, metres, z up.
        rotations: (T, J, 4) global joint orientations, unit quaternions w,x,y,z, z up.
        fps: frames per second.
        name: the clip's name (the file stem, or ``<file>#<index>`` for files with several clips).
        source: the dataset label, e.g. ``amass``.
        file: the path it was read from.
        height: the subject's standing height, metres (for scaling to the robot); None when unknown.
        betas: (B,) shape coefficients of SMPL-family subjects, else empty.
        gender: ``male``, ``female``, ``neutral`` or ``""``.
        split: the split the source assigns (AMASS's official one by sub-dataset), or ``""`` when it assigns none.
    """

    skeleton: Skeleton
    positions: np.ndarray
    rotations: np.ndarray
    fps: float
    name: str
    source: str = ""
    file: str = ""
    height: float | None = None
    betas: np.ndarray = field(default_factory=lambda: np.zeros(0))
    gender: str = ""
    split: str = ""

    @property
    def length(self) -> int:
        return self.positions.shape[0]

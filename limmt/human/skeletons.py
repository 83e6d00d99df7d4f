"""The built-in human skeletons, as data: SMPL (AMASS SMPL+H), SMPL-X (AMASS SMPL-X, PHUMA) and LaFAN1.

Every skeleton is in limmt's world axes: z up, x forward, y to the subject's left, metres. Its rest pose (every local
rotation the identity) is a T-pose facing +x, so a joint's global rotation is its turn away from that pose.

The SMPL family's own ("native") axes are y up, z forward, x left. :data:`Y_UP_TO_Z_UP` turns them into limmt's:
``(x, y, z)_limmt = (z, x, y)_native``, the same permutation ProtoMotions and PHUMA use (a proper rotation, 120°
about (1, 1, 1)). BVH files (LaFAN1) are y up as well and are turned the same way.
"""

from __future__ import annotations

import numpy as np

from limmt.human.fk import rest_positions
from limmt.human.motion import Skeleton
from limmt.quaternion import rotate

Y_UP_TO_Z_UP = np.array([0.5, 0.5, 0.5, 0.5])
"""w,x,y,z rotation from y-up axes (x left, y up, z forward) to limmt's z-up axes (x forward, y left, z up)."""

HEIGHT_MARGIN = 0.165
"""Head top above the head joint plus ankle joint above the sole, m, added to a rest skeleton's head-to-ankle span to
estimate standing height. Set so that the SMPL-X template's rest joints (below) give 1.66 m, the template height
that SMPL-X's ``1.66 + 0.1·betas[0]`` rule starts from; other skeletons get the same margin, an approximation."""

SMPLX_BASE_HEIGHT, SMPLX_HEIGHT_PER_BETA0 = 1.66, 0.1
"""SMPL-X's rule of thumb: standing height ≈ 1.66 m + 0.1 m per unit of the first shape coefficient."""

SMPL_JOINTS = (
    "pelvis", "left_hip", "right_hip", "spine1", "left_knee", "right_knee", "spine2", "left_ankle", "right_ankle",
    "spine3", "left_foot", "right_foot", "neck", "left_collar", "right_collar", "head", "left_shoulder",
    "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist", "left_hand", "right_hand",
)
SMPL_PARENTS = np.array([-1, 0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 12, 13, 14, 16, 17, 18, 19, 20, 21])
SMPL_BODY_JOINTS = 22
"""SMPL+H and SMPL-X share SMPL's first 22 joints; SMPL's two hand joints (22, 23) are their palms' stand-ins."""
SMPL_HEAD = "head"
SMPL_ANKLES = ("left_ankle", "right_ankle")

# SMPL neutral mean shape, bone offsets in limmt's axes (m), from NVlabs/ProtoMotions @0c4d665 :
# protomotions/data/assets/mjcf/smpl_humanoid.xml (bodies renamed from PHC's Pelvis, L_Hip, ..., Torso, Spine, Chest,
# L_Thorax, ... to SMPL's joint names). The root row is the pelvis's rest position in the model's coordinates (the
# file's raw pelvis position (-0.0018, -0.2233, 0.0282), y up, turned to z up).
_SMPL_OFFSETS = np.array([
    [0.0282, -0.0018, -0.2233],    # pelvis
    [-0.0068, 0.0695, -0.0914],    # left_hip
    [-0.0043, -0.0677, -0.0905],   # right_hip
    [-0.0267, -0.0025, 0.1090],    # spine1
    [-0.0045, 0.0343, -0.3752],    # left_knee
    [-0.0089, -0.0383, -0.3826],   # right_knee
    [0.0011, 0.0055, 0.1352],      # spine2
    [-0.0437, -0.0136, -0.3980],   # left_ankle
    [-0.0423, 0.0158, -0.3984],    # right_ankle
    [0.0254, 0.0015, 0.0529],      # spine3
    [0.1193, 0.0264, -0.0558],     # left_foot
    [0.1233, -0.0254, -0.0481],    # right_foot
    [-0.0429, -0.0028, 0.2139],    # neck
    [-0.0341, 0.0788, 0.1217],     # left_collar
    [-0.0386, -0.0818, 0.1188],    # right_collar
    [0.0513, 0.0052, 0.0650],      # head
    [-0.0089, 0.0910, 0.0305],     # left_shoulder
    [-0.0091, -0.0960, 0.0326],    # right_shoulder
    [-0.0275, 0.2596, -0.0128],    # left_elbow
    [-0.0214, -0.2537, -0.0133],   # right_elbow
    [-0.0012, 0.2492, 0.0090],     # left_wrist
    [-0.0056, -0.2553, 0.0078],    # right_wrist
    [-0.0149, 0.0840, -0.0082],    # left_hand
    [-0.0103, -0.0846, -0.0061],   # right_hand
])

SMPL = Skeleton(name="smpl", joints=SMPL_JOINTS, parents=SMPL_PARENTS, offsets=_SMPL_OFFSETS)
"""SMPL's 24 joints with the neutral mean shape's rest offsets; the skeleton of AMASS SMPL+H clips read without a
body model (AMASS fits gendered SMPL+H models with 16 betas, so joints are off by up to a few cm)."""

# SMPL-X template rest joints (J_regressor @ v_template, native y-up axes, m), the 22 body joints, from
# kimodo/web/src/rigs.js SMPLX_REST_WORLD as vendored in public code (4 decimals; the model's gender is not stated
# there, kimodo drives the neutral model). SMPL-X has no palm joint: the hands take the SMPL mean shape's
# wrist-to-hand offsets.
_SMPLX_REST_NATIVE = np.array([
    [0.0031, -0.3514, 0.0120],     # pelvis
    [0.0613, -0.4442, -0.0140],    # left_hip
    [-0.0601, -0.4553, -0.0092],   # right_hip
    [0.0004, -0.2415, -0.0156],    # spine1
    [0.1160, -0.8229, -0.0234],    # left_knee
    [-0.1044, -0.8177, -0.0260],   # right_knee
    [0.0098, -0.1097, -0.0215],    # spine2
    [0.0726, -1.2260, -0.0552],    # left_ankle
    [-0.0889, -1.2284, -0.0462],   # right_ankle
    [-0.0015, -0.0574, 0.0069],    # spine3
    [0.1198, -1.2840, 0.0630],     # left_foot
    [-0.1277, -1.2868, 0.0728],    # right_foot
    [-0.0137, 0.1077, -0.0247],    # neck
    [0.0448, 0.0275, -0.0003],     # left_collar
    [-0.0492, 0.0269, -0.0065],    # right_collar
    [0.0111, 0.2682, -0.0040],     # head
    [0.1641, 0.0852, -0.0158],     # left_shoulder
    [-0.1518, 0.0804, -0.0191],    # right_shoulder
    [0.4182, 0.0131, -0.0582],     # left_elbow
    [-0.4229, 0.0439, -0.0456],    # right_elbow
    [0.6702, 0.0363, -0.0607],     # left_wrist
    [-0.6722, 0.0394, -0.0609],    # right_wrist
])


def smpl_skeleton(rest_joints_native: np.ndarray, name: str = "smpl") -> Skeleton:
    """The SMPL-tree skeleton of a body model's rest joints.

    Args:
        rest_joints_native: (22, 3) or (24, 3) rest joint positions in the model's native y-up axes, m, in SMPL's
            joint order (SMPL+H's and SMPL-X's first 22 joints are SMPL's). With 22, the hands get the SMPL mean
            shape's wrist-to-hand offsets.
        name: the skeleton's name; SMPL-family bodies share joint names and tree, so one mapping table (``smpl``)
            serves them all.
    """
    joints = np.asarray(rest_joints_native, dtype=np.float64)
    if joints.shape not in ((SMPL_BODY_JOINTS, 3), (len(SMPL_JOINTS), 3)):
        raise ValueError(f"rest joints must be (22, 3) or (24, 3), got {joints.shape}")
    rest = rotate(Y_UP_TO_Z_UP, joints)
    offsets = np.empty((len(SMPL_JOINTS), 3))
    offsets[0] = rest[0]
    offsets[1:len(rest)] = rest[1:] - rest[SMPL_PARENTS[1:len(rest)]]
    offsets[len(rest):] = _SMPL_OFFSETS[len(rest):]
    return Skeleton(name=name, joints=SMPL_JOINTS, parents=SMPL_PARENTS.copy(), offsets=offsets)


SMPLX = smpl_skeleton(_SMPLX_REST_NATIVE)
"""SMPL's 24 joints on the SMPL-X template (its pelvis sits 13 cm lower in the model's coordinates than SMPL's, which
matters because a clip's ``transl`` is relative to it); the skeleton of SMPL-X clips (AMASS SMPL-X, PHUMA) read
without a body model. Named ``smpl``: same joints, same mapping table."""

LAFAN1_JOINTS = (
    "Hips", "LeftUpLeg", "LeftLeg", "LeftFoot", "LeftToe", "RightUpLeg", "RightLeg", "RightFoot", "RightToe",
    "Spine", "Spine1", "Spine2", "Neck", "Head", "LeftShoulder", "LeftArm", "LeftForeArm", "LeftHand",
    "RightShoulder", "RightArm", "RightForeArm", "RightHand",
)
LAFAN1_PARENTS = np.array([-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 12, 11, 14, 15, 16, 11, 18, 19, 20])
LAFAN1_HEAD = "Head"
LAFAN1_ANKLES = ("LeftFoot", "RightFoot")

# LaFAN1's bone offsets in its BVH files (cm, y up), from a public LaFAN1 loader (lafan1_skeleton_offset; the same
# numbers as in the research notes, §4). In the files every bone but the hips' and the spine-top's branches lies
# along its parent joint's local +x, so the BVH's zero pose is no standing pose at all; the skeleton below stands the
# same bones up as a T-pose (the BVH reader re-expresses each file's rotations against it, see limmt.formats.bvh).
# The hips' frame in the files has +x up the spine, +z to the left (LeftUpLeg is at +10.5 cm z) and so +y forward;
# the spine-top's (Spine2) the same. Rows: (x, y, z) in that frame, cm.
_LAFAN1_HIPS_FRAME_CM = {
    "LeftUpLeg": (0.103458, 1.857834, 10.548502), "RightUpLeg": (0.103456, 1.857835, -10.548497),
    "Spine": (6.901966, -2.603724, 0.000006),
    "LeftShoulder": (19.745913, -1.480379, 6.000116), "RightShoulder": (19.746098, -1.480396, -6.000068),
}
_LAFAN1_LENGTHS_CM = {
    "LeftLeg": 43.500008, "LeftFoot": 42.372200, "LeftToe": 17.300005,
    "RightLeg": 43.500038, "RightFoot": 42.372269, "RightToe": 17.299995,
    "Spine1": 12.588104, "Spine2": 12.343198, "Neck": 25.832897, "Head": 11.766611,
    "LeftArm": 11.284129, "LeftForeArm": 33.000038, "LeftHand": 25.200012,
    "RightArm": 11.284148, "RightForeArm": 33.000088, "RightHand": 25.199785,
}
FOOT_PITCH = np.arctan2(0.0558, np.hypot(0.1193, 0.0264))
"""Rest pitch (rad, toes down) of the ankle-to-toe bone of a skeleton that has no standing rest pose of its own:
the SMPL mean shape's (left_foot's offset above), whose template stands with flat feet, about 24.5°."""


def _lafan1_offsets() -> np.ndarray:
    down, up = np.array([0.0, 0.0, -1.0]), np.array([0.0, 0.0, 1.0])
    left = np.array([0.0, 1.0, 0.0])
    toe = np.array([np.cos(FOOT_PITCH), 0.0, -np.sin(FOOT_PITCH)])
    direction = {"Leg": down, "Foot": down, "Toe": toe, "Spine1": up, "Spine2": up, "Neck": up, "Head": up,
                 "Arm": left, "ForeArm": left, "Hand": left}
    offsets = np.zeros((len(LAFAN1_JOINTS), 3))
    for j, name in enumerate(LAFAN1_JOINTS):
        if name in _LAFAN1_HIPS_FRAME_CM:
            up_cm, forward_cm, left_cm = _LAFAN1_HIPS_FRAME_CM[name]
            offsets[j] = np.array([forward_cm, left_cm, up_cm]) / 100.0
        elif name in _LAFAN1_LENGTHS_CM:
            side = name.removeprefix("Left").removeprefix("Right")
            mirror = np.array([1.0, -1.0, 1.0]) if name.startswith("Right") else 1.0
            offsets[j] = direction[side] * mirror * _LAFAN1_LENGTHS_CM[name] / 100.0
    return offsets


LAFAN1 = Skeleton(name="lafan1", joints=LAFAN1_JOINTS, parents=LAFAN1_PARENTS, offsets=_lafan1_offsets())
"""LaFAN1's 22 joints, standing as a T-pose facing +x: legs straight down, spine and head straight up, arms out
sideways, feet pitched down by :data:`FOOT_PITCH`; bone lengths and the hips' and shoulders' branch offsets are the
files'. The root (Hips) rests at the origin, as in the files."""


def standing_height(skeleton: Skeleton, head: str, ankles: tuple[str, str]) -> float:
    """Standing height (m) estimated from a skeleton's rest pose: its head joint's height above the mean of its two
    ankle joints, plus :data:`HEIGHT_MARGIN`."""
    rest = rest_positions(skeleton)
    ankle = np.mean([rest[skeleton.index(a), 2] for a in ankles])
    return float(rest[skeleton.index(head), 2] - ankle + HEIGHT_MARGIN)


def smplx_height(betas: np.ndarray) -> float:
    """Standing height (m) of an SMPL-X subject by SMPL-X's rule: 1.66 m + 0.1 m · betas[0]."""
    first = float(np.asarray(betas).reshape(-1)[0]) if np.size(betas) else 0.0
    return SMPLX_BASE_HEIGHT + SMPLX_HEIGHT_PER_BETA0 * first

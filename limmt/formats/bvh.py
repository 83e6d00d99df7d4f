"""BVH motion files (LaFAN1, and others on a similar skeleton) on limmt's LaFAN1 skeleton, standing as a T-pose.

A BVH file is y up, in centimetres (LaFAN1: 30 fps, 6 channels on the root, 3 rotation channels elsewhere). Each
joint's rotation channels are intrinsic Euler angles in degrees, in the order the file's ``CHANNELS`` line lists
them (``Zrotation Yrotation Xrotation``: R = Rz·Ry·Rx); position channels replace the joint's ``OFFSET`` (as
LaFAN1's reference reader does), and ``End Site`` blocks are not joints. Reading turns the file to z up and metres
and runs the file's own tree through forward kinematics, so positions do not depend on the mapping below.

Joints are matched by name: a namespace prefix (``mixamorig:``) is dropped and :data:`JOINT_ALIASES` renames
(``LeftToeBase`` → ``LeftToe``, Xsens's names); every LaFAN1 joint must be found, hanging from its LaFAN1 parent
(joints between them, e.g. CMU's ``LHipJoint``, are allowed).

The rest pose. A BVH's zero pose is whatever its author chose: LaFAN1's lays every bone along its parent's local +x,
which stands nothing up. So each file's joints are given rest frames A (rotations) that turn its bones onto the
directions of :data:`~limmt.human.skeletons.LAFAN1`'s T-pose: a joint with one child by the smallest turn from its
parent's rest frame, a joint with several children (hips, upper spine) by the rotation that best fits all of them
(Kabsch). The motion's skeleton then has the file's bone lengths in that T-pose (offset = A_parent · bone), and its
global rotations are the file's times A⁻¹: the identity in the T-pose facing +x, as for SMPL. Positions are the
file's whatever A is.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from limmt.errors import MotionFileError
from limmt.human.fk import forward_kinematics, rest_positions
from limmt.human.motion import HumanMotion, Skeleton
from limmt.human.skeletons import LAFAN1, LAFAN1_ANKLES, LAFAN1_HEAD, Y_UP_TO_Z_UP, standing_height
from limmt.quaternion import between, conjugate, from_euler, from_matrix, multiply, rotate

SOURCE = "lafan1"
CENTIMETRES = 0.01
"""Metres per BVH unit (LaFAN1's and most BVH files' unit is the centimetre)."""

JOINT_ALIASES: Mapping[str, str] = {
    # LaFAN1 as holosoma's converted files and mixamo name the toes
    "LeftToeBase": "LeftToe", "RightToeBase": "RightToe",
    # Xsens MVN
    "Pelvis": "Hips", "L5": "Spine", "L3": "Spine1", "T8": "Spine2",
    "LeftUpperLeg": "LeftUpLeg", "LeftLowerLeg": "LeftLeg", "RightUpperLeg": "RightUpLeg", "RightLowerLeg": "RightLeg",
    "LeftUpperArm": "LeftArm", "RightUpperArm": "RightArm",
}
"""File joint name (after dropping a ``prefix:``) → LaFAN1 joint name, for names other than LaFAN1's own."""

_AXIS = {"x": 0, "y": 1, "z": 2}


@dataclass(frozen=True)
class BvhJoint:
    """One joint of a BVH hierarchy: ``offset`` in file units and axes, ``channels`` as the file names them."""

    name: str
    parent: int
    offset: tuple[float, float, float]
    channels: tuple[str, ...]


@dataclass(frozen=True)
class Bvh:
    """A parsed BVH file: its joints (parents first), seconds per frame and (T, C) channel values in file order."""

    joints: tuple[BvhJoint, ...]
    frame_time: float
    values: np.ndarray


def parse_bvh(path: Path) -> Bvh:
    """Parse a BVH file's hierarchy and motion (the motion as one numpy array, not line by line).

    Raises:
        MotionFileError: naming the file and what is wrong: a malformed hierarchy, a frame count that does not fit
            the values, no frames, non-numeric or non-finite values.
    """
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as error:
        raise MotionFileError(path, f"cannot be read as text: {error}") from None
    hierarchy, motion = _split_sections(path, text)
    joints = _parse_hierarchy(path, hierarchy)
    frames = re.search(r"Frames:\s*(\S+)", motion)
    frame_time = re.search(r"Frame Time:\s*(\S+)[^\n]*\n?", motion)
    if frames is None or frame_time is None:
        raise MotionFileError(path, "the MOTION section has no 'Frames:' or 'Frame Time:' line")
    try:
        count, seconds = int(frames.group(1)), float(frame_time.group(1))
        values = np.array(motion[frame_time.end():].split(), dtype=np.float64)
    except ValueError as error:
        raise MotionFileError(path, f"non-numeric motion data: {error}") from None
    if count == 0 or values.size == 0:
        raise MotionFileError(path, "the clip has no frames")
    if not np.isfinite(seconds) or seconds <= 0:
        raise MotionFileError(path, f"Frame Time must be a positive number of seconds, got {frame_time.group(1)}")
    channels = sum(len(j.channels) for j in joints)
    if values.size != count * channels:
        raise MotionFileError(path, f"'Frames: {count}' with {channels} channels needs {count * channels} values; "
                                    f"the file has {values.size}")
    values = values.reshape(count, channels)
    bad = np.flatnonzero(~np.isfinite(values).all(axis=1))
    if bad.size:
        raise MotionFileError(path, f"NaN or infinite values in the motion (first at frame {int(bad[0])})")
    return Bvh(joints=joints, frame_time=seconds, values=values)


def read_bvh(path: Path, aliases: Mapping[str, str] = JOINT_ALIASES, unit: float = CENTIMETRES,
             source: str = SOURCE) -> list[HumanMotion]:
    """The clip of a BVH file on limmt's LaFAN1 skeleton (see the module notes), in limmt's world (z up, m).

    Args:
        path: the file.
        aliases: file joint names → LaFAN1 joint names, beyond LaFAN1's own.
        unit: metres per file unit.
        source: the dataset label of the clip.

    Returns:
        One :class:`HumanMotion` at the file's rate (1 / Frame Time, rounded to a whole number when within 0.1 %),
        its height estimated from the rest skeleton (:func:`~limmt.human.skeletons.standing_height`).

    Raises:
        MotionFileError: naming the file and what is wrong, e.g. each LaFAN1 joint it lacks.
    """
    bvh = parse_bvh(path)
    tree = Skeleton(name=path.stem, joints=tuple(j.name for j in bvh.joints),
                    parents=np.array([j.parent for j in bvh.joints]),
                    offsets=rotate(Y_UP_TO_Z_UP, np.array([j.offset for j in bvh.joints])) * unit)
    index = _match_joints(path, bvh, aliases)
    local, offsets = _local_motion(bvh, tree, unit)
    positions, rotations = forward_kinematics(tree, local, offsets[:, 0], offsets)
    zero_pose = rest_positions(tree)[index]
    rest = _rest_frames(zero_pose)
    parents = LAFAN1.parents
    skeleton_offsets = np.empty_like(zero_pose)
    skeleton_offsets[0] = zero_pose[0]
    skeleton_offsets[1:] = rotate(rest[parents[1:]], zero_pose[1:] - zero_pose[parents[1:]])
    skeleton = Skeleton(name=LAFAN1.name, joints=LAFAN1.joints, parents=parents.copy(), offsets=skeleton_offsets)
    fps = 1.0 / bvh.frame_time
    if abs(fps - round(fps)) < 1e-3 * fps:
        fps = float(round(fps))
    return [HumanMotion(skeleton=skeleton, positions=positions[:, index],
                        rotations=multiply(rotations[:, index], conjugate(rest)), fps=fps, name=path.stem,
                        source=source, file=str(path), height=standing_height(skeleton, LAFAN1_HEAD, LAFAN1_ANKLES))]


def _split_sections(path: Path, text: str) -> tuple[str, str]:
    parts = re.split(r"^\s*MOTION\s*$", text, maxsplit=1, flags=re.MULTILINE)
    if len(parts) != 2 or not parts[0].lstrip().startswith("HIERARCHY"):
        raise MotionFileError(path, "not a BVH file: no HIERARCHY section followed by a MOTION section")
    return parts[0].lstrip().removeprefix("HIERARCHY"), parts[1]


def _parse_hierarchy(path: Path, text: str) -> tuple[BvhJoint, ...]:
    tokens = text.split()
    names: list[str] = []
    parents: list[int] = []
    offsets: dict[int, tuple[float, float, float]] = {}
    channels: dict[int, tuple[str, ...]] = {}
    open_blocks: list[int] = []  # joint indices; -1 for an End Site
    pending: int | None = None
    i = 0
    try:
        while i < len(tokens):
            token = tokens[i]
            if token in ("ROOT", "JOINT"):
                if token == "ROOT" and names:
                    raise ValueError(f"a second ROOT, {tokens[i + 1]}")
                if token == "JOINT" and not open_blocks:
                    raise ValueError(f"JOINT {tokens[i + 1]} outside the ROOT")
                pending = len(names)
                parents.append(next((b for b in reversed(open_blocks) if b >= 0), -1))
                names.append(tokens[i + 1])
                i += 2
            elif token == "End":
                pending, i = -1, i + 2  # "End Site"
            elif token == "{":
                if pending is None:
                    raise ValueError("a '{' that opens no joint")
                open_blocks.append(pending)
                pending, i = None, i + 1
            elif token == "}":
                open_blocks.pop()
                i += 1
            elif token == "OFFSET":
                if open_blocks[-1] >= 0:
                    offsets[open_blocks[-1]] = (float(tokens[i + 1]), float(tokens[i + 2]), float(tokens[i + 3]))
                i += 4
            elif token == "CHANNELS":
                count = int(tokens[i + 1])
                channels[open_blocks[-1]] = tuple(tokens[i + 2:i + 2 + count])
                i += 2 + count
            else:
                raise ValueError(f"unexpected {token!r}")
    except (ValueError, IndexError) as error:
        raise MotionFileError(path, f"malformed HIERARCHY: {error}") from None
    if not names or open_blocks:
        raise MotionFileError(path, "malformed HIERARCHY: no ROOT joint, or unbalanced braces")
    joints = []
    for j, name in enumerate(names):
        kinds = [c.lower() for c in channels.get(j, ())]
        rotations = sorted(c for c in kinds if c.endswith("rotation"))
        positions = sorted(c for c in kinds if c.endswith("position"))
        if (rotations not in ([], ["xrotation", "yrotation", "zrotation"])
                or positions not in ([], ["xposition", "yposition", "zposition"])
                or len(rotations) + len(positions) != len(kinds)):
            raise MotionFileError(path, f"joint {name!r}: channels {list(channels.get(j, ()))} are not 3 rotations "
                                        f"and 0 or 3 positions")
        joints.append(BvhJoint(name=name, parent=parents[j], offset=offsets.get(j, (0.0, 0.0, 0.0)),
                               channels=channels.get(j, ())))
    return tuple(joints)


def _match_joints(path: Path, bvh: Bvh, aliases: Mapping[str, str]) -> np.ndarray:
    """(22,) the file joint of each LaFAN1 joint."""
    found: dict[str, int] = {}
    for j, joint in enumerate(bvh.joints):
        bare = joint.name.rsplit(":", 1)[-1]
        name = aliases.get(bare, bare)
        if name in found:
            raise MotionFileError(path, f"joints {bvh.joints[found[name]].name!r} and {joint.name!r} both map to "
                                        f"LaFAN1's {name!r}")
        found[name] = j
    missing = [name for name in LAFAN1.joints if name not in found]
    if missing:
        raise MotionFileError(path, f"no joint {', '.join(map(repr, missing))} of the LaFAN1 skeleton (names are "
                                    f"matched after dropping a 'prefix:' and through the aliases {dict(aliases)}); "
                                    f"the file's joints: {', '.join(j.name for j in bvh.joints)}")
    index = np.array([found[name] for name in LAFAN1.joints])
    mapped = {int(f): c for c, f in enumerate(index)}
    for child, parent in enumerate(LAFAN1.parents[1:], start=1):
        ancestor = bvh.joints[index[child]].parent
        while ancestor >= 0 and ancestor not in mapped:
            ancestor = bvh.joints[ancestor].parent
        if ancestor < 0 or mapped[ancestor] != parent:
            above = "nothing" if ancestor < 0 else repr(LAFAN1.joints[mapped[ancestor]])
            raise MotionFileError(path, f"joint {bvh.joints[index[child]].name!r} ({LAFAN1.joints[child]}) hangs "
                                        f"from {above}, not from {LAFAN1.joints[parent]!r}")
    return index


def _local_motion(bvh: Bvh, tree: Skeleton, unit: float) -> tuple[np.ndarray, np.ndarray]:
    """(T, J, 4) local rotations and (T, J, 3) offsets (the root's: its position) per frame, z up, m."""
    frames = bvh.values.shape[0]
    local = np.zeros((frames, len(bvh.joints), 4))
    local[..., 0] = 1.0
    offsets = np.repeat(tree.offsets[None], frames, axis=0)
    by_order: dict[str, tuple[list[int], list[list[int]]]] = {}
    start = 0
    for j, joint in enumerate(bvh.joints):
        kinds = [c.lower() for c in joint.channels]
        columns = {kind: start + k for k, kind in enumerate(kinds)}
        start += len(kinds)
        rotation = [kind[0] for kind in kinds if kind.endswith("rotation")]
        if rotation:
            joints, cols = by_order.setdefault("".join(rotation), ([], []))
            joints.append(j)
            cols.append([columns[f"{axis}rotation"] for axis in rotation])
        if any(kind.endswith("position") for kind in kinds):
            xyz = bvh.values[:, [columns[f"{axis}position"] for axis in "xyz"]]
            offsets[:, j] = rotate(Y_UP_TO_Z_UP, xyz) * unit
    to_native = conjugate(Y_UP_TO_Z_UP)
    for order, (joints, cols) in by_order.items():
        quats = from_euler(np.radians(bvh.values[:, cols]), order)  # (T, joints of this order, 4)
        local[:, joints] = multiply(multiply(Y_UP_TO_Z_UP, quats), to_native)
    return local, offsets


def _rest_frames(zero_pose: np.ndarray) -> np.ndarray:
    """(22, 4) rest frame A of each LaFAN1 joint: the rotation that turns the file's bones at its zero pose (the
    LaFAN1 joints' positions there, (22, 3), z up) onto LaFAN1's T-pose directions (see the module notes)."""
    children = [np.flatnonzero(LAFAN1.parents == j) for j in range(len(LAFAN1.joints))]
    rest = np.tile([1.0, 0.0, 0.0, 0.0], (len(LAFAN1.joints), 1))
    for j, kids in enumerate(children):
        above = rest[LAFAN1.parents[j]] if j > 0 else rest[0]
        bones = zero_pose[kids] - zero_pose[j]
        lengths = np.linalg.norm(bones, axis=-1)
        if len(kids) == 0 or np.any(lengths < 1e-9):
            rest[j] = above
        elif len(kids) == 1:
            rest[j] = multiply(between(rotate(above, bones[0]), LAFAN1.offsets[kids[0]]), above)
        else:
            rest[j] = _best_rotation(bones / lengths[:, None], LAFAN1.offsets[kids])
    return rest


def _best_rotation(source: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(4,) the rotation R minimising Σ |R·sᵢ − tᵢ/|tᵢ||² over unit directions ``source`` (K, 3) (Kabsch)."""
    target = target / np.linalg.norm(target, axis=-1, keepdims=True)
    u, _, vt = np.linalg.svd(source.T @ target)
    sign = np.sign(np.linalg.det(vt.T @ u.T))
    return from_matrix(vt.T @ np.diag([1.0, 1.0, sign]) @ u.T)

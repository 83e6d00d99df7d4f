"""Mirroring robot motion in the world x–z plane (y → −y), as the paper doubles AMASS with its mirrored copy.

The reflection ``M = diag(1, −1, 1)`` maps a body frame with rotation ``R`` at ``p`` to ``M R M`` at ``M p``. On a
qpos row that is:

- root position ``(x, y, z)`` → ``(x, −y, z)``;
- root quaternion ``(w, x, y, z)`` → ``(w, −x, y, −z)`` (``M R M`` is the rotation about ``−M n`` by the same angle);
- each joint takes the angle of its left/right partner (``left_*`` ↔ ``right_*``; a centre joint is its own
  partner), negated where the reflection reverses the rotation: a hinge about axis ``a`` becomes a hinge about ``−M a``
  turning the same way, so the angle is kept when the partner's axis is ``−M a`` (pitch axes, y) and negated when it
  is ``M a`` (roll and yaw axes, x and z).

This holds only for a model whose kinematics are mirror-symmetric: each body's frame relative to its parent, each
joint's anchor and axis the mirror image of its partner's. :func:`asymmetries` measures that on the MuJoCo model;
:func:`mirror_map` derives the permutation and signs from the joint names and axes and refuses a model that departs
from its mirror image by more than :data:`POSITION_TOLERANCE` / :data:`ANGLE_TOLERANCE`. On limmt's G1 (and on
Unitree's ``g1_29dof.xml``, whose kinematics it copies) the only departure is the shoulders: the left shoulder-pitch
link sits 0.10022 m left of the torso, the right one 0.10021 m right (10 µm, tolerated: a mirrored clip's arm
bodies land 10 µm from the reflection of their partners). Joint ranges are mirror images (the
roll ranges of each side are the other's negated), so a mirrored clip stays within the joint limits. The collision
primitives are fitted to each side's meshes separately and differ by a few mm (at most 8 mm, the hip-roll capsules),
so self-collision depths of a clip and its mirror differ slightly; the sole spheres are exact mirror images.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import mujoco
import numpy as np

from limmt.errors import LimmtError
from limmt.robot.model import load_mujoco
from limmt.robot.spec import ROOT_DIM, RobotSpec

REFLECTION = np.diag([1.0, -1.0, 1.0])
"""The mirror, y → −y, as a 3×3 matrix."""
ROOT_SIGN = np.array([1.0, -1.0, 1.0, 1.0, -1.0, 1.0, -1.0])
"""What the mirror multiplies the 7 root columns of qpos by: position x, y, z, quaternion w, x, y, z."""
POSITION_TOLERANCE = 1e-4
"""Largest departure from mirror symmetry of a body frame or joint anchor that :func:`mirror_map` accepts, m (a
tenth of a millimetre: below what a mirrored clip's bodies may be off their mirror images)."""
ANGLE_TOLERANCE = 1e-4
"""Largest departure from mirror symmetry of a body rotation, joint axis or joint limit that :func:`mirror_map`
accepts, rad."""


@dataclass(frozen=True)
class Asymmetry:
    """One way a model departs from its mirror image.

    Attributes:
        part: the body or joint, e.g. ``left_shoulder_pitch_link``; the pair is it and :func:`mirror_name` of it.
        kind: ``frame position`` (m), ``frame rotation`` (rad), ``joint anchor`` (m), ``joint axis`` (rad) or
            ``joint range`` (rad).
        size: how far the part's mirror image is from its partner, in the unit of ``kind``.
    """

    part: str
    kind: str
    size: float

    @property
    def unit(self) -> str:
        return "m" if self.kind in ("frame position", "joint anchor") else "rad"

    @property
    def tolerated(self) -> bool:
        """Whether it is small enough for :func:`mirror_map`."""
        return self.size <= (POSITION_TOLERANCE if self.unit == "m" else ANGLE_TOLERANCE)

    def __str__(self) -> str:
        partner = mirror_name(self.part)
        pair = self.part if partner == self.part else f"{self.part} vs {partner}"
        return f"{pair}: {self.kind} off its mirror image by {self.size:.3g} {self.unit}"


@dataclass(frozen=True)
class MirrorMap:
    """How a robot's qpos maps under the mirror (see the module docstring).

    Attributes:
        joint_names: the robot's ndof joints in qpos order.
        source: (ndof,) int64: joint ``i`` of a mirrored row takes the angle of joint ``source[i]``, its partner.
        sign: (ndof,) float64, +1 where the angle is kept (pitch), −1 where it is negated (roll, yaw).
        asymmetries: the model's departures from mirror symmetry, all within tolerance, largest first.
    """

    joint_names: tuple[str, ...]
    source: np.ndarray
    sign: np.ndarray
    asymmetries: tuple[Asymmetry, ...]

    def apply(self, qpos: np.ndarray) -> np.ndarray:
        """The mirror image of ``qpos`` (..., 7 + ndof) (root position m, root quaternion w,x,y,z, joint angles
        rad), in its dtype. Negation and a permutation only, so mirroring twice gives back the same bits."""
        qpos = np.asarray(qpos)
        if qpos.shape[-1] != ROOT_DIM + self.source.size:
            raise LimmtError(f"qpos rows must have {ROOT_DIM + self.source.size} columns (7 root + "
                             f"{self.source.size} joints) to be mirrored, got shape {qpos.shape}")
        mirrored = np.empty_like(qpos)
        mirrored[..., :ROOT_DIM] = qpos[..., :ROOT_DIM] * ROOT_SIGN.astype(qpos.dtype)
        mirrored[..., ROOT_DIM:] = qpos[..., ROOT_DIM + self.source] * self.sign.astype(qpos.dtype)
        return mirrored


def mirror_name(name: str) -> str:
    """The name of a body or joint's mirror partner: ``left_*`` ↔ ``right_*``; any other name is its own."""
    for this, other in (("left_", "right_"), ("right_", "left_")):
        if name.startswith(this):
            return other + name[len(this):]
    return name


def _partner(model: mujoco.MjModel, kind: mujoco.mjtObj, index: int) -> int:
    name = mujoco.mj_id2name(model, kind, index)
    partner = mujoco.mj_name2id(model, kind, mirror_name(name))
    if partner < 0:
        raise LimmtError(f"{name} has no mirror partner {mirror_name(name)!r} in the model")
    return partner


def _mirror_quat(quat: np.ndarray) -> np.ndarray:
    """(..., 4) the w,x,y,z rotation ``M R M`` of the w,x,y,z rotation ``R``."""
    return quat * ROOT_SIGN[3:]


def _rotation_angle(a: np.ndarray, b: np.ndarray) -> float:
    """The angle between two unit w,x,y,z rotations, rad."""
    return float(2.0 * np.arccos(min(1.0, abs(float(a @ b)) / (np.linalg.norm(a) * np.linalg.norm(b)))))


def _joint_sign(model: mujoco.MjModel, joint: int, partner: int) -> tuple[float, float]:
    """The sign the mirror gives ``joint``'s angle on ``partner`` (see the module docstring), and the angle between
    ``partner``'s axis and the nearer of ±(mirrored axis), rad."""
    cosine = float(REFLECTION @ model.jnt_axis[joint] @ model.jnt_axis[partner])
    return (1.0 if cosine < 0 else -1.0), float(np.arccos(min(1.0, abs(cosine))))


def asymmetries(model: mujoco.MjModel) -> list[Asymmetry]:
    """Every departure of a free-floating model of hinge joints from its mirror image larger than 1e-9, largest
    first (relative to its tolerance): body frames relative to their parents, joint anchors, axes and ranges, each
    against its partner's (:func:`mirror_name`); a left/right pair is listed once, under its left member.

    Raises:
        LimmtError: a body or joint without a partner, a partner on another branch of the tree, or a model whose
            first joint is not a free joint or whose others are not hinges.
    """
    free, hinge = mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_HINGE
    if model.njnt == 0 or model.jnt_type[0] != free or any(model.jnt_type[1:] != hinge):
        raise LimmtError("mirroring handles a free-floating root followed by hinge joints only")
    body, joint = mujoco.mjtObj.mjOBJ_BODY, mujoco.mjtObj.mjOBJ_JOINT
    found = []
    root = int(model.jnt_bodyid[0])
    for b in range(1, model.nbody):
        name = model.body(b).name
        if b == root or mirror_name(name) < name:
            continue  # the root is placed by the free joint (the root columns' mirror); a pair is checked once
        p = _partner(model, body, b)
        parent, partner_parent = int(model.body_parentid[b]), int(model.body_parentid[p])
        if _partner(model, body, parent) != partner_parent:
            raise LimmtError(f"{name} and its mirror partner {model.body(p).name} hang from bodies that are not "
                             f"mirror partners ({model.body(parent).name}, {model.body(partner_parent).name})")
        found += [Asymmetry(name, "frame position",
                            float(np.abs(REFLECTION @ model.body_pos[b] - model.body_pos[p]).max())),
                  Asymmetry(name, "frame rotation", _rotation_angle(_mirror_quat(model.body_quat[b]),
                                                                    model.body_quat[p]))]
    for j in range(1, model.njnt):
        name = model.joint(j).name
        if mirror_name(name) < name:
            continue
        p = _partner(model, joint, j)
        if int(model.jnt_bodyid[p]) != _partner(model, body, int(model.jnt_bodyid[j])):
            raise LimmtError(f"joint {name} and its mirror partner {model.joint(p).name} move bodies that are not "
                             f"mirror partners")
        sign, axis_error = _joint_sign(model, j, p)
        mirrored_range = np.sort(sign * model.jnt_range[j])
        found += [Asymmetry(name, "joint anchor",
                            float(np.abs(REFLECTION @ model.jnt_pos[j] - model.jnt_pos[p]).max())),
                  Asymmetry(name, "joint axis", axis_error),
                  Asymmetry(name, "joint range", float(np.abs(mirrored_range - model.jnt_range[p]).max()))]
    found = [a for a in found if a.size > 1e-9]
    scale = {"m": POSITION_TOLERANCE, "rad": ANGLE_TOLERANCE}
    return sorted(found, key=lambda a: a.size / scale[a.unit], reverse=True)


def mirror_map_of(model: mujoco.MjModel, joint_names: tuple[str, ...]) -> MirrorMap:
    """The :class:`MirrorMap` of a free-floating MuJoCo model of hinge joints, whose hinges are ``joint_names`` in
    qpos order.

    Raises:
        LimmtError: the model's joints are not ``joint_names``, or it is not mirror-symmetric within tolerance
            (the message lists what is off, and by how much).
    """
    hinges = tuple(model.joint(j).name for j in range(1, model.njnt))
    if hinges != tuple(joint_names):
        raise LimmtError(f"the model's joints {hinges} are not the robot's {tuple(joint_names)}")
    found = asymmetries(model)
    too_large = [str(a) for a in found if not a.tolerated]
    if too_large:
        raise LimmtError(f"the model is not mirror-symmetric in the x-z plane, so a mirrored clip would not be the "
                         f"mirror image of the motion: {'; '.join(too_large)} (tolerance {POSITION_TOLERANCE:g} m, "
                         f"{ANGLE_TOLERANCE:g} rad)")
    joint = mujoco.mjtObj.mjOBJ_JOINT
    # qpos column 7 + i is the hinge joint i + 1 (joint 0 is the free joint).
    source = np.array([_partner(model, joint, i + 1) - 1 for i in range(len(hinges))], dtype=np.int64)
    sign = np.array([_joint_sign(model, i + 1, int(source[i]) + 1)[0] for i in range(len(hinges))])
    for array in (source, sign):
        array.setflags(write=False)  # the map of a robot is made once and shared
    return MirrorMap(joint_names=hinges, source=source, sign=sign, asymmetries=tuple(found))


@functools.cache
def _robot_mirror_map(robot: str, joint_names: tuple[str, ...]) -> MirrorMap:
    return mirror_map_of(load_mujoco(robot, scene=False), joint_names)


def mirror_map(robot: RobotSpec) -> MirrorMap:
    """The :class:`MirrorMap` of a robot that ships with limmt, from its MuJoCo model (made once per robot).

    Raises:
        LimmtError: as :func:`mirror_map_of`.
    """
    return _robot_mirror_map(robot.name, robot.joint_names)


def mirror_qpos(qpos: np.ndarray, robot: RobotSpec) -> np.ndarray:
    """The mirror image in the world x–z plane of a (T, 7 + ndof) qpos track of ``robot`` (root position m, root
    quaternion w,x,y,z, joint angles rad in the robot's order), (T, 7 + ndof) in the same dtype: left and right
    swapped, roll and yaw angles negated, the root reflected. Its own inverse, bit for bit."""
    return mirror_map(robot).apply(qpos)

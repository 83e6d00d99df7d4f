"""Mapping tables: which human joints the robot's bodies follow, and the IK targets they make.

A table (``robots/<robot>/retarget/<skeleton>.yaml``) lists position targets as a chain from the root: a body's
target is its ``start`` body's target plus the human bone from ``start``'s joint to its joint, scaled to the robot's
bone between the two bodies (lengths measured on the clip and on the robot at its zero pose). Matching bone by bone
keeps the targets reachable: limbs keep their directions and take the robot's lengths, so hands do not pull the arms
straight. The shoulders are placed by the robot's own torso (``scale: robot``): the robot's offset from the pelvis
to each shoulder, turned as the human torso turns. A human's shoulders, scaled, sit closer together than the G1's
(by 3.9 cm a side for LaFAN1's skeleton, 2.5 cm for the AMASS sample's body at rest), and arms chained from them
hang inside the robot's chest. The G1's hip-roll motors also stand out further than a person's hips do, so the
shipped tables set the shoulders a ``clearance`` of 2 cm further out still: arms hanging and swinging at the sides
then pass the hips instead of brushing them (on scripted LaFAN1 motion 34 % of frames brushed them without it, 0.1 %
with it, for 2 mm more key-body error). The root's target is the human root scaled by the leg ratio (robot over human
hip-to-ankle length along the chain), which sets the robot's stride and height from the subject's; a leg scaled by
that same ratio throughout (``scale: leg``) puts the ankle target at the scaled human ankle, so a planted foot stays
planted.

Orientation targets are built from joint positions, not from the skeleton's joint frames: a frame's first axis
points from one joint to another (e.g. pelvis ``z`` from the pelvis up the spine), its second is the component of
another such vector orthogonal to it (``y`` from the right hip to the left), and the third completes a right-handed
frame. The same construction on the skeleton's rest pose (upright, facing +x, like the robot's zero pose) gives the
rest frame, so a target is the human's rotation away from rest applied to the robot's body at its zero pose; no
table holds per-dataset quaternion offsets.
"""

from __future__ import annotations

import functools
from importlib import resources
from typing import Literal

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, model_validator

from limmt.errors import LimmtError, UnknownChoiceError

Axis = Literal["x", "y", "z"]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


class PositionTarget(_Strict):
    """The robot ``body`` follows the human ``joint``, chained from the target of ``start``."""

    body: str
    joint: str
    start: str = Field(description="the body whose target this one is chained from (listed earlier)")
    weight: float = Field(gt=0, description="IK weight of the position task, per m²")
    scale: Literal["bone", "leg", "robot"] = Field(
        "bone", description="bone: the robot's over the human's length of this bone; leg: the leg ratio, as the "
                            "root's. A leg scaled by the leg ratio throughout keeps a planted human foot planted. "
                            "robot: not the human bone but the robot's own offset from start to body, turned as "
                            "the orientation target of `frame` turns")
    frame: str | None = Field(None, description="with scale: robot, the body whose orientation target turns the "
                                                "offset (e.g. the torso for the shoulders)")
    clearance: tuple[float, float, float] = Field(
        (0.0, 0.0, 0.0), description="with scale: robot, m added to the robot's offset, in the axes of `frame` at "
                                     "its zero pose: moves the target, and the limb chained from it, off the body")

    @model_validator(mode="after")
    def _frame_with_robot_scale(self) -> PositionTarget:
        if (self.scale == "robot") != (self.frame is not None):
            raise ValueError(f"position target {self.body!r}: give `frame` exactly when scale is 'robot'")
        if self.scale != "robot" and any(self.clearance):
            raise ValueError(f"position target {self.body!r}: `clearance` needs scale 'robot'")
        return self


class OrientationTarget(_Strict):
    """The robot ``body`` turns as the frame built from human joint positions turns away from its rest pose."""

    body: str
    axes: dict[Axis, tuple[str, str]] = Field(
        description="two axes, each from a joint to a joint: the first is kept exactly, the second made orthogonal")
    weight: float = Field(gt=0, description="IK weight of the orientation task, per rad²")

    @model_validator(mode="after")
    def _two_axes(self) -> OrientationTarget:
        if len(self.axes) != 2:
            raise ValueError(f"orientation of {self.body!r}: give exactly two axes, got {list(self.axes)}")
        return self


class MappingTable(_Strict):
    """How one human skeleton drives one robot."""

    skeleton: str
    root_body: str
    root_joint: str
    legs: tuple[tuple[str, str], tuple[str, str]] = Field(
        description="human (hip, ankle) joints of each leg; the leg ratio scales the root's target")
    positions: tuple[PositionTarget, ...]
    orientations: tuple[OrientationTarget, ...]
    posture_weight: float = Field(1e-3, ge=0, description="weight pulling joints towards the zero pose, per rad²")
    damping: float = Field(1e-3, ge=0, description="weight of joint motion per solver step, per rad²: smooths "
                                                    "joints the targets leave free (wrists, shoulder yaw)")

    @model_validator(mode="after")
    def _chained(self) -> MappingTable:
        seen = {self.root_body}
        oriented = [o.body for o in self.orientations]
        for target in self.positions:
            if target.start not in seen:
                raise ValueError(f"position target {target.body!r} starts from {target.start!r}, which is not the "
                                 f"root or a body listed before it")
            if target.frame is not None and target.frame not in oriented:
                raise ValueError(f"position target {target.body!r} turns with {target.frame!r}, which has no "
                                 f"orientation target; choose one of {oriented}")
            seen.add(target.body)
        return self

    @property
    def joints(self) -> set[str]:
        """Every human joint the table reads."""
        names = {self.root_joint, *(t.joint for t in self.positions), *(j for leg in self.legs for j in leg)}
        return names | {j for o in self.orientations for pair in o.axes.values() for j in pair}

    def joint_of(self, body: str) -> str:
        return self.root_joint if body == self.root_body else next(t.joint for t in self.positions if t.body == body)


@functools.cache
def load_mapping(robot: str, skeleton: str) -> MappingTable:
    """The mapping table ``robots/<robot>/retarget/<skeleton>.yaml`` that ships with limmt."""
    folder = resources.files("limmt.robots") / robot / "retarget"
    names = sorted(p.name.removesuffix(".yaml") for p in folder.iterdir() if p.name.endswith(".yaml"))
    if skeleton not in names:
        raise UnknownChoiceError(f"{robot} mapping table for skeleton", skeleton, names)
    try:
        return MappingTable.model_validate(yaml.safe_load((folder / f"{skeleton}.yaml").read_text()))
    except ValueError as error:
        raise LimmtError(f"robots/{robot}/retarget/{skeleton}.yaml: {error}") from None


# ------------------------------------------------------------------------------------------------ geometry


def _normalize(v: np.ndarray) -> np.ndarray:
    norm = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.where(norm > 1e-9, norm, 1.0)


def frames_from_axes(first: np.ndarray, second: np.ndarray, names: tuple[str, str]) -> np.ndarray:
    """(..., 3, 3) rotation matrices whose axis ``names[0]`` points along ``first`` and axis ``names[1]`` along
    the part of ``second`` orthogonal to it (both (..., 3)); columns are the frame's x, y, z axes."""
    a = _normalize(first)
    b = _normalize(second - np.sum(second * a, axis=-1, keepdims=True) * a)
    order = "xyz"
    i, j = order.index(names[0]), order.index(names[1])
    k = 3 - i - j
    c = np.cross(a, b) if (j - i) % 3 == 1 else np.cross(b, a)  # keeps the frame right-handed
    frame = np.empty((*a.shape[:-1], 3, 3))
    frame[..., :, i], frame[..., :, j], frame[..., :, k] = a, b, c
    return frame


def human_frames(positions: np.ndarray, joints: dict[str, int], target: OrientationTarget) -> np.ndarray:
    """(..., 3, 3) the frame ``target`` builds from joint ``positions`` (..., J, 3)."""
    (first_axis, (a0, a1)), (second_axis, (b0, b1)) = target.axes.items()
    first = positions[..., joints[a1], :] - positions[..., joints[a0], :]
    second = positions[..., joints[b1], :] - positions[..., joints[b0], :]
    return frames_from_axes(first, second, (first_axis, second_axis))


def bone_lengths(positions: np.ndarray, joints: dict[str, int], pairs: list[tuple[str, str]]) -> np.ndarray:
    """(len(pairs),) the median over frames of each joint pair's distance in ``positions`` (T, J, 3): a clip's
    own bone lengths, whatever skeleton or body shape it was made with."""
    return np.array([np.median(np.linalg.norm(positions[:, joints[b]] - positions[:, joints[a]], axis=-1))
                     for a, b in pairs])

"""Robot specs: joint order, position ranges, velocity and effort limits, read from ``robots/<name>/robot.yaml``.

The spec is data the code reads, so a second robot is a second folder, not new code. Joint order is MuJoCo qpos
order: a robot qpos row is ``[root x, y, z (m), root quaternion w, x, y, z, joint angles (rad) in this order]``.
"""

from __future__ import annotations

import functools
from importlib import resources
from pathlib import Path

import numpy as np
import yaml
from pydantic import BaseModel, ConfigDict, Field, model_validator

from limmt.errors import LimmtError, UnknownChoiceError

ROOT_DIM = 7
"""Columns of a qpos row before the joints: root position (3, metres) and root quaternion (4, w,x,y,z)."""


class JointSpec(BaseModel):
    """One actuated hinge joint."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    lower: float = Field(description="Lower position limit, rad.")
    upper: float = Field(description="Upper position limit, rad.")
    velocity_limit: float = Field(gt=0, description="Maximum joint speed, rad/s.")
    effort_limit: float = Field(gt=0, description="Maximum joint torque, N·m.")


class VariantSpec(BaseModel):
    """A reduced joint set, defined by the joints it leaves out of the full order."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    without: tuple[str, ...]


class FootSpec(BaseModel):
    """A foot: the body that carries it and the geoms whose lowest points are its sole."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    body: str
    sole_geoms: tuple[str, ...]


class RobotSpec(BaseModel):
    """A floating-base robot with hinge joints."""

    model_config = ConfigDict(extra="forbid", frozen=True)

    name: str
    description: str
    root_body: str
    mjcf: str = Field(description="MuJoCo model of the robot alone, relative to the robot's folder.")
    scene: str = Field(description="MuJoCo scene: the robot on a floor, relative to the robot's folder.")
    feet: dict[str, FootSpec]
    key_bodies: tuple[str, ...]
    joints: tuple[JointSpec, ...]
    variants: dict[str, VariantSpec] = {}

    @model_validator(mode="after")
    def _check(self) -> RobotSpec:
        names = [j.name for j in self.joints]
        if len(set(names)) != len(names):
            raise ValueError(f"robot {self.name!r} lists a joint twice")
        for variant, spec in self.variants.items():
            unknown = sorted(set(spec.without) - set(names))
            if unknown:
                raise ValueError(f"variant {variant!r} leaves out unknown joints {unknown}")
        return self

    @property
    def folder(self) -> Path:
        """The folder of the robot's description files."""
        return Path(str(resources.files("limmt.robots") / self.name))

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Joint names in qpos order."""
        return tuple(j.name for j in self.joints)

    @property
    def ndof(self) -> int:
        return len(self.joints)

    @property
    def nq(self) -> int:
        """Width of a qpos row: 7 root columns plus one per joint."""
        return ROOT_DIM + self.ndof

    @property
    def position_limits(self) -> np.ndarray:
        """(ndof, 2) lower and upper joint limits, rad."""
        return np.array([[j.lower, j.upper] for j in self.joints])

    @property
    def velocity_limits(self) -> np.ndarray:
        """(ndof,) joint speed limits, rad/s."""
        return np.array([j.velocity_limit for j in self.joints])

    def variant_joint_names(self, variant: str) -> tuple[str, ...]:
        """Joint names of a reduced variant (e.g. ``"23dof"``), in the full order with the left-out joints removed."""
        if variant not in self.variants:
            raise UnknownChoiceError(f"{self.name} variant", variant, self.variants)
        left_out = set(self.variants[variant].without)
        return tuple(n for n in self.joint_names if n not in left_out)

    def variant_for_dof(self, ndof: int) -> str | None:
        """The variant with ``ndof`` joints, or ``None`` when ``ndof`` is the full count.

        Raises:
            LimmtError: when neither the full robot nor any variant has ``ndof`` joints.
        """
        if ndof == self.ndof:
            return None
        for variant in self.variants:
            if len(self.variant_joint_names(variant)) == ndof:
                return variant
        counts = sorted({self.ndof, *(len(self.variant_joint_names(v)) for v in self.variants)})
        raise LimmtError(f"{ndof} joint values fit no {self.name} joint set; expected one of {counts}")

    def joint_permutation(self, names: list[str] | tuple[str, ...]) -> np.ndarray:
        """Indices into this robot's joint order of the given joint names.

        Names may omit the ``_joint`` suffix. Raises ``LimmtError`` naming the unknown and the missing joints.
        """
        known = {n: i for i, n in enumerate(self.joint_names)}
        known.update({n.removesuffix("_joint"): i for n, i in list(known.items())})
        unknown = [n for n in names if n not in known]
        index = [known[n] for n in names if n in known]
        if unknown or len(set(index)) != len(names):
            missing = [self.joint_names[i] for i in range(self.ndof) if i not in set(index)]
            duplicated = sorted({n for n in names if list(names).count(n) > 1})
            parts = []
            if unknown:
                parts.append(f"unknown joints {unknown}")
            if duplicated:
                parts.append(f"repeated joints {duplicated}")
            if missing and len(names) >= self.ndof:
                parts.append(f"missing joints {missing}")
            raise LimmtError(f"joint names do not match robot {self.name!r}: " + "; ".join(parts))
        return np.asarray(index, dtype=np.int64)

    def expand_joints(self, values: np.ndarray, names: list[str] | tuple[str, ...]) -> np.ndarray:
        """Place joint values given in another order or a reduced set into the full joint order.

        Args:
            values: (T, k) joint angles, rad, in the order of ``names``.
            names: the k joint names.

        Returns:
            (T, ndof) joint angles in this robot's order, 0 where ``names`` has no value.
        """
        index = self.joint_permutation(names)
        full = np.zeros((values.shape[0], self.ndof), dtype=values.dtype)
        full[:, index] = values
        return full


def available_robots() -> list[str]:
    """Names of the robots that ship with limmt."""
    root = resources.files("limmt.robots")
    return sorted(p.name for p in root.iterdir() if p.is_dir() and (p / "robot.yaml").is_file())


@functools.cache
def load_robot(name: str = "g1") -> RobotSpec:
    """The spec of a robot that ships with limmt, by name."""
    if name not in available_robots():
        raise UnknownChoiceError("robot", name, available_robots())
    text = (resources.files("limmt.robots") / name / "robot.yaml").read_text()
    return RobotSpec.model_validate(yaml.safe_load(text))

"""Loading a robot's model, one place for every library: MuJoCo from the robot's MJCF, Pinocchio and placo from a URDF
generated from that same MJCF, so all three agree on the kinematics by construction.

A reduced variant (e.g. ``"23dof"``) is derived here from the full description: its left-out joints are removed, which
welds their links to the parent at the zero angle.

Quaternion conventions: MuJoCo's free joint is ``[x, y, z, qw, qx, qy, qz]``; Pinocchio's free flyer is
``[x, y, z, qx, qy, qz, qw]`` (see :func:`pinocchio_configuration`).
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING
from xml.sax.saxutils import quoteattr

import mujoco
import numpy as np

from limmt.robot.spec import RobotSpec, load_robot

if TYPE_CHECKING:
    import pinocchio
    import placo


def _robot(robot: RobotSpec | str) -> RobotSpec:
    return load_robot(robot) if isinstance(robot, str) else robot


def mujoco_spec(robot: RobotSpec | str = "g1", *, variant: str | None = None, scene: bool = True) -> mujoco.MjSpec:
    """The editable MuJoCo spec of the robot (on its floor when ``scene``), reduced to ``variant`` if given."""
    robot = _robot(robot)
    spec = mujoco.MjSpec.from_file(str(robot.folder / (robot.scene if scene else robot.mjcf)))
    if variant is not None:
        keep = set(robot.variant_joint_names(variant))
        for name in robot.joint_names:
            if name in keep:
                continue
            for actuator in [a for a in spec.actuators if a.target == name]:
                spec.delete(actuator)
            spec.delete(spec.joint(name))
        for key in list(spec.keys):
            spec.delete(key)  # keyframes list every joint; the full model's no longer fit
    return spec


@functools.cache
def load_mujoco(robot: str = "g1", *, variant: str | None = None, scene: bool = True) -> mujoco.MjModel:
    """The compiled MuJoCo model (shared: do not modify it; make an ``MjData`` per user)."""
    return mujoco_spec(robot, variant=variant, scene=scene).compile()


def _rpy(quat_wxyz: np.ndarray) -> tuple[float, float, float]:
    """URDF roll, pitch, yaw (fixed axes x, y, z) of a rotation."""
    matrix = np.zeros(9)
    mujoco.mju_quat2Mat(matrix, np.asarray(quat_wxyz, dtype=np.float64))
    r = matrix.reshape(3, 3)
    return (math.atan2(r[2, 1], r[2, 2]), math.asin(max(-1.0, min(1.0, -r[2, 0]))), math.atan2(r[1, 0], r[0, 0]))


def _origin(pos: np.ndarray, quat: np.ndarray) -> str:
    xyz = " ".join(f"{v:.9g}" for v in pos)
    rpy = " ".join(f"{v:.12g}" for v in _rpy(quat))
    return f'<origin xyz="{xyz}" rpy="{rpy}"/>'


@functools.cache
def urdf(robot: str = "g1", *, variant: str | None = None) -> str:
    """A URDF of the robot (kinematics, inertia, joint limits) generated from its MuJoCo model.

    The root link is the floating base body; its free joint is left to the loader (Pinocchio's free flyer, placo's
    floating base). Collision and visual geometry are omitted: Pinocchio and placo are used for kinematics and IK.
    """
    spec = _robot(robot)
    model = load_mujoco(robot, variant=variant, scene=False)
    limits = {j.name: j for j in spec.joints}
    lines = ['<?xml version="1.0"?>', f"<robot name={quoteattr(spec.name)}>"]
    for body in range(1, model.nbody):
        name = model.body(body).name
        inertia = model.body_inertia[body]
        lines += [
            f"  <link name={quoteattr(name)}>",
            "    <inertial>",
            f"      {_origin(model.body_ipos[body], model.body_iquat[body])}",
            f'      <mass value="{model.body_mass[body]:.9g}"/>',
            f'      <inertia ixx="{inertia[0]:.9g}" ixy="0" ixz="0" iyy="{inertia[1]:.9g}" iyz="0" '
            f'izz="{inertia[2]:.9g}"/>',
            "    </inertial>",
            "  </link>",
        ]
        if model.body_parentid[body] == 0:
            continue  # the floating base
        hinges = [j for j in range(model.njnt) if model.jnt_bodyid[j] == body]
        parent = model.body(model.body_parentid[body]).name
        joint_name = model.joint(hinges[0]).name if hinges else f"{name}_fixed"
        kind = "revolute" if hinges else "fixed"
        lines += [
            f"  <joint name={quoteattr(joint_name)} type={quoteattr(kind)}>",
            f"    <parent link={quoteattr(parent)}/>",
            f"    <child link={quoteattr(name)}/>",
            f"    {_origin(model.body_pos[body], model.body_quat[body])}",
        ]
        if hinges:
            joint, limit = hinges[0], limits[joint_name]
            axis = " ".join(f"{v:.9g}" for v in model.jnt_axis[joint])
            lower, upper = model.jnt_range[joint]
            lines += [
                f'    <axis xyz="{axis}"/>',
                f'    <limit lower="{lower:.9g}" upper="{upper:.9g}" effort="{limit.effort_limit:.9g}" '
                f'velocity="{limit.velocity_limit:.9g}"/>',
            ]
        lines.append("  </joint>")
    lines.append("</robot>")
    return "\n".join(lines) + "\n"


def load_pinocchio(robot: str = "g1", *, variant: str | None = None) -> pinocchio.Model:
    """The Pinocchio model with a free-flyer root; body frames carry the MuJoCo body names."""
    import pinocchio

    return pinocchio.buildModelFromXML(urdf(robot, variant=variant), pinocchio.JointModelFreeFlyer())


def load_placo(robot: str = "g1", *, variant: str | None = None) -> placo.RobotWrapper:
    """A placo robot (floating base) for whole-body IK."""
    import placo

    return placo.RobotWrapper("", 0, urdf(robot, variant=variant))


def pinocchio_configuration(qpos: np.ndarray) -> np.ndarray:
    """MuJoCo qpos (..., 7 + n) with root quaternion w,x,y,z to Pinocchio's (..., 7 + n) with x,y,z,w."""
    q = np.array(qpos, dtype=np.float64)
    q[..., 3:7] = q[..., [4, 5, 6, 3]]
    return q

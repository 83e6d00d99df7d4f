"""Forward kinematics of a qpos track, for the exporters: every body's pose and velocity, and MuJoCo qvel.

Poses come from ``mj_kinematics`` frame by frame on the robot's model without the floor scene (the loop holds only
the MuJoCo call and two copies); velocities are central differences over the whole track in numpy, one-sided at the
two ends (as ``np.gradient``), so a clip of T frames gives T velocities.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from limmt.quaternion import conjugate, multiply, rotation_vector
from limmt.robot.model import load_mujoco
from limmt.robot.spec import RobotSpec


@dataclass(frozen=True)
class BodyMotion:
    """The bodies of a robot over T frames. World frame, metres, radians, seconds; derivatives at ``fps``.

    Attributes:
        fps: frames per second.
        body_names: the robot's B bodies in MuJoCo (depth-first) order, MuJoCo's world body excluded; the first is
            the floating base.
        body_pos: (T, B, 3) position of each body frame's origin.
        body_quat: (T, B, 4) orientation of each body frame, w,x,y,z: products of the root quaternion with the
            joint rotations, so sign-continuous wherever the root quaternion track is.
        body_lin_vel: (T, B, 3) linear velocity of each body origin, m/s.
        body_ang_vel: (T, B, 3) angular velocity of each body, rad/s, in the world frame.
        qvel: (T, nv) MuJoCo generalized velocity: root linear velocity (world frame), root angular velocity (body
            frame, as ``mujoco.mj_differentiatePos`` gives), joint velocities (rad/s).
    """

    fps: float
    body_names: tuple[str, ...]
    body_pos: np.ndarray
    body_quat: np.ndarray
    body_lin_vel: np.ndarray
    body_ang_vel: np.ndarray
    qvel: np.ndarray

    @property
    def length(self) -> int:
        return int(self.body_pos.shape[0])


def _neighbours(frames: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per frame the earlier and later frame of its central difference (itself at an end) and the (T,) frame span
    between them (0 only for a single frame)."""
    t = np.arange(frames)
    before, after = np.maximum(t - 1, 0), np.minimum(t + 1, frames - 1)
    return before, after, (after - before).astype(np.float64)


def linear_velocity(values: np.ndarray, fps: float) -> np.ndarray:
    """(T, ...) time derivative of a (T, ...) track sampled at ``fps``: central differences, one-sided at the ends,
    zeros for a single frame."""
    before, after, span = _neighbours(values.shape[0])
    step = (values[after] - values[before]).astype(np.float64)
    return step * (fps / np.maximum(span, 1.0)).reshape((-1,) + (1,) * (values.ndim - 1))


def angular_velocity(quat: np.ndarray, fps: float, *, local: bool = False) -> np.ndarray:
    """(T, ..., 3) angular velocity, rad/s, of a (T, ..., 4) w,x,y,z orientation track sampled at ``fps``, in the
    world frame (``q₊ ⊗ q₋*``), or in the body frame when ``local`` (``q₋* ⊗ q₊``, MuJoCo's free-joint qvel).
    Central differences of the rotation between neighbouring frames, one-sided at the ends."""
    before, after, span = _neighbours(quat.shape[0])
    a, b = quat[before].astype(np.float64), quat[after].astype(np.float64)
    delta = multiply(conjugate(a), b) if local else multiply(b, conjugate(a))
    return rotation_vector(delta) * (fps / np.maximum(span, 1.0)).reshape((-1,) + (1,) * (quat.ndim - 1))


def qpos_velocity(qpos: np.ndarray, fps: float) -> np.ndarray:
    """(T, 6 + n) MuJoCo qvel of a (T, 7 + n) qpos track of a free-floating robot with n hinge joints: root linear
    velocity (world frame, m/s), root angular velocity (body frame, rad/s), joint velocities (rad/s); central
    differences, one-sided at the ends (``mj_differentiatePos`` between the neighbouring frames)."""
    qpos = np.asarray(qpos, dtype=np.float64)
    return np.concatenate([linear_velocity(qpos[:, :3], fps), angular_velocity(qpos[:, 3:7], fps, local=True),
                           linear_velocity(qpos[:, 7:], fps)], axis=1)


def _model(robot: RobotSpec | str) -> mujoco.MjModel:
    model = load_mujoco(robot if isinstance(robot, str) else robot.name, scene=False)
    free, hinge = mujoco.mjtJoint.mjJNT_FREE, mujoco.mjtJoint.mjJNT_HINGE
    if model.njnt == 0 or model.jnt_type[0] != free or any(model.jnt_type[1:] != hinge):
        raise ValueError("the exporters' kinematics handle a free-floating root followed by hinge joints only")
    return model


def body_names(robot: RobotSpec | str = "g1") -> tuple[str, ...]:
    """The robot's bodies in MuJoCo (depth-first) order, MuJoCo's world body excluded."""
    model = _model(robot)
    return tuple(model.body(b).name for b in range(1, model.nbody))


def body_poses(qpos: np.ndarray, robot: RobotSpec | str = "g1") -> tuple[np.ndarray, np.ndarray]:
    """(T, B, 3) positions, m, and (T, B, 4) w,x,y,z orientations in the world frame of the bodies of
    :func:`body_names`, for a (T, 7 + ndof) MuJoCo qpos track (root quaternion w,x,y,z)."""
    model = _model(robot)
    qpos = np.asarray(qpos, dtype=np.float64)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ValueError(f"qpos must be (T, {model.nq}), got shape {qpos.shape}")
    frames = qpos.shape[0]
    data = mujoco.MjData(model)
    xpos = np.empty((frames, model.nbody, 3))
    xquat = np.empty((frames, model.nbody, 4))
    kinematics, data_qpos, data_xpos, data_xquat = mujoco.mj_kinematics, data.qpos, data.xpos, data.xquat
    for t in range(frames):
        data_qpos[:] = qpos[t]
        kinematics(model, data)
        xpos[t] = data_xpos
        xquat[t] = data_xquat
    return xpos[:, 1:], xquat[:, 1:]


def forward_kinematics(qpos: np.ndarray, fps: float, robot: RobotSpec | str = "g1") -> BodyMotion:
    """Body poses and velocities, and qvel, of a (T, 7 + ndof) MuJoCo qpos track (root quaternion w,x,y,z)
    recorded at ``fps``, on the robot's full model without its floor scene."""
    body_pos, body_quat = body_poses(qpos, robot)
    return BodyMotion(
        fps=float(fps), body_names=body_names(robot), body_pos=body_pos, body_quat=body_quat,
        body_lin_vel=linear_velocity(body_pos, fps), body_ang_vel=angular_velocity(body_quat, fps),
        qvel=qpos_velocity(qpos, fps),
    )

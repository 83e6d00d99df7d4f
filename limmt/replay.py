"""Kinematic replay: a clip's qpos set frame by frame in MuJoCo (forward kinematics and collision, no dynamics), and
what the scorers and trackers read off it.

The per-frame loop does only ``mj_kinematics`` + ``mj_collision`` and a few array copies; everything else is numpy
over the whole clip. Contacts come from MuJoCo's collision pipeline with the model's own filters: the floor against
the sole spheres and the links, and self contacts between links, minus parent-child pairs and the pairs the model
excludes as touching by construction.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from limmt.robot import RobotSpec, load_robot
from limmt.robot_model import load_mujoco

FLOOR_GEOM = "floor"


@dataclass(frozen=True)
class Replay:
    """What a replay of T frames gives. Lengths in metres, angles in radians, derivatives at the clip's fps.

    Attributes:
        fps: frames per second of the clip.
        body_names: the robot's bodies in MuJoCo order (the world excluded).
        body_pos: (T, B, 3) world position of each body origin.
        foot_names: the feet, e.g. ``("left", "right")``.
        foot_pos: (T, F, 3) world position of each foot body.
        sole_pos: (T, F, S, 3) world position of the centre of each foot's S sole spheres (a sphere's bottom, the
            point a foot stands on, is its radius lower).
        sole_radius: (F, S) radius of each sole sphere (F feet, order of ``foot_names``).
        floor_penetration: (T,) depth below the floor of the deepest robot point, 0 when nothing penetrates.
        self_penetration: (T,) summed depth of the self contacts of each frame, 0 when none.
        self_contacts: (K, 4) one row per self contact: frame, body index 1, body index 2 (into ``body_names``),
            penetration depth.
        joint_pos: (T, n) joint positions, rad, in the robot's joint order.
        joint_vel: (T, n) joint velocities, rad/s (central differences; one-sided at the ends).
        joint_acc: (T, n) joint accelerations, rad/s².
    """

    fps: float
    body_names: tuple[str, ...]
    body_pos: np.ndarray
    foot_names: tuple[str, ...]
    foot_pos: np.ndarray
    sole_pos: np.ndarray
    sole_radius: np.ndarray
    floor_penetration: np.ndarray
    self_penetration: np.ndarray
    self_contacts: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    joint_acc: np.ndarray

    @property
    def length(self) -> int:
        return int(self.body_pos.shape[0])

    @property
    def sole_bottom(self) -> np.ndarray:
        """(T, F, S) height above the floor of the bottom of each sole sphere."""
        return self.sole_pos[..., 2] - self.sole_radius

    @property
    def sole_height(self) -> np.ndarray:
        """(T, F) height above the floor of each foot's lowest sole point; negative when below the floor."""
        return self.sole_bottom.min(axis=2)

    @property
    def lowest_sole(self) -> np.ndarray:
        """(T,) height of the lowest sole point over all feet."""
        return self.sole_height.min(axis=1)


def finite_differences(values: np.ndarray, fps: float) -> tuple[np.ndarray, np.ndarray]:
    """First and second time derivatives of a (T, n) track sampled at ``fps`` (np.gradient: central differences
    inside, one-sided at the ends; zeros for a single frame)."""
    if values.shape[0] < 2:
        zeros = np.zeros_like(values, dtype=np.float64)
        return zeros, zeros
    dt = 1.0 / fps
    first = np.gradient(values.astype(np.float64), dt, axis=0)
    return first, np.gradient(first, dt, axis=0)


class Replayer:
    """Replays clips of one robot; build once and reuse (it holds the compiled model and its work buffers)."""

    def __init__(self, robot: RobotSpec | str = "g1", *, variant: str | None = None) -> None:
        self.robot = load_robot(robot) if isinstance(robot, str) else robot
        self.model = load_mujoco(self.robot.name, variant=variant, scene=True)
        self.data = mujoco.MjData(self.model)
        model = self.model
        self.body_names = tuple(model.body(b).name for b in range(1, model.nbody))
        self.foot_names = tuple(self.robot.feet)
        self._foot_bodies = np.array([model.body(f.body).id for f in self.robot.feet.values()])
        sole = [[model.geom(name).id for name in foot.sole_geoms] for foot in self.robot.feet.values()]
        self._sole_geoms = np.array(sole)  # (F, S)
        self._sole_radius = model.geom_size[self._sole_geoms, 0]
        self._floor = model.geom(FLOOR_GEOM).id
        self._geom_body = model.geom_bodyid.copy()

    def replay(self, qpos: np.ndarray, fps: float) -> Replay:
        """Replay (T, nq) MuJoCo qpos (root quaternion w,x,y,z) recorded at ``fps``."""
        model, data = self.model, self.data
        qpos = np.asarray(qpos, dtype=np.float64)
        if qpos.ndim != 2 or qpos.shape[1] != model.nq:
            raise ValueError(f"qpos must be (T, {model.nq}), got {qpos.shape}")
        frames = qpos.shape[0]
        xpos = np.empty((frames, model.nbody, 3))
        geom_xpos = np.empty((frames, model.ngeom, 3))
        touched: list[tuple[int, np.ndarray, np.ndarray]] = []
        kinematics, collision = mujoco.mj_kinematics, mujoco.mj_collision
        # Views into MjData's buffers, bound once: the loop then holds only MuJoCo calls and plain copies, and
        # contacts are sorted out with numpy after it.
        data_qpos, data_xpos, data_geom_xpos = data.qpos, data.xpos, data.geom_xpos
        for t in range(frames):
            data_qpos[:] = qpos[t]
            kinematics(model, data)
            collision(model, data)
            xpos[t] = data_xpos
            geom_xpos[t] = data_geom_xpos
            if data.ncon:
                contact = data.contact
                touched.append((t, contact.geom.copy(), contact.dist.copy()))
        floor_penetration, self_penetration, self_contacts = self._sort_contacts(touched, frames)
        body_pos = xpos[:, 1:]
        joints = qpos[:, 7:]
        vel, acc = finite_differences(joints, fps)
        return Replay(
            fps=float(fps), body_names=self.body_names, body_pos=body_pos, foot_names=self.foot_names,
            foot_pos=body_pos[:, self._foot_bodies - 1], sole_pos=geom_xpos[:, self._sole_geoms],
            sole_radius=self._sole_radius,
            floor_penetration=floor_penetration, self_penetration=self_penetration, self_contacts=self_contacts,
            joint_pos=joints, joint_vel=vel, joint_acc=acc,
        )

    def _sort_contacts(self, touched: list[tuple[int, np.ndarray, np.ndarray]],
                       frames: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per-frame floor penetration, summed self penetration, and the self-contact rows (see ``Replay``)."""
        floor_penetration, self_penetration = np.zeros(frames), np.zeros(frames)
        if not touched:
            return floor_penetration, self_penetration, np.empty((0, 4))
        frame = np.concatenate([np.full(len(dist), t) for t, _, dist in touched])
        geoms = np.concatenate([g for _, g, _ in touched])
        depth = -np.concatenate([dist for _, _, dist in touched])
        with_floor = (geoms == self._floor).any(axis=1)
        np.maximum.at(floor_penetration, frame[with_floor], np.maximum(depth[with_floor], 0.0))
        own = ~with_floor
        self_contacts = np.column_stack([frame[own], self._geom_body[geoms[own]] - 1, depth[own]]).astype(np.float64)
        self_penetration += np.bincount(frame[own], weights=depth[own], minlength=frames)
        return floor_penetration, self_penetration, self_contacts

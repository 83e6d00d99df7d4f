"""Kinematic replay: a clip's qpos set frame by frame in MuJoCo (forward kinematics and collision, no dynamics), and
what the scorers and trackers read off it.

The per-frame loop does only ``mj_kinematics`` + ``mj_collision`` and a few array copies; everything else is numpy
over the whole clip. Self contacts come from MuJoCo's collision pipeline with the model's own filters (parent-child
pairs and the pairs the model excludes as touching by construction are left out); floor contact is computed from the
geom poses after the loop, exactly, for the geoms the model lets touch the floor (see ``_replay_model``).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
from collections.abc import Callable, Hashable
from dataclasses import dataclass, field
from typing import Any

import mujoco
import numpy as np

from limmt.robot.model import load_mujoco
from limmt.robot.spec import RobotSpec, load_robot
from limmt.timeseries import finite_differences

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
        lowest_point: (T,) height above the floor of the robot's lowest point (negative below it).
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
    lowest_point: np.ndarray
    self_penetration: np.ndarray
    self_contacts: np.ndarray
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    joint_acc: np.ndarray
    # Not an init field, so a replay made from this one (raised, window) starts with an empty one.
    _memo: dict[Hashable, Any] = field(default_factory=dict, init=False, repr=False, compare=False)

    @property
    def length(self) -> int:
        return int(self.body_pos.shape[0])

    def memo(self, key: Hashable, compute: Callable[[], Any]) -> Any:
        """``compute()``, computed once per replay and ``key``: what a term's clip value and its windows (or several
        terms) derive from the same replay, e.g. planted slips, is not derived twice. The result must not be
        changed in place."""
        if key not in self._memo:
            self._memo[key] = compute()
        return self._memo[key]

    @property
    def floor_penetration(self) -> np.ndarray:
        """(T,) depth below the floor of the deepest robot point, 0 when nothing penetrates."""
        return np.maximum(-self.lowest_point, 0.0)

    def raised(self, height: float) -> Replay:
        """This replay with the whole robot ``height`` m higher (lower when negative): positions and the lowest
        point move, self contacts and joints do not. Equal to replaying the clip with its root that much higher."""
        up = np.array([0.0, 0.0, height])
        return dataclasses.replace(self, body_pos=self.body_pos + up, foot_pos=self.foot_pos + up,
                                   sole_pos=self.sole_pos + up, lowest_point=self.lowest_point + height)

    def window(self, start: int, stop: int) -> Replay:
        """Frames ``start`` to ``stop`` (exclusive) of this replay, as a replay of their own: self contacts
        renumbered from 0, joint derivatives as the whole clip had them."""
        rows = self.self_contacts
        contacts = rows[(rows[:, 0] >= start) & (rows[:, 0] < stop)].copy()
        contacts[:, 0] -= start
        part = slice(start, stop)
        return dataclasses.replace(
            self, body_pos=self.body_pos[part], foot_pos=self.foot_pos[part], sole_pos=self.sole_pos[part],
            lowest_point=self.lowest_point[part], self_penetration=self.self_penetration[part], self_contacts=contacts,
            joint_pos=self.joint_pos[part], joint_vel=self.joint_vel[part], joint_acc=self.joint_acc[part])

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


class _FloorGeoms:
    """The geoms that touch the floor, and how far each reaches below its centre along the vertical.

    For a geom whose local axes have world z-components ``r = (R[2,0], R[2,1], R[2,2])`` the lowest point lies
    ``|r|·axes + rounding + disk·sqrt(1 − r₂²)`` below its centre: a sphere reaches down by its radius (rounding), a
    capsule by its half-length along its axis plus its radius, a cylinder by its half-length plus its radius across
    the tilted end disk, a box by its half-sizes projected on the vertical. That is the exact plane distance MuJoCo's
    own sphere, capsule, cylinder and box contacts with a plane report.
    """

    def __init__(self, model: mujoco.MjModel, floor: int) -> None:
        kinds = mujoco.mjtGeom
        contype, conaffinity = model.geom_contype, model.geom_conaffinity
        ids = np.array([g for g in range(model.ngeom) if g != floor and (
            contype[g] & conaffinity[floor] or contype[floor] & conaffinity[g])], dtype=np.int64)
        axes, self._rounding, disk = np.zeros((ids.size, 3)), np.zeros(ids.size), np.zeros(ids.size)
        for row, geom in enumerate(ids):
            kind, size = model.geom_type[geom], model.geom_size[geom]
            if kind == kinds.mjGEOM_SPHERE:
                self._rounding[row] = size[0]
            elif kind == kinds.mjGEOM_CAPSULE:
                axes[row, 2], self._rounding[row] = size[1], size[0]
            elif kind == kinds.mjGEOM_CYLINDER:
                axes[row, 2], disk[row] = size[1], size[0]
            elif kind == kinds.mjGEOM_BOX:
                axes[row] = size
            else:
                raise ValueError(f"geom {model.geom(geom).name!r} is a {kinds(kind).name} touching the floor; the "
                                 f"replay computes floor contact for sphere, capsule, cylinder and box geoms only")
        # Columns of the flattened (T, ngeom·3) positions and (T, ngeom·9) rotation matrices: the centre heights and
        # R[2,2] of every geom; R[2,0] and R[2,1] only of the boxes, the one kind with extent across its z-axis.
        self._centre_z, self._z_axis = ids * 3 + 2, ids * 9 + 8
        self._length = axes[:, 2]
        self._boxes = np.flatnonzero(axes[:, 0] > 0)
        self._box_rows = (ids[self._boxes, None] * 9 + np.arange(6, 8)).ravel()
        self._box_axes = axes[self._boxes, :2].ravel()
        self._cylinders = np.flatnonzero(disk > 0)
        self._disk = disk[self._cylinders]

    def lowest(self, geom_xpos: np.ndarray, geom_xmat: np.ndarray) -> np.ndarray:
        """(T,) height of the lowest point of these geoms above the floor (z = 0), negative below it, from the
        (T, ngeom, 3) geom positions and (T, ngeom, 9) rotation matrices."""
        frames = geom_xpos.shape[0]
        rotations = geom_xmat.reshape(frames, -1)
        z_axis = rotations[:, self._z_axis]
        reach = np.abs(z_axis) * self._length + self._rounding
        across = np.abs(rotations[:, self._box_rows]) * self._box_axes
        reach[:, self._boxes] += across.reshape(frames, -1, 2).sum(axis=2)
        tilt = z_axis[:, self._cylinders]
        reach[:, self._cylinders] += self._disk * np.sqrt(np.clip(1.0 - tilt**2, 0.0, None))
        lowest = geom_xpos.reshape(frames, -1)[:, self._centre_z] - reach
        return lowest.min(axis=1, initial=np.inf)


@functools.lru_cache(maxsize=8)
def _replay_model(robot: str, variant: str | None) -> tuple[mujoco.MjModel, _FloorGeoms]:
    """The robot's scene model with the floor out of collision, and the geoms that touch the floor (shared by the
    replayers of a process, which only read them).

    Floor contact is a geom's lowest point against the plane z = 0, which the replay computes from the geom poses
    after the loop, exactly; so MuJoCo's collision pass does only the self contacts, and most frames (limbs apart)
    have no contact to copy out.
    """
    model = copy.deepcopy(load_mujoco(robot, variant=variant, scene=True))
    floor = model.geom(FLOOR_GEOM).id
    touching = _FloorGeoms(model, floor)
    model.geom_contype[floor] = 0
    model.geom_conaffinity[floor] = 0
    return model, touching


class Replayer:
    """Replays clips of one robot; build once and reuse (it holds the compiled model and its work buffers)."""

    def __init__(self, robot: RobotSpec | str = "g1", *, variant: str | None = None) -> None:
        self.robot = load_robot(robot) if isinstance(robot, str) else robot
        model, self._floor_geoms = _replay_model(self.robot.name, variant)
        self.body_names = tuple(model.body(b).name for b in range(1, model.nbody))
        self.foot_names = tuple(self.robot.feet)
        self._foot_bodies = np.array([model.body(f.body).id for f in self.robot.feet.values()])
        sole = [[model.geom(name).id for name in foot.sole_geoms] for foot in self.robot.feet.values()]
        self._sole_geoms = np.array(sole)  # (F, S)
        self._sole_radius = model.geom_size[self._sole_geoms, 0]
        self.model = model
        self.data = mujoco.MjData(model)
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
        geom_xmat = np.empty((frames, model.ngeom, 9))
        contact_count = np.zeros(frames, dtype=np.int64)
        # Contacts of all frames back to back, in buffers that grow by doubling: a copy into a slice costs less than
        # a fresh array per frame.
        geoms, distances, stored = np.empty((4 * frames + 16, 2), dtype=np.int32), np.empty(4 * frames + 16), 0
        kinematics, collision = mujoco.mj_kinematics, mujoco.mj_collision
        # Views into MjData's buffers, bound once: the loop then holds only MuJoCo calls and plain copies, and
        # contacts are sorted out with numpy after it.
        data_qpos, data_xpos, data_geom_xpos = data.qpos, data.xpos, data.geom_xpos
        data_geom_xmat = data.geom_xmat
        for t in range(frames):
            data_qpos[:] = qpos[t]
            kinematics(model, data)
            collision(model, data)
            xpos[t] = data_xpos
            geom_xpos[t] = data_geom_xpos
            geom_xmat[t] = data_geom_xmat  # whole: a contiguous copy is cheaper than one of the z-rows
            count = data.ncon
            if count:
                while stored + count > distances.size:
                    geoms = np.concatenate([geoms, np.empty_like(geoms)])
                    distances = np.concatenate([distances, np.empty_like(distances)])
                contact = data.contact
                contact_count[t] = count
                geoms[stored : stored + count] = contact.geom
                distances[stored : stored + count] = contact.dist
                stored += count
        self_penetration, self_contacts = self._sort_contacts(contact_count, geoms[:stored], distances[:stored])
        lowest_point = self._floor_geoms.lowest(geom_xpos, geom_xmat)
        sole_pos = geom_xpos[:, self._sole_geoms]
        body_pos = xpos[:, 1:]
        joints = qpos[:, 7:]
        vel, acc = finite_differences(joints, fps)
        return Replay(
            fps=float(fps), body_names=self.body_names, body_pos=body_pos, foot_names=self.foot_names,
            foot_pos=body_pos[:, self._foot_bodies - 1], sole_pos=sole_pos,
            sole_radius=self._sole_radius,
            lowest_point=lowest_point, self_penetration=self_penetration, self_contacts=self_contacts,
            joint_pos=joints, joint_vel=vel, joint_acc=acc,
        )

    def update(self, replay: Replay, qpos: np.ndarray, frames: np.ndarray) -> Replay:
        """The replay of (T, nq) ``qpos`` given ``replay``, that of a clip which differs from ``qpos`` only at the
        indices ``frames``: those frames are replayed again and the rest is kept (joint derivatives are taken anew
        over the whole clip). Costs what replaying ``frames`` alone does."""
        qpos = np.asarray(qpos, dtype=np.float64)
        frames = np.asarray(frames, dtype=np.int64)
        part = self.replay(qpos[frames], replay.fps)

        def spliced(whole: np.ndarray, new: np.ndarray) -> np.ndarray:
            out = whole.copy()
            out[frames] = new
            return out

        kept = replay.self_contacts[~np.isin(replay.self_contacts[:, 0], frames)]
        moved = part.self_contacts.copy()
        moved[:, 0] = frames[moved[:, 0].astype(np.int64)]
        contacts = np.concatenate([kept, moved])
        joints = qpos[:, 7:]
        vel, acc = finite_differences(joints, replay.fps)
        return dataclasses.replace(
            replay, body_pos=spliced(replay.body_pos, part.body_pos), foot_pos=spliced(replay.foot_pos, part.foot_pos),
            sole_pos=spliced(replay.sole_pos, part.sole_pos), lowest_point=spliced(replay.lowest_point,
                                                                                   part.lowest_point),
            self_penetration=spliced(replay.self_penetration, part.self_penetration),
            self_contacts=contacts[np.argsort(contacts[:, 0], kind="stable")], joint_pos=joints, joint_vel=vel,
            joint_acc=acc)

    def _sort_contacts(self, contact_count: np.ndarray, geoms: np.ndarray,
                       distances: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Per-frame summed self penetration and the self-contact rows (see ``Replay``), from the (T,) number of
        contacts of each frame and the (C, 2) geoms and (C,) signed distances of all contacts, frame after frame."""
        frames = contact_count.size
        if not distances.size:
            return np.zeros(frames), np.empty((0, 4))
        frame = np.repeat(np.arange(frames), contact_count)
        depth = -distances
        self_contacts = np.column_stack([frame, self._geom_body[geoms] - 1, depth]).astype(np.float64)
        return np.bincount(frame, weights=depth, minlength=frames), self_contacts

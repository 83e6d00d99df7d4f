"""Human motion to robot motion: targets from a mapping table, placo whole-body IK frame by frame, ground alignment.

Per clip: the human joint positions are resampled to the output rate (linear in time), the table's position and
orientation targets are computed for every frame at once (numpy), and placo solves a weighted IK problem per frame,
warm-started from the previous frame, under the robot's joint-position and joint-velocity limits (the velocity limit
applied over one output frame), with a light pull towards the zero pose so redundant joints stay put. The first
frame is solved to convergence from the zero pose. A replay of the result (MuJoCo, the collision model Stage I uses)
finds where links are pushed into each other, and those stretches are solved again with placo's self-collision
constraint on the pairs that touched (:meth:`WholeBodyIK.solve`); the same replay gives the ground alignment and the
quality figures.

Ground alignment shifts the whole clip vertically so that the soles stand on the floor where the human stood: the
median over frames of the lowest sole point is put at z = 0. A stance foot is the lowest point in most frames of a
walk or a dance, so the median is its height, and a jump's flight does not move it; no fixed lift is added (GMR's
0.1 m makes feet float).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from limmt.errors import LimmtError
from limmt.formats.clip import Clip, robot_clip
from limmt.human.fk import rest_positions
from limmt.human.motion import HumanMotion
from limmt.quaternion import to_matrix
from limmt.retarget.mapping import MappingTable, bone_lengths, human_frames
from limmt.robot.spec import ROOT_DIM, RobotSpec
from limmt.timeseries import linear_samples

if TYPE_CHECKING:  # the replay is MuJoCo's; importing it here would load MuJoCo with the table
    from limmt.robot.replay import Replay

COLLISION_MARGIN = 0.005
"""m: the gap the self-collision constraint keeps between two links."""
COLLISION_TRIGGER = 0.03
"""m: links closer than this enter the constraint."""
COLLISION_DEPTH = 0.002
"""m: a contact this deep or shallower is a touch, left as it is (real clips brush hands on thighs)."""
COLLISION_ROUNDS = 2
"""How often a clip is replayed and its contact stretches solved again."""
REJOIN_S = 0.2
"""s: after a stretch solved again, its difference from the first solve fades out over this long."""


class RetargetConfig(BaseModel):
    """Settings of the retargeter."""

    model_config = ConfigDict(extra="forbid")

    fps: float = Field(30.0, gt=0, description="frame rate of the robot clip")
    iterations: int = Field(2, ge=1, description="IK solver iterations per frame (warm-started)")
    first_iterations: int = Field(60, ge=1, description="IK iterations for the first frame, from the zero pose")
    velocity_limits: bool = Field(True, description="keep joint speeds within the robot's limits")
    ground: bool = Field(True, description="put the stance sole on the floor (median lowest sole point at z = 0)")
    self_collision: bool = Field(True, description="solve again, with placo's self-collision constraint, the "
                                                   "stretches where links touch")


@dataclass(frozen=True)
class Retargeted:
    """A retargeted clip and its quality figures (see :func:`quality`)."""

    clip: Clip
    quality: dict[str, float]
    seconds: float


# ------------------------------------------------------------------------------------------------ targets


def resample_positions(positions: np.ndarray, fps: float, rate: float) -> np.ndarray:
    """(T', J, 3) ``positions`` (T, J, 3) at ``fps`` linearly interpolated at times 0, 1/rate, ... up to the last
    frame."""
    before, after, share = linear_samples(positions.shape[0], fps, rate)
    w = share[:, None, None]
    return positions[before] * (1 - w) + positions[after] * w


@dataclass(frozen=True)
class RobotRest:
    """The robot's bodies at its zero pose, pelvis at the origin: positions (3,) and rotations (3, 3) by name."""

    positions: dict[str, np.ndarray]
    rotations: dict[str, np.ndarray]

    def length(self, a: str, b: str) -> float:
        return float(np.linalg.norm(self.positions[b] - self.positions[a]))


def _rest(ik: Any, bodies: set[str]) -> RobotRest:
    ik.robot.state.q = ik.robot.neutral_state().q.copy()
    ik.robot.update_kinematics()
    poses = {body: ik.robot.get_T_world_frame(body) for body in bodies}
    return RobotRest({b: T[:3, 3].copy() for b, T in poses.items()}, {b: T[:3, :3].copy() for b, T in poses.items()})


@dataclass(frozen=True)
class Targets:
    """Per frame IK targets: positions (T, 3) and rotations (T, 3, 3) by robot body, and the leg ratio used."""

    positions: dict[str, np.ndarray]
    rotations: dict[str, np.ndarray]
    leg_ratio: float


def compute_targets(positions: np.ndarray, motion: HumanMotion, table: MappingTable, rest: RobotRest) -> Targets:
    """The table's targets for human joint ``positions`` (T, J, 3) of ``motion``'s skeleton."""
    joints = {name: i for i, name in enumerate(motion.skeleton.joints)}
    missing = sorted(table.joints - set(joints))
    if missing:
        raise LimmtError(f"{motion.file or motion.name}: skeleton {motion.skeleton.name!r} lacks the joints "
                         f"{missing} that the mapping table reads")
    chains = [_chain(table, _body_of(table, hip), _body_of(table, ankle)) for hip, ankle in table.legs]
    robot_leg = sum(rest.length(a, b) for chain in chains for a, b in chain)
    human_leg = sum(bone_lengths(positions, joints, [(table.joint_of(a), table.joint_of(b)) for a, b in chain]).sum()
                    for chain in chains)
    leg_ratio = float(robot_leg / human_leg)
    # The skeleton's rest pose stands upright facing +x, as the robot's zero pose does, so a body's target is the
    # human frame's turn away from its rest, applied to the robot body's own zero-pose orientation.
    rest_human = rest_positions(motion.skeleton)
    rotations = {}
    for target in table.orientations:
        now = human_frames(positions, joints, target)
        at_rest = human_frames(rest_human, joints, target)
        rotations[target.body] = now @ (at_rest.T @ rest.rotations[target.body])
    targets = {table.root_body: positions[:, joints[table.root_joint]] * leg_ratio}
    for target in table.positions:
        start_joint = table.joint_of(target.start)
        if target.scale == "robot":
            offset = rest.rotations[target.frame].T @ (rest.positions[target.body] - rest.positions[target.start])
            offset = offset + np.asarray(target.clearance)
            targets[target.body] = targets[target.start] + rotations[target.frame] @ offset
            continue
        if target.scale == "leg":
            scale = leg_ratio
        else:
            human = bone_lengths(positions, joints, [(start_joint, target.joint)])[0]
            scale = rest.length(target.start, target.body) / human if human > 1e-6 else 0.0
        bone = positions[:, joints[target.joint]] - positions[:, joints[start_joint]]
        targets[target.body] = targets[target.start] + scale * bone
    return Targets(targets, rotations, leg_ratio)


def _body_of(table: MappingTable, joint: str) -> str:
    if joint == table.root_joint:
        return table.root_body
    for target in table.positions:
        if target.joint == joint:
            return target.body
    raise LimmtError(f"mapping table for {table.skeleton!r}: leg joint {joint!r} has no position target")


def _chain(table: MappingTable, top: str, bottom: str) -> list[tuple[str, str]]:
    """The (start, body) bones of the target chain from body ``top`` down to body ``bottom``."""
    starts = {t.body: t.start for t in table.positions}
    bones, body = [], bottom
    while body != top:
        if body not in starts:
            raise LimmtError(f"mapping table for {table.skeleton!r}: {bottom!r} is not chained from {top!r}")
        bones.append((starts[body], body))
        body = starts[body]
    return bones


# ------------------------------------------------------------------------------------------------ IK


class WholeBodyIK:
    """A placo kinematics solver on the robot, with one task per target of a mapping table."""

    def __init__(self, robot: RobotSpec, table: MappingTable) -> None:
        import placo

        from limmt.retarget.collision import CollisionAvoidance
        from limmt.robot.model import load_placo
        from limmt.robot.replay import Replayer

        self.robot_spec = robot
        self.table = table
        self.robot = load_placo(robot.name)
        self.solver = placo.KinematicsSolver(self.robot)
        self.solver.mask_fbase(False)
        self.solver.enable_joint_limits(True)
        self.positions = {}
        for body, weight in [(table.root_body, 100.0), *((t.body, t.weight) for t in table.positions)]:
            task = self.solver.add_position_task(body, np.zeros(3))
            task.configure(f"position:{body}", "soft", weight)
            self.positions[body] = task
        self.orientations = {}
        for target in table.orientations:
            task = self.solver.add_orientation_task(target.body, np.eye(3))
            task.configure(f"orientation:{target.body}", "soft", target.weight)
            self.orientations[target.body] = task
        posture = self.solver.add_joints_task()
        posture.set_joints({name: 0.0 for name in robot.joint_names})
        posture.configure("posture", "soft", table.posture_weight)
        if table.damping > 0:
            self.solver.add_regularization_task(table.damping)
        bodies = {table.root_body, *(t.body for t in table.positions), *(o.body for o in table.orientations)}
        self.rest = _rest(self, bodies)
        self.avoidance = CollisionAvoidance(self.robot, self.solver, robot.name, margin=COLLISION_MARGIN,
                                            trigger=COLLISION_TRIGGER)
        self.replayer = Replayer(robot)

    def solve(self, targets: Targets, fps: float, config: RetargetConfig) -> tuple[np.ndarray, Replay]:
        """(T, nq) MuJoCo qpos (root quaternion w,x,y,z) following ``targets``, and its replay.

        With ``config.self_collision``, the replay finds the stretches of frames where links are pushed more than
        ``COLLISION_DEPTH`` into each other, and each stretch is solved again as the first solve did it (warm-started
        from the frame before, within the velocity limits), with placo's self-collision constraint keeping the body
        pairs that touched in it ``COLLISION_MARGIN`` apart. After the stretch the difference from the first solve
        fades out over ``REJOIN_S``. That is repeated while a replay still finds such contacts, at most
        ``COLLISION_ROUNDS`` times, a later round keeping the earlier rounds' pairs apart too.
        """
        frames = next(iter(targets.positions.values())).shape[0]
        q = self._solve_frames(targets, fps, config, 0, frames)
        replay = self.replayer.replay(_mujoco_qpos(q), fps)
        if config.self_collision:
            earlier: frozenset[tuple[str, str]] = frozenset()
            for _ in range(COLLISION_ROUNDS):
                contacts = replay.self_contacts
                stretches = _contact_stretches(contacts[contacts[:, 3] > COLLISION_DEPTH], replay.body_names)
                if not stretches:
                    break
                changed = np.zeros(frames, dtype=bool)
                for start, stop, pairs in stretches:
                    self.avoidance.avoid(earlier | pairs)
                    changed[start:self._resolve(q, targets, fps, config, start, stop)] = True
                self.avoidance.avoid(())
                earlier = earlier.union(*(pairs for _, _, pairs in stretches))
                replay = self.replayer.update(replay, _mujoco_qpos(q), np.flatnonzero(changed))
        return _mujoco_qpos(q), replay

    def _solve_frames(self, targets: Targets, fps: float, config: RetargetConfig, start: int, stop: int,
                      q: np.ndarray | None = None) -> np.ndarray:
        """Solve frames ``start`` to ``stop`` (exclusive) into ``q`` ((T, nq) placo configurations, allocated when
        None), warm-started from frame ``start - 1`` of ``q``, or solved to convergence from the zero pose at 0."""
        robot = self.robot
        if q is None:
            q = np.empty((next(iter(targets.positions.values())).shape[0], robot.state.q.size))
        if start == 0:
            robot.state.q = robot.neutral_state().q.copy()
            robot.state.q[:3] = targets.positions[self.table.root_body][0]
        else:
            robot.state.q = q[start - 1].copy()
        for t in range(start, stop):
            self._solve_frame(targets, t, fps, config, first=t == 0)
            q[t] = robot.state.q
        return q

    def _solve_frame(self, targets: Targets, t: int, fps: float, config: RetargetConfig, first: bool) -> None:
        for body, task in self.positions.items():
            task.target_world = targets.positions[body][t]
        for body, task in self.orientations.items():
            task.R_world_frame = targets.rotations[body][t]
        self.solver.enable_velocity_limits(config.velocity_limits and not first)
        steps = config.first_iterations if first else config.iterations
        self.solver.dt = 1.0 / (fps * steps)
        for _ in range(steps):
            self.robot.update_kinematics()
            self.solver.solve(True)
        self.robot.update_kinematics()

    def _resolve(self, q: np.ndarray, targets: Targets, fps: float, config: RetargetConfig, start: int,
                 stop: int) -> int:
        """Solve frames ``start`` to ``stop`` of ``q`` ((T, nq) placo configurations) again under the current
        collision pairs, from frame ``start - 1`` on as the first solve did; over the ``REJOIN_S`` after ``stop``,
        the difference from the first solve at the seam fades out linearly. Returns the end of the frames changed."""
        seam = q[stop - 1].copy()
        self._solve_frames(targets, fps, config, start, stop, q)
        rejoin = max(1, round(REJOIN_S * fps))
        after = np.arange(stop, min(stop + rejoin, q.shape[0]))
        fade = 1.0 - (after - stop + 1)[:, None] / (rejoin + 1)
        q[after] += (q[stop - 1] - seam) * fade
        q[after, 3:7] /= np.linalg.norm(q[after, 3:7], axis=1, keepdims=True)
        return stop + after.size


def _mujoco_qpos(q: np.ndarray) -> np.ndarray:
    """(T, nq) MuJoCo qpos from (T, nq) placo configurations (root quaternion x,y,z,w to w,x,y,z)."""
    qpos = q.copy()
    qpos[:, 3:7] = q[:, [6, 3, 4, 5]]
    return qpos


def _contact_stretches(contacts: np.ndarray,
                       body_names: tuple[str, ...]) -> list[tuple[int, int, frozenset[tuple[str, str]]]]:
    """(start, stop, body pairs) of each run of consecutive frames with self contacts (``Replay.self_contacts``
    rows), ``stop`` exclusive."""
    frames = np.unique(contacts[:, 0].astype(np.int64))
    stretches = []
    for group in np.split(frames, np.flatnonzero(np.diff(frames) > 1) + 1):
        if not group.size:
            continue
        first, last = int(group[0]), int(group[-1])
        rows = contacts[(contacts[:, 0] >= first) & (contacts[:, 0] <= last)]
        pairs = frozenset(tuple(sorted((body_names[int(a)], body_names[int(b)]))) for a, b in rows[:, 1:3])
        stretches.append((first, last + 1, pairs))
    return stretches


# ------------------------------------------------------------------------------------------------ the clip


def retarget(motion: HumanMotion, table: MappingTable, robot: RobotSpec, config: RetargetConfig | None = None,
             ik: WholeBodyIK | None = None) -> Retargeted:
    """The robot clip for ``motion`` (at ``config.fps``) and its quality figures.

    Raises:
        LimmtError: the motion is empty, not finite, or its skeleton lacks joints the table reads.
    """
    config = config or RetargetConfig()
    started = time.perf_counter()
    where = motion.file or motion.name
    if motion.length == 0:
        raise LimmtError(f"{where}: the clip has no frames")
    if not np.isfinite(motion.positions).all():
        bad = int((~np.isfinite(motion.positions).all(axis=(1, 2))).sum())
        raise LimmtError(f"{where}: {bad} of {motion.length} frames have non-finite joint positions")
    ik = ik or WholeBodyIK(robot, table)
    positions = resample_positions(motion.positions, motion.fps, config.fps)
    targets = compute_targets(positions, motion, table, ik.rest)
    qpos, replay = ik.solve(targets, config.fps, config)
    shift = -float(np.median(replay.lowest_sole)) if config.ground else 0.0
    qpos[:, 2] += shift
    clip = robot_clip(robot, name=motion.name, file=motion.file, source=motion.source, fps=config.fps,
                      root_pos=qpos[:, :3], root_quat_wxyz=qpos[:, 3:7], joints=qpos[:, 7:])
    figures = quality(clip, targets, shift, robot, replay.raised(shift))
    return Retargeted(clip, figures, time.perf_counter() - started)


QUALITY_UNITS = {
    "key_error_mean": "m", "key_error_max": "m", "foot_sliding": "dm/s", "penetration": "m",
    "self_penetration_share": "fraction of frames", "self_penetration_max": "m",
    "limit_hits": "fraction of frames", "orientation_error": "rad", "ground_shift": "m", "leg_ratio": "robot/human",
}
"""The quality figures of a retargeted clip and their units."""
SELF_PENETRATION_DEEP = 0.01
"""m: a frame whose deepest self contact goes further counts in ``self_penetration_share``."""


def quality(clip: Clip, targets: Targets, shift: float, robot: RobotSpec, replay: Replay) -> dict[str, float]:
    """Per clip: the mean and max distance of the key bodies from their (scaled) human targets, Stage I's foot
    sliding and penetration, the share of frames where two links are pushed more than ``SELF_PENETRATION_DEEP``
    into each other and the deepest such contact (the robot's collision model, as Stage I replays it), the share of
    frames with a joint at its limit, the mean angle between the orientation targets and what the IK reached (its
    residual), the ground shift and the leg ratio (units in ``QUALITY_UNITS``), from ``replay``, the clip's."""
    from limmt.robot.contact import mean_floor_penetration, planted_slip
    from limmt.robot.kinematics import body_poses

    errors = []
    for body, target in targets.positions.items():
        index = replay.body_names.index(body)
        shifted = target + np.array([0.0, 0.0, shift])
        errors.append(np.linalg.norm(replay.body_pos[:, index] - shifted, axis=-1))
    error = np.stack(errors, axis=1)
    _, quats = body_poses(clip.qpos, robot)
    angles = []
    for body, target in targets.rotations.items():
        reached = to_matrix(quats[:, replay.body_names.index(body)])
        cosine = (np.einsum("tij,tij->t", reached, target) - 1.0) / 2.0
        angles.append(np.arccos(np.clip(cosine, -1.0, 1.0)))
    limits = robot.position_limits
    joints = clip.qpos[:, ROOT_DIM:]
    at_limit = (joints <= limits[:, 0] + 1e-3) | (joints >= limits[:, 1] - 1e-3)
    deepest = np.zeros(replay.length)
    np.maximum.at(deepest, replay.self_contacts[:, 0].astype(np.int64), replay.self_contacts[:, 3])
    return {
        "key_error_mean": float(error.mean()), "key_error_max": float(error.max()),
        "foot_sliding": planted_slip(replay) * 10.0, "penetration": mean_floor_penetration(replay),
        "self_penetration_share": float((deepest > SELF_PENETRATION_DEEP).mean()),
        "self_penetration_max": float(deepest.max(initial=0.0)),
        "limit_hits": float(at_limit.any(axis=1).mean()), "orientation_error": float(np.mean(angles)),
        "ground_shift": shift, "leg_ratio": targets.leg_ratio,
    }

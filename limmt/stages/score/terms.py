"""The built-in physics penalty terms. Formulas over a replay of T frames at ``fps``; each states its unit.

Default weights are the paper's table (§4.5). The paper gives no units; its table's "Value" column is each term's
boundary, and a term at its boundary costs ``weight × boundary`` points (10 for the toxic terms, so one toxic term
past its boundary drops a clip; about 1 for the others). The units below are chosen so that Unitree's LaFAN1 G1
retargets and the holosoma clip stay well inside every boundary while gross artifacts (hovering for most of a clip,
feet skating at walking speed, a body sunk into the floor) cross it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from pydantic import Field

from limmt.robot.contact import (
    PLANTED_HEIGHT,
    PLANTED_VERTICAL_SPEED,
    mean_floor_penetration,
    planted_slip,
    planted_slips,
)
from limmt.robot.spec import RobotSpec
from limmt.stages.score.penalty import PenaltyTerm, TermConfig
from limmt.timeseries import resample

if TYPE_CHECKING:  # a replay is handed in; importing MuJoCo here would load it for `limmt --help`
    from limmt.robot.replay import Replay


def window_means(per_frame: np.ndarray, starts: np.ndarray, length: int) -> np.ndarray:
    """(W,) the mean of (T,) ``per_frame`` over each window of ``length`` frames from ``starts`` (W,)."""
    total = np.concatenate([[0.0], np.cumsum(per_frame, dtype=np.float64)])
    stops = np.minimum(starts + length, per_frame.size)
    return (total[stops] - total[starts]) / np.maximum(stops - starts, 1)


class FloatingConfig(TermConfig):
    weight: float = Field(24.19, ge=0, description="points per unit fraction of frames (paper: boundary 0.4133)")
    contact_height: float = Field(0.05, gt=0, description="m: a robot whose lowest point is higher is off the floor")
    window_s: float = Field(0.5, ge=0, description="s: airborne stretches up to this long (a jump's flight) cost "
                                                   "nothing")


class Floating(PenaltyTerm):
    """Share of the clip spent in unsupported flight: no part of the robot (any geom that touches the floor, soles,
    knees, hands, pelvis, back) within ``contact_height`` of the floor, for longer than ``window_s``.
    L = (frames in such stretches) / T.

    The paper measures the foot–ground distance. On whole-body motion that mistakes support for flight: lying on the
    back with the legs raised, sitting, kneeling, crawling and hand-stands rest on other bodies (in Unitree's LaFAN1
    falls and crawls, 53-83 % of the frames the soles called floating had a knee, hand or back on the floor). A body
    floating above the floor has nothing near it, which the lowest point of the whole robot says as the soles do for
    a standing one."""

    name = "floating"
    unit = "fraction"
    description = "share of frames in unsupported stretches (no part near the floor) longer than the window"
    Config = FloatingConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        return float(self.windows(replay, robot, np.zeros(1, dtype=np.int64), replay.length)[0])

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        airborne = replay.lowest_point > self.config.contact_height
        if not airborne.any():
            return np.zeros(starts.size)
        # The airborne stretches, from the edges of the 0/1 signal, cut to each window: (W, runs) lengths inside.
        edges = np.diff(np.concatenate([[0], airborne.astype(np.int8), [0]]))
        run_starts, run_stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        stops = np.minimum(starts + length, replay.length)
        inside = (np.minimum(run_stops[None], stops[:, None]) - np.maximum(run_starts[None], starts[:, None])).clip(0)
        long_runs = np.where(inside > self.config.window_s * replay.fps, inside, 0)
        return long_runs.sum(axis=1) / (stops - starts)


class PenetrationConfig(TermConfig):
    weight: float = Field(216.62, ge=0, description="points per m (paper: boundary 0.050)")


class Penetration(PenaltyTerm):
    """Mean over frames of how deep the deepest robot point is below the floor (0 for frames above it)."""

    name = "penetration"
    unit = "m"
    description = "mean depth of the deepest point below the floor"
    Config = PenetrationConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        return mean_floor_penetration(replay)

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        return window_means(replay.floor_penetration, starts, length)


class VelocityConfig(TermConfig):
    weight: float = Field(44.22, ge=0, description="points per rad/s (paper: boundary 0.0226)")


class VelocityViolation(PenaltyTerm):
    """Mean amount by which joint speeds exceed the robot's velocity limits, over the (frame, joint) samples that
    exceed them; 0 when none does. The physics scorer also uses it as the hard constraint (above 0.05 rad/s the
    motion is mechanically impossible)."""

    name = "velocity"
    unit = "rad/s"
    description = "mean excess of joint speed over its limit, where exceeded"
    Config = VelocityConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        excess, count = self.per_frame(replay, robot)
        return float(excess.sum() / count.sum()) if count.any() else 0.0

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        excess, count = self.per_frame(replay, robot)
        # Window sums of the excess and of the samples over, from the per-frame ones.
        total, samples = window_means(excess, starts, length), window_means(count, starts, length)
        return np.divide(total, samples, out=np.zeros_like(total), where=samples > 0)

    @staticmethod
    def per_frame(replay: Replay, robot: RobotSpec) -> tuple[np.ndarray, np.ndarray]:
        """(T,) per frame, the summed excess of the joints over their limits (rad/s) and how many are over."""
        def compute() -> tuple[np.ndarray, np.ndarray]:
            excess = np.abs(replay.joint_vel) - robot.velocity_limits
            over = excess > 0
            return np.where(over, excess, 0.0).sum(axis=1), over.sum(axis=1).astype(np.float64)

        return replay.memo(("velocity_excess", robot.name), compute)


class FootSlidingConfig(TermConfig):
    weight: float = Field(1.70, ge=0, description="points per dm/s (paper: boundary 5.8716)")
    contact_height: float = Field(PLANTED_HEIGHT, gt=0, description="m: a sole point lower than this can be "
                                                                    "planted (paper: 5 cm)")
    max_vertical_speed: float = Field(PLANTED_VERTICAL_SPEED, gt=0, description="m/s: a sole point rising or "
                                                                                 "landing faster is not planted")


class FootSliding(PenaltyTerm):
    """How fast planted feet slip, at the point they stand on.

    A sole point (a sole sphere's bottom) is planted while it is below ``contact_height`` and hardly moving
    vertically. A foot's slip in a frame is the horizontal speed of its slowest planted point: a foot rolling from
    heel to toe or pivoting on its ball keeps one point still and does not slip, a skating foot moves all of them.
    L = the median slip over the (frame, foot) pairs with a planted point, in dm/s; 0 when no foot is ever planted.

    The median rather than the mean: touch-down frames are fast and low, and on Unitree's LaFAN1 retargets they pull
    the mean to 10-26 cm/s while the typical planted slip is 3-7 cm/s. At the paper's weight a median slip of
    0.59 m/s (walking speed on a treadmill clip whose root does not move) costs 10 points.
    """

    name = "foot_sliding"
    unit = "dm/s"
    description = "median horizontal slip speed of planted feet"
    Config = FootSlidingConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        return planted_slip(replay, self.config.contact_height, self.config.max_vertical_speed) * 10.0

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        """The median slip of each window over its own (frame, foot) pairs, velocities taken over the whole clip."""
        if replay.length < 2:
            return np.zeros(starts.size)
        slip, standing = planted_slips(replay, self.config.contact_height, self.config.max_vertical_speed)
        frames = np.minimum(starts[:, None] + np.arange(min(length, replay.length)), replay.length - 1)  # (W, L)
        # Each window's planted slips first in its sorted row (the others are inf): the median is their middle.
        values = np.sort(np.where(standing, slip, np.inf)[frames].reshape(starts.size, -1), axis=1)
        count = standing[frames].reshape(starts.size, -1).sum(axis=1)
        rows = np.arange(starts.size)
        some = np.maximum(count, 1)
        middle = (values[rows, (some - 1) // 2] + values[rows, some // 2]) / 2
        return np.where(count > 0, middle, 0.0) * 10.0


class SelfCollisionConfig(TermConfig):
    weight: float = Field(0.17, ge=0, description="points per cm (paper: boundary 5.8343)")


class SelfCollision(PenaltyTerm):
    """Mean over frames of the summed depth of the robot's self contacts (links pushed into each other), in cm.

    Real retargets brush wrists on the hips and press upper arms into the chest (LaFAN1 0.03-0.6 cm, holosoma's box
    lift 2.2 cm, on the collision model fitted to Unitree's meshes); at the paper's light weight only arms buried in
    the body for most of a clip (about 60 cm summed per frame) cost 10 points."""

    name = "self_collision"
    unit = "cm"
    description = "mean summed depth of self contacts"
    Config = SelfCollisionConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        return float(replay.self_penetration.mean() * 100.0)

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        return window_means(replay.self_penetration, starts, length) * 100.0


class JerkConfig(TermConfig):
    weight: float = Field(0.28, ge=0, description="points per 100 rad/s³ (paper: boundary 3.6025)")
    rate_hz: float = Field(30.0, gt=0, description="Hz: the joint tracks are resampled to this rate first, so noise "
                                                   "of a given size costs the same at any recording rate")


class Jerk(PenaltyTerm):
    """Mean magnitude of the third time derivative of the joint positions, over frames and joints, in 100 rad/s³.

    The derivative is the third finite difference ``Δ³q · rate³`` of the joint tracks resampled (cubically) to
    ``rate_hz``: exact for a cubic trajectory, and as sensitive to frame-to-frame noise as a derivative can be, which
    is what this term is for. A third difference grows with the cube of the rate, so without the fixed rate the same
    0.5 mrad of mocap noise would cost 64 times more at 120 fps than at 30. Real motion is jerky too (LaFAN1: walk 1.6,
    run 6, dance 10 at 30 fps); at the paper's light weight only noise of about 0.1 rad on most upper-body joints
    (36 units) costs 10 points.
    """

    name = "jerk"
    unit = "100 rad/s³"
    description = "mean |third difference| of the joint positions at a fixed rate"
    Config = JerkConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        jerk = self._per_sample(replay)
        return float(jerk.mean()) if jerk.size else 0.0

    def windows(self, replay: Replay, robot: RobotSpec, starts: np.ndarray, length: int) -> np.ndarray:
        """Each window's mean over the third differences of the whole clip's resampled tracks that lie within it."""
        rate = self.config.rate_hz
        jerk = self._per_sample(replay)  # (T'-3,): samples k..k+3
        if not jerk.size:
            return np.zeros(starts.size)
        # A difference lies within the window when its four samples do: sample times k/rate in [start, stop) / fps.
        first = np.ceil(starts * rate / replay.fps - 1e-9).astype(np.int64)
        last = np.floor((np.minimum(starts + length, replay.length) - 1) * rate / replay.fps + 1e-9).astype(np.int64)
        count = np.clip(last - first - 2, 0, None)
        total = np.concatenate([[0.0], np.cumsum(jerk)])
        begin = np.clip(first, 0, jerk.size)
        sums = total[np.clip(begin + count, 0, jerk.size)] - total[begin]
        return np.divide(sums, count, out=np.zeros(starts.size), where=count > 0)

    def _per_sample(self, replay: Replay) -> np.ndarray:
        """(T'-3,) the mean |Δ³q|·rate³ over the joints (100 rad/s³) at each sample of the tracks resampled to
        ``rate_hz``, the first of the four it spans; empty when fewer than four samples."""
        rate = self.config.rate_hz

        def compute() -> np.ndarray:
            joints = resample(replay.joint_pos, replay.fps, rate)
            if joints.shape[0] < 4:
                return np.empty(0)
            return np.abs(np.diff(joints, 3, axis=0)).mean(axis=1) * rate**3 / 100.0

        return replay.memo(("jerk", rate), compute)


BUILTIN_TERMS = (Floating, Penetration, VelocityViolation, FootSliding, SelfCollision, Jerk)
"""The six terms of the paper, in its order."""

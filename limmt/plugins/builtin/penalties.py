"""The built-in physics penalty terms. Formulas over a replay of T frames at ``fps``; each states its unit."""

from __future__ import annotations

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

import limmt
from limmt.penalties import PenaltyTerm
from limmt.plugins.hookspecs import Register
from limmt.replay import Replay
from limmt.robot import RobotSpec


class FloatingConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    contact_height: float = Field(0.05, gt=0, description="m: a foot whose lowest sole point is higher is off the "
                                                          "floor")
    window_s: float = Field(0.5, ge=0, description="s: airborne stretches up to this long (a jump's flight) cost "
                                                   "nothing")


class Floating(PenaltyTerm):
    """Share of the clip spent continuously airborne: both feet above ``contact_height`` for longer than
    ``window_s``. L = (frames in such stretches) / T."""

    name = "floating"
    unit = "fraction of frames (0-1)"
    description = "share of frames in airborne stretches longer than the window"
    Config = FloatingConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        airborne = replay.lowest_sole > self.config.contact_height
        if not airborne.any():
            return 0.0
        # Run lengths of the airborne stretches, from the edges of the 0/1 signal.
        edges = np.diff(np.concatenate([[0], airborne.astype(np.int8), [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        lengths = stops - starts
        long_runs = lengths > self.config.window_s * replay.fps
        return float(lengths[long_runs].sum() / replay.length)


class Penetration(PenaltyTerm):
    """Mean over frames of how deep the deepest robot point is below the floor (0 for frames above it)."""

    name = "penetration"
    unit = "m"
    description = "mean depth of the deepest point below the floor"

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        return float(replay.floor_penetration.mean())


class VelocityViolation(PenaltyTerm):
    """Mean amount by which joint speeds exceed the robot's velocity limits, over the (frame, joint) samples that
    exceed them; 0 when none does. The physics scorer also uses it as the hard constraint (above 0.05 rad/s the
    motion is mechanically impossible)."""

    name = "velocity"
    unit = "rad/s"
    description = "mean excess of joint speed over its limit, where exceeded"

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        excess = np.abs(replay.joint_vel) - robot.velocity_limits
        over = excess > 0
        return float(excess[over].mean()) if over.any() else 0.0


class FootSlidingConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    contact_height: float = Field(0.02, gt=0, description="m: a foot whose lowest sole point is lower can be planted")
    max_vertical_speed: float = Field(0.1, gt=0, description="m/s: a foot rising or landing faster is not planted")


class FootSliding(PenaltyTerm):
    """How fast planted feet slide: the median horizontal speed of a foot over the frames in which it is planted
    (sole below ``contact_height`` and hardly moving vertically), both feet pooled; 0 when no foot is ever planted.

    The median, not the paper's plain mean below 5 cm: lift-off and touch-down frames move fast while still near the
    floor, and on Unitree's LaFAN1 retargets they make the mean 17-37 cm/s even though the planted foot moves 3-7
    cm/s (median), which is what a tracker has to follow.
    """

    name = "foot_sliding"
    unit = "cm/s"
    description = "median horizontal speed of planted feet"
    Config = FootSlidingConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        if replay.length < 2:
            return 0.0
        velocity = np.gradient(replay.foot_pos, 1.0 / replay.fps, axis=0)  # (T, F, 3) m/s
        planted = (replay.sole_height < self.config.contact_height) & (
            np.abs(velocity[..., 2]) < self.config.max_vertical_speed)
        if not planted.any():
            return 0.0
        return float(np.median(np.linalg.norm(velocity[..., :2], axis=-1)[planted]) * 100.0)


class SelfCollision(PenaltyTerm):
    """Mean over frames of the summed depth of the robot's self contacts (links pushed into each other)."""

    name = "self_collision"
    unit = "cm"
    description = "mean summed depth of self contacts"

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        return float(replay.self_penetration.mean() * 100.0)


@limmt.hookimpl
def register_penalties(register: Register) -> None:
    for term in (Floating, Penetration, VelocityViolation, FootSliding, SelfCollision):
        register(term)

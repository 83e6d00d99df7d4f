"""An example limmt plugin: the ``nearest-pose`` tracker and the ``arm_reach`` physics penalty term.

A tracker is a ``Tracker`` subclass (``train``, ``evaluate`` returning one ``Rollout`` per test clip) registered from a
``register_trackers`` hook; a penalty term is a ``PenaltyTerm`` subclass registered from ``register_penalties``, which
the physics scorer then weighs like its own terms. Everything comes from ``limmt.plugin_api``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from limmt.plugin_api import (
    Clip,
    LimmtError,
    PenaltyTerm,
    Replay,
    RobotSpec,
    Rollout,
    TermConfig,
    Tracker,
    body_names,
    body_poses,
    hookimpl,
)

POSES = "poses.npy"

_CHUNK_ELEMENTS = 1 << 24
"""Elements of the (frames, poses, joints) difference block computed at once: 128 MB of float64."""


class NearestPoseConfig(BaseModel):
    model_config = ConfigDict(extra="forbid")

    stride: int = Field(1, ge=1, description="keep every stride-th training frame as a pose (fewer poses: larger "
                                             "errors)")


class NearestPose(Tracker):
    """A toy tracker: "trains" by storing the training clips' joint poses and plays, at each test frame, the stored
    pose closest to the reference (smallest mean absolute joint-angle error) with the reference's root. Its errors
    are real and depend on the training set, but nothing is simulated: it measures how well the training poses cover
    the test poses."""

    name = "nearest-pose"
    version = "0.1.0"
    description = "plays each test frame's nearest training pose (a toy: pose coverage, no physics)"
    Config = NearestPoseConfig

    config: NearestPoseConfig

    def train(self, clips: list[Clip], workdir: Path) -> Path:
        """Write the training poses, (N, ndof) joint angles, to ``workdir/poses.npy``; returns that path."""
        if not clips:
            raise LimmtError("nearest-pose needs at least one training clip")
        workdir.mkdir(parents=True, exist_ok=True)
        poses = np.concatenate([clip.qpos[:: self.config.stride, 7:] for clip in clips]).astype(np.float64)
        np.save(workdir / POSES, poses)
        return workdir / POSES

    def evaluate(self, artifact: Any, clips: list[Clip], workdir: Path) -> list[Rollout]:
        """Per test clip, the reference's root with the nearest training pose at every frame, and its errors."""
        poses = np.load(artifact)
        names = body_names(self.robot)
        keys = [names.index(body) for body in self.robot.key_bodies]
        root = names.index(self.robot.root_body)
        return [self._rollout(clip, poses, keys, root) for clip in clips]

    def _rollout(self, clip: Clip, poses: np.ndarray, keys: list[int], root: int) -> Rollout:
        reference = clip.qpos.astype(np.float64)
        played = reference.copy()
        played[:, 7:] = poses[_nearest(reference[:, 7:], poses)]
        reference_bodies, _ = body_poses(reference, self.robot)
        played_bodies, _ = body_poses(played, self.robot)
        # Relative to the root body, as limmt's root-relative MPKPE reads it.
        local = (played_bodies[:, keys] - played_bodies[:, [root]]) - (reference_bodies[:, keys]
                                                                       - reference_bodies[:, [root]])
        return Rollout(
            clip=clip.name, frames=clip.length, bodies=self.robot.key_bodies, qpos=played,
            joint_error=np.abs(played[:, 7:] - reference[:, 7:]).mean(axis=1),
            body_error=np.linalg.norm(played_bodies[:, keys] - reference_bodies[:, keys], axis=2),
            body_error_local=np.linalg.norm(local, axis=2),
            height_error=np.abs(played_bodies[:, keys, 2] - reference_bodies[:, keys, 2]),
        )


def _nearest(frames: np.ndarray, poses: np.ndarray) -> np.ndarray:
    """(T,) index of the pose in ``poses`` (N, n) with the smallest mean absolute difference to each frame (T, n)."""
    rows = max(1, _CHUNK_ELEMENTS // (poses.shape[0] * poses.shape[1]))
    return np.concatenate([np.abs(frames[start:start + rows, None] - poses[None]).sum(axis=2).argmin(axis=1)
                           for start in range(0, frames.shape[0], rows)])


class ArmReachConfig(TermConfig):
    weight: float = Field(0.0, ge=0, description="points per m; 0 (the default) records the term without changing "
                                                 "S_phy")
    hands: tuple[str, ...] = Field(("left_wrist_yaw_link", "right_wrist_yaw_link"), min_length=1,
                                   description="the bodies whose reach is measured")
    anchor: str = Field("torso_link", description="the body reach is measured from")
    radius: float = Field(0.45, gt=0, description="m: horizontal distance from the anchor a hand reaches for free")


class ArmReach(PenaltyTerm):
    """How far the hands reach horizontally beyond ``radius`` from the torso: per frame the largest excess over the
    hands, averaged over frames. Long horizontal reaches shift the centre of mass and are hard to track."""

    name = "arm_reach"
    unit = "m"
    description = "mean horizontal hand reach beyond the radius from the torso"
    Config = ArmReachConfig

    config: ArmReachConfig

    def __call__(self, replay: Replay, robot: RobotSpec) -> float:
        wanted = (*self.config.hands, self.config.anchor)
        unknown = [body for body in wanted if body not in replay.body_names]
        if unknown:
            raise LimmtError(f"arm_reach: {robot.name} has no bodies {', '.join(unknown)}")
        hands = replay.body_pos[:, [replay.body_names.index(body) for body in self.config.hands], :2]
        anchor = replay.body_pos[:, [replay.body_names.index(self.config.anchor)], :2]
        excess = np.linalg.norm(hands - anchor, axis=2) - self.config.radius
        return float(np.clip(excess, 0.0, None).max(axis=1).mean())


@hookimpl
def register_trackers(register):
    register(NearestPose)


@hookimpl
def register_penalties(register):
    register(ArmReach)

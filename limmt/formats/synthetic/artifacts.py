"""The labelled artifacts of the synthetic dataset, each added to a clean clip over a stretch of it.

Each artifact is sized past the boundary of its physics term (paper §4.5) and lasts for a stretch of at least
:data:`ARTIFACT_SHARE` of the clip; the units of their magnitudes are in :mod:`limmt.formats.synthetic`.
"""

from __future__ import annotations

import math

import numpy as np

from limmt.formats.synthetic.motions import JOINT_MARGIN, MAX_DRAWS, OUTWARD, SIDES, Pose
from limmt.robot.replay import Replayer
from limmt.robot.spec import ROOT_DIM, RobotSpec
from limmt.timeseries import finite_differences

ARTIFACTS = ("floating", "penetration", "foot_sliding", "velocity_spike", "jitter", "self_collision", "too_short")

DOWN_HEIGHT = 0.02
"""m: a foot whose lowest sole point is below this counts as down on the floor."""
RAMP_S = 0.2
"""s: the cosine ramps into and out of an artifact stretch, so only the stretch itself carries the artifact's size."""
ARTIFACT_SHARE = 0.7
"""The least share of a clip an artifact's stretch covers."""
BURIED_DEPTH = 0.6
"""m: the least summed self-penetration of the self_collision artifact's pose."""
_JITTER_JOINTS = ("waist_yaw", "waist_roll", "waist_pitch", "left_shoulder_pitch", "left_elbow", "left_wrist_roll",
                  "left_wrist_pitch", "left_wrist_yaw", "right_shoulder_pitch", "right_elbow", "right_wrist_roll",
                  "right_wrist_pitch", "right_wrist_yaw")
"""Joints the jitter artifact shakes: the waist and arms but the shoulder roll and yaw, which would swing the arms
into the legs."""
JITTER_BRUSH = 0.01
"""m: the most mean summed self-penetration a jittered clip may have (hands brushing the thighs now and then)."""
_SPIKE_JOINTS = {"waist_yaw": 0.0, "left_hip_yaw": 1.0, "right_hip_yaw": -1.0, "left_knee": 1.0, "right_knee": 1.0}
"""Joints a velocity spike may hit, with the direction it may jump them (0: either): ranges wide enough for a
one-frame jump past the speed limit, in directions that lift the foot or turn it outward, never into the floor or the
other leg."""


def _window(frames: int, start: int, stop: int, ramp: int) -> np.ndarray:
    """(T,) 1 on frames ``[start, stop)``, cosine ramps of ``ramp`` frames on either side (cut at the clip's ends)."""
    index = np.arange(frames)
    outside = np.maximum(start - index, index - (stop - 1)).clip(min=0)
    return np.where(outside >= ramp, 0.0, (1 + np.cos(np.pi * outside / max(ramp, 1))) / 2)


def _stretch(rng: np.random.Generator, frames: int) -> tuple[int, int]:
    """Random frames ``[start, stop)`` covering from ``ARTIFACT_SHARE`` of the clip to all of it."""
    length = int(rng.integers(math.ceil(ARTIFACT_SHARE * frames), frames + 1))
    start = int(rng.integers(0, frames - length + 1))
    return start, start + length


class Artifacts:
    """The artifact half of :class:`~limmt.formats.synthetic.Synthesizer`: one labelled artifact added to a clip."""

    robot: RobotSpec
    fps: float
    replayer: Replayer
    limits: np.ndarray  # (ndof, 2) joint position limits, rad
    speed_limits: np.ndarray  # (ndof,) joint speed limits, rad/s

    def inject(self, rng: np.random.Generator, artifact: str, qpos: np.ndarray,
               lowest_sole: np.ndarray) -> tuple[np.ndarray, float, tuple[int, int]]:
        """Add one artifact to a clean clip.

        Args:
            qpos: (T, 36) the clean clip.
            lowest_sole: (T,) its lowest sole height, m (from :meth:`motion`).

        Returns:
            The (T', 36) qpos with the artifact, its magnitude (units in :mod:`limmt.formats.synthetic`) and the frames
            ``[start, stop)`` it affects at full size.
        """
        qpos = qpos.copy()
        frames, fps, ramp = qpos.shape[0], self.fps, int(RAMP_S * self.fps)
        if artifact == "floating":
            whole = rng.random() < 0.5
            start, stop = (0, frames) if whole else _stretch(rng, frames)
            magnitude = rng.uniform(0.1, 0.5)
            qpos[:, 2] += magnitude * _window(frames, start, stop, ramp)
        elif artifact == "penetration":
            start, stop = _stretch(rng, frames)
            magnitude = rng.uniform(0.08, 0.15)
            qpos[:, 2] -= magnitude * _window(frames, start, stop, ramp)
        elif artifact == "foot_sliding":
            start, stop = _stretch(rng, frames)
            magnitude = rng.uniform(0.7, 1.5)
            heading = rng.uniform(-np.pi, np.pi)
            speed = magnitude * _window(frames, start, stop, ramp) * (lowest_sole < DOWN_HEIGHT)
            drift = np.cumsum(speed / fps)[:, None] * np.array([np.cos(heading), np.sin(heading)])
            qpos[:, :2] += np.concatenate([np.zeros((1, 2)), drift[:-1]])
        elif artifact == "velocity_spike":
            qpos, magnitude, (start, stop) = self._velocity_spike(rng, qpos)
        elif artifact == "jitter":
            start, stop = _stretch(rng, frames)
            magnitude = rng.uniform(0.15, 0.3)
            qpos = self._jitter(rng, qpos, start, stop, magnitude)
        elif artifact == "self_collision":
            qpos, magnitude, (start, stop) = self._self_collision(rng, qpos)
        elif artifact == "too_short":
            length = int(rng.integers(max(2, math.ceil(0.15 * fps)), math.ceil(0.5 * fps)))
            first = int(rng.integers(0, frames - length + 1))
            qpos = qpos[first : first + length]
            start, stop, magnitude = 0, length, length / fps
        else:
            raise ValueError(f"unknown artifact {artifact!r}; choose one of: {', '.join(ARTIFACTS)}")
        return qpos, float(magnitude), (start, stop)

    def _velocity_spike(self, rng: np.random.Generator, qpos: np.ndarray) -> tuple[np.ndarray, float, tuple[int, int]]:
        """Jump one joint away and back for 1-3 frames, so its speed by central differences passes its limit by a
        drawn excess of 1-6 rad/s (less where the joint's range has no room for it); the magnitude is the excess
        measured."""
        length = int(rng.integers(1, 4))
        start = int(rng.integers(1, qpos.shape[0] - length))
        span = slice(start, start + length)
        options = []
        for name, direction in _SPIKE_JOINTS.items():
            joint = self.robot.joint_names.index(f"{name}_joint")
            lower, upper = self.limits[joint] + np.array([JOINT_MARGIN, -JOINT_MARGIN])
            rooms = {1.0: upper - qpos[span, ROOT_DIM + joint].max(), -1.0: qpos[span, ROOT_DIM + joint].min() - lower}
            sign = max(rooms, key=rooms.__getitem__) if direction == 0.0 else direction
            options.append((rooms[sign] * self.fps / 2 - self.speed_limits[joint], joint, sign))
        reachable = [option for option in options if option[0] >= 1.0] or [max(options)]
        most, joint, sign = reachable[int(rng.integers(len(reachable)))]
        excess = min(rng.uniform(1.0, 6.0), most)
        qpos[span, ROOT_DIM + joint] += sign * 2 / self.fps * (self.speed_limits[joint] + excess)
        speed = np.abs(finite_differences(qpos[:, ROOT_DIM + joint : ROOT_DIM + joint + 1], self.fps)[0][:, 0])
        return qpos, float(speed.max() - self.speed_limits[joint]), (start - 1, start + length + 1)

    def _jitter(self, rng: np.random.Generator, qpos: np.ndarray, start: int, stop: int, std: float) -> np.ndarray:
        """White noise of ``std`` rad on the ``_JITTER_JOINTS`` over frames ``[start, stop)``; redrawn while the
        hands brush the body by more than ``JITTER_BRUSH`` on average, so the clip carries no second artifact."""
        joints = [self.robot.joint_names.index(f"{name}_joint") for name in _JITTER_JOINTS]
        columns = [ROOT_DIM + joint for joint in joints]
        limits = self.limits[joints]
        clean = qpos[start:stop, columns]
        for _ in range(MAX_DRAWS):
            noisy = qpos.copy()
            noisy[start:stop, columns] = np.clip(clean + rng.normal(0.0, std, clean.shape),
                                                 limits[:, 0] + JOINT_MARGIN, limits[:, 1] - JOINT_MARGIN)
            if self.replayer.replay(noisy, self.fps).self_penetration.mean() <= JITTER_BRUSH:
                return noisy
        raise RuntimeError(f"{MAX_DRAWS} draws of jitter all brought the limbs into contact")

    def _self_collision(self, rng: np.random.Generator, qpos: np.ndarray) -> tuple[np.ndarray, float, tuple[int, int]]:
        """Blend the arms, over a stretch of the clip, into a pose that buries them in the torso and each other
        (shoulders pitched forward and rolled and turned inward, elbows overstretched): at least ``BURIED_DEPTH`` of
        summed penetration in every frame of the stretch. The magnitude is the deepest summed self-penetration of a
        frame, from a replay."""
        frames = qpos.shape[0]
        start, stop = _stretch(rng, frames)
        weight = _window(frames, start, stop, int(RAMP_S * self.fps))[:, None]
        arms = slice(ROOT_DIM + 15, ROOT_DIM + 29)
        for _ in range(MAX_DRAWS):
            pose = Pose(self.robot, 1)
            pitch, inward, turn, elbow = (rng.uniform(0.8, 1.4), rng.uniform(0.8, 1.4), rng.uniform(0.5, 1.0),
                                          rng.uniform(0.5, 0.9))
            for side in SIDES:
                pose[f"{side}_shoulder_pitch"] = -pitch
                pose[f"{side}_shoulder_roll"] = -OUTWARD[side] * inward
                pose[f"{side}_shoulder_yaw"] = -OUTWARD[side] * turn
                pose[f"{side}_elbow"] = -elbow
            buried = qpos.copy()
            buried[:, arms] = (1 - weight) * qpos[:, arms] + weight * pose.q[:, 15:29]
            depth = self.replayer.replay(buried, self.fps).self_penetration
            if depth[start:stop].min() >= BURIED_DEPTH:
                return buried, float(depth[start:stop].max()), (start, stop)
        raise RuntimeError(f"{MAX_DRAWS} draws of the buried-arms pose all stayed under {BURIED_DEPTH} m")

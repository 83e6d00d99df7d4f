"""Synthetic G1 motion: the embedded default dataset of the demo and the tests, with labelled artifacts.

Every clip is one behaviour, built as joint trajectories with numpy, then put on the floor with one forward-kinematics
replay: the root height puts the lowest sole point at 0 (jumps leave the floor on a ballistic root height), and the
root moves horizontally exactly as far as keeps the lower foot, the stance foot, from sliding. Walking therefore
advances only by what the legs push.

Behaviours: ``stand`` (arm and waist motion), ``squat``, ``step`` (stepping in place), ``walk``, ``turn`` (stepping
while the root yaws, the stance foot turned back by its hip yaw), ``jump`` (crouch, push, 0.25-0.4 s of flight,
landing; 1-3 jumps), ``dance`` (bounce, sway and arm motion at mixed frequencies).

A share of the clips carries exactly one artifact, labelled with its size. The artifacts are sized as a curation
filter should catch them with its default settings: each lies past the boundary of its physics term (paper §4.5),
and since the terms are means or medians over a clip, each lasts for a stretch of at least 70 % of it.
``labels/artifact_magnitude`` units:

    ``none``            0
    ``floating``        m: how far the root is lifted (the whole clip, or a stretch of it)
    ``penetration``     m: how far the root is lowered into the floor
    ``foot_sliding``    m/s: horizontal root drift while the feet are down, 0.7-1.5 m/s (a treadmill clip whose
                        root stands still slides its feet at walking speed)
    ``velocity_spike``  rad/s: by how much the spiked joint's speed (central differences) exceeds its limit
    ``jitter``          rad: standard deviation of white noise on the waist and arm joints, 0.15-0.3 rad (legs
                        untouched, so the feet stay put; the hands may brush the thighs)
    ``self_collision``  m: the largest summed self-penetration depth of a frame while the arms are buried in the
                        torso and each other
    ``too_short``       s: the clip's duration, under 0.5 s

Clip ``i`` of seed ``s`` depends only on ``(s, i)``: its motion comes from ``numpy.random.default_rng([s, i, 0])`` and
its artifact from ``default_rng([s, i, 1])``, so a clip's motion is the same with or without its artifact.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from limmt.formats.clip import Clip
from limmt.formats.corpus import Corpus
from limmt.formats.producer import Producer
from limmt.replay import Replay, Replayer
from limmt.robot import ROOT_DIM, RobotSpec, load_robot
from limmt.timeseries import finite_differences

VERSION = "2"
"""Bump when the same seed would give other clips."""

BEHAVIOURS = ("stand", "squat", "step", "walk", "turn", "jump", "dance")
ARTIFACTS = ("floating", "penetration", "foot_sliding", "velocity_spike", "jitter", "self_collision", "too_short")

GRAVITY = 9.81
"""m/s²."""
JOINT_MARGIN = 0.02
"""rad kept clear of each position limit."""
DOWN_HEIGHT = 0.02
"""m: a foot whose lowest sole point is below this counts as down on the floor."""
PROVISIONAL_HEIGHT = 0.8
"""m: root height of the forward-kinematics replay, before the clip is put on the floor."""
MAX_DRAWS = 20
"""Draws of a behaviour's parameters, or of jitter noise, before giving up on one without self contact."""
RAMP_S = 0.2
"""s: the cosine ramps into and out of an artifact stretch, so only the stretch itself carries the artifact's size."""
ARTIFACT_SHARE = 0.7
"""The least share of a clip an artifact's stretch covers."""
BURIED_DEPTH = 0.6
"""m: the least summed self-penetration of the self_collision artifact's pose."""

# Neutral stance: knees slightly bent with the feet flat; arms out by enough that the hands clear the thighs.
_NEUTRAL = {"hip_pitch": -0.15, "knee": 0.3, "ankle_pitch": -0.15, "shoulder_roll": 0.25, "elbow": 0.8}
_SIDES = ("left", "right")
_OUTWARD = {"left": 1.0, "right": -1.0}
"""Sign of a roll joint angle that moves the limb away from the body's midline."""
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


@dataclass(frozen=True)
class SyntheticClip:
    """A synthetic clip with its labels.

    Attributes:
        clip: the motion (source ``synthetic``).
        behaviour: one of :data:`BEHAVIOURS`.
        artifact: one of :data:`ARTIFACTS`, or ``none``.
        magnitude: the artifact's size, in the unit the module docstring gives; 0 for ``none``.
        stretch: frames ``[start, stop)`` the artifact affects at full size; ``(0, 0)`` for ``none``.
    """

    clip: Clip
    behaviour: str
    artifact: str
    magnitude: float
    stretch: tuple[int, int]


@dataclass(frozen=True)
class _Motion:
    """A behaviour's output before it is put on the floor.

    Attributes:
        joints: (T, 29) joint angles, rad.
        yaw: (T,) root heading, rad.
        flight: (T,) frames with both feet in the air.
        lift: (T,) ballistic root height above the take-off height during flight, m; 0 elsewhere.
    """

    joints: np.ndarray
    yaw: np.ndarray
    flight: np.ndarray
    lift: np.ndarray


class _Pose:
    """Joint angles (T, 29) addressed by name without the ``_joint`` suffix, starting from the neutral stance."""

    def __init__(self, robot: RobotSpec, frames: int) -> None:
        self.index = {name.removesuffix("_joint"): i for i, name in enumerate(robot.joint_names)}
        self.q = np.zeros((frames, robot.ndof))
        for side in _SIDES:
            self.leg(side, _NEUTRAL["hip_pitch"], _NEUTRAL["knee"])
            self[f"{side}_shoulder_roll"] = _OUTWARD[side] * _NEUTRAL["shoulder_roll"]
            self[f"{side}_elbow"] = _NEUTRAL["elbow"]

    def __getitem__(self, name: str) -> np.ndarray:
        return self.q[:, self.index[name]]

    def __setitem__(self, name: str, value: np.ndarray | float) -> None:
        self.q[:, self.index[name]] = value

    def leg(self, side: str, hip_pitch: np.ndarray | float, knee: np.ndarray | float,
            roll: np.ndarray | float = 0.0) -> None:
        """Set a leg's pitch chain with the ankle keeping the sole parallel to the floor (the pitch angles sum to 0)
        and its roll with the ankle roll undoing the hip roll."""
        self[f"{side}_hip_pitch"] = hip_pitch
        self[f"{side}_knee"] = knee
        self[f"{side}_ankle_pitch"] = -(np.asarray(hip_pitch) + np.asarray(knee))
        self[f"{side}_hip_roll"] = roll
        self[f"{side}_ankle_roll"] = -np.asarray(roll)

    def crouch(self, side: str, depth: np.ndarray | float, roll: np.ndarray | float = 0.0) -> None:
        """Bend a leg by ``depth`` rad at the hip (twice at the knee), which keeps the ankle under the hip."""
        self.leg(side, _NEUTRAL["hip_pitch"] - np.asarray(depth), _NEUTRAL["knee"] + 2 * np.asarray(depth), roll)


def _sines(rng: np.random.Generator, t: np.ndarray, amplitude: tuple[float, float], frequency: tuple[float, float],
           count: int = 2) -> np.ndarray:
    """(T,) a sum of ``count`` sines of random amplitude (rad), frequency (Hz) and phase."""
    amp = rng.uniform(*amplitude, count)[:, None]
    freq = rng.uniform(*frequency, count)[:, None]
    phase = rng.uniform(0, 2 * np.pi, count)[:, None]
    return (amp * np.sin(2 * np.pi * freq * t + phase)).sum(axis=0) / count


def _arm_motion(rng: np.random.Generator, pose: _Pose, t: np.ndarray, amplitude: float,
                frequency: tuple[float, float]) -> None:
    """Free arm and waist motion; the shoulder roll only ever opens outward from neutral and the elbows only raise
    the hands, so the hands clear the body."""
    for side in _SIDES:
        pose[f"{side}_shoulder_pitch"] = _sines(rng, t, (0.3 * amplitude, amplitude), frequency) - 0.2 * amplitude
        # An offset as large as the sines' amplitude keeps the opening and the elbow lift one-signed.
        opening = 0.3 * amplitude + _sines(rng, t, (0.1 * amplitude, 0.3 * amplitude), frequency)
        pose[f"{side}_shoulder_roll"] = _OUTWARD[side] * (_NEUTRAL["shoulder_roll"] + opening)
        pose[f"{side}_shoulder_yaw"] = _sines(rng, t, (0.0, 0.4 * amplitude), frequency)
        raise_ = 0.5 * amplitude + _sines(rng, t, (0.1 * amplitude, 0.5 * amplitude), frequency)
        pose[f"{side}_elbow"] = _NEUTRAL["elbow"] - raise_
        pose[f"{side}_wrist_roll"] = _sines(rng, t, (0.0, 0.5), frequency)
    pose["waist_yaw"] = _sines(rng, t, (0.0, 0.3), frequency)
    pose["waist_roll"] = _sines(rng, t, (0.0, 0.08), frequency)


def _still(frames: int, yaw: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Yaw, flight and lift tracks of a clip that stays on the ground facing ``yaw``."""
    return np.full(frames, yaw), np.zeros(frames, dtype=bool), np.zeros(frames)


def _stand(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    pose = _Pose(robot, t.size)
    _arm_motion(rng, pose, t, rng.uniform(0.3, 0.9), (0.15, 0.8))
    return _Motion(pose.q, *_still(t.size, rng.uniform(-np.pi, np.pi)))


def _squat(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    pose = _Pose(robot, t.size)
    depth = rng.uniform(0.3, 0.6)
    bend = depth * (1 - np.cos(2 * np.pi * rng.uniform(0.25, 0.5) * t)) / 2
    for side in _SIDES:
        pose.crouch(side, bend)
        # Arms reach forward as the hips go down, as people balance a squat.
        pose[f"{side}_shoulder_pitch"] = -rng.uniform(0.8, 1.5) * bend / depth
    pose["waist_pitch"] = 0.4 * bend
    return _Motion(pose.q, *_still(t.size, rng.uniform(-np.pi, np.pi)))


STANCE_SHARE = 0.6
"""Share of a gait cycle each foot is down: 0.1 of a cycle of double support at each step."""


SWING_HOLD = 0.2
"""Share of the swing at its start and at its end in which the swing foot stays above its footprint, rising or
setting down, before and after it travels."""


def _smootherstep(x: np.ndarray) -> np.ndarray:
    """0 to 1 over ``x`` in [0, 1] (clipped) with zero speed and acceleration at both ends, so joining segments adds
    no jerk spike."""
    x = np.clip(x, 0.0, 1.0)
    return x**3 * (10 - 15 * x + 6 * x**2)


def _hip_travel(swing: np.ndarray) -> np.ndarray:
    """(T,) how far the swing foot has travelled, 0 to 1, over the swing progress ``swing`` (0 to 1): it rests for
    :data:`SWING_HOLD` at either end of the swing in between."""
    return _smootherstep((swing - SWING_HOLD) / (1 - 2 * SWING_HOLD))


def _hip_travel_rate(swing: np.ndarray) -> np.ndarray:
    """(T,) the derivative of :func:`_hip_travel` by the swing progress."""
    travel = np.clip((swing - SWING_HOLD) / (1 - 2 * SWING_HOLD), 0.0, 1.0)
    return 30 * travel**2 * (1 - travel) ** 2 / (1 - 2 * SWING_HOLD)


def _single_support_weight(step: np.ndarray) -> np.ndarray:
    """(T,) when the root may yaw over a step (``step`` runs 0 to 0.5 from one touch-down to the next), mean 1: only
    while the swing foot travels, not in double support, where two planted feet pin the pelvis's heading, nor while
    the swing foot hangs low over a footprint."""
    double = STANCE_SHARE - 0.5
    single = np.clip((step - double) / (0.5 - double), 0.0, 1.0)  # the other leg's swing progress
    return _hip_travel_rate(single) * 0.5 / (0.5 - double)


def _hip_swing(cycle: np.ndarray, swing: np.ndarray, stride: float) -> np.ndarray:
    """(T,) hip pitch about neutral over a gait cycle, rad.

    In stance (``cycle`` below :data:`STANCE_SHARE`) it grows at a constant rate from ``-stride`` (leg in front) to
    ``+stride`` (leg behind), so the foot moves back under the body at constant speed. In swing (``swing`` runs 0 to
    1) it keeps that rate, which holds the foot still on the ground as the body moves on, less a smooth step that
    carries the foot forward between the holds at either end of the swing.
    """
    rate = 2 * stride / STANCE_SHARE * (1 - STANCE_SHARE)  # the stance rate per unit of swing progress
    swinging = stride + rate * swing - (2 * stride + rate) * _hip_travel(swing)
    return np.where(cycle < STANCE_SHARE, -stride + 2 * stride * cycle / STANCE_SHARE, swinging)


def _gait(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec, stride: float, turn_rate: float) -> _Motion:
    """Alternating steps: each hip swings by ``stride`` rad about neutral, the swing leg folds to lift its foot, the
    arms swing against the legs; the root yaws at ``turn_rate`` rad/s on average, in single support only, while the
    stance foot's hip yaw turns it back, so a planted foot keeps its heading.

    Each leg is down for :data:`STANCE_SHARE` of the cycle, the legs half a cycle apart.
    """
    pose = _Pose(robot, t.size)
    cadence = rng.uniform(0.7, 1.0)  # gait cycles per second, two steps each
    start = rng.uniform(0, 1)
    fold = rng.uniform(0.3, 0.45)  # hip flexion of mid-swing, rad
    arm_swing = max(stride * rng.uniform(1.0, 1.8), rng.uniform(0.1, 0.3))
    dt = np.gradient(t)
    turning = _single_support_weight((cadence * t + start) % 0.5)
    for side, offset in zip(_SIDES, (0.0, 0.5)):
        cycle = (cadence * t + start + offset) % 1.0  # 0 at touch-down
        swing = np.clip((cycle - STANCE_SHARE) / (1 - STANCE_SHARE), 0.0, 1.0)
        lift = _smootherstep(1 - np.abs(2 * swing - 1)) * (swing > 0)  # 0 in stance, 1 in mid-swing
        hip = _NEUTRAL["hip_pitch"] + _hip_swing(cycle, swing, stride) - fold * lift
        pose.leg(side, hip, _NEUTRAL["knee"] + 2 * fold * lift, roll=_OUTWARD[side] * 0.04)
        # The foot's heading is root yaw + hip yaw: held while the foot is down or above its footprint, caught up
        # while it travels (the rate factor has mean 1 over a cycle).
        catch_up = _hip_travel_rate(swing) / (1 - STANCE_SHARE)
        hip_yaw = np.cumsum(turn_rate * (catch_up - turning) * dt)
        pose[f"{side}_hip_yaw"] = hip_yaw - hip_yaw.mean()
        # The arm is furthest forward when its leg is furthest back, at the end of stance.
        pose[f"{side}_shoulder_pitch"] = -arm_swing * np.cos(2 * np.pi * (cycle - STANCE_SHARE))
    yaw, flight, no_lift = _still(t.size, rng.uniform(-np.pi, np.pi))
    return _Motion(pose.q, yaw + turn_rate * np.cumsum(turning * dt), flight, no_lift)


def _step(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    return _gait(rng, t, robot, stride=0.0, turn_rate=0.0)


def _walk(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    return _gait(rng, t, robot, stride=rng.uniform(0.2, 0.35), turn_rate=rng.uniform(-0.15, 0.15))


def _turn(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    return _gait(rng, t, robot, stride=rng.uniform(0.0, 0.1), turn_rate=rng.choice([-1, 1]) * rng.uniform(0.4, 0.9))


def _keyframes(t: np.ndarray, times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """(T,) a track through ``values`` at ``times``, each segment a :func:`_smootherstep`."""
    segment = np.clip(np.searchsorted(times, t, side="right") - 1, 0, times.size - 2)
    s = (t - times[segment]) / (times[segment + 1] - times[segment])
    return values[segment] + (values[segment + 1] - values[segment]) * _smootherstep(s)


def _jump_schedule(rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, list[tuple[float, float]]]:
    """Keyframe times (s) and leg bends (rad) of 1-3 jumps, and the (take-off, landing) times of each flight, s."""
    times, values, flights = [0.0], [0.0], []
    for _ in range(int(rng.integers(1, 4))):
        air, absorb = rng.uniform(0.25, 0.4), rng.uniform(0.3, 0.5)
        # rest, crouch, push to take-off, tuck and stretch in the air, absorb the landing, stand up
        steps = [(rng.uniform(0.3, 0.8), 0.0), (rng.uniform(0.4, 0.6), rng.uniform(0.4, 0.6)),
                 (rng.uniform(0.2, 0.3), 0.0), (air / 2, 0.2), (air / 2, 0.0),
                 (absorb / 2, rng.uniform(0.3, 0.5)), (absorb / 2, 0.0)]
        for index, (duration, value) in enumerate(steps):
            if index == 3:
                flights.append((times[-1], times[-1] + air))
            times.append(times[-1] + duration)
            values.append(value)
    times.append(times[-1] + rng.uniform(0.3, 0.8))
    values.append(0.0)
    return np.array(times), np.array(values), flights


def _jump(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    """Jumps in place; the clip lasts as long as its jump schedule (``t`` gives only the frame rate)."""
    fps = 1.0 / (t[1] - t[0])
    times, values, flights = _jump_schedule(rng)
    t = np.arange(int(times[-1] * fps)) / fps
    bend = _keyframes(t, times, values)
    pose = _Pose(robot, t.size)
    for side in _SIDES:
        pose.crouch(side, bend)
        pose[f"{side}_shoulder_pitch"] = 1.5 * bend  # arms back in the crouch, swung forward by the push
    flight, lift = np.zeros(t.size, dtype=bool), np.zeros(t.size)
    for take_off, landing in flights:
        air = (t >= take_off) & (t < landing)
        tau = t[air] - take_off
        flight |= air
        lift[air] = GRAVITY * tau * (landing - take_off - tau) / 2  # ballistic: v0 = g * flight time / 2
    return _Motion(pose.q, np.full(t.size, rng.uniform(-np.pi, np.pi)), flight, lift)


def _dance(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    pose = _Pose(robot, t.size)
    beat = rng.uniform(0.8, 2.0)  # Hz
    bounce = rng.uniform(0.05, 0.25) * (1 - np.cos(2 * np.pi * beat * t)) / 2
    # Both legs roll the same way: a parallelogram that sways the pelvis sideways with both feet flat.
    sway = rng.uniform(0.03, 0.12) * np.sin(2 * np.pi * beat * rng.choice([0.25, 0.5]) * t + rng.uniform(0, 2 * np.pi))
    for side in _SIDES:
        pose.crouch(side, bounce, roll=sway)
    _arm_motion(rng, pose, t, rng.uniform(0.5, 1.2), (beat / 4, beat))
    pose["waist_yaw"] = _sines(rng, t, (0.1, 0.5), (beat / 4, beat / 2))
    return _Motion(pose.q, *_still(t.size, rng.uniform(-np.pi, np.pi)))


_BEHAVIOUR_FUNCTIONS: dict[str, Callable[[np.random.Generator, np.ndarray, RobotSpec], _Motion]] = {
    "stand": _stand, "squat": _squat, "step": _step, "walk": _walk, "turn": _turn, "jump": _jump, "dance": _dance,
}


def _yaw_quaternion(yaw: np.ndarray) -> np.ndarray:
    """(T, 4) w, x, y, z quaternions of rotations by ``yaw`` rad about z."""
    zeros = np.zeros_like(yaw)
    return np.stack([np.cos(yaw / 2), zeros, zeros, np.sin(yaw / 2)], axis=1)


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


class Synthesizer:
    """Builds synthetic clips of one robot at one frame rate; build once and reuse (it holds a replayer)."""

    def __init__(self, fps: float = 30.0, robot: RobotSpec | str = "g1") -> None:
        self.robot = load_robot(robot) if isinstance(robot, str) else robot
        self.fps = float(fps)
        self.replayer = Replayer(self.robot)
        self.limits = self.robot.position_limits
        self.speed_limits = self.robot.velocity_limits

    # ----------------------------------------------------------------------------------------------- clean motion

    def motion(self, rng: np.random.Generator, behaviour: str) -> tuple[np.ndarray, np.ndarray]:
        """A clean clip of ``behaviour`` on the floor.

        Redraws a motion whose links touch each other (rare: the behaviours keep the limbs apart), so clean clips
        carry no self contact.

        Returns:
            (T, 36) qpos and (T,) the height of its lowest sole point above the floor, m.
        """
        duration = rng.uniform(2.0, 10.0)
        t = np.arange(int(duration * self.fps)) / self.fps
        for _ in range(MAX_DRAWS):
            motion = _BEHAVIOUR_FUNCTIONS[behaviour](rng, t, self.robot)
            joints = np.clip(motion.joints, self.limits[:, 0] + JOINT_MARGIN, self.limits[:, 1] - JOINT_MARGIN)
            frames = joints.shape[0]
            qpos = np.concatenate([np.zeros((frames, 2)), np.full((frames, 1), PROVISIONAL_HEIGHT),
                                   _yaw_quaternion(motion.yaw), joints], axis=1)
            replay = self.replayer.replay(qpos, self.fps)
            if not replay.self_contacts.size:
                break
        else:
            raise RuntimeError(f"{MAX_DRAWS} draws of {behaviour!r} all had self contacts")
        qpos[:, 2] = self._root_height(replay, motion)
        qpos[:, :2] = self._root_travel(replay)
        return qpos, replay.lowest_sole + qpos[:, 2] - PROVISIONAL_HEIGHT

    @staticmethod
    def _root_height(replay: Replay, motion: _Motion) -> np.ndarray:
        """(T,) root height that puts the lowest sole point on the floor, or in flight, the take-off height plus the
        ballistic lift (the legs may fold under it)."""
        grounded = PROVISIONAL_HEIGHT - replay.lowest_sole
        frames = np.arange(grounded.size)
        on_ground = ~motion.flight
        # Folding the legs in the air must lift the feet, not lower the root; a frame that straddles take-off keeps the
        # whole ballistic lift above the floor.
        take_off = np.interp(frames, frames[on_ground], grounded[on_ground])
        return np.where(on_ground, grounded, np.maximum(take_off, grounded) + motion.lift)

    @staticmethod
    def _root_travel(replay: Replay) -> np.ndarray:
        """(T, 2) root horizontal position that holds the stance (lower) foot still: each frame the root moves by
        minus that foot's motion relative to it."""
        feet = replay.foot_pos[:, :, :2]
        stance = replay.sole_height[1:].argmin(axis=1)
        foot_step = (feet[1:] - feet[:-1])[np.arange(stance.size), stance]
        return np.concatenate([np.zeros((1, 2)), -np.cumsum(foot_step, axis=0)])

    # ----------------------------------------------------------------------------------------------- artifacts

    def inject(self, rng: np.random.Generator, artifact: str, qpos: np.ndarray,
               lowest_sole: np.ndarray) -> tuple[np.ndarray, float, tuple[int, int]]:
        """Add one artifact to a clean clip.

        Args:
            qpos: (T, 36) the clean clip.
            lowest_sole: (T,) its lowest sole height, m (from :meth:`motion`).

        Returns:
            The (T', 36) qpos with the artifact, its magnitude (units in the module docstring) and the frames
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
            pose = _Pose(self.robot, 1)
            pitch, inward, turn, elbow = (rng.uniform(0.8, 1.4), rng.uniform(0.8, 1.4), rng.uniform(0.5, 1.0),
                                          rng.uniform(0.5, 0.9))
            for side in _SIDES:
                pose[f"{side}_shoulder_pitch"] = -pitch
                pose[f"{side}_shoulder_roll"] = -_OUTWARD[side] * inward
                pose[f"{side}_shoulder_yaw"] = -_OUTWARD[side] * turn
                pose[f"{side}_elbow"] = -elbow
            buried = qpos.copy()
            buried[:, arms] = (1 - weight) * qpos[:, arms] + weight * pose.q[:, 15:29]
            depth = self.replayer.replay(buried, self.fps).self_penetration
            if depth[start:stop].min() >= BURIED_DEPTH:
                return buried, float(depth[start:stop].max()), (start, stop)
        raise RuntimeError(f"{MAX_DRAWS} draws of the buried-arms pose all stayed under {BURIED_DEPTH} m")

    # ----------------------------------------------------------------------------------------------- clips

    def clip(self, seed: int, index: int, *, behaviour: str | None = None, artifact: str | None = None,
             artifact_share: float = 0.3) -> SyntheticClip:
        """Clip ``index`` of ``seed``.

        Args:
            behaviour: force a behaviour instead of drawing one.
            artifact: force an artifact (or ``"none"``) instead of the one :func:`artifact_for` gives.
            artifact_share: the share of clips with an artifact, when ``artifact`` is not given.
        """
        motion_rng = np.random.default_rng([seed, index, 0])
        artifact_rng = np.random.default_rng([seed, index, 1])
        behaviour = behaviour or str(motion_rng.choice(BEHAVIOURS))
        if behaviour not in BEHAVIOURS:
            raise ValueError(f"unknown behaviour {behaviour!r}; choose one of: {', '.join(BEHAVIOURS)}")
        qpos, lowest_sole = self.motion(motion_rng, behaviour)
        if artifact is None:
            artifact = str(artifact_rng.choice(ARTIFACTS)) if has_artifact(index, artifact_share) else "none"
        magnitude, stretch = 0.0, (0, 0)
        if artifact != "none":
            qpos, magnitude, stretch = self.inject(artifact_rng, artifact, qpos, lowest_sole)
        clip = Clip(name=f"synth_{index:06d}_{behaviour}", fps=self.fps, qpos=qpos, source="synthetic")
        return SyntheticClip(clip, behaviour, artifact, magnitude, stretch)


def has_artifact(index: int, share: float) -> bool:
    """Whether clip ``index`` carries an artifact: spread evenly, so any first N clips hold ``round(N * share)``
    of them give or take one, and clip ``index`` does not depend on N."""
    return math.floor((index + 1) * share) > math.floor(index * share)


def synthesize(clips: int, seed: int, *, fps: float = 30.0, artifact_share: float = 0.3) -> Iterator[SyntheticClip]:
    """Clips ``0 .. clips - 1`` of ``seed``, one at a time."""
    if not 0.0 <= artifact_share <= 1.0:
        raise ValueError(f"artifact share must lie in [0, 1], got {artifact_share}")
    synthesizer = Synthesizer(fps)
    for index in range(clips):
        yield synthesizer.clip(seed, index, artifact_share=artifact_share)


def write_corpus(path: str | Path, clips: int, seed: int, *, fps: float = 30.0, artifact_share: float = 0.3,
                 provenance: dict[str, Any] | None = None, on_clip: Callable[[int], None] | None = None) -> Corpus:
    """A new corpus store at ``path`` of synthetic clips with the columns ``labels/artifact`` (str),
    ``labels/artifact_magnitude`` (float, units in the module docstring) and ``labels/behaviour`` (str).

    ``on_clip`` is called with the number of clips made so far, for progress display."""
    config = {"clips": clips, "seed": seed, "fps": fps, "artifact_share": artifact_share}
    corpus = Corpus.create(path, load_robot("g1"))
    artifacts, magnitudes, behaviours = [], [], []
    with corpus.writer(provenance={**(provenance or {}), "synthetic": config}) as writer:
        for done, item in enumerate(synthesize(clips, seed, fps=fps, artifact_share=artifact_share), start=1):
            if writer.append(item.clip):  # a repeat of a stored motion is skipped; its labels must be too
                artifacts.append(item.artifact)
                magnitudes.append(item.magnitude)
                behaviours.append(item.behaviour)
            if on_clip is not None:
                on_clip(done)
    producer = Producer(name="synthetic", version=VERSION, config=config)
    corpus.write_column("labels/artifact", artifacts, producer)
    corpus.write_column("labels/artifact_magnitude", np.array(magnitudes, dtype=np.float64), producer)
    corpus.write_column("labels/behaviour", behaviours, producer)
    return corpus

"""The behaviours of the synthetic dataset: joint trajectories drawn for each, and putting them on the floor.

A behaviour gives joint angles (T, 29) in rad, the root heading (T,) in rad and the flight phases, with the root at a
provisional height; :class:`Motions` replays them once through forward kinematics to set the root height (lowest sole
point at 0, or a ballistic lift in flight) and the root's horizontal travel (whatever keeps the stance foot still).
See :mod:`limmt.formats.synthetic` for the behaviours and their determinism.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from limmt.robot.replay import Replay, Replayer
from limmt.robot.spec import RobotSpec

BEHAVIOURS = ("stand", "squat", "step", "walk", "turn", "jump", "dance")

GRAVITY = 9.81
"""m/s²."""
JOINT_MARGIN = 0.02
"""rad kept clear of each position limit."""
PROVISIONAL_HEIGHT = 0.8
"""m: root height of the forward-kinematics replay, before the clip is put on the floor."""
MAX_DRAWS = 20
"""Draws of a behaviour's parameters, or of jitter noise, before giving up on one without self contact."""

# Neutral stance: knees slightly bent with the feet flat; arms out by enough that the hands clear the thighs.
_NEUTRAL = {"hip_pitch": -0.15, "knee": 0.3, "ankle_pitch": -0.15, "shoulder_roll": 0.25, "elbow": 0.8}
SIDES = ("left", "right")
OUTWARD = {"left": 1.0, "right": -1.0}
"""Sign of a roll joint angle that moves the limb away from the body's midline."""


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


class Pose:
    """Joint angles (T, 29) addressed by name without the ``_joint`` suffix, starting from the neutral stance."""

    def __init__(self, robot: RobotSpec, frames: int) -> None:
        self.index = {name.removesuffix("_joint"): i for i, name in enumerate(robot.joint_names)}
        self.q = np.zeros((frames, robot.ndof))
        for side in SIDES:
            self.leg(side, _NEUTRAL["hip_pitch"], _NEUTRAL["knee"])
            self[f"{side}_shoulder_roll"] = OUTWARD[side] * _NEUTRAL["shoulder_roll"]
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


def _arm_motion(rng: np.random.Generator, pose: Pose, t: np.ndarray, amplitude: float,
                frequency: tuple[float, float]) -> None:
    """Free arm and waist motion; the shoulder roll only ever opens outward from neutral and the elbows only raise
    the hands, so the hands clear the body."""
    for side in SIDES:
        pose[f"{side}_shoulder_pitch"] = _sines(rng, t, (0.3 * amplitude, amplitude), frequency) - 0.2 * amplitude
        # An offset as large as the sines' amplitude keeps the opening and the elbow lift one-signed.
        opening = 0.3 * amplitude + _sines(rng, t, (0.1 * amplitude, 0.3 * amplitude), frequency)
        pose[f"{side}_shoulder_roll"] = OUTWARD[side] * (_NEUTRAL["shoulder_roll"] + opening)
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
    pose = Pose(robot, t.size)
    _arm_motion(rng, pose, t, rng.uniform(0.3, 0.9), (0.15, 0.8))
    return _Motion(pose.q, *_still(t.size, rng.uniform(-np.pi, np.pi)))


def _squat(rng: np.random.Generator, t: np.ndarray, robot: RobotSpec) -> _Motion:
    pose = Pose(robot, t.size)
    depth = rng.uniform(0.3, 0.6)
    bend = depth * (1 - np.cos(2 * np.pi * rng.uniform(0.25, 0.5) * t)) / 2
    for side in SIDES:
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
    pose = Pose(robot, t.size)
    cadence = rng.uniform(0.7, 1.0)  # gait cycles per second, two steps each
    start = rng.uniform(0, 1)
    fold = rng.uniform(0.3, 0.45)  # hip flexion of mid-swing, rad
    arm_swing = max(stride * rng.uniform(1.0, 1.8), rng.uniform(0.1, 0.3))
    dt = np.gradient(t)
    turning = _single_support_weight((cadence * t + start) % 0.5)
    for side, offset in zip(SIDES, (0.0, 0.5)):
        cycle = (cadence * t + start + offset) % 1.0  # 0 at touch-down
        swing = np.clip((cycle - STANCE_SHARE) / (1 - STANCE_SHARE), 0.0, 1.0)
        lift = _smootherstep(1 - np.abs(2 * swing - 1)) * (swing > 0)  # 0 in stance, 1 in mid-swing
        hip = _NEUTRAL["hip_pitch"] + _hip_swing(cycle, swing, stride) - fold * lift
        pose.leg(side, hip, _NEUTRAL["knee"] + 2 * fold * lift, roll=OUTWARD[side] * 0.04)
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
    pose = Pose(robot, t.size)
    for side in SIDES:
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
    pose = Pose(robot, t.size)
    beat = rng.uniform(0.8, 2.0)  # Hz
    bounce = rng.uniform(0.05, 0.25) * (1 - np.cos(2 * np.pi * beat * t)) / 2
    # Both legs roll the same way: a parallelogram that sways the pelvis sideways with both feet flat.
    sway = rng.uniform(0.03, 0.12) * np.sin(2 * np.pi * beat * rng.choice([0.25, 0.5]) * t + rng.uniform(0, 2 * np.pi))
    for side in SIDES:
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


class Motions:
    """The clean-motion half of :class:`~limmt.formats.synthetic.Synthesizer`: a behaviour's clip on the floor."""

    robot: RobotSpec
    fps: float
    replayer: Replayer
    limits: np.ndarray  # (ndof, 2) joint position limits, rad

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

"""Scripted human motion on LaFAN1's skeleton: standing, walking, turning, squats, jumps and arm swings, played one
after another with smooth blends, for tests and benchmarks of the retargeter.

Unlike :func:`limmt.testing.make_human_motion` (every joint swinging about the T-pose), every behaviour here keeps a
real posture: arms hanging at the sides a few degrees out with the elbows a little bent, an upright spine with a small
sway, the feet flat on the floor. That is the case that matters for a retargeter, which must keep the robot's arms
off its torso and hips.

Each behaviour is a set of joint-angle channels over time (pelvis tilt, hip flexion, knee, foot pitch, arm swing, ...);
blends mix the channels, not the rotations, so that the feet stay flat through a blend. The ankles are solved, not
scripted: each foot takes the pitch its channel asks for in the heading frame. The root is not scripted either: it is
computed from the pose, so that the lowest foot joint (ankle or toe) stays at :data:`FOOT_HEIGHT` above the floor and
does not slide while on the ground; only a jump's flight leaves the floor, on a ballistic path.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from limmt.errors import UnknownChoiceError
from limmt.human.fk import forward_kinematics
from limmt.human.motion import HumanMotion, Skeleton
from limmt.human.skeletons import LAFAN1
from limmt.quaternion import conjugate, multiply, rotate

BEHAVIOURS: tuple[str, ...] = ("stand", "walk", "turn", "squat", "jump", "arm_swing")

FOOT_HEIGHT = 0.05
"""Height (m) of the lowest foot joint above the floor while on the ground, as in ``make_human_motion``."""

BLEND = 0.4
"""Length (s) of the cross-fade between two behaviours, centred on their boundary."""

MIN_SECONDS = 2.5
"""Shortest ``seconds_each`` (s): room for one jump or squat between two half blends."""

GRAVITY = 9.81

_FEET = ("LeftFoot", "LeftToe", "RightFoot", "RightToe")
_SIDES = ("Left", "Right")
_DEG = np.pi / 180.0

Channels = dict[str, np.ndarray]
"""A pose over T frames, angles in rad: ``(T,)`` per body, ``(T, 2)`` per side (left, right); see :func:`_neutral`."""


@dataclass(frozen=True)
class _Style:
    """One subject's posture, drawn once per clip (rad)."""

    abduction: np.ndarray     # (2,) shoulder abduction, left and right, 3–12°
    elbow: np.ndarray         # (2,) resting elbow flexion, 5–15° (behaviours add up to 10°)
    knee: float               # resting knee flexion, 2–6°
    pelvis_tilt: float        # forward pelvis tilt, 0–4°
    spine_lean: float         # forward spine lean, 0–3°
    sway_hz: np.ndarray       # (4,) frequencies of the standing sway, 0.1–0.4 Hz
    sway_phase: np.ndarray    # (4,)

    @staticmethod
    def draw(rng: np.random.Generator) -> _Style:
        base = rng.uniform(4.0, 11.0)
        return _Style(abduction=np.clip(base + rng.uniform(-1.0, 1.0, 2), 3.0, 12.0) * _DEG,
                      elbow=rng.uniform(5.0, 15.0, 2) * _DEG, knee=rng.uniform(2.0, 6.0) * _DEG,
                      pelvis_tilt=rng.uniform(0.0, 4.0) * _DEG, spine_lean=rng.uniform(0.0, 3.0) * _DEG,
                      sway_hz=rng.uniform(0.1, 0.4, 4), sway_phase=rng.uniform(0.0, 2 * np.pi, 4))

    def sway(self, t: np.ndarray, amplitude: float) -> tuple[np.ndarray, np.ndarray]:
        """(T,) forward and (T,) sideways sway angles (rad) at times ``t`` (s), each two slow sines of up to
        ``amplitude`` rad together."""
        waves = np.sin(2 * np.pi * self.sway_hz * t[:, None] + self.sway_phase) * (amplitude / 2)
        return waves[:, 0] + waves[:, 1], waves[:, 2] + waves[:, 3]


def scripted_motion(behaviours: Sequence[str] = BEHAVIOURS, *, seconds_each: float = 4.0, fps: float = 30.0,
                    seed: int = 0, skeleton: Skeleton = LAFAN1, name: str = "scripted") -> HumanMotion:
    """A clip of scripted, physically plausible human motion: ``behaviours`` in turn, ``seconds_each`` each, with
    :data:`BLEND`-second cross-fades between them, starting at the origin facing +x.

    Behaviours (ranges drawn from ``seed``):
        stand: quiet standing, swaying by about 1° at the ankles and 2° at the spine.
        walk: walking forward at 0.8–1.4 m/s, about 1.5–2 steps/s (a whole number of strides), arms swinging
            ±15–35° against the legs, the pelvis bobbing 2–6 cm.
        turn: the walk while turning at 30–90°/s, left or right.
        squat: one or two squats (as fit), knees to 70–110°, trunk leaning in, arms hanging or slightly forward.
        jump: one or two countermovement jumps: a dip (knees to 60–80°), a push-off onto the toes, 0.33–0.4 s of
            flight with the knees tucked (55–70°), a landing that absorbs (knees to 45–65°) and recovers.
        arm_swing: standing while both arms swing ±20–35° forward and back (together or in turn) at 0.6–1.0 Hz, a
            few degrees outward at the ends, the hands passing close by the thighs.

    Every behaviour keeps the arms hanging (shoulders abducted 3–12°, elbows bent 5–25°) and the spine upright but
    for a squat's or a jump's lean.

    Args:
        behaviours: names from :data:`BEHAVIOURS`, played in order; one may repeat.
        seconds_each: length of each behaviour, s, at least :data:`MIN_SECONDS`.
        fps: frames per second.
        seed: draws the subject's posture and each behaviour's speeds, amplitudes and timing.
        skeleton: a skeleton with LaFAN1's joint names standing in the same T-pose (e.g. one read from a BVH file).
        name: the clip's name.

    Returns:
        A :class:`HumanMotion` of ``round(len(behaviours) · seconds_each · fps)`` frames, source ``scripted``.

    Raises:
        UnknownChoiceError: a behaviour not in :data:`BEHAVIOURS`, listing them.
        ValueError: no behaviours, or ``seconds_each`` below :data:`MIN_SECONDS`.
    """
    for behaviour in behaviours:
        if behaviour not in _MAKERS:
            raise UnknownChoiceError("behaviour", behaviour, BEHAVIOURS)
    if not behaviours:
        raise ValueError("no behaviours to play")
    if seconds_each < MIN_SECONDS:
        raise ValueError(f"seconds_each must be at least {MIN_SECONDS} s, got {seconds_each}")
    rng = np.random.default_rng(seed)
    style = _Style.draw(rng)
    t = np.arange(round(len(behaviours) * seconds_each * fps)) / fps
    channels: Channels = {}
    flight = np.zeros(len(t), dtype=bool)
    for i, behaviour in enumerate(behaviours):
        start = i * seconds_each
        segment, airborne = _MAKERS[behaviour](t - start, seconds_each, style, rng, skeleton)
        weight = _ease((t - start + BLEND / 2) / BLEND) if i else np.ones(len(t))
        for key, value in segment.items():
            w = weight.reshape((-1,) + (1,) * (value.ndim - 1))
            channels[key] = value if not i else channels[key] * (1 - w) + value * w
        flight |= airborne & (t >= start) & (t < start + seconds_each)
    heading = np.concatenate([[0.0], np.cumsum(channels["yaw_rate"][:-1]) / fps])
    local = _rotations(skeleton, channels, heading)
    relative, rotations = forward_kinematics(skeleton, local, np.zeros((len(t), 3)))
    root = _root_path(skeleton, relative, flight, fps)
    return HumanMotion(skeleton=skeleton, positions=relative + root[:, None], rotations=rotations, fps=fps,
                       name=name, source="scripted")


# --- poses -------------------------------------------------------------------------------------------------------

def _neutral(count: int, style: _Style) -> Channels:
    """Quiet standing without sway, ``count`` frames: the channels every behaviour starts from."""

    def one(value: float) -> np.ndarray:
        return np.full(count, value)

    channels = {key: one(0.0) for key in ("pelvis_tilt", "pelvis_roll", "pelvis_yaw", "spine_pitch", "spine_roll",
                                          "spine_yaw", "yaw_rate")}
    channels.update({key: np.zeros((count, 2)) for key in ("leg_roll", "hip_flex", "knee", "foot_pitch",
                                                           "arm_flex")})
    channels["abduction"] = np.tile(style.abduction, (count, 1))
    channels["elbow"] = np.tile(style.elbow, (count, 1))
    _crouch(channels, one(style.knee), style)
    return channels


def _crouch(channels: Channels, knee: np.ndarray, style: _Style, shank: float = 0.35) -> None:
    """Set both legs and the trunk to a balanced crouch with knees bent ``knee`` (T,) rad, feet flat: the shanks
    tilt forward by ``shank`` of the knee angle and the thighs by the rest, and the pelvis and spine lean in by 25 %
    and 20 % to keep the trunk's weight over the feet. A squat's 35 % takes the hips back over the heels; half keeps
    them over the ankles, as a jump's dip does so that the push-off drives the body up, not forward."""
    pelvis = style.pelvis_tilt + 0.25 * knee
    channels["pelvis_tilt"] = pelvis
    channels["spine_pitch"] = style.spine_lean + 0.2 * knee
    channels["hip_flex"] = np.repeat(((1 - shank) * knee + pelvis)[:, None], 2, axis=1)
    channels["knee"] = np.repeat(knee[:, None], 2, axis=1)


def _rotations(skeleton: Skeleton, ch: Channels, heading: np.ndarray) -> np.ndarray:
    """(T, J, 4) local rotations of the channels' pose, the root turned to ``heading`` (T,) rad about z."""
    count = len(heading)
    local = np.zeros((count, len(skeleton.joints), 4))
    local[..., 0] = 1.0

    def put(joint: str, rotation: np.ndarray) -> None:
        local[:, skeleton.index(joint)] = rotation

    pelvis = _chain(_about(2, ch["pelvis_yaw"]), _about(1, ch["pelvis_tilt"]), _about(0, ch["pelvis_roll"]))
    root = multiply(_about(2, heading), pelvis)
    put("Hips", root)
    for s, side in enumerate(_SIDES):
        # Each leg rolls by leg_roll in the world: the hip undoes the pelvis's roll.
        hip = _chain(_about(0, ch["leg_roll"][:, s] - ch["pelvis_roll"]), _about(1, -ch["hip_flex"][:, s]))
        knee = _about(1, ch["knee"][:, s])
        foot = multiply(_about(2, heading), _about(1, -ch["foot_pitch"][:, s]))
        put(f"{side}UpLeg", hip)
        put(f"{side}Leg", knee)
        put(f"{side}Foot", multiply(conjugate(_chain(root, hip, knee)), foot))
    spine = _chain(_about(2, ch["spine_yaw"] / 3), _about(1, ch["spine_pitch"] / 3), _about(0, ch["spine_roll"] / 3))
    for joint in ("Spine", "Spine1", "Spine2"):
        put(joint, spine)
    lean = ch["pelvis_tilt"] + ch["spine_pitch"]
    # Neck and head take back most of the trunk's lean, so that the gaze stays near level.
    put("Neck", _about(1, -0.4 * lean))
    put("Head", _about(1, -0.3 * lean))
    roll = ch["pelvis_roll"] + ch["spine_roll"]
    for s, (side, sign) in enumerate(zip(_SIDES, (1.0, -1.0))):
        # Arm flexion and abduction are the world's: the shoulder undoes the trunk's lean and roll so the arms hang.
        abduction = ch["abduction"][:, s] - sign * roll
        shoulder = _chain(_about(1, -(ch["arm_flex"][:, s] + lean)), _about(0, -sign * (np.pi / 2 - abduction)))
        put(f"{side}Arm", shoulder)
        put(f"{side}ForeArm", _about(2, -sign * ch["elbow"][:, s]))
    return local


def _about(axis: int, angle: np.ndarray) -> np.ndarray:
    """(T, 4) rotations by ``angle`` (T,) rad about the world axis ``axis`` (0 x, 1 y, 2 z)."""
    q = np.zeros(angle.shape + (4,))
    q[..., 0] = np.cos(angle / 2)
    q[..., 1 + axis] = np.sin(angle / 2)
    return q


def _chain(*rotations: np.ndarray) -> np.ndarray:
    out = rotations[0]
    for rotation in rotations[1:]:
        out = multiply(out, rotation)
    return out


def _root_path(skeleton: Skeleton, relative: np.ndarray, flight: np.ndarray, fps: float) -> np.ndarray:
    """(T, 3) root positions (m) that put the lowest foot joint of ``relative`` (T, J, 3), the joints' positions
    with the root at the origin, at :data:`FOOT_HEIGHT` and keep it from sliding, except in ``flight`` (T,) frames,
    where the root flies a parabola between take-off and landing at the take-off's horizontal velocity."""
    feet = np.array([skeleton.index(joint) for joint in _FEET])
    frames = np.arange(len(relative))
    pivot = feet[np.argmin(relative[:, feet, 2], axis=1)]
    root = np.zeros((len(relative), 3))
    root[:, 2] = FOOT_HEIGHT - relative[frames, pivot, 2]
    # The stance joint of frame t stays put from t to t + 1: the root moves back by what that joint moved.
    step = relative[frames[:-1], pivot[:-1], :2] - relative[frames[1:], pivot[:-1], :2]
    ground = ~(flight[:-1] | flight[1:])
    last = np.maximum.accumulate(np.where(ground, frames[:-1], -1))
    step = np.where((last >= 0)[:, None], step[np.maximum(last, 0)], 0.0)
    root[1:, :2] = np.cumsum(step, axis=0)
    edges = np.flatnonzero(np.diff(flight.astype(int)))
    for up, down in zip(edges[flight[edges + 1]], edges[~flight[edges + 1]]):
        land = down + 1
        span = (land - up) / fps
        tau = (frames[up:land + 1] - up) / fps
        rise = (root[land, 2] - root[up, 2]) / span + GRAVITY * span / 2
        root[up:land + 1, 2] = root[up, 2] + rise * tau - GRAVITY * tau ** 2 / 2
    return root


def _lowest(skeleton: Skeleton, channels: Channels) -> np.ndarray:
    """(T,) height (m) of the lowest foot joint of the channels' pose, root at the origin, relative to the root."""
    local = _rotations(skeleton, channels, np.zeros(len(channels["yaw_rate"])))
    positions, _ = forward_kinematics(skeleton, local, np.zeros((len(local), 3)))
    return positions[:, [skeleton.index(joint) for joint in _FEET], 2].min(axis=1)


# --- curves ------------------------------------------------------------------------------------------------------

def _ease(x: np.ndarray) -> np.ndarray:
    """Smoothstep of ``x`` clipped to [0, 1]: 0 to 1 with zero slope at both ends."""
    x = np.clip(x, 0.0, 1.0)
    return x * x * (3 - 2 * x)


def _keyed(t: np.ndarray, times: Sequence[float], values: Sequence[float]) -> np.ndarray:
    """(T,) eased piecewise curve through the keys ``(times[i], values[i])`` (``times`` increasing), held before the
    first and after the last."""
    times, values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
    i = np.clip(np.searchsorted(times, t, side="right") - 1, 0, len(times) - 2)
    share = _ease((t - times[i]) / (times[i + 1] - times[i]))
    return values[i] + (values[i + 1] - values[i]) * share


def _schedule(seconds: float, cycle: float, most: int = 2) -> tuple[list[float], float]:
    """Start times (s) of up to ``most`` repeats of a ``cycle``-second event inside a segment, evenly spaced and
    clear of the blends, and the factor (≤ 1) their durations must shrink by to fit one."""
    margin = BLEND / 2 + 0.05
    room = seconds - 2 * margin
    count = max(1, min(most, int(room // (cycle + 0.2))))
    scale = min(1.0, room / cycle)
    gap = (room - count * cycle * scale) / (count + 1)
    return [margin + gap * (k + 1) + k * cycle * scale for k in range(count)], scale


# --- behaviours --------------------------------------------------------------------------------------------------
# Each maker takes the segment's own times t (T,) s (negative before it, beyond ``seconds`` after, where it keeps
# standing or walking so that the blends have something to mix), its length, the subject's style, the clip's random
# generator and the skeleton, and returns its channels and a (T,) flight mask.

Maker = Callable[[np.ndarray, float, _Style, np.random.Generator, Skeleton], tuple[Channels, np.ndarray]]


def _sway(channels: Channels, t: np.ndarray, style: _Style, legs: bool = True) -> None:
    """Add quiet standing's sway: the whole body over the ankles (forward) and the legs as a parallelogram
    (sideways), about 1°, both feet staying flat; the spine about 2°, a little faster."""
    if legs:
        forward, sideways = style.sway(t, 1.0 * _DEG)
        channels["pelvis_tilt"] = channels["pelvis_tilt"] + forward
        channels["leg_roll"] = channels["leg_roll"] + sideways[:, None]
    forward, sideways = style.sway(1.6 * t, 2.0 * _DEG)
    channels["spine_pitch"] = channels["spine_pitch"] + forward
    channels["spine_roll"] = channels["spine_roll"] + sideways


def _stand(t: np.ndarray, seconds: float, style: _Style, rng: np.random.Generator,
           skeleton: Skeleton) -> tuple[Channels, np.ndarray]:
    channels = _neutral(len(t), style)
    _sway(channels, t, style)
    return channels, np.zeros(len(t), dtype=bool)


@dataclass(frozen=True)
class _Gait:
    """One walker's gait (m, s, rad)."""

    speed: float          # m/s
    steps: float          # steps/s
    arm: float            # arm swing amplitude
    pelvis_yaw: float     # pelvis rotation amplitude, the thorax turning against it
    obliquity: float      # pelvis drop to the swing side
    shift: float          # pelvis shift over the stance foot, m
    clearance: float      # the swing toe's lift at mid-swing, m
    width: float          # each foot's placement outside its hip, m


_STANCE = 0.55
"""Share of the gait cycle a foot is planted on its lowest joint (foot flat, then up on the toe): two short double
supports."""
_STANCE_KNEE = 5.0 * _DEG
"""Knee bend of the stance leg where it reaches furthest (the double supports); it sets the pelvis's height."""


def _gait(phase: np.ndarray, gait: _Gait, skeleton: Skeleton, style: _Style) -> Channels:
    """Walking's channels at gait phases ``phase`` (T,) cycles of the left leg (0 = its foot planting flat, the
    right half a cycle later). The feet are placed, not the joints: each toe joint stays fixed on the floor through
    its stance (the root moving at ``gait.speed``), swings one stride forward on an eased path with a lift, and the
    legs reach them by two-link inverse kinematics, at the pelvis height the legs allow."""
    stride = 2 * gait.speed / gait.steps
    count = len(phase)
    grid = np.arange(240) / 240
    phases = np.concatenate([phase, grid])
    channels = _gait_upper(phases, gait, style)
    hips, lengths = _hips(skeleton, channels)
    reach = np.sqrt(lengths[0] ** 2 + lengths[1] ** 2 + 2 * lengths[0] * lengths[1] * np.cos(_STANCE_KNEE))

    def height(toes: np.ndarray) -> np.ndarray:
        """(T,) the highest the root may be over the floor with every ankle within reach of its hip."""
        ankles = toes - _toe_offsets(skeleton, channels["foot_pitch"])
        room = reach ** 2 - np.sum((ankles - hips)[..., :2] ** 2, axis=-1)
        return (np.sqrt(np.maximum(room, 0.0)) - hips[..., 2] + ankles[..., 2]).min(axis=1)

    # Stance sweeps the toe a long way under the hip (there is no heel to roll over): centre the sweep where the
    # pelvis can stand highest, and smooth the height's dips at the double supports, keeping it within reach.
    ahead = max(np.linspace(-0.1, 0.2, 31),
                key=lambda a: height(_gait_toes(phases, gait, stride, a, skeleton))[count:].min())
    toes = _gait_toes(phases, gait, stride, ahead, skeleton)
    allowed = height(toes)[count:]
    sigma = 0.025 * len(grid)  # samples
    smooth = np.fft.irfft(np.fft.rfft(allowed) * np.exp(-0.5 * (2 * np.pi * sigma * np.fft.rfftfreq(len(grid))) ** 2),
                          len(grid))
    smooth -= np.max(smooth - allowed)
    toes[..., 2] -= np.interp(phases, grid, smooth, period=1.0)[:, None]
    ankles = toes - _toe_offsets(skeleton, channels["foot_pitch"])
    roll, flex, knee = _leg_ik(ankles - hips, channels, lengths)
    channels["leg_roll"] = roll + channels["pelvis_roll"][:, None]
    channels["hip_flex"], channels["knee"] = flex, knee
    return {key: value[:count] for key, value in channels.items()}


def _gait_upper(phase: np.ndarray, gait: _Gait, style: _Style) -> Channels:
    """The gait's channels but the legs' joints: pelvis, spine, arms and the feet's pitch."""
    channels = _neutral(len(phase), style)
    sides = np.mod(phase[:, None] + np.array([0.0, 0.5]), 1.0)
    swing = np.cos(2 * np.pi * phase)  # +1 when the left foot plants, ahead
    over = np.cos(2 * np.pi * (phase - _STANCE / 2))  # +1 at the left foot's mid-stance
    channels["pelvis_tilt"] = channels["pelvis_tilt"] + 1.0 * _DEG * np.cos(4 * np.pi * phase)
    channels["pelvis_yaw"] = -gait.pelvis_yaw * swing
    channels["pelvis_roll"] = gait.obliquity * over
    channels["spine_yaw"] = 1.3 * gait.pelvis_yaw * swing
    channels["spine_roll"] = -0.7 * gait.obliquity * over
    # Feet: flat from planting, up on the toes by toe-off, toes up in the swing, flat again to plant.
    channels["foot_pitch"] = _keyed(sides, (0.0, 0.25, _STANCE, 0.8, 1.0),
                                    np.array([0.0, 0.0, -28.0, 8.0, 0.0]) * _DEG)
    arm = -np.cos(2 * np.pi * sides)  # back when the same side's foot is ahead
    channels["arm_flex"] = gait.arm * arm + 3.0 * _DEG
    channels["elbow"] = channels["elbow"] + 8.0 * _DEG * (1 + arm) / 2
    return channels


def _gait_toes(phase: np.ndarray, gait: _Gait, stride: float, ahead: float, skeleton: Skeleton) -> np.ndarray:
    """(T, 2, 3) toe joints relative to the root in the heading frame, the floor at z = 0 (the root's height is
    taken off later): planted from phase 0 to :data:`_STANCE`, passing ``ahead`` m in front of the root mid-way, then
    swinging a stride forward."""
    sides = np.mod(phase[:, None] + np.array([0.0, 0.5]), 1.0)
    over = np.cos(2 * np.pi * (phase - _STANCE / 2))
    front = ahead + stride * _STANCE / 2
    flight = np.clip((sides - _STANCE) / (1 - _STANCE), 0.0, 1.0)
    toes = np.zeros((len(phase), 2, 3))
    # The swinging toe rises before it moves forward and stops before it comes down, so that it never skims the
    # floor; relative to the root it also falls back at the walking speed.
    forward = _ease((flight - 0.1) / 0.8)
    toes[..., 0] = np.where(sides < _STANCE, front - stride * sides,
                            front - stride * _STANCE + stride * (forward - (1 - _STANCE) * flight))
    lateral = np.array([1.0, -1.0]) * (skeleton.offsets[skeleton.index("LeftUpLeg"), 1] + gait.width)
    toes[..., 1] = lateral - gait.shift * over[:, None]
    toes[..., 2] = gait.clearance * np.sin(np.pi * flight)
    return toes


def _single_support(phase: np.ndarray) -> np.ndarray:
    """(T,) 1 while one foot is planted and the other is in the middle of its swing, else 0, eased between."""
    flight = (np.mod(phase[:, None] + np.array([0.0, 0.5]), 1.0) - _STANCE) / (1 - _STANCE)
    return np.sum(_ease((flight - 0.1) / 0.1) * _ease((0.9 - flight) / 0.1), axis=1)


def _toe_offsets(skeleton: Skeleton, pitch: np.ndarray) -> np.ndarray:
    """(T, 2, 3) toe-from-ankle vectors of feet pitched ``pitch`` (T, 2) rad toes up, heading frame."""
    offsets = np.stack([skeleton.offsets[skeleton.index(f"{side}Toe")] for side in _SIDES])
    return np.stack([_rotate_y(-pitch[:, s], offsets[s]) for s in range(2)], axis=1)


def _rotate_y(angle: np.ndarray, vector: np.ndarray) -> np.ndarray:
    """(T, 3) ``vector`` (3,) turned by ``angle`` (T,) rad about y."""
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * vector[0] + s * vector[2], np.full_like(angle, vector[1]), c * vector[2] - s * vector[0]],
                    axis=1)


def _hips(skeleton: Skeleton, channels: Channels) -> tuple[np.ndarray, np.ndarray]:
    """(T, 2, 3) hip joints relative to the root in the heading frame, and the (2,) thigh and shank lengths."""
    local = _rotations(skeleton, channels, np.zeros(len(channels["yaw_rate"])))
    positions, _ = forward_kinematics(skeleton, local, np.zeros((len(local), 3)))
    hips = positions[:, [skeleton.index(f"{side}UpLeg") for side in _SIDES]]
    lengths = np.linalg.norm(skeleton.offsets[[skeleton.index("LeftLeg"), skeleton.index("LeftFoot")]], axis=1)
    return hips, lengths


def _leg_ik(reach: np.ndarray, channels: Channels, lengths: np.ndarray) -> tuple[np.ndarray, ...]:
    """Hip roll, hip flexion and knee bend (each (T, 2), rad) that put the ankles at ``reach`` (T, 2, 3) from the
    hips (heading frame), the knees pointing forward; a target out of reach gets the straight leg."""
    pelvis = _chain(_about(2, channels["pelvis_yaw"]), _about(1, channels["pelvis_tilt"]),
                    _about(0, channels["pelvis_roll"]))
    r = np.stack([rotate(conjugate(pelvis), reach[:, s]) for s in range(2)], axis=1)
    roll = np.arctan2(r[..., 1], -r[..., 2])
    down = np.hypot(r[..., 1], r[..., 2])
    thigh, shank = lengths
    d = np.clip(np.hypot(r[..., 0], down), abs(thigh - shank) + 1e-6, thigh + shank - 1e-9)
    knee = np.pi - np.arccos(np.clip((thigh ** 2 + shank ** 2 - d ** 2) / (2 * thigh * shank), -1.0, 1.0))
    flex = np.arctan2(r[..., 0], down) + np.arccos(np.clip((thigh ** 2 + d ** 2 - shank ** 2) / (2 * thigh * d),
                                                           -1.0, 1.0))
    return roll, flex, knee


def _walk(t: np.ndarray, seconds: float, style: _Style, rng: np.random.Generator, skeleton: Skeleton,
          turning: bool = False) -> tuple[Channels, np.ndarray]:
    speed = rng.uniform(0.8, 1.4)
    # A whole number of strides per segment, starting and ending at the left foot's mid-stance: consecutive walks
    # blend in step, and a blend to or from standing lowers or lifts the passing right foot instead of dragging it.
    strides = max(1, round((1.6 + 0.5 * (speed - 0.8)) / 2 * seconds))  # faster walkers take quicker steps too
    gait = _Gait(speed=speed, steps=2 * strides / seconds, arm=rng.uniform(15.0, 35.0) * _DEG,
                 pelvis_yaw=rng.uniform(3.0, 6.0) * _DEG, obliquity=rng.uniform(2.0, 4.0) * _DEG,
                 shift=rng.uniform(0.015, 0.03), clearance=rng.uniform(0.05, 0.08), width=rng.uniform(0.0, 0.02))
    yaw_rate = rng.uniform(30.0, 90.0) * _DEG * rng.choice([-1.0, 1.0]) if turning else 0.0
    phase = _STANCE / 2 + gait.steps / 2 * t
    channels = _gait(phase, gait, skeleton, style)
    _sway(channels, t, style, legs=False)
    # Turn on one foot: only while the other is well off the floor, or the turn would drag it round the stance toe.
    grid = np.arange(240) / 240
    channels["yaw_rate"] = yaw_rate * _single_support(phase) / _single_support(grid).mean()
    return channels, np.zeros(len(t), dtype=bool)


def _turn(t: np.ndarray, seconds: float, style: _Style, rng: np.random.Generator,
          skeleton: Skeleton) -> tuple[Channels, np.ndarray]:
    return _walk(t, seconds, style, rng, skeleton, turning=True)


def _squat(t: np.ndarray, seconds: float, style: _Style, rng: np.random.Generator,
           skeleton: Skeleton) -> tuple[Channels, np.ndarray]:
    depth = rng.uniform(70.0, 110.0) * _DEG
    down, hold, up = rng.uniform(0.8, 1.2), rng.uniform(0.1, 0.3), rng.uniform(0.7, 1.0)
    reach = rng.uniform(0.0, 0.3)  # the arms' forward swing, as a share of the knees' bend
    starts, scale = _schedule(seconds, down + hold + up)
    down, hold, up = down * scale, hold * scale, up * scale
    share = sum(_ease((t - s) / down) - _ease((t - s - down - hold) / up) for s in starts)
    knee = style.knee + (depth - style.knee) * share
    channels = _neutral(len(t), style)
    _crouch(channels, knee, style)
    _sway(channels, t, style, legs=False)
    channels["arm_flex"] = np.repeat((reach * (knee - style.knee))[:, None], 2, axis=1)
    return channels, np.zeros(len(t), dtype=bool)


def _jump(t: np.ndarray, seconds: float, style: _Style, rng: np.random.Generator,
          skeleton: Skeleton) -> tuple[Channels, np.ndarray]:
    dip, dip_time = rng.uniform(60.0, 80.0) * _DEG, rng.uniform(0.4, 0.5)
    toes = rng.uniform(-35.0, -25.0) * _DEG  # the feet's pitch at take-off, up on the toes
    flight, tuck = rng.uniform(0.33, 0.4), rng.uniform(55.0, 70.0) * _DEG
    touch_knee, touch_toes = 8.0 * _DEG, -15.0 * _DEG
    absorb, recover = rng.uniform(45.0, 65.0) * _DEG, rng.uniform(0.4, 0.5)

    toe = skeleton.offsets[skeleton.index("LeftToe")]
    foot, rest_pitch = np.hypot(toe[0], toe[2]), np.arctan2(-toe[2], toe[0])
    leg = sum(np.linalg.norm(skeleton.offsets[skeleton.index(joint)]) for joint in ("LeftLeg", "LeftFoot"))

    def pose(knee: np.ndarray, pitch: np.ndarray) -> Channels:
        channels = _neutral(len(knee), style)
        _crouch(channels, knee, style, shank=0.5)
        channels["foot_pitch"] = np.repeat(pitch[:, None], 2, axis=1)
        # Rising on the toes carries the ankles forward round them; leaning the legs back by as much keeps the
        # hips over the same spot, so that the body leaves the floor straight up.
        ahead = foot * (np.cos(rest_pitch) - np.cos(rest_pitch - pitch))
        channels["hip_flex"] = channels["hip_flex"] + np.arcsin(ahead / leg)[:, None]
        return channels

    def height(knee: np.ndarray, pitch: np.ndarray) -> np.ndarray:
        return FOOT_HEIGHT - _lowest(skeleton, pose(knee, pitch))

    # The push-off and the landing are paths through poses (q from 0 to 1) on which the root height rises or sinks
    # monotonically; time runs along them so that the root leaves the floor at the flight's take-off speed and meets
    # it at its landing speed, with uniform acceleration.
    q = np.linspace(0.0, 1.0, 65)
    push = (dip * (1 - q), toes * np.clip((q - 0.4) / 0.6, 0.0, 1.0))
    land = (touch_knee + (absorb - touch_knee) * q, touch_toes * np.clip(1 - q / 0.5, 0.0, 1.0))
    push_z = np.maximum.accumulate(height(*push))
    land_z = np.minimum.accumulate(height(*land))
    lift, sink = push_z[-1] - push_z[0], land_z[0] - land_z[-1]
    rise = (land_z[0] - push_z[-1]) / flight + GRAVITY * flight / 2
    push_time, land_time = 2 * lift / rise, 2 * sink / (GRAVITY * flight - rise)
    starts, _ = _schedule(seconds, dip_time + push_time + flight + land_time + recover)  # short enough to fit

    knee, pitch = np.full(len(t), style.knee), np.zeros(len(t))
    airborne = np.zeros(len(t), dtype=bool)
    arm = np.zeros(len(t))
    for s in starts:
        ends = s + np.cumsum([0.0, dip_time, push_time, flight, land_time, recover])
        phase = np.searchsorted(ends, t, side="right")
        w = (t - ends[np.clip(phase - 1, 0, 5)]) / np.diff(ends)[np.clip(phase - 1, 0, 4)]
        on = phase == 1
        knee[on] = style.knee + (dip - style.knee) * _ease(w[on])
        on = phase == 2
        along = np.interp(push_z[0] + lift * w[on] ** 2, push_z, q)
        knee[on], pitch[on] = np.interp(along, q, push[0]), np.interp(along, q, push[1])
        on = phase == 3
        airborne |= on
        knee[on] = _keyed(w[on], (0.0, 0.5, 1.0), (0.0, tuck, touch_knee))
        pitch[on] = _keyed(w[on], (0.0, 0.5, 1.0), (toes, -20.0 * _DEG, touch_toes))
        on = phase == 4
        along = np.interp(-(land_z[0] - sink * (1 - (1 - w[on]) ** 2)), -land_z, q)
        knee[on], pitch[on] = np.interp(along, q, land[0]), np.interp(along, q, land[1])
        on = phase == 5
        knee[on] = absorb + (style.knee - absorb) * _ease(w[on])
        # The arms swing back in the dip, forward through the push-off, and settle by the end.
        arm += _keyed(t, ends, np.array([0.0, -25.0, 30.0, 15.0, 10.0, 0.0]) * _DEG)
    channels = pose(knee, pitch)
    _sway(channels, t, style, legs=False)
    channels["arm_flex"] = np.repeat(arm[:, None], 2, axis=1)
    return channels, airborne


def _arm_swing(t: np.ndarray, seconds: float, style: _Style, rng: np.random.Generator,
               skeleton: Skeleton) -> tuple[Channels, np.ndarray]:
    amplitude, hz = rng.uniform(20.0, 35.0) * _DEG, rng.uniform(0.6, 1.0)
    together = rng.random() < 0.5
    outward, bend = rng.uniform(1.5, 3.0) * _DEG, rng.uniform(5.0, 10.0) * _DEG
    swing = np.sin(2 * np.pi * hz * t + rng.uniform(0.0, 2 * np.pi))[:, None] * np.array([1.0, 1.0 if together
                                                                                           else -1.0])
    channels = _neutral(len(t), style)
    _sway(channels, t, style)
    channels["arm_flex"] = amplitude * swing
    channels["abduction"] = channels["abduction"] + outward * swing ** 2  # out a little at either end
    channels["elbow"] = channels["elbow"] + bend * np.maximum(swing, 0.0)  # the elbows bend as the arm goes forward
    return channels, np.zeros(len(t), dtype=bool)


_MAKERS: dict[str, Maker] = {"stand": _stand, "walk": _walk, "turn": _turn, "squat": _squat, "jump": _jump,
                             "arm_swing": _arm_swing}

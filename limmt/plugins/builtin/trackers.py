"""The ``pd-replay`` tracker: the reference replayed open loop through joint PD control in MuJoCo physics, no learning.

It asks whether the robot's own actuators, driven straight at the reference, can follow a clip: a feasibility probe
(time to fall, drift, and with ``root_assist`` how much outside help the clip needs), never a policy's tracking
performance. Open-loop PD has no balance feedback, so clips that walk or dance fall within seconds without assistance.

Physics. The robot's scene model (``limmt.robot.model.load_mujoco(scene=True)``: floor, 0.002 s timestep, 29 motors
whose ``ctrlrange`` is the effort limit). Each motor becomes a PD servo inside MuJoCo, so the physics rate needs no
Python: force ``kp·(a − q) − kd·q̇`` clipped to the motor's effort limit (``forcerange``), where the actuator state
``a`` integrates the control (``dyntype = integrator``). Per reference frame ``k`` the tracker sets ``a`` to the
reference joint position at the physics step nearest the frame's time plus ``(kd / kp)·v_k`` and the control to
``v_k = (q_{k+1} − q_k)·fps``; MuJoCo then moves the target along the straight line to the next frame step by step,
and the force is exactly ``kp·(q_ref(t) − q) + kd·(v_k − q̇)``: position targets interpolated to the physics rate,
velocity targets from finite differences. ``mj_step`` runs the frame's steps in one call.

Start and record. The robot starts on the reference's first frame (qpos, and qvel from the difference to the second
frame). The state is recorded at the physics step nearest each frame time (within half a step, 1 ms) and compared
with the reference frame: joint error (mean absolute over the joints the clip has, rad), key-body position errors
(the robot spec's ``key_bodies``; global, relative to the pelvis, and in height; m).

Stop. The rollout ends, setting ``failed_at``, when the mean key-body error has exceeded ``stop_deviation_m`` (phc's
0.5 m) for longer than ``grace_s``, when the pelvis falls below ``min_pelvis_height_m``, or when the simulation
diverges. :mod:`limmt.stages.track.metrics` judges failure either way.

Root assistance (``root_assist: true``). A virtual PD wrench on the pelvis towards the reference root pose, world
frame: ``F = kp_pos·(p_ref − p) + kd_pos·(v_ref − v)``, ``τ = kp_rot·log(q_ref ⊗ q⁻¹) + kd_rot·(ω_ref − ω)``, with
the reference pose interpolated to each physics step and its velocities the forward differences. The spring part and
``kd·v_ref`` go through ``xfrc_applied`` (at the pelvis's centre of mass), recomputed before every physics step; the
``−kd·v`` part is MuJoCo's own damping of the root's free joint, which the Euler integrator applies implicitly
(explicit damping on the light pelvis, coupled to stiff servos, chatters above about 20 N·m·s/rad at 2 ms steps).
Default stiffnesses: holding the whole weight (344 N) sags the pelvis by 17 cm, and a 0.1 rad lean is met with
50 N·m; the damping has a 0.1 s time constant (kd = 0.1 s · kp). ``Rollout.info`` reports the assistance used: time
means and maxima over the physics steps of ``|F|`` (N) and ``|τ|`` (N·m), damping included, and the robot's weight (N)
to compare them with.
"""

from __future__ import annotations

import math
from fnmatch import fnmatchcase
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

import limmt
from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.plugins.hookspecs import Register
from limmt.quaternion import conjugate, multiply, rotate, rotation_vector
from limmt.robot.model import mujoco_spec
from limmt.robot.spec import ROOT_DIM, RobotSpec
from limmt.stages.track.tracker import Rollout, Tracker

# Default gains follow BeyondMimic's G1 rule (whole_body_tracking robots/g1.py, also mjlab's): kp = I·ω², kd = 2ζ·I·ω,
# with I the reflected rotor inertia of the joint's Unitree motor (kg·m²) and ζ = 2. BeyondMimic's ω = 2π·10 Hz suits
# a policy that balances the robot; replayed open loop, the standing G1 folds at the ankles with it (kp = 28.5 N·m/rad
# for an ankle's two 5020 motors, against m·g·h ≈ 35 kg · 9.81 m/s² · 0.65 m ≈ 220 N·m/rad of gravity torque per
# radian of lean). The bandwidth was chosen by measurement on the standing G1 (tests/plugins/builtin/test_trackers.py):
# at 30 Hz it stands but sways by about 3 cm, and swinging both arms ±0.6 rad at 0.5 Hz tips it over; at 50 Hz it holds
# that swing within 1 cm; from about 80 Hz the explicit servo at the 2 ms step starts to chatter (ω·dt nears 1). Torques
# are clipped to the effort limits whatever the gains, so stiffness sets how hard the motors try, not what they can do.
MOTOR_INERTIA = {"7520-14": 0.010177520, "7520-22": 0.025101925, "5020": 0.003609725, "ankle/waist 2×5020": 0.00721945,
                 "4010": 0.00425}
"""Reflected inertia (kg·m²) of the G1's motors, from Unitree via BeyondMimic; two 5020s drive an ankle or waist
roll/pitch joint through a linkage."""
BANDWIDTH_HZ = 50.0
DAMPING_RATIO = 2.0
JOINT_MOTORS = {"*_hip_pitch_joint": "7520-14", "*_hip_roll_joint": "7520-22", "*_hip_yaw_joint": "7520-14",
                "*_knee_joint": "7520-22", "*_ankle_*_joint": "ankle/waist 2×5020", "waist_yaw_joint": "7520-14",
                "waist_*_joint": "ankle/waist 2×5020", "*_shoulder_*_joint": "5020", "*_elbow_joint": "5020",
                "*_wrist_roll_joint": "5020", "*_wrist_*_joint": "4010"}
"""Which motor drives which G1 joints (BeyondMimic's actuator groups), by joint-name pattern, first match first."""


def _default_gains() -> dict[str, dict[str, float]]:
    omega = 2.0 * math.pi * BANDWIDTH_HZ
    return {pattern: {"kp": round(MOTOR_INERTIA[motor] * omega**2, 1),
                      "kd": round(2.0 * DAMPING_RATIO * MOTOR_INERTIA[motor] * omega, 2)}
            for pattern, motor in JOINT_MOTORS.items()}


class Gain(BaseModel):
    """PD gains of a joint."""

    model_config = ConfigDict(extra="forbid")

    kp: float = Field(gt=0, description="N·m/rad: stiffness")
    kd: float = Field(ge=0, description="N·m·s/rad: damping")


class PdReplayConfig(BaseModel):
    """Settings of the pd-replay tracker."""

    model_config = ConfigDict(extra="forbid")

    gains: dict[str, Gain] = Field(
        default_factory=_default_gains, validate_default=True,
        description="PD gains by joint-name pattern (shell-style, e.g. '*_knee_joint'); a joint takes the first "
                    "pattern that matches it. Patterns given here come before the defaults (BeyondMimic's rule "
                    "kp = I·ω², kd = 2ζ·I·ω from the motor's reflected inertia I, with ζ = 2 and ω = 2π·50 Hz)")
    stop_deviation_m: float = Field(0.5, gt=0, description="m: stop when the mean key-body position error exceeds "
                                                           "this (phc's rule) for longer than grace_s")
    grace_s: float = Field(0.25, ge=0, description="s: how long the error may exceed stop_deviation_m")
    min_pelvis_height_m: float = Field(0.2, description="m: stop when the pelvis is lower than this (fallen)")
    root_assist: bool = Field(False, description="add a virtual PD wrench on the pelvis towards the reference root "
                                                 "pose (xfrc_applied) and report its size")
    assist_kp_pos: float = Field(2000.0, ge=0, description="N/m: stiffness of the assist's force")
    assist_kd_pos: float = Field(200.0, ge=0, description="N·s/m: damping of the assist's force")
    assist_kp_rot: float = Field(500.0, ge=0, description="N·m/rad: stiffness of the assist's torque")
    assist_kd_rot: float = Field(50.0, ge=0, description="N·m·s/rad: damping of the assist's torque")

    @field_validator("gains")
    @classmethod
    def _before_defaults(cls, value: dict[str, Gain]) -> dict[str, Gain]:
        defaults = {pattern: Gain(**gain) for pattern, gain in _default_gains().items() if pattern not in value}
        return {**value, **defaults}


def joint_gains(config: PdReplayConfig, joint_names: tuple[str, ...]) -> tuple[np.ndarray, np.ndarray]:
    """(n,) kp (N·m/rad) and (n,) kd (N·m·s/rad) of each joint, from the first of ``config.gains`` that matches it.

    Raises:
        LimmtError: naming the joints no pattern matches.
    """
    kp, kd, unmatched = [], [], []
    for joint in joint_names:
        gain = next((g for pattern, g in config.gains.items() if fnmatchcase(joint, pattern)), None)
        if gain is None:
            unmatched.append(joint)
            continue
        kp.append(gain.kp)
        kd.append(gain.kd)
    if unmatched:
        raise LimmtError(f"pd-replay: no gains pattern matches the joints {', '.join(unmatched)}")
    return np.array(kp), np.array(kd)


def servo_model(robot: RobotSpec, kp: np.ndarray, kd: np.ndarray) -> mujoco.MjModel:
    """The robot's scene model with each motor turned into a PD servo on an integrated target (see the module):
    gain ``kp`` on the actuator state, bias ``−kp·q − kd·q̇``, force clipped to the motor's ``ctrlrange``.

    Args:
        kp, kd: (n,) gains in the robot's joint order.
    """
    spec = mujoco_spec(robot, scene=True)
    index = {name: i for i, name in enumerate(robot.joint_names)}
    for actuator in spec.actuators:
        joint = index[actuator.target]
        gain, bias = np.zeros(10), np.zeros(10)
        gain[0], bias[1], bias[2] = kp[joint], -kp[joint], -kd[joint]
        actuator.forcelimited, actuator.forcerange = True, actuator.ctrlrange.copy()
        actuator.ctrllimited = False  # the control is now a target velocity, not a torque
        actuator.dyntype = mujoco.mjtDyn.mjDYN_INTEGRATOR
        actuator.gaintype, actuator.gainprm = mujoco.mjtGain.mjGAIN_FIXED, gain
        actuator.biastype, actuator.biasprm = mujoco.mjtBias.mjBIAS_AFFINE, bias
    return spec.compile()


def _forward_rate(values: np.ndarray, fps: float) -> np.ndarray:
    """(T, ...) forward differences times ``fps`` (the slope to the next frame); the last frame holds still."""
    rate = np.zeros_like(values, dtype=np.float64)
    rate[:-1] = np.diff(values, axis=0) * fps
    return rate


class PdReplay(Tracker):
    """Open-loop PD replay of each test clip in MuJoCo physics, optionally with a virtual root wrench."""

    name = "pd-replay"
    description = ("PD replay of the reference in MuJoCo physics with the robot's motors, optionally root-assisted; "
                   "no learning: a feasibility probe, not a policy")
    Config = PdReplayConfig
    learns = False

    def __init__(self, config: BaseModel | None = None, robot: RobotSpec | str = "g1") -> None:
        super().__init__(config, robot)
        self._kp, self._kd = joint_gains(self.config, self.robot.joint_names)
        self._model = model = servo_model(self.robot, self._kp, self._kd)
        self._root = model.body(self.robot.root_body).id
        if self.config.root_assist:
            # The assistance's −kd·v is the free joint's damping, applied implicitly by MuJoCo (see the module).
            dof = model.jnt_dofadr[model.body_jntadr[self._root]]
            model.dof_damping[dof:dof + 3] += self.config.assist_kd_pos
            model.dof_damping[dof + 3:dof + 6] += self.config.assist_kd_rot
        # Columns of a qpos row each actuator drives, and its gains, in actuator order.
        joints = model.actuator_trnid[:, 0]
        self._qpos_columns = model.jnt_qposadr[joints]
        by_column = {ROOT_DIM + i: i for i in range(self.robot.ndof)}
        order = np.array([by_column[c] for c in self._qpos_columns])
        self._lead = self._kd[order] / self._kp[order]  # s: kd/kp folds the velocity target into the servo target
        self._key_bodies = np.array([model.body(name).id for name in self.robot.key_bodies])
        self._weight = float(model.body_subtreemass[self._root] * np.linalg.norm(model.opt.gravity))

    def train(self, clips: list[Clip], workdir: Path) -> None:
        """Nothing to learn."""
        return None

    def evaluate(self, artifact: Any, clips: list[Clip], workdir: Path) -> list[Rollout]:
        """:meth:`rollout` of each clip, in order (``artifact`` and ``workdir`` are not used)."""
        rollouts = []
        for clip in clips:
            rollouts.append(self.rollout(clip))
            self.progress("evaluate", len(rollouts), len(clips), "rollouts")
        return rollouts

    def rollout(self, clip: Clip) -> Rollout:
        """Replay one clip from its first frame; see the module for what is simulated and recorded."""
        model, config = self._model, self.config
        reference = clip.qpos.astype(np.float64)
        if reference.shape[1] != model.nq:
            raise LimmtError(f"clip {clip.name!r} has {reference.shape[1]} qpos columns, the robot {model.nq}")
        frames, fps, dt = clip.length, clip.fps, model.opt.timestep
        # The physics step nearest each frame time, and how far the step's time lies from the frame's (s).
        step_at = np.rint(np.arange(frames) / (fps * dt)).astype(np.int64)
        offset = step_at * dt - np.arange(frames) / fps
        target = reference[:, self._qpos_columns]
        target_rate = _forward_rate(target, fps)
        servo_start = target + target_rate * (offset[:, None] + self._lead)
        assist = (_RootAssist(config, reference, fps, offset, self._root, int(step_at[-1]))
                  if config.root_assist else None)

        data = mujoco.MjData(model)
        data.qpos[:] = reference[0]
        if frames > 1:
            mujoco.mj_differentiatePos(model, data.qvel, 1.0 / fps, reference[0], reference[1])
        mujoco.mj_forward(model, data)
        # The reference's bodies come from kinematics on a second MjData, frame by frame, so a rollout that falls
        # early costs no kinematics of the frames it never reaches.
        reference_data = mujoco.MjData(model)
        qpos = np.empty((frames, model.nq))
        bodies = np.empty((frames, len(self._key_bodies), 3))
        reference_bodies = np.empty_like(bodies)
        qpos[0], bodies[0], reference_bodies[0] = data.qpos, data.xpos[self._key_bodies], data.xpos[self._key_bodies]
        grace_frames = config.grace_s * fps
        over, failed_at, tracked, diverged = 0, None, frames, False
        for frame in range(frames - 1):
            data.act[:] = servo_start[frame]
            data.ctrl[:] = target_rate[frame]
            steps = int(step_at[frame + 1] - step_at[frame])
            if assist is None:
                mujoco.mj_step(model, data, nstep=steps)
            else:
                assist.step(model, data, frame, steps)
            # mj_step leaves body poses of the state before its last step; bring them to the recorded state.
            mujoco.mj_kinematics(model, data)
            now = frame + 1
            reference_data.qpos[:] = reference[now]
            mujoco.mj_kinematics(model, reference_data)
            qpos[now], bodies[now] = data.qpos, data.xpos[self._key_bodies]
            reference_bodies[now] = reference_data.xpos[self._key_bodies]
            diverged = data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0
            deviation = np.linalg.norm(bodies[now] - reference_bodies[now], axis=1).mean()
            over = over + 1 if deviation > config.stop_deviation_m else 0
            if diverged or over > grace_frames or data.qpos[2] < config.min_pelvis_height_m:
                failed_at, tracked = now, now + 1
                break
        qpos, bodies, reference, reference_bodies = (qpos[:tracked], bodies[:tracked], reference[:tracked],
                                                     reference_bodies[:tracked])
        present = np.array([name not in clip.missing_joints for name in self.robot.joint_names])
        joint_error = np.abs(qpos[:, ROOT_DIM:] - reference[:, ROOT_DIM:])[:, present].mean(axis=1)
        # The free joint's position is the root body's origin.
        local = (bodies - qpos[:, None, :3]) - (reference_bodies - reference[:, None, :3])
        info: dict[str, Any] = {"root_assist": config.root_assist, "diverged": bool(diverged)}
        if assist is not None:
            info.update(assist.report(), robot_weight_n=round(self._weight, 2))
        return Rollout(
            clip=clip.name, frames=frames, bodies=self.robot.key_bodies, joint_error=joint_error,
            body_error=np.linalg.norm(bodies - reference_bodies, axis=2),
            body_error_local=np.linalg.norm(local, axis=2),
            height_error=np.abs(bodies[..., 2] - reference_bodies[..., 2]), qpos=qpos.astype(np.float32),
            failed_at=failed_at, info=info)


ASSIST_KEYS = ("assist_force_mean_n", "assist_force_max_n", "assist_torque_mean_nm", "assist_torque_max_nm")
"""What ``Rollout.info`` reports of the root assistance: time mean and maximum of the force's magnitude (N) and of the
torque's (N·m)."""


class _RootAssist:
    """The virtual PD wrench on the root body, updated every physics step, and the record of its size (see the
    module)."""

    def __init__(self, config: PdReplayConfig, reference: np.ndarray, fps: float, offset: np.ndarray, root: int,
                 steps: int) -> None:
        self._config, self._offset = config, offset
        self._position = reference[:, :3]
        self._velocity = _forward_rate(self._position, fps)
        self._quat = np.ascontiguousarray(reference[:, 3:7])
        # Angular velocity to the next frame, in the frame's body frame (to integrate the target orientation) and in
        # the world frame (the damping's target).
        turn = multiply(conjugate(self._quat[:-1]), self._quat[1:])
        self._spin_body = np.zeros((reference.shape[0], 3))
        self._spin_body[:-1] = rotation_vector(turn) * fps
        self._spin_world = rotate(self._quat, self._spin_body)
        self._record = np.zeros((steps, 6))  # what the assistance applied at each physics step: force (N), torque (N·m)
        self._recorded = 0
        self._root = root
        self._target_quat, self._error, self._torque, self._spin = np.zeros(4), np.zeros(3), np.zeros(3), np.zeros(3)

    def step(self, model: mujoco.MjModel, data: mujoco.MjData, frame: int, steps: int) -> None:
        """Run the ``steps`` physics steps of reference frame ``frame``, the wrench recomputed before each."""
        config, dt = self._config, model.opt.timestep
        kp_pos, kd_pos, kp_rot, kd_rot = (config.assist_kp_pos, config.assist_kd_pos, config.assist_kp_rot,
                                          config.assist_kd_rot)
        position, velocity, quat = self._position[frame], self._velocity[frame], self._quat[frame]
        spin_body, spin_world = self._spin_body[frame], self._spin_world[frame]
        target_quat, error, torque, spin = self._target_quat, self._error, self._torque, self._spin
        wrench = data.xfrc_applied[self._root]
        root_pos, root_quat, root_vel, root_spin = data.qpos[:3], data.qpos[3:7], data.qvel[:3], data.qvel[3:6]
        for step in range(steps):
            # Time since the reference frame (s): the target pose moves on towards the next frame.
            since = self._offset[frame] + step * dt
            wrench[:3] = kp_pos * (position + since * velocity - root_pos) + kd_pos * velocity
            target_quat[:] = quat
            mujoco.mju_quatIntegrate(target_quat, spin_body, since)
            # The orientation error and the free joint's angular velocity are in the root's body frame; the wrench
            # is in the world frame.
            mujoco.mju_subQuat(error, target_quat, root_quat)
            mujoco.mju_rotVecQuat(torque, kp_rot * error, root_quat)
            wrench[3:] = torque + kd_rot * spin_world
            # What the assistance applies in all: the wrench and the free joint's damping (at this step's velocity).
            mujoco.mju_rotVecQuat(spin, root_spin, root_quat)
            record = self._record[self._recorded]
            record[:3], record[3:] = wrench[:3] - kd_pos * root_vel, wrench[3:] - kd_rot * spin
            self._recorded += 1
            mujoco.mj_step(model, data)

    def report(self) -> dict[str, float]:
        """Time means and maxima of the wrench's force (N) and torque (N·m) over the rollout."""
        applied = self._record[:self._recorded]
        if not applied.size:
            return dict.fromkeys(ASSIST_KEYS, 0.0)
        force, torque = np.linalg.norm(applied[:, :3], axis=1), np.linalg.norm(applied[:, 3:], axis=1)
        figures = (force.mean(), force.max(), torque.mean(), torque.max())
        return {key: round(float(value), 3) for key, value in zip(ASSIST_KEYS, figures)}


@limmt.hookimpl
def register_trackers(register: Register) -> None:
    register(PdReplay)

"""The built-in ``pd-replay`` tracker: open-loop PD replay in MuJoCo physics, its stop rules and root assistance, on
short constructed clips; and, with ../shared/data, the figures on three Unitree LaFAN1 G1 clips."""

from __future__ import annotations

import math
import time
from pathlib import Path

import mujoco
import numpy as np
import pytest
from pydantic import ValidationError

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.plugins import get_registry
from limmt.plugins.builtin.trackers import (
    ASSIST_KEYS,
    MOTOR_INERTIA,
    PdReplay,
    PdReplayConfig,
    joint_gains,
    servo_model,
)
from limmt.robot.model import load_mujoco
from limmt.stages.track.metrics import clip_metrics
from limmt.stages.track.tracker import make_tracker
from tests.poses import ROBOT, STAND_HEIGHT, joint_column, standing

REGISTRY = get_registry()

FPS = 30.0


def clip_of(qpos: np.ndarray, name: str = "test", fps: float = FPS) -> Clip:
    return Clip(name=name, fps=fps, qpos=qpos, source="test")


@pytest.fixture(scope="module")
def tracker() -> PdReplay:
    return PdReplay()


@pytest.fixture(scope="module")
def assisted() -> PdReplay:
    return PdReplay(PdReplayConfig(root_assist=True))


def test_registered_as_the_default_tracker() -> None:
    assert REGISTRY.has("trackers", "pd-replay")
    tracker = make_tracker(REGISTRY)
    assert isinstance(tracker, PdReplay) and tracker.learns is False
    assert make_tracker(REGISTRY, {"type": "pd-replay", "root_assist": True}).config.root_assist is True
    with pytest.raises(ValidationError):
        PdReplayConfig(assist_kp=1.0)


def test_standing_is_tracked_to_the_end(tracker: PdReplay, tmp_path: Path) -> None:
    clip = clip_of(standing(60), "stand")
    assert tracker.train([clip], tmp_path) is None
    [rollout] = tracker.evaluate(None, [clip], tmp_path)
    assert (rollout.clip, rollout.frames, rollout.tracked, rollout.failed_at) == ("stand", 60, 60, None)
    assert rollout.bodies == ROBOT.key_bodies and rollout.qpos.shape == (60, ROBOT.nq)
    assert rollout.body_error.shape == rollout.body_error_local.shape == rollout.height_error.shape == (60, 14)
    assert rollout.joint_error[0] == pytest.approx(0.0, abs=1e-9)  # started on the reference's first frame
    metrics = clip_metrics(rollout)
    assert not metrics.failed
    assert metrics.mpjpe < 0.01 and metrics.mpkpe_global < 40 and metrics.mpkpe_local < 25
    assert rollout.info == {"root_assist": False, "diverged": False}


def test_a_slow_arm_wave_is_followed(tracker: PdReplay) -> None:
    qpos = standing(60)
    wave = 0.6 * np.sin(2 * np.pi * 0.5 * np.arange(60) / FPS)
    for side in ("left", "right"):
        qpos[:, joint_column(f"{side}_shoulder_pitch_joint")] = -wave
        qpos[:, joint_column(f"{side}_elbow_joint")] = 0.5 + 0.5 * wave
    rollout = tracker.rollout(clip_of(qpos))
    metrics = clip_metrics(rollout)
    assert not metrics.failed and metrics.mpjpe < 0.015
    shoulder = ROBOT.joint_names.index("left_shoulder_pitch_joint")
    assert np.abs(rollout.qpos[:, 7 + shoulder] - qpos[:, 7 + shoulder]).max() < 0.1


def test_an_impossible_jump_ends_the_rollout(tracker: PdReplay) -> None:
    qpos = standing(60)
    qpos[30:, 0] += 2.0  # the reference teleports 2 m forward at frame 30
    rollout = tracker.rollout(clip_of(qpos))
    grace = math.floor(tracker.config.grace_s * FPS)
    assert rollout.failed_at == 30 + grace and rollout.tracked == rollout.failed_at + 1
    assert clip_metrics(rollout).failure_frame == 30


def test_a_floating_reference_falls_without_assistance_and_is_held_with_it(tracker: PdReplay,
                                                                          assisted: PdReplay) -> None:
    qpos = standing(60)
    qpos[:, 2] += 1.0
    clip = clip_of(qpos, "floating")
    plain = tracker.rollout(clip)
    assert plain.failed_at is not None and clip_metrics(plain).failed
    held = assisted.rollout(clip)
    assert held.tracked == 60 and held.failed_at is None and not clip_metrics(held).failed
    info = held.info
    assert info["root_assist"] is True and set(ASSIST_KEYS) <= set(info)
    weight = info["robot_weight_n"]
    assert weight == pytest.approx(35.11 * 9.81, rel=0.01)
    # Holding the robot 1 m up takes its weight; the spring sags by about weight / kp_pos.
    assert 0.8 * weight < info["assist_force_mean_n"] < 1.2 * weight
    assert info["assist_force_max_n"] >= info["assist_force_mean_n"] and info["assist_torque_max_nm"] > 0
    sag = weight / assisted.config.assist_kp_pos
    assert held.body_error[-1, 0] == pytest.approx(sag, abs=0.05)


def test_the_assistance_on_a_standing_clip_is_small(assisted: PdReplay) -> None:
    rollout = assisted.rollout(clip_of(standing(30)))
    assert rollout.tracked == 30 and rollout.info["assist_force_mean_n"] < 0.2 * rollout.info["robot_weight_n"]


def test_a_fallen_pelvis_ends_the_rollout() -> None:
    tracker = PdReplay(PdReplayConfig(min_pelvis_height_m=STAND_HEIGHT + 0.1, stop_deviation_m=10.0))
    rollout = tracker.rollout(clip_of(standing(30)))
    assert rollout.failed_at == 1


def test_gains_follow_beyondmimics_rule_at_50_hz() -> None:
    kp, kd = joint_gains(PdReplayConfig(), ROBOT.joint_names)
    omega = 2 * np.pi * 50.0
    knee = ROBOT.joint_names.index("left_knee_joint")
    ankle = ROBOT.joint_names.index("right_ankle_pitch_joint")
    wrist = ROBOT.joint_names.index("left_wrist_yaw_joint")
    assert kp[knee] == pytest.approx(MOTOR_INERTIA["7520-22"] * omega**2, abs=0.05)
    assert kd[knee] == pytest.approx(4 * MOTOR_INERTIA["7520-22"] * omega, abs=0.005)
    assert kp[ankle] > 35.11 * 9.81 * 0.65  # stiff enough to stand without balance feedback
    assert kp[wrist] == pytest.approx(MOTOR_INERTIA["4010"] * omega**2, abs=0.05)


def test_gains_given_come_before_the_defaults() -> None:
    config = PdReplayConfig(gains={"*_knee_joint": {"kp": 400.0, "kd": 10.0}})
    kp, kd = joint_gains(config, ROBOT.joint_names)
    knee, hip = ROBOT.joint_names.index("right_knee_joint"), ROBOT.joint_names.index("right_hip_pitch_joint")
    assert (kp[knee], kd[knee]) == (400.0, 10.0)
    assert kp[hip] == joint_gains(PdReplayConfig(), ROBOT.joint_names)[0][hip]
    assert list(config.gains)[0] == "*_knee_joint"
    assert PdReplayConfig.model_validate(config.model_dump()) == config
    with pytest.raises(LimmtError, match="tail_joint"):
        joint_gains(config, (*ROBOT.joint_names, "tail_joint"))
    with pytest.raises(ValidationError):
        PdReplayConfig(gains={"*": {"kp": -1.0, "kd": 0.0}})


def test_servos_are_clipped_to_the_motors_effort_limits() -> None:
    kp, kd = joint_gains(PdReplayConfig(), ROBOT.joint_names)
    model, motors = servo_model(ROBOT, kp, kd), load_mujoco(scene=True)
    assert model.nu == motors.nu == 29 and model.opt.timestep == motors.opt.timestep == 0.002
    assert model.actuator_forcelimited.all() and not model.actuator_ctrllimited.any()
    np.testing.assert_array_equal(model.actuator_forcerange, motors.actuator_ctrlrange)
    effort = {j.name: j.effort_limit for j in ROBOT.joints}
    joints = [model.joint(j).name for j in model.actuator_trnid[:, 0]]
    np.testing.assert_array_equal(model.actuator_forcerange[:, 1], [effort[j] for j in joints])


def test_the_servo_target_moves_linearly_and_the_force_is_pd() -> None:
    kp, kd = joint_gains(PdReplayConfig(), ROBOT.joint_names)
    model = servo_model(ROBOT, kp, kd)
    data = mujoco.MjData(model)
    data.qpos[:] = standing(1)[0]
    rng = np.random.default_rng(0)
    start, rate = rng.uniform(-0.05, 0.05, model.nu), rng.uniform(-1.0, 1.0, model.nu)
    data.act[:], data.ctrl[:] = start, rate
    mujoco.mj_step(model, data, nstep=7)
    np.testing.assert_allclose(data.act, start + 7 * model.opt.timestep * rate, atol=1e-12)
    mujoco.mj_forward(model, data)
    joints = model.actuator_trnid[:, 0]
    q, qdot = data.qpos[model.jnt_qposadr[joints]], data.qvel[model.jnt_dofadr[joints]]
    order = [ROBOT.joint_names.index(model.joint(j).name) for j in joints]
    expected = np.clip(kp[order] * (data.act - q) - kd[order] * qdot, *model.actuator_forcerange.T)
    np.testing.assert_allclose(data.actuator_force, expected, atol=1e-9)


def test_the_wrong_robot_width_is_refused(tracker: PdReplay) -> None:
    with pytest.raises(LimmtError, match="qpos columns"):
        tracker.rollout(clip_of(standing(10)[:, :-6]))


LAFAN1 = ("dance1_subject2", "run1_subject2", "walk1_subject1")
SECONDS = 10.0


def test_lafan1_clips(shared_data: Path, tracker: PdReplay, assisted: PdReplay) -> None:
    """The first 10 s of three Unitree LaFAN1 G1 retargets, without and with root assistance (run with -s)."""
    lines = [f"pd-replay, first {SECONDS:g} s of each clip ({FPS:g} fps); phc rule",
             f"{'clip':16} {'assist':6} {'tracked':>13} {'failed':>6} {'MPJPE rad':>9} {'MPKPE g mm':>10} "
             f"{'MPKPE l mm':>10} {'wall s':>6} {'frames/s':>8} {'F mean/max N':>14} {'τ mean/max N·m':>14}"]
    for name in LAFAN1:
        [clip] = UnitreeCsv().read(shared_data / "lafan1_g1_csv" / f"{name}.csv", ROBOT)
        clip = clip_of(clip.qpos[:round(SECONDS * clip.fps)], name, clip.fps)
        tracked = {}
        for label, which in (("no", tracker), ("yes", assisted)):
            start = time.perf_counter()
            rollout = which.rollout(clip)
            wall = time.perf_counter() - start
            metrics = clip_metrics(rollout)
            tracked[label] = metrics.tracked
            info = rollout.info
            wrench = (f"{info['assist_force_mean_n']:.0f}/{info['assist_force_max_n']:.0f}",
                      f"{info['assist_torque_mean_nm']:.0f}/{info['assist_torque_max_nm']:.0f}") if which is assisted \
                else ("-", "-")
            lines.append(f"{name:16} {label:6} {metrics.tracked:5d} ({100 * metrics.completion:3.0f} %) "
                         f"{'yes' if metrics.failed else 'no':>6} {metrics.mpjpe:9.3f} {metrics.mpkpe_global:10.1f} "
                         f"{metrics.mpkpe_local:10.1f} {wall:6.2f} {rollout.tracked / wall:8.0f} {wrench[0]:>14} "
                         f"{wrench[1]:>14}")
            assert not rollout.info["diverged"]
        assert tracked["yes"] >= tracked["no"]
    print("\n" + "\n".join(lines))

"""limmt.human.scripted: scripted human motion that keeps a real posture and plants its feet."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import UnknownChoiceError
from limmt.formats.bvh import read_bvh
from limmt.human.motion import HumanMotion
from limmt.human.scripted import BEHAVIOURS, FOOT_HEIGHT, scripted_motion
from limmt.human.skeletons import LAFAN1
from limmt.quaternion import yaw
from limmt.retarget.mapping import load_mapping
from limmt.retarget.retargeter import RetargetConfig, retarget
from limmt.robot.spec import load_robot
from limmt.testing import write_bvh

FEET = [LAFAN1.index(joint) for joint in ("LeftFoot", "LeftToe", "RightFoot", "RightToe")]
ALL = scripted_motion(seed=3)


def _lowest(motion: HumanMotion) -> tuple[np.ndarray, np.ndarray]:
    """(T,) index of each frame's lowest foot joint and (T,) its height."""
    heights = motion.positions[:, FEET, 2]
    return np.array(FEET)[np.argmin(heights, axis=1)], heights.min(axis=1)


def _longest_run(mask: np.ndarray) -> int:
    best = run = 0
    for value in mask:
        run = run + 1 if value else 0
        best = max(best, run)
    return best


def test_the_clip_has_the_asked_length_rate_and_skeleton() -> None:
    motion = scripted_motion(("stand", "walk"), seconds_each=3.0, fps=50.0, name="two")
    assert (motion.length, motion.fps, motion.name, motion.source) == (300, 50.0, "two", "scripted")
    assert motion.skeleton is LAFAN1
    assert motion.positions.shape == (300, len(LAFAN1.joints), 3) and motion.rotations.shape == (300, 22, 4)
    np.testing.assert_allclose(np.linalg.norm(motion.rotations, axis=-1), 1.0, atol=1e-9)
    assert ALL.length == len(BEHAVIOURS) * 4 * 30 and np.isfinite(ALL.positions).all()


def test_a_seed_gives_the_same_clip_and_another_seed_another() -> None:
    again = scripted_motion(seed=3)
    np.testing.assert_array_equal(again.positions, ALL.positions)
    other = scripted_motion(seed=4)
    assert np.abs(other.positions - ALL.positions).max() > 0.05


@pytest.mark.parametrize("seed", [0, 3, 11])
def test_the_arms_hang_at_the_sides_in_every_frame(seed: int) -> None:
    motion = ALL if seed == 3 else scripted_motion(seed=seed)
    p = motion.positions
    arm = np.linalg.norm(LAFAN1.offsets[LAFAN1.index("LeftForeArm")]) + np.linalg.norm(
        LAFAN1.offsets[LAFAN1.index("LeftHand")])
    heading = yaw(motion.rotations[:, 0])
    left = np.stack([-np.sin(heading), np.cos(heading)], axis=1)  # the body's left, horizontal
    for side, outward in (("Left", 1.0), ("Right", -1.0)):
        shoulder, hand = p[:, LAFAN1.index(f"{side}Arm")], p[:, LAFAN1.index(f"{side}Hand")]
        assert (shoulder[:, 2] - hand[:, 2]).min() > 0.6 * arm
        lateral = outward * np.sum((hand - shoulder)[:, :2] * left, axis=1)
        assert lateral.min() > -0.05 and lateral.max() < 0.15, (side, lateral.min(), lateral.max())


def test_a_foot_on_the_floor_does_not_slide_and_stands_at_the_floor_height() -> None:
    lowest, height = _lowest(ALL)
    frames = np.arange(ALL.length - 1)
    speed = np.linalg.norm(ALL.positions[frames + 1, lowest[:-1], :2] - ALL.positions[frames, lowest[:-1], :2],
                           axis=1) * ALL.fps
    grounded = height[:-1] < FOOT_HEIGHT + 0.01
    assert np.median(speed[grounded]) < 0.02 and np.percentile(speed[grounded], 95) < 0.02
    assert height.min() == pytest.approx(FOOT_HEIGHT, abs=1e-9)
    # Both toes stay put while near the floor, not only the lowest (the ankles never come that low).
    for joint in (LAFAN1.index("LeftToe"), LAFAN1.index("RightToe")):
        near = ALL.positions[:-1, joint, 2] < FOOT_HEIGHT + 0.01
        assert near.mean() > 0.3
        moved = np.linalg.norm(np.diff(ALL.positions[:, joint, :2], axis=0), axis=1)[near] * ALL.fps
        assert np.median(moved) < 0.02


@pytest.mark.parametrize("seed", range(6))
def test_a_jump_leaves_the_floor_by_10_cm_for_a_fifth_of_a_second(seed: int) -> None:
    motion = scripted_motion(("jump",), seed=seed)
    _, height = _lowest(motion)
    assert _longest_run(height > FOOT_HEIGHT + 0.10) / motion.fps >= 0.2 - 1e-9
    assert _longest_run(height > FOOT_HEIGHT + 0.01) / motion.fps <= 0.45  # a flight, not a float
    assert np.linalg.norm(np.ptp(motion.positions[:, 0, :2], axis=0)) < 0.1  # straight up, not a long jump


@pytest.mark.parametrize("seed", range(4))
def test_walking_covers_the_ground_of_its_speed(seed: int) -> None:
    motion = scripted_motion(("walk",), seed=seed)
    seconds = motion.length / motion.fps
    covered = np.linalg.norm(motion.positions[-1, 0, :2] - motion.positions[0, 0, :2])
    assert 0.8 * seconds * 0.8 <= covered <= 1.4 * seconds * 1.1
    assert abs(motion.positions[-1, 0, 1]) < 0.1  # straight ahead


def test_a_bvh_round_trip_keeps_the_joints(tmp_path: Path) -> None:
    motion = scripted_motion(("walk", "jump"), seconds_each=2.5, seed=1)
    write_bvh(tmp_path / "scripted.bvh", motion)
    (back,) = read_bvh(tmp_path / "scripted.bvh")
    assert back.length == motion.length
    assert np.abs(back.positions - motion.positions).max() < 1e-3


def test_unknown_behaviours_and_short_segments_are_refused() -> None:
    with pytest.raises(UnknownChoiceError, match="'moonwalk'; choose one of: arm_swing, jump, squat, stand, turn, "
                                                 "walk"):
        scripted_motion(("walk", "moonwalk"))
    with pytest.raises(ValueError, match="seconds_each"):
        scripted_motion(("stand",), seconds_each=1.0)


def test_it_retargets_to_finite_robot_motion() -> None:
    motion = scripted_motion(("walk", "arm_swing"), seconds_each=2.5, seed=2)
    done = retarget(motion, load_mapping("g1", "lafan1"), load_robot(), RetargetConfig())
    assert done.clip.qpos.shape[0] > 0 and np.isfinite(done.clip.qpos).all()

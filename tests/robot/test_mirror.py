"""limmt.robot.mirror: the mirror of G1 qpos in the world x-z plane, checked against MuJoCo's forward kinematics."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.clip import Clip
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.robot.kinematics import body_names, body_poses
from limmt.robot.mirror import asymmetries, mirror_map, mirror_map_of, mirror_name, mirror_qpos
from limmt.robot.model import mujoco_spec
from limmt.robot.spec import load_robot
from limmt.stages.score.physics import PhysicsScorer
from tests.conftest import SHARED

ROBOT = load_robot()
REFLECT_POS = np.array([1.0, -1.0, 1.0])
REFLECT_QUAT = np.array([1.0, -1.0, 1.0, -1.0])


def random_qpos(frames: int, seed: int = 0) -> np.ndarray:
    """(frames, 36) float32: joint angles uniform within their limits, a random root position and orientation."""
    rng = np.random.default_rng(seed)
    limits = ROBOT.position_limits
    quat = rng.normal(size=(frames, 4))
    quat /= np.linalg.norm(quat, axis=1, keepdims=True)
    root = rng.uniform([-3, -3, 0.3], [3, 3, 1.2], size=(frames, 3))
    joints = rng.uniform(limits[:, 0], limits[:, 1], size=(frames, ROBOT.ndof))
    return np.concatenate([root, quat, joints], axis=1).astype(np.float32)


def read_csv(name: str) -> Clip:
    (clip,) = UnitreeCsv().read(SHARED / "data" / "lafan1_g1_csv" / name, ROBOT)
    return clip


def fk_mirror_error(qpos: np.ndarray) -> tuple[float, float]:
    """The largest distance, m, between a body of the mirrored qpos and the reflection of its partner body in the
    original, and the largest angle, rad, between their orientations, over all bodies and frames."""
    names = body_names(ROBOT)
    partner = [names.index(mirror_name(name)) for name in names]
    pos, quat = body_poses(qpos, ROBOT)
    mirrored_pos, mirrored_quat = body_poses(mirror_qpos(qpos, ROBOT), ROBOT)
    expected_pos, expected_quat = pos[:, partner] * REFLECT_POS, quat[:, partner] * REFLECT_QUAT
    distance = np.linalg.norm(mirrored_pos - expected_pos, axis=-1).max()
    cosine = np.clip(np.abs(np.sum(mirrored_quat * expected_quat, axis=-1)), 0.0, 1.0)
    return float(distance), float(2 * np.arccos(cosine).max())


def test_the_map_derived_from_the_model_swaps_sides_and_negates_roll_and_yaw() -> None:
    mirror = mirror_map(ROBOT)
    names = ROBOT.joint_names
    assert [names[i] for i in mirror.source] == [mirror_name(name) for name in names]
    assert mirror_name("left_knee_joint") == "right_knee_joint" and mirror_name("waist_yaw_joint") == "waist_yaw_joint"
    # The hand table the model's axes must agree with: pitch-like hinges (y axes) keep their angle.
    kept = {name for name in names if name.endswith(("pitch_joint", "knee_joint", "elbow_joint"))}
    assert {name for name, sign in zip(names, mirror.sign) if sign > 0} == kept
    assert set(np.unique(mirror.sign)) == {-1.0, 1.0}


def test_the_g1_is_mirror_symmetric_but_for_10_microns_at_the_shoulders() -> None:
    found = mirror_map(ROBOT).asymmetries
    assert [(a.part, a.kind) for a in found] == [("left_shoulder_pitch_link", "frame position")]
    assert found[0].size == pytest.approx(1e-5, abs=1e-9) and found[0].tolerated


def test_unitrees_reference_model_has_the_same_symmetry(shared_data: Path) -> None:
    model = mujoco.MjModel.from_xml_path(str(SHARED / "robots" / "g1_reference" / "g1_29dof.xml"))
    found = asymmetries(model)
    assert [(a.part, a.kind) for a in found] == [("left_shoulder_pitch_link", "frame position")]
    assert mirror_map_of(model, ROBOT.joint_names).sign.tolist() == mirror_map(ROBOT).sign.tolist()


def test_an_asymmetric_model_is_refused_naming_the_part() -> None:
    spec = mujoco_spec(ROBOT, scene=False)
    spec.joint("right_hip_roll_joint").axis = [1.0, 0.0, 0.1]
    spec.body("left_knee_link").pos = spec.body("left_knee_link").pos + [0.0, 0.0, 0.002]
    with pytest.raises(LimmtError, match=r"left_hip_roll_joint vs right_hip_roll_joint: joint axis off its mirror "
                                         r"image by 0\.0997 rad.*left_knee_link vs right_knee_link: frame position "
                                         r"off its mirror image by 0\.002 m"):
        mirror_map_of(spec.compile(), ROBOT.joint_names)


def test_mirroring_twice_gives_back_the_same_bits() -> None:
    qpos = random_qpos(500)
    once = mirror_qpos(qpos, ROBOT)
    assert once.dtype == np.float32 and once.shape == qpos.shape
    assert not np.array_equal(once, qpos)
    np.testing.assert_array_equal(mirror_qpos(once, ROBOT).view(np.uint32), qpos.view(np.uint32))
    with pytest.raises(LimmtError, match="must have 36 columns"):
        mirror_qpos(qpos[:, :30], ROBOT)


def test_fk_of_the_mirror_is_the_reflected_fk_for_random_poses_within_limits() -> None:
    distance, angle = fk_mirror_error(random_qpos(2000, seed=1))
    assert distance < 1e-3
    assert distance == pytest.approx(1e-5, abs=2e-6)  # the shoulder offset, carried to the arms
    assert angle < 1e-5


@pytest.mark.parametrize("name", ["walk1_subject1.csv", "dance1_subject2.csv", "run1_subject2.csv"])
def test_fk_of_a_mirrored_real_clip_is_the_reflected_fk(shared_data: Path, name: str) -> None:
    clip = read_csv(name)
    distance, angle = fk_mirror_error(clip.qpos)
    assert distance < 1e-3 and angle < 1e-5
    np.testing.assert_array_equal(mirror_qpos(mirror_qpos(clip.qpos, ROBOT), ROBOT), clip.qpos)


def test_a_mirrored_walk_scores_the_same_s_phy(shared_data: Path) -> None:
    clip = read_csv("walk1_subject1.csv")
    piece = Clip(name="walk", fps=clip.fps, qpos=clip.qpos[: int(20 * clip.fps)])
    mirrored = Clip(name="walk~mirror", fps=clip.fps, qpos=mirror_qpos(piece.qpos, ROBOT))
    scorer = PhysicsScorer()
    original, copy = scorer.score(piece), scorer.score(mirrored)
    assert copy["scores/physics/s_phy"] == pytest.approx(original["scores/physics/s_phy"], abs=0.5)
    # The floor terms see mirror-image soles; only self-collision sees the sides' slightly different primitives.
    for term in ("floating", "penetration", "foot_sliding", "jerk", "velocity"):
        assert copy[f"scores/physics/{term}"] == pytest.approx(original[f"scores/physics/{term}"], rel=1e-4, abs=1e-6)

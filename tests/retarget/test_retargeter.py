"""limmt.retarget.retargeter: targets, whole-body IK, ground alignment and quality, against known answers."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.formats.bvh import read_bvh
from limmt.human.motion import HumanMotion, Skeleton
from limmt.plugins import get_registry
from limmt.quaternion import rotate
from limmt.retarget.mapping import MappingTable, load_mapping
from limmt.retarget.retargeter import (
    QUALITY_UNITS,
    RetargetConfig,
    WholeBodyIK,
    resample_positions,
    retarget,
)
from limmt.robot.kinematics import body_names, body_poses
from limmt.robot.spec import ROOT_DIM, load_robot
from limmt.stages.score.scorer import make_scorer
from limmt.testing import make_clip, make_human_motion, write_bvh

REGISTRY = get_registry()

ROBOT = load_robot()

# A "human" whose joints are points of the G1 itself: retargeting it must give the robot's own motion back.
_POINTS = {  # joint: (body, offset in the body's frame, parent joint)
    "pelvis": ("pelvis", (0, 0, 0), None), "pelvis_up": ("pelvis", (0, 0, 0.1), "pelvis"),
    "l_hip": ("left_hip_roll_link", (0, 0, 0), "pelvis"), "r_hip": ("right_hip_roll_link", (0, 0, 0), "pelvis"),
    "l_knee": ("left_knee_link", (0, 0, 0), "l_hip"), "r_knee": ("right_knee_link", (0, 0, 0), "r_hip"),
    "l_ankle": ("left_ankle_roll_link", (0, 0, 0), "l_knee"), "r_ankle": ("right_ankle_roll_link", (0, 0, 0), "r_knee"),
    "l_toe": ("left_ankle_roll_link", (0.12, 0, 0), "l_ankle"),
    "r_toe": ("right_ankle_roll_link", (0.12, 0, 0), "r_ankle"),
    "torso": ("torso_link", (0, 0, 0), "pelvis"), "torso_up": ("torso_link", (0, 0, 0.1), "torso"),
    "l_sh": ("left_shoulder_roll_link", (0, 0, 0), "torso"), "r_sh": ("right_shoulder_roll_link", (0, 0, 0), "torso"),
    "l_el": ("left_elbow_link", (0, 0, 0), "l_sh"), "r_el": ("right_elbow_link", (0, 0, 0), "r_sh"),
    "l_wr": ("left_wrist_yaw_link", (0, 0, 0), "l_el"), "r_wr": ("right_wrist_yaw_link", (0, 0, 0), "r_el"),
}
_G1_TABLE = MappingTable.model_validate({
    "skeleton": "g1-points", "root_body": "pelvis", "root_joint": "pelvis",
    "legs": [["l_hip", "l_ankle"], ["r_hip", "r_ankle"]],
    "positions": [{"body": body, "joint": joint, "start": _POINTS[parent][0] if parent != "torso" else "pelvis",
                   "weight": 50 if "ankle" in joint else 10, "scale": "leg" if joint[2:] in ("hip", "knee", "ankle")
                   else "bone"}
                  for joint, (body, offset, parent) in _POINTS.items()
                  if parent and offset == (0, 0, 0) and joint != "torso"],
    "orientations": [
        {"body": "pelvis", "axes": {"z": ["pelvis", "pelvis_up"], "y": ["r_hip", "l_hip"]}, "weight": 10},
        {"body": "torso_link", "axes": {"z": ["torso", "torso_up"], "y": ["r_sh", "l_sh"]}, "weight": 5},
        {"body": "left_ankle_roll_link", "axes": {"x": ["l_ankle", "l_toe"], "y": ["r_hip", "l_hip"]}, "weight": 10},
        {"body": "right_ankle_roll_link", "axes": {"x": ["r_ankle", "r_toe"], "y": ["r_hip", "l_hip"]},
         "weight": 10}],
})


def _points(qpos: np.ndarray) -> np.ndarray:
    positions, quats = body_poses(qpos, ROBOT)
    names = list(body_names(ROBOT))
    columns = []
    for body, offset, _ in _POINTS.values():
        b = names.index(body)
        columns.append(positions[:, b] + rotate(quats[:, b], np.broadcast_to(np.array(offset, float),
                                                                           positions[:, b].shape)))
    return np.stack(columns, axis=1)


def g1_motion(qpos: np.ndarray, fps: float) -> HumanMotion:
    joints = list(_POINTS)
    zero = np.zeros((1, ROBOT.nq))
    zero[0, 3] = 1.0
    rest = _points(zero)[0]
    parents = np.array([-1 if p is None else joints.index(p) for _, _, p in _POINTS.values()])
    offsets = np.array([rest[j] - (rest[parents[j]] if parents[j] >= 0 else 0.0) for j in range(len(joints))])
    positions = _points(qpos)
    rotations = np.tile([1.0, 0.0, 0.0, 0.0], (*positions.shape[:2], 1))
    return HumanMotion(Skeleton("g1-points", tuple(joints), parents, offsets), positions, rotations, fps, "g1")


def test_resample_positions_is_linear_in_time() -> None:
    track = np.arange(5.0)[:, None, None] * np.ones((1, 2, 3))
    assert np.allclose(resample_positions(track, 30.0, 60.0)[:, 0, 0], np.arange(9) / 2)
    assert resample_positions(track, 120.0, 30.0).shape[0] == 2


def synthetic(behaviour: str) -> np.ndarray:
    from limmt.formats.synthetic import Synthesizer

    return Synthesizer().clip(3, 0, behaviour=behaviour, artifact="none").clip


@pytest.mark.parametrize("behaviour", ["walk", "dance"])
def test_the_robots_own_motion_comes_back(behaviour: str) -> None:
    clip = synthetic(behaviour)
    done = retarget(g1_motion(clip.qpos.astype(np.float64), 30.0), _G1_TABLE, ROBOT)
    assert done.quality["leg_ratio"] == pytest.approx(1.0, abs=2e-3)
    assert done.quality["key_error_mean"] < 0.005, done.quality
    assert done.quality["orientation_error"] < 0.01
    # The targeted joints (legs, waist, shoulders, elbows) are recovered; the wrists are free (no target reads them).
    legs_and_waist = slice(0, 15)
    error = np.abs(done.clip.qpos[:, ROOT_DIM:][:, legs_and_waist] - clip.qpos[:, ROOT_DIM:][:, legs_and_waist])
    assert np.median(error) < 0.02, np.median(error)


def test_ground_alignment_undoes_a_lift() -> None:
    clip = synthetic("squat")
    lifted = clip.qpos.astype(np.float64).copy()
    lifted[:, 2] += 0.3
    grounded = retarget(g1_motion(clip.qpos.astype(np.float64), 30.0), _G1_TABLE, ROBOT)
    raised = retarget(g1_motion(lifted, 30.0), _G1_TABLE, ROBOT)
    assert raised.quality["ground_shift"] == pytest.approx(grounded.quality["ground_shift"] - 0.3, abs=2e-3)
    assert np.allclose(raised.clip.qpos[:, 2], grounded.clip.qpos[:, 2], atol=2e-3)


def test_a_synthetic_lafan1_bvh_retargets_inside_every_joint_range(tmp_path: Path) -> None:
    path = tmp_path / "walk1_subject9.bvh"
    write_bvh(path, make_human_motion(frames=90, fps=30.0, seed=4))
    [motion] = read_bvh(path)
    done = retarget(motion, load_mapping("g1", motion.skeleton.name), ROBOT, RetargetConfig(fps=30.0))
    joints = done.clip.qpos[:, ROOT_DIM:]
    limits = ROBOT.position_limits
    assert (joints >= limits[:, 0] - 1e-6).all() and (joints <= limits[:, 1] + 1e-6).all()
    speed = np.abs(np.diff(joints, axis=0)) * 30.0
    assert (speed <= ROBOT.velocity_limits * 1.01).all()
    assert set(done.quality) == set(QUALITY_UNITS)
    assert done.clip.length == 90 and done.clip.fps == 30.0


ARM_BODIES = ("shoulder_roll_link", "shoulder_yaw_link", "elbow_link", "wrist_roll_link", "wrist_pitch_link",
              "wrist_yaw_link")


def _arm_in_body(replay) -> np.ndarray:
    """(T,) deepest contact of an arm link with the torso, the pelvis or a leg."""
    deepest = np.zeros(replay.length)
    for frame, a, b, depth in replay.self_contacts:
        names = (replay.body_names[int(a)], replay.body_names[int(b)])
        arms = [n.split("_", 1)[1] in ARM_BODIES for n in names]
        if arms.count(True) == 1:
            deepest[int(frame)] = max(deepest[int(frame)], depth)
    return deepest


def test_an_arms_at_the_sides_walk_keeps_the_arms_outside_the_torso_and_hips(tmp_path: Path) -> None:
    """The shipped table's shoulder clearance keeps hanging arms off the hips; where a table lacks it, the
    self-collision constraint does the same."""
    from limmt.human.scripted import scripted_motion
    from limmt.robot.replay import Replayer

    path = tmp_path / "walk1_subject9.bvh"
    write_bvh(path, scripted_motion(("stand", "walk", "turn", "arm_swing"), seconds_each=3.0, seed=1))
    [motion] = read_bvh(path)
    table = load_mapping("g1", motion.skeleton.name)
    tight = table.model_copy(update={"positions": tuple(t.model_copy(update={"clearance": (0.0, 0.0, 0.0)})
                                                        for t in table.positions)})
    replayer = Replayer(ROBOT)
    runs = {"shipped": retarget(motion, table, ROBOT), "constraint": retarget(motion, tight, ROBOT),
            "neither": retarget(motion, tight, ROBOT, RetargetConfig(self_collision=False))}
    inside = {name: _arm_in_body(replayer.replay(r.clip.qpos, 30.0)) for name, r in runs.items()}
    assert np.mean(inside["neither"] > 0.005) > 0.1  # the hands hang into the hips unless kept out
    for name in ("shipped", "constraint"):
        share, deepest = np.mean(inside[name] > 0.005), inside[name].max()
        assert share <= 0.02 and deepest <= 0.01, (name, share, deepest)
        done = runs[name]
        assert done.quality["self_penetration_share"] <= 0.02 and done.quality["self_penetration_max"] <= 0.02
        speed = np.abs(np.diff(done.clip.qpos[:, ROOT_DIM:], axis=0)) * 30.0
        assert (speed <= ROBOT.velocity_limits * 1.01).all()
        # What the arms give up to stay out: the hands' targets, by a few millimetres on average.
        assert done.quality["key_error_mean"] <= runs["neither"].quality["key_error_mean"] + 0.01


def test_retargets_stay_out_of_themselves_on_unitrees_mesh_model(shared_data: Path) -> None:
    """Judged on Unitree's own model (link meshes, collided as convex hulls), not on limmt's primitives."""
    from limmt.formats.amass import read_amass
    from limmt.human.scripted import scripted_motion
    from limmt.robot.reference import reference_model, self_contacts
    from limmt.robot.replay import Replayer
    from tests.conftest import SHARED

    mesh = reference_model(SHARED / "robots" / "g1_reference" / "g1_29dof.xml")
    motions = [scripted_motion(seconds_each=3.0, seed=2), *read_amass(shared_data / "amass" / "amass_sample.npz")]
    for motion in motions:
        done = retarget(motion, load_mapping("g1", motion.skeleton.name), ROBOT)
        deepest = self_contacts(mesh, done.clip.qpos.astype(np.float64)).deepest
        assert np.mean(deepest > 0.01) <= 0.02 and deepest.max() <= 0.02, (motion.name, deepest.max())
        sole = np.median(Replayer(ROBOT).replay(done.clip.qpos, done.clip.fps).lowest_sole)
        assert abs(sole) <= 0.005, (motion.name, sole)


def test_bad_motions_are_refused_with_the_file() -> None:
    ik = WholeBodyIK(ROBOT, load_mapping("g1", "lafan1"))
    motion = make_human_motion(frames=10)
    motion.file = "bad.bvh"
    motion.positions[3, 2] = np.nan
    with pytest.raises(LimmtError, match=r"bad\.bvh: 1 of 10 frames have non-finite joint positions"):
        retarget(motion, ik.table, ROBOT, ik=ik)
    empty = make_human_motion(frames=10)
    empty.positions, empty.file = empty.positions[:0], "empty.bvh"
    with pytest.raises(LimmtError, match=r"empty\.bvh: the clip has no frames"):
        retarget(empty, ik.table, ROBOT, ik=ik)
    with pytest.raises(LimmtError, match="lacks the joints"):
        retarget(g1_motion(make_clip(ROBOT, frames=10).qpos.astype(np.float64), 30.0), ik.table, ROBOT, ik=ik)


def test_the_amass_sample_is_kept_by_stage_one(shared_data: Path) -> None:
    from limmt.formats.amass import read_amass

    [motion] = read_amass(shared_data / "amass" / "amass_sample.npz")
    done = retarget(motion, load_mapping("g1", motion.skeleton.name), ROBOT)
    assert done.clip.fps == 30.0 and done.clip.length == 151  # 601 frames at 120 fps
    row = make_scorer(REGISTRY, None, ROBOT).score(done.clip)
    print(f"\n  AMASS sample: S_phy {row['scores/physics/s_phy']:.2f}, "
          + ", ".join(f"{k} {v:.4g}" for k, v in done.quality.items()))
    assert row["scores/physics/keep"] and row["scores/physics/s_phy"] >= 90
    assert done.quality["key_error_mean"] < 0.06


def test_phuma_kick_slides_and_sinks_no_more_than_phumas_own_retarget(shared_data: Path) -> None:
    from limmt.formats.phuma_npy import PhumaNpy
    from limmt.formats.phuma_smplx import read_phuma_smplx

    [motion] = read_phuma_smplx(shared_data / "phuma" / "kick_chunk_0000_human_preprocessed.npy")
    ours = retarget(motion, load_mapping("g1", motion.skeleton.name), ROBOT).clip
    [theirs] = PhumaNpy().read(shared_data / "phuma" / "kick_chunk_0000_g1.npy", ROBOT)
    scorer = make_scorer(REGISTRY, None, ROBOT)
    rows = {"limmt": scorer.score(ours), "PHUMA": scorer.score(theirs)}
    terms = ("floating", "penetration", "velocity", "foot_sliding", "self_collision", "jerk", "s_phy")
    print("\n  | clip | " + " | ".join(terms) + " |")
    for label, row in rows.items():
        print(f"  | {label} | " + " | ".join(f"{float(row[f'scores/physics/{t}']):.4g}" for t in terms) + " |")
    for term in ("foot_sliding", "penetration"):
        assert rows["limmt"][f"scores/physics/{term}"] <= rows["PHUMA"][f"scores/physics/{term}"]
    assert rows["limmt"]["scores/physics/keep"]

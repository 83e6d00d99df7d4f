"""limmt's primitive G1 collision model against Unitree's mesh model (robots/g1/g1.xml's header says how it was fitted).

Both are measured with ``limmt.robot.reference.self_contacts``; the mesh model is read from ../shared where present.
"""

from __future__ import annotations

import numpy as np
import pytest

from limmt.formats.phuma_npy import PhumaNpy
from limmt.formats.unitree_csv import UnitreeCsv
from limmt.robot.model import load_mujoco
from limmt.robot.reference import reference_model, self_contacts
from tests.conftest import SHARED
from tests.poses import ROBOT, joint_column, standing

MESH_MODEL = SHARED / "robots" / "g1_reference" / "g1_29dof.xml"
SPEARMAN = 0.9
MISSED_DEPTH = 0.01
"""m: a frame where the meshes are deeper than this while the primitives see nothing is a missed contact."""
ARM_PAIR = ("left_shoulder_yaw_link", "torso_link")


@pytest.fixture(scope="module")
def ours():
    return load_mujoco("g1", scene=False)


@pytest.fixture(scope="module")
def meshes():
    if not MESH_MODEL.is_file():
        pytest.skip(f"{MESH_MODEL} is not present")
    return reference_model(MESH_MODEL)


def arm_in_chest() -> np.ndarray:
    """(1, nq) the zero pose with the left upper arm rolled 0.25 rad into the chest, the forearm turned outwards
    (shoulder yaw 0.6 rad) so that only the upper arm touches the torso: the meshes are about 3 cm deep."""
    qpos = standing(1)
    qpos[:, joint_column("left_shoulder_roll_joint")] = -0.25
    qpos[:, joint_column("left_shoulder_yaw_joint")] = 0.6
    return qpos


def random_poses(model, count: int = 300, seed: int = 0) -> np.ndarray:
    """(count, nq) poses with the root fixed and every joint uniform in its range."""
    rng = np.random.default_rng(seed)
    qpos = standing(count)
    qpos[:, 7:] = rng.uniform(model.jnt_range[1:, 0], model.jnt_range[1:, 1], size=(count, model.nq - 7))
    return qpos


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    """Spearman's rank correlation of two (T,) series, tied values sharing their mean rank."""
    def ranks(x: np.ndarray) -> np.ndarray:
        values, inverse, counts = np.unique(x, return_inverse=True, return_counts=True)
        mean_rank = np.cumsum(counts) - (counts + 1) / 2.0  # 0-based mean rank of each distinct value
        return mean_rank[inverse]
    return float(np.corrcoef(ranks(a), ranks(b))[0, 1])


def missed_frames(ours_summed: np.ndarray, mesh_deepest: np.ndarray) -> int:
    return int(((mesh_deepest > MISSED_DEPTH) & (ours_summed == 0)).sum())


def test_spearman_of_ties_uses_mean_ranks():
    assert spearman(np.array([0.0, 0.0, 1.0, 2.0]), np.array([0.0, 0.0, 3.0, 5.0])) == pytest.approx(1.0)
    assert spearman(np.array([0.0, 1.0, 2.0]), np.array([2.0, 1.0, 0.0])) == pytest.approx(-1.0)


def test_zero_pose_and_stand_have_no_self_contact(ours):
    stand = standing(1)
    stand[0] = load_mujoco("g1").key("stand").qpos
    for qpos in (standing(1), stand):
        contacts = self_contacts(ours, qpos)
        assert contacts.summed[0] == 0.0 and contacts.pairs == {}


def test_upper_arm_pushed_3_cm_into_the_chest_is_seen(ours):
    contacts = self_contacts(ours, arm_in_chest())
    assert contacts.pairs[ARM_PAIR][0] == pytest.approx(0.031, abs=0.005)
    assert {pair[0] for pair in contacts.pairs} <= {"left_shoulder_roll_link", "left_shoulder_yaw_link"}


def test_upper_arm_in_the_chest_is_as_deep_as_the_meshes_say(ours, meshes):
    mesh = self_contacts(meshes, arm_in_chest()).pairs[ARM_PAIR][0]
    assert mesh == pytest.approx(0.03, abs=0.005)
    assert self_contacts(ours, arm_in_chest()).pairs[ARM_PAIR][0] == pytest.approx(mesh, abs=0.005)


def shared_clips(data) -> dict[str, np.ndarray]:
    """(T, nq) qpos of every G1 clip in ../shared/data, every frame (about 19,400, 2 s of mesh collision)."""
    clips = {}
    for path in sorted((data / "lafan1_g1_csv").glob("*.csv")):
        (clip,) = UnitreeCsv().read(path, ROBOT)
        clips[path.stem] = clip.qpos
    clips["holosoma"] = np.load(data / "holosoma" / "sub3_largebox_003_mj.npz")["joint_pos"]
    (clip,) = PhumaNpy().read(data / "phuma" / "kick_chunk_0000_g1.npy", ROBOT)
    clips["phuma"] = clip.qpos
    return clips


def test_primitives_rank_frames_as_the_meshes_do_and_miss_nothing(shared_data, ours, meshes):
    sets = {"random": random_poses(ours), **shared_clips(shared_data)}
    assert len(sets) == 6
    summed = {name: (self_contacts(ours, qpos), self_contacts(meshes, qpos)) for name, qpos in sets.items()}
    for name, (primitive, mesh) in summed.items():
        assert missed_frames(primitive.summed, mesh.deepest) == 0, name
    clips = [name for name in sets if name != "random"]
    primitive, mesh = summed["random"]
    assert spearman(primitive.summed, mesh.summed) >= SPEARMAN
    pooled = {kind: np.concatenate([summed[name][kind].summed for name in clips]) for kind in (0, 1)}
    assert spearman(pooled[0], pooled[1]) >= SPEARMAN
    everything = {kind: np.concatenate([s[kind].summed for s in summed.values()]) for kind in (0, 1)}
    assert spearman(everything[0], everything[1]) >= SPEARMAN

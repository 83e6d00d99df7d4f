from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.amass import amass_split, find_amass_files, is_amass_npz, read_amass
from limmt.human.body_model import BodyModels
from limmt.human.fk import rest_positions
from limmt.human.skeletons import SMPL, SMPL_PARENTS, SMPLX, Y_UP_TO_Z_UP
from limmt.quaternion import conjugate, rotate, rotation_vector
from limmt.testing import write_body_model

UPRIGHT = rotation_vector(Y_UP_TO_Z_UP)  # the root orientation that stands SMPL's y-up body in AMASS's z-up world
NATIVE_PELVIS = rotate(conjugate(Y_UP_TO_Z_UP), SMPL.offsets[0])


def _smplh(path, frames=5, **override):
    arrays = {"poses": np.zeros((frames, 156)), "trans": np.tile([0.5, -1.0, 0.9], (frames, 1)),
              "betas": np.zeros(16), "gender": np.array("male"), "mocap_framerate": np.array(120.0),
              "dmpls": np.zeros((frames, 8))}
    arrays["poses"][:, :3] = UPRIGHT
    arrays.update(override)
    np.savez(path, **arrays)
    return path


def test_the_amass_sample(shared_data):
    (motion,) = read_amass(shared_data / "amass" / "amass_sample.npz")
    assert (motion.length, motion.fps, motion.gender, motion.source) == (601, 120.0, "male", "amass")
    assert motion.skeleton.name == "smpl" and motion.betas.shape == (16,) and motion.name == "amass_sample"
    z = motion.positions[..., 2]
    joints = {name: i for i, name in enumerate(motion.skeleton.joints)}
    pelvis, head = np.median(z[:, 0]), np.median(z[:, joints["head"]])
    lowest_foot = z[:, [joints[n] for n in ("left_ankle", "right_ankle", "left_foot", "right_foot")]].min()
    print(f"AMASS sample: pelvis z {pelvis:.3f} m, head z {head:.3f} m, lowest foot joint z {lowest_foot:.3f} m, "
          f"height {motion.height:.3f} m")
    # The subject crouches on bent knees (about 75°) through the clip: pelvis well below a standing 0.9 m.
    assert 0.6 < pelvis < 0.8 and head - pelvis > 0.45
    assert 0.0 < lowest_foot < 0.06  # the balls of the feet (SMPL's foot joints) a few cm above the floor
    assert motion.height == pytest.approx(1.61, abs=0.01)  # SMPL mean shape: no body model given
    pelvis_up = rotate(motion.rotations[:, 0], np.array([0.0, 0.0, 1.0]))
    assert np.all(pelvis_up[:, 2] > 0.8)  # z up: the pelvis frame stands roughly upright
    np.testing.assert_allclose(np.linalg.norm(motion.rotations, axis=-1), 1.0)


def test_an_upright_zero_pose_is_the_rest_t_pose_about_the_pelvis(tmp_path):
    (motion,) = read_amass(_smplh(tmp_path / "a.npz"))
    pelvis = np.array([0.5, -1.0, 0.9]) + NATIVE_PELVIS  # SMPL adds the rest pelvis unrotated
    rest = rest_positions(SMPL)
    np.testing.assert_allclose(motion.positions, np.broadcast_to(rest - rest[0] + pelvis, (5, 24, 3)), atol=1e-12)
    np.testing.assert_allclose(motion.rotations[..., 0], 1.0, atol=1e-12)  # every joint as in the T-pose
    assert motion.height == pytest.approx(1.61, abs=0.01) and motion.fps == 120.0


def test_a_bent_knee_and_a_turned_root(tmp_path):
    poses = np.zeros((1, 156))
    poses[0, :3] = [np.pi / 2, 0.0, 0.0]  # AMASS's usual upright: native y up onto z, facing -y
    poses[0, 3 * 4:3 * 5] = [np.pi / 2, 0.0, 0.0]  # left knee bent 90° about the native x-axis (the body's left)
    (motion,) = read_amass(_smplh(tmp_path / "a.npz", frames=1, poses=poses, trans=np.zeros((1, 3))))
    joints = SMPL.joints
    knee, ankle = (motion.positions[0, joints.index(n)] for n in ("left_knee", "left_ankle"))
    shin = np.linalg.norm(SMPL.offsets[joints.index("left_ankle")])
    assert np.linalg.norm(ankle - knee) == pytest.approx(shin)
    assert abs(ankle[2] - knee[2]) < 0.05  # the shin lies horizontal
    assert ankle[1] - knee[1] > 0.35  # the shin swings backwards: +y, as the subject faces -y


def test_smplx_files_in_both_layouts(tmp_path):
    rng = np.random.default_rng(0)
    body = rng.normal(scale=0.3, size=(4, 63))
    common = {"trans": rng.normal(size=(4, 3)), "betas": np.array([0.5] + [0.0] * 15), "gender": np.array("neutral"),
              "mocap_frame_rate": np.array(60.0), "surface_model_type": np.array("smplx")}
    np.savez(tmp_path / "split_stageii.npz", root_orient=np.tile(UPRIGHT, (4, 1)), pose_body=body, **common)
    poses = np.concatenate([np.tile(UPRIGHT, (4, 1)), body, rng.normal(size=(4, 99))], axis=1)
    np.savez(tmp_path / "poses_stageii.npz", poses=poses, **common)
    (split,), (whole,) = read_amass(tmp_path / "split_stageii.npz"), read_amass(tmp_path / "poses_stageii.npz")
    assert split.skeleton is SMPLX and split.fps == 60.0 and split.gender == "neutral"
    assert split.height == pytest.approx(1.66 + 0.05)  # SMPL-X's rule
    np.testing.assert_allclose(whole.positions, split.positions, atol=1e-12)
    np.testing.assert_allclose(split.positions[:, 0], common["trans"] + rotate(conjugate(Y_UP_TO_Z_UP),
                                                                                SMPLX.offsets[0]), atol=1e-12)


def test_smpl_poses_turn_the_hand_joints(tmp_path):
    poses = np.zeros((2, 72))
    poses[:, :3] = UPRIGHT
    poses[:, 66:69] = [0.0, 0.0, 1.0]
    (motion,) = read_amass(_smplh(tmp_path / "s.npz", frames=2, poses=poses))
    assert motion.rotations[0, SMPL.index("left_hand"), 0] == pytest.approx(np.cos(0.5))
    assert motion.rotations[0, SMPL.index("right_hand"), 0] == pytest.approx(1.0)


def test_body_models_give_each_subject_its_own_rest_joints(tmp_path):
    shapedirs = np.random.default_rng(2).normal(scale=0.02, size=(24, 3, 16))
    (tmp_path / "models" / "smplh" / "male").mkdir(parents=True)
    mean_native = rotate(conjugate(Y_UP_TO_Z_UP), rest_positions(SMPL))
    write_body_model(tmp_path / "models" / "smplh" / "male" / "model.npz", mean_native, SMPL_PARENTS, shapedirs)
    models = BodyModels(tmp_path / "models")
    plain = _smplh(tmp_path / "mean.npz")
    (without,), (with_model,) = read_amass(plain), read_amass(plain, models)
    np.testing.assert_allclose(with_model.positions, without.positions, atol=1e-12)  # the model is the mean shape
    betas = np.linspace(1.0, -1.0, 16)
    (shaped,) = read_amass(_smplh(tmp_path / "shaped.npz", betas=betas), models)
    np.testing.assert_allclose(shaped.positions[-1, 0], np.array([0.5, -1.0, 0.9]) + mean_native[0]
                               + shapedirs[0] @ betas, atol=1e-12)  # the pelvis is where the betas move it
    assert shaped.height != without.height


def test_bad_files_name_the_file_and_the_problem(tmp_path):
    good = _smplh(tmp_path / "good.npz").read_bytes()
    cases = {
        "truncated.npz": (good[: len(good) // 2], "not a readable npz archive"),
        "empty.npz": (b"", "empty file"),
    }
    for name, (content, reason) in cases.items():
        (tmp_path / name).write_bytes(content)
        with pytest.raises(MotionFileError, match=reason) as error:
            read_amass(tmp_path / name)
        assert error.value.path == tmp_path / name and str(tmp_path / name) in str(error.value)
    nan = np.zeros((5, 156))
    nan[3, 10] = np.nan
    arrays = {
        "zero.npz": ({"poses": np.zeros((0, 156)), "trans": np.zeros((0, 3))}, "the clip has no frames"),
        "nan.npz": ({"poses": nan}, r"poses holds NaN or infinite values \(first at frame 3\)"),
        "trans.npz": ({"trans": np.zeros((5, 2))}, r"trans must be \(T, 3\) for the 5 pose frames"),
        "narrow.npz": ({"poses": np.zeros((5, 30))}, r"poses must be \(T, 72\), \(T, 156\) or \(T, 165\)"),
        "rate.npz": ({"mocap_framerate": np.array(-1.0)}, "mocap_framerate must be one positive number"),
        "model.npz": ({"surface_model_type": np.array("mano")}, "surface_model_type 'mano' is none of"),
    }
    for name, (override, reason) in arrays.items():
        with pytest.raises(MotionFileError, match=reason):
            read_amass(_smplh(tmp_path / name, **override))
    np.savez(tmp_path / "nofps.npz", poses=np.zeros((2, 156)), trans=np.zeros((2, 3)))
    with pytest.raises(MotionFileError, match="no mocap_framerate"):
        read_amass(tmp_path / "nofps.npz")


def test_the_official_split_of_a_folder_tree(tmp_path):
    for rel in ("HumanEva/S1/walk_poses.npz", "CMU/01/01_01_poses.npz", "SSM/20160330/punch_stageii.npz",
                "MPI_HDM05/bk/a_poses.npz", "Transitions_mocap/x/b_poses.npz"):
        (tmp_path / rel).parent.mkdir(parents=True, exist_ok=True)
        _smplh(tmp_path / rel)
    np.savez(tmp_path / "CMU" / "01" / "shape.npz", betas=np.zeros(16), gender=np.array("male"))
    files = {f.path.relative_to(tmp_path).as_posix(): (f.dataset, f.split) for f in find_amass_files(tmp_path)}
    assert files == {"CMU/01/01_01_poses.npz": ("CMU", "train"), "HumanEva/S1/walk_poses.npz": ("HumanEva", "valid"),
                     "MPI_HDM05/bk/a_poses.npz": ("MPI_HDM05", "valid"),
                     "SSM/20160330/punch_stageii.npz": ("SSM", "test"),
                     "Transitions_mocap/x/b_poses.npz": ("Transitions_mocap", "test")}
    assert [(f.dataset, f.split) for f in find_amass_files(tmp_path / "HumanEva")] == [("HumanEva", "valid")]
    assert [amass_split(n) for n in ("sfu", "MoSh", "MPI_mosh", "HDM05", "ssm_synced", "BMLrub")] == \
        ["valid", "valid", "valid", "valid", "test", "train"]
    assert not is_amass_npz(tmp_path / "CMU" / "01" / "shape.npz")


def test_a_file_in_an_amass_tree_carries_its_official_split(tmp_path):
    from limmt.formats.amass import split_of_path

    assert split_of_path(tmp_path / "AMASS" / "HumanEva" / "S1" / "walk_poses.npz") == "valid"
    assert split_of_path(tmp_path / "AMASS" / "Transitions_mocap" / "a" / "b_poses.npz") == "test"
    assert split_of_path(tmp_path / "AMASS" / "CMU" / "01" / "01_01_poses.npz") == ""

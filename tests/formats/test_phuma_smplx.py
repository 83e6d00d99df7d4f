from __future__ import annotations

import numpy as np
import pytest

from limmt.errors import MotionFileError
from limmt.formats.phuma_smplx import read_phuma_smplx
from limmt.human.fk import rest_positions
from limmt.human.skeletons import SMPLX, Y_UP_TO_Z_UP
from limmt.quaternion import conjugate, rotate

FEET = [SMPLX.index(n) for n in ("left_ankle", "right_ankle", "left_foot", "right_foot")]


def test_the_kick_stands_upright_with_its_feet_on_the_ground(shared_data):
    # PHUMA's preprocessing moved the ground to y = 0 (z = 0 here); the raw clip is the same motion, ground unshifted.
    (chunk,) = read_phuma_smplx(shared_data / "phuma" / "kick_chunk_0000_human_preprocessed.npy")
    (raw,) = read_phuma_smplx(shared_data / "phuma" / "kick_human_smplx.npy")
    assert (chunk.length, raw.length, chunk.fps, chunk.source) == (120, 146, 30.0, "phuma")
    assert chunk.skeleton is SMPLX and chunk.height == 1.66 and chunk.gender == "neutral"
    pelvis = np.median(chunk.positions[:, 0, 2])
    feet = chunk.positions[:, FEET, 2].min(axis=1)  # the lowest foot joint per frame
    print(f"PHUMA kick chunk: pelvis z {pelvis:.3f} m, lowest foot joint z {np.median(feet):.3f} m (median)")
    assert 0.85 < pelvis < 1.0  # y up became z up: the pelvis about 1 m above the ground
    assert np.all(np.abs(feet) < 0.03)  # one foot always down (a kick on the other)
    head = chunk.positions[:, SMPLX.index("head"), 2]
    assert np.all(head - chunk.positions[:, 0, 2] > 0.45)
    raw_pelvis = raw.positions[:, 0, 2] - raw.positions[:, FEET, 2].min(axis=1)
    assert np.median(raw_pelvis) == pytest.approx(pelvis - np.median(feet), abs=0.03)


def test_a_zero_pose_in_y_up_is_the_t_pose_facing_x(tmp_path):
    data = np.zeros((3, 73), dtype=np.float32)
    data[:, :3] = [0.2, 1.1, -0.4]  # transl, y up
    data[:, 69:] = 1.0  # contact scores are not read
    np.save(tmp_path / "stand.npy", data)
    (motion,) = read_phuma_smplx(tmp_path / "stand.npy")
    pelvis = rotate(Y_UP_TO_Z_UP, np.array([0.2, 1.1, -0.4]) + rotate(conjugate(Y_UP_TO_Z_UP), SMPLX.offsets[0]))
    np.testing.assert_allclose(pelvis, [-0.4 + 0.012, 0.2 + 0.0031, 1.1 - 0.3514], atol=1e-6)
    rest = rest_positions(SMPLX)
    np.testing.assert_allclose(motion.positions, np.broadcast_to(rest - rest[0] + pelvis, (3, 24, 3)), atol=1e-6)
    np.testing.assert_allclose(motion.rotations[..., 0], 1.0, atol=1e-12)


def test_bad_files_name_the_file_and_the_problem(tmp_path):
    nan = np.zeros((4, 69))
    nan[2, 40] = np.nan
    cases = {"zero.npy": (np.zeros((0, 69)), "the clip has no frames"),
             "nan.npy": (nan, r"NaN or infinite values \(first at frame 2\)"),
             "betas.npy": (np.zeros(10, dtype=np.float32), r"or \(T, 73\) array; this is float32 \(10,\)"),
             "ints.npy": (np.zeros((4, 69), dtype=np.int64), "this is int64")}
    for name, (array, reason) in cases.items():
        np.save(tmp_path / name, array)
        with pytest.raises(MotionFileError, match=reason) as error:
            read_phuma_smplx(tmp_path / name)
        assert error.value.path == tmp_path / name
    np.save(tmp_path / "g1.npy", np.array({"root_trans": np.zeros((2, 3))}, dtype=object), allow_pickle=True)
    with pytest.raises(MotionFileError, match="pickled object.*format phuma_npy"):  # PHUMA's G1 layout
        read_phuma_smplx(tmp_path / "g1.npy")
    (tmp_path / "cut.npy").write_bytes((tmp_path / "nan.npy").read_bytes()[:100])
    with pytest.raises(MotionFileError, match="not a readable npy file"):
        read_phuma_smplx(tmp_path / "cut.npy")

from __future__ import annotations

import numpy as np
import pytest

from limmt.human.fk import rest_positions
from limmt.human.skeletons import (
    LAFAN1,
    LAFAN1_ANKLES,
    LAFAN1_HEAD,
    SMPL,
    SMPL_ANKLES,
    SMPL_HEAD,
    SMPLX,
    Y_UP_TO_Z_UP,
    smpl_skeleton,
    smplx_height,
    standing_height,
)
from limmt.quaternion import rotate

# SMPL neutral absolute T-pose joints in the model's native y-up axes, m (the research notes' cross-check, §3).
SMPL_NEUTRAL_TPOSE = {
    "pelvis": (-0.001795, -0.223333, 0.028219), "left_hip": (0.067725, -0.314740, 0.021404),
    "left_knee": (0.102001, -0.689938, 0.016908), "left_ankle": (0.088406, -1.087899, -0.026785),
    "left_foot": (0.114764, -1.143690, 0.092503), "neck": (-0.000162, 0.287603, -0.014817),
    "head": (0.004990, 0.352572, 0.036532), "left_shoulder": (0.172438, 0.225951, -0.014918),
    "left_elbow": (0.432050, 0.213179, -0.042374), "left_wrist": (0.681284, 0.222165, -0.043545),
}

# LaFAN1 bone offsets from the research notes (§4), cm, in the BVH files' own frames.
LAFAN1_LENGTHS_CM = {"LeftLeg": 43.500008, "LeftFoot": 42.372200, "LeftToe": 17.300005, "RightLeg": 43.500038,
                     "Spine1": 12.588104, "Spine2": 12.343198, "Neck": 25.832897, "Head": 11.766611,
                     "LeftArm": 11.284129, "LeftForeArm": 33.000038, "LeftHand": 25.200012,
                     "RightForeArm": 33.000088, "LeftUpLeg": np.linalg.norm([0.103458, 1.857834, 10.548502]),
                     "LeftShoulder": np.linalg.norm([19.745913, -1.480379, 6.000116])}


def test_y_up_to_z_up_permutes_axes_as_phuma_and_protomotions_do():
    native = np.array([1.0, 2.0, 3.0])  # x left, y up, z forward
    np.testing.assert_allclose(rotate(Y_UP_TO_Z_UP, native), [3.0, 1.0, 2.0])  # forward, left, up


def test_smpl_mean_shape_matches_the_absolute_t_pose_within_a_millimetre():
    rest = rest_positions(SMPL)
    expected = rotate(Y_UP_TO_Z_UP, np.array(list(SMPL_NEUTRAL_TPOSE.values())))
    errors = np.linalg.norm(rest[[SMPL.index(n) for n in SMPL_NEUTRAL_TPOSE]] - expected, axis=1)
    assert errors.max() < 1e-3, dict(zip(SMPL_NEUTRAL_TPOSE, errors.round(5), strict=True))
    print(f"SMPL mean-shape FK vs absolute T-pose: max error {errors.max() * 1000:.2f} mm")


SMPL_NAMES = ("head", ("left_shoulder", "left_wrist"), ("right_shoulder", "right_wrist"), ("left_foot", "right_foot"))
LAFAN1_NAMES = ("Head", ("LeftArm", "LeftHand"), ("RightArm", "RightHand"), ("LeftToe", "RightToe"))


@pytest.mark.parametrize(("skeleton", "names"), [(SMPL, SMPL_NAMES), (SMPLX, SMPL_NAMES), (LAFAN1, LAFAN1_NAMES)],
                         ids=["smpl", "smplx", "lafan1"])
def test_trees_list_parents_first_and_stand_as_a_t_pose_facing_x(skeleton, names):
    assert skeleton.parents[0] == -1 and all(p < j for j, p in enumerate(skeleton.parents) if j)
    assert skeleton.offsets.shape == (len(skeleton.joints), 3) == (len(skeleton.parents), 3)
    rest = rest_positions(skeleton)
    rest -= rest[0]
    at = {name: rest[skeleton.index(name)] for name in (names[0], *names[1], *names[2], *names[3])}
    head, (left_arm, left_wrist), (right_arm, right_wrist), toes = names
    assert at[head][2] > 0.5  # head above the root: z up
    assert all(at[t][2] < -0.7 and at[t][0] > 0.05 for t in toes)  # toes below, pointing forward (+x)
    assert at[left_wrist][1] > 0.5 and at[right_wrist][1] < -0.5  # arms out to the left (+y) and right
    assert abs(at[left_wrist][2] - at[left_arm][2]) < 0.05 and abs(at[right_wrist][2] - at[right_arm][2]) < 0.05


def test_smplx_shares_smpls_joints_with_its_own_template():
    assert SMPLX.joints == SMPL.joints and SMPLX.name == SMPL.name == "smpl"
    np.testing.assert_array_equal(SMPLX.parents, SMPL.parents)
    assert SMPLX.offsets[0, 2] < SMPL.offsets[0, 2] - 0.1  # SMPL-X's pelvis sits lower in its model coordinates
    np.testing.assert_allclose(SMPLX.offsets[22:], SMPL.offsets[22:])  # hands: SMPL's wrist-to-palm offsets


def test_smpl_skeleton_of_rest_joints_gives_them_back():
    native = rotate(np.array([0.5, -0.5, -0.5, -0.5]), rest_positions(SMPL))  # z-up back to native y-up
    again = smpl_skeleton(native)
    np.testing.assert_allclose(again.offsets, SMPL.offsets, atol=1e-12)
    np.testing.assert_allclose(smpl_skeleton(native[:22]).offsets, SMPL.offsets, atol=1e-12)
    with pytest.raises(ValueError, match=r"\(22, 3\) or \(24, 3\)"):
        smpl_skeleton(native[:10])


def test_lafan1_keeps_the_files_bone_lengths_in_metres():
    lengths = np.linalg.norm(LAFAN1.offsets, axis=1)
    for name, cm in LAFAN1_LENGTHS_CM.items():
        assert lengths[LAFAN1.index(name)] == pytest.approx(cm / 100.0, abs=1e-9), name
    np.testing.assert_array_equal(LAFAN1.parents, [-1, 0, 1, 2, 3, 0, 5, 6, 7, 0, 9, 10, 11, 12, 11, 14, 15, 16, 11,
                                                   18, 19, 20])
    np.testing.assert_allclose(LAFAN1.offsets[LAFAN1.index("LeftUpLeg")], [0.01857834, 0.10548502, 0.00103458])


def test_heights_from_the_rest_skeletons_and_smplxs_rule():
    assert standing_height(SMPLX, SMPL_HEAD, SMPL_ANKLES) == pytest.approx(1.66, abs=0.002)
    assert standing_height(SMPL, SMPL_HEAD, SMPL_ANKLES) == pytest.approx(1.61, abs=0.01)
    assert standing_height(LAFAN1, LAFAN1_HEAD, LAFAN1_ANKLES) == pytest.approx(1.72, abs=0.01)
    assert smplx_height(np.array([1.5, 3.0])) == pytest.approx(1.81)
    assert smplx_height(np.zeros(0)) == 1.66

from __future__ import annotations

import pickle

import numpy as np
import pytest

from limmt.errors import LimmtError
from limmt.human.body_model import BodyModels, load_body_model
from limmt.human.fk import rest_positions
from limmt.human.skeletons import SMPL, SMPL_PARENTS, Y_UP_TO_Z_UP
from limmt.quaternion import conjugate, rotate
from limmt.testing import write_body_model

MEAN_REST = rotate(conjugate(Y_UP_TO_Z_UP), rest_positions(SMPL))  # (24, 3) native y-up
# SMPL+H's 52 joints: SMPL's first 22, then 15 finger joints under each wrist (their place does not matter here)
SMPLH_PARENTS = np.concatenate([SMPL_PARENTS[:22], np.full(15, 20), np.full(15, 21)])


def _smplh_rest() -> np.ndarray:
    fingers = np.random.default_rng(0).normal(scale=0.1, size=(30, 3))
    return np.concatenate([MEAN_REST[:22], fingers])


def test_a_model_whose_joints_are_the_mean_shape_gives_the_built_in_skeleton(tmp_path):
    shapedirs = np.random.default_rng(1).normal(scale=0.01, size=(52, 3, 16))
    (tmp_path / "smplh" / "male").mkdir(parents=True)
    write_body_model(tmp_path / "smplh" / "male" / "model.npz", _smplh_rest(), SMPLH_PARENTS, shapedirs)
    models = BodyModels(tmp_path)
    skeleton = models.skeleton("smplh", "male", np.zeros(16))
    np.testing.assert_allclose(skeleton.offsets, SMPL.offsets, atol=1e-12)  # hands: SMPL's, as SMPL+H has none
    assert skeleton.joints == SMPL.joints and skeleton.name == "smpl"
    betas = np.linspace(-2, 2, 16)
    moved = models.skeleton("smplh", "male", betas)
    expected = rotate(Y_UP_TO_Z_UP, MEAN_REST[:22] + shapedirs[:22] @ betas)
    np.testing.assert_allclose(rest_positions(moved)[:22], expected, atol=1e-12)
    # fewer betas than shape directions use the first ones; more than there are use as many as there are
    np.testing.assert_allclose(models.model("smplh", "male").rest_joints(betas[:3]),
                               _smplh_rest() + shapedirs[..., :3] @ betas[:3], atol=1e-12)


def test_an_smpl_model_keeps_its_own_hand_joints(tmp_path):
    rest = MEAN_REST.copy()
    rest[22] += [0.01, 0.0, 0.0]
    write_body_model(tmp_path / "SMPL_NEUTRAL.npz", rest, SMPL_PARENTS, np.zeros((24, 3, 10)))
    skeleton = BodyModels(tmp_path).skeleton("smpl", "female", np.zeros(10))  # no female file: the neutral one
    np.testing.assert_allclose(skeleton.offsets[22], SMPL.offsets[22] + rotate(Y_UP_TO_Z_UP, [0.01, 0.0, 0.0]),
                               atol=1e-12)


def test_both_layouts_and_pickled_models_are_found(tmp_path):
    (tmp_path / "models" / "smplx").mkdir(parents=True)
    arrays = {"v_template": MEAN_REST[:22], "shapedirs": np.zeros((22, 3, 400)), "J_regressor": np.eye(22),
              "kintree_table": np.stack([SMPL_PARENTS[:22], np.arange(22)])}
    with (tmp_path / "models" / "smplx" / "SMPLX_NEUTRAL.pkl").open("wb") as f:
        pickle.dump(arrays, f)
    models = BodyModels(tmp_path)
    assert models.find("smplx", "neutral").name == "SMPLX_NEUTRAL.pkl"
    np.testing.assert_allclose(models.skeleton("smplx", "neutral", np.ones(16)).offsets, SMPL.offsets, atol=1e-12)
    with pytest.raises(LimmtError, match=r"no smplh model for gender 'male' \(or neutral\) in .*smplh/male/model.npz"):
        models.find("smplh", "male")
    with pytest.raises(LimmtError, match="does not exist"):
        BodyModels(tmp_path / "nowhere")


class Chumpy:
    """Stands for the chumpy objects in some pkl releases."""


def test_bad_model_files_are_reported_with_their_path(tmp_path):
    with (tmp_path / "chumpy.pkl").open("wb") as f:
        pickle.dump({"v_template": Chumpy()}, f)
    with pytest.raises(LimmtError, match=r"chumpy.pkl: cannot be read: .*Chumpy objects; use the model's npz"):
        load_body_model(tmp_path / "chumpy.pkl")
    np.savez(tmp_path / "partial.npz", v_template=MEAN_REST)
    with pytest.raises(LimmtError, match="partial.npz: no shapedirs, J_regressor, kintree_table"):
        load_body_model(tmp_path / "partial.npz")
    parents = SMPL_PARENTS.copy()
    parents[4] = 2
    write_body_model(tmp_path / "tree.npz", MEAN_REST, parents, np.zeros((24, 3, 1)))
    with pytest.raises(LimmtError, match="tree.npz: its joint tree .* is not SMPL's"):
        load_body_model(tmp_path / "tree.npz")
    (tmp_path / "broken.npz").write_bytes(b"PK\x03\x04 not really")
    with pytest.raises(LimmtError, match="broken.npz: cannot be read"):
        load_body_model(tmp_path / "broken.npz")

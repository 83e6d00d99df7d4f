from __future__ import annotations

import mujoco
import numpy as np
import pytest

from limmt.robot.model import load_mujoco, load_pinocchio, load_placo, pinocchio_configuration, urdf
from limmt.robot.spec import load_robot
from tests.conftest import SHARED

REFERENCE = SHARED / "robots" / "g1_reference" / "g1_29dof.xml"
ROBOT = load_robot()


def random_configurations(model: mujoco.MjModel, count: int, seed: int = 0) -> np.ndarray:
    """(count, nq) qpos: random root pose, every joint uniform within its range."""
    rng = np.random.default_rng(seed)
    q = np.zeros((count, model.nq))
    q[:, :3] = rng.normal(scale=0.5, size=(count, 3))
    quat = rng.normal(size=(count, 4))
    q[:, 3:7] = quat / np.linalg.norm(quat, axis=1, keepdims=True)
    ranges = model.jnt_range[1:]
    q[:, 7:] = rng.uniform(ranges[:, 0], ranges[:, 1], size=(count, model.nq - 7))
    return q


def body_poses(model: mujoco.MjModel, qpos: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    data = mujoco.MjData(model)
    positions, rotations = [], []
    for q in qpos:
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        positions.append(data.xpos[1:].copy())
        rotations.append(data.xmat[1:].reshape(-1, 3, 3).copy())
    return np.array(positions), np.array(rotations)


def test_kinematics_and_mass_match_unitrees_model():
    if not REFERENCE.is_file():
        pytest.skip("../shared/robots/g1_reference is not present")
    reference = mujoco.MjModel.from_xml_path(str(REFERENCE))
    ours = load_mujoco(scene=False)
    assert [ours.body(b).name for b in range(ours.nbody)] == [reference.body(b).name for b in range(reference.nbody)]
    assert [ours.joint(j).name for j in range(ours.njnt)] == [reference.joint(j).name for j in range(reference.njnt)]
    np.testing.assert_allclose(ours.jnt_range, reference.jnt_range, atol=1e-9)
    assert ours.body_mass.sum() == pytest.approx(reference.body_mass.sum(), rel=0.01)
    qpos = random_configurations(ours, 1000)
    ours_pos, ours_rot = body_poses(ours, qpos)
    ref_pos, ref_rot = body_poses(reference, qpos)
    assert np.abs(ours_pos - ref_pos).max() < 1e-3
    relative = np.einsum("nbji,nbjk->nbik", ours_rot, ref_rot)  # R_ours^T R_ref
    angle = np.arccos(np.clip((np.trace(relative, axis1=2, axis2=3) - 1) / 2, -1, 1))
    assert np.degrees(angle).max() < 0.1


def test_mujoco_and_pinocchio_agree():
    import pinocchio

    mj = load_mujoco(scene=False)
    pin_model = load_pinocchio()
    pin_data = pin_model.createData()
    qpos = random_configurations(mj, 200, seed=1)
    positions, rotations = body_poses(mj, qpos)
    frames = [pin_model.getFrameId(mj.body(b).name) for b in range(1, mj.nbody)]
    worst = 0.0
    for q, pos, rot in zip(qpos, positions, rotations):
        pinocchio.forwardKinematics(pin_model, pin_data, pinocchio_configuration(q))
        pinocchio.updateFramePlacements(pin_model, pin_data)
        for i, frame in enumerate(frames):
            worst = max(worst, np.abs(pin_data.oMf[frame].translation - pos[i]).max())
            np.testing.assert_allclose(pin_data.oMf[frame].rotation, rot[i], atol=1e-9)
    assert worst < 1e-6


def test_soles_rest_on_the_floor_at_the_zero_pose():
    model = load_mujoco()
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    mujoco.mj_kinematics(model, data)
    soles = [model.geom(name).id for foot in ROBOT.feet.values() for name in foot.sole_geoms]
    bottoms = data.geom_xpos[soles, 2] - model.geom_size[soles, 0]
    assert np.abs(bottoms).max() < 1e-3
    assert data.xpos[model.body("pelvis").id, 2] - bottoms.min() == pytest.approx(0.7919, abs=1e-4)
    mujoco.mj_collision(model, data)
    # Standing touches the floor with the soles only, and nothing else.
    pairs = {frozenset((model.geom(c.geom1).name, model.geom(c.geom2).name)) for c in data.contact[: data.ncon]}
    assert all("floor" in pair for pair in pairs)
    touching = {name for pair in pairs for name in pair} - {"floor"}
    assert touching == {name for foot in ROBOT.feet.values() for name in foot.sole_geoms}
    assert np.all(-data.contact.dist[: data.ncon] < 1e-4)


def test_actuators_carry_the_effort_limits():
    model = load_mujoco()
    assert model.nu == 29
    for i, joint in enumerate(ROBOT.joints):
        assert model.actuator(i).name == joint.name.removesuffix("_joint")
        np.testing.assert_allclose(model.actuator_ctrlrange[i], [-joint.effort_limit, joint.effort_limit])


def test_23dof_variant_is_derived_from_the_same_model():
    full, reduced = load_mujoco(scene=False), load_mujoco(variant="23dof", scene=False)
    assert reduced.nq == 7 + 23 and reduced.nu == 23 and reduced.nbody == full.nbody
    names = [reduced.joint(j).name for j in range(1, reduced.njnt)]
    assert tuple(names) == ROBOT.variant_joint_names("23dof")
    # With the wrists at zero both give the same hands.
    q_full = np.zeros(full.nq)
    q_full[3] = 1
    q_reduced = np.zeros(reduced.nq)
    q_reduced[3] = 1
    np.testing.assert_allclose(body_poses(full, q_full[None])[0], body_poses(reduced, q_reduced[None])[0], atol=1e-12)
    assert load_pinocchio(variant="23dof").nq == 30


def test_urdf_and_placo():
    text = urdf()
    assert text.count("<link ") == 30 and text.count('type="revolute"') == 29
    assert 'velocity="20"' in text and 'effort="139"' in text  # knee limits from the robot spec
    robot = load_placo()
    assert robot.model.nq == 36 and robot.total_mass() == pytest.approx(35.11, abs=0.01)

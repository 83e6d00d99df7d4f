from __future__ import annotations

import numpy as np
import pytest

from limmt.human.fk import forward_kinematics, rest_positions, to_local
from limmt.human.motion import Skeleton
from limmt.human.skeletons import LAFAN1
from limmt.quaternion import conjugate, from_rotation_vector, multiply

# hip -> knee -> ankle, 0.4 m bones hanging down, the hip 1 m up at rest
LEG = Skeleton(name="leg", joints=("hip", "knee", "ankle"), parents=np.array([-1, 0, 1]),
               offsets=np.array([[0.0, 0.0, 1.0], [0.0, 0.0, -0.4], [0.0, 0.0, -0.4]]))


def _about(axis: str, angle: float) -> np.ndarray:
    return from_rotation_vector(np.eye(3)["xyz".index(axis)] * angle)


def test_a_single_bent_joint():
    local = np.tile([1.0, 0.0, 0.0, 0.0], (1, 3, 1))
    local[0, 1] = _about("y", np.pi / 2)  # knee bent 90° about y: the shin turns from -z to -x
    positions, rotations = forward_kinematics(LEG, local, np.array([[0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(positions[0], [[0, 0, 1.0], [0, 0, 0.6], [-0.4, 0, 0.6]], atol=1e-12)
    np.testing.assert_allclose(rotations[0, 2], _about("y", np.pi / 2), atol=1e-12)  # the ankle turns with it
    np.testing.assert_allclose(rotations[0, 0], [1, 0, 0, 0])


def test_a_rotated_root_turns_and_carries_the_whole_tree():
    local = np.zeros((1, 3, 3))
    local[0, 0] = [0.0, 0.0, np.pi / 2]  # yaw 90°: x -> y
    local[0, 1] = [0.0, np.pi / 2, 0.0]  # knee bent as above, now in the turned frame
    positions, rotations = forward_kinematics(LEG, local, np.array([[2.0, 3.0, 1.0]]))
    np.testing.assert_allclose(positions[0], [[2, 3, 1.0], [2, 3, 0.6], [2, 2.6, 0.6]], atol=1e-12)
    np.testing.assert_allclose(rotations[0, 2], multiply(_about("z", np.pi / 2), _about("y", np.pi / 2)),
                               atol=1e-12)


def test_frames_are_independent_and_axis_angle_equals_quaternions():
    rng = np.random.default_rng(0)
    axis_angle = rng.normal(scale=0.7, size=(50, len(LAFAN1.joints), 3))
    root = rng.normal(size=(50, 3))
    positions, rotations = forward_kinematics(LAFAN1, axis_angle, root)
    again, _ = forward_kinematics(LAFAN1, from_rotation_vector(axis_angle), root)
    np.testing.assert_allclose(again, positions, atol=1e-12)
    one, _ = forward_kinematics(LAFAN1, axis_angle[7:8], root[7:8])
    np.testing.assert_allclose(one[0], positions[7], atol=1e-12)
    # bones keep their lengths whatever the pose
    bones = np.linalg.norm(positions[:, 1:] - positions[:, LAFAN1.parents[1:]], axis=-1)
    np.testing.assert_allclose(bones, np.broadcast_to(np.linalg.norm(LAFAN1.offsets[1:], axis=-1), bones.shape))
    np.testing.assert_allclose(np.linalg.norm(rotations, axis=-1), 1.0)


def test_to_local_inverts_the_rotation_chain():
    rng = np.random.default_rng(1)
    local = from_rotation_vector(rng.normal(size=(10, len(LAFAN1.joints), 3)))
    _, rotations = forward_kinematics(LAFAN1, local, np.zeros((10, 3)))
    back = to_local(LAFAN1, rotations)
    same = np.abs(np.sum(back * local, axis=-1))  # q and -q are one rotation
    np.testing.assert_allclose(same, 1.0, atol=1e-12)
    np.testing.assert_allclose(multiply(conjugate(back), back)[..., 0], 1.0, atol=1e-12)


def test_rest_positions_sum_the_offsets_and_per_frame_offsets_override_them():
    np.testing.assert_allclose(rest_positions(LEG), [[0, 0, 1.0], [0, 0, 0.6], [0, 0, 0.2]])
    identity = np.tile([1.0, 0.0, 0.0, 0.0], (2, 3, 1))
    longer = np.broadcast_to(LEG.offsets * [1, 1, 2], (2, 3, 3))
    positions, _ = forward_kinematics(LEG, identity, np.zeros((2, 3)), offsets=longer)
    np.testing.assert_allclose(positions[:, 2], [[0, 0, -1.6]] * 2)


def test_rotations_that_do_not_fit_the_skeleton_are_refused():
    with pytest.raises(ValueError, match="do not fit the 3 joints of skeleton 'leg'"):
        forward_kinematics(LEG, np.zeros((4, 2, 3)), np.zeros((4, 3)))

from __future__ import annotations

import numpy as np
import pytest

from limmt.quaternion import (
    between,
    from_euler,
    from_matrix,
    from_rotation_vector,
    multiply,
    normalize_continuous,
    rotate,
    rotation_vector,
    slerp,
    to_matrix,
    wxyz_to_xyzw,
    xyzw_to_wxyz,
)


def test_order_conversions_are_inverse():
    q = np.array([[0.1, 0.2, 0.3, 0.9]])
    np.testing.assert_array_equal(xyzw_to_wxyz(q), [[0.9, 0.1, 0.2, 0.3]])
    np.testing.assert_array_equal(wxyz_to_xyzw(xyzw_to_wxyz(q)), q)


def test_normalises_and_removes_sign_flips():
    angle = np.linspace(0, 2.5 * np.pi, 50)  # past 2*pi: the half-angle form w = cos(a/2) changes sign
    q = np.stack([np.cos(angle / 2), np.zeros(50), np.zeros(50), np.sin(angle / 2)], axis=1) * 3.0
    q[::7] *= -1  # sign flips as some exporters write them
    out = normalize_continuous(q)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", out[1:], out[:-1]) > 0)
    # Same rotations: each output equals the input up to sign.
    unit = q / np.linalg.norm(q, axis=1, keepdims=True)
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", out, unit)), 1.0)


def test_zero_quaternion_names_the_frame():
    q = np.tile([1.0, 0, 0, 0], (5, 1))
    q[3] = 0
    with pytest.raises(ValueError, match="frame 3"):
        normalize_continuous(q)


def _about(axis: list[float], angle: float) -> np.ndarray:
    axis = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    return np.concatenate([[np.cos(angle / 2)], np.sin(angle / 2) * axis])


def test_slerp_is_unit_and_halves_the_angle():
    a, b = _about([1, 2, 3], 0.4), _about([-1, 0.5, 2], 2.9)
    share = np.linspace(0, 1, 11)
    out = slerp(np.tile(a, (11, 1)), np.tile(b, (11, 1)), share)
    np.testing.assert_allclose(np.linalg.norm(out, axis=1), 1.0, atol=1e-12)
    np.testing.assert_allclose(out[[0, -1]], [a, b], atol=1e-12)
    # Halfway from the identity to a turn of 2.4 rad about z is the turn of 1.2 rad about z.
    np.testing.assert_allclose(slerp(_about([0, 0, 1], 0.0), _about([0, 0, 1], 2.4), 0.5), _about([0, 0, 1], 1.2),
                               atol=1e-12)
    # The shorter arc: -b is the same rotation as b.
    np.testing.assert_allclose(slerp(a, -b, 0.3), slerp(a, b, 0.3), atol=1e-12)
    np.testing.assert_allclose(slerp(a, a + 1e-9, 0.5), a, atol=1e-8)  # nearly equal: no division by ~0


def test_rotation_vector_and_rotate():
    q = _about([0, 3, 4], 2.0)
    np.testing.assert_allclose(rotation_vector(q), [0, 1.2, 1.6], atol=1e-12)
    np.testing.assert_allclose(rotation_vector(-q), [0, 1.2, 1.6], atol=1e-12)
    np.testing.assert_array_equal(rotation_vector(np.array([1.0, 0, 0, 0])), [0, 0, 0])
    np.testing.assert_allclose(rotate(_about([0, 0, 1], np.pi / 2), np.array([1.0, 0, 0])), [0, 1, 0], atol=1e-12)
    a, b, v = _about([1, 0, 1], 0.7), _about([0, 1, 1], -1.3), np.array([0.3, -2.0, 0.5])
    np.testing.assert_allclose(rotate(multiply(a, b), v), rotate(a, rotate(b, v)), atol=1e-12)


def _random_rotations(count: int, seed: int = 0) -> np.ndarray:
    q = np.random.default_rng(seed).normal(size=(count, 4))
    return q / np.linalg.norm(q, axis=1, keepdims=True)


def test_rotation_vectors_matrices_and_quaternions_convert_both_ways():
    q = _random_rotations(200)
    q[0] = [1.0, 0, 0, 0]
    q[1] = [0.0, 1.0, 0, 0]  # half turns: the matrix's trace is -1
    same = np.abs(np.sum(from_rotation_vector(rotation_vector(q)) * q, axis=1))
    np.testing.assert_allclose(same, 1.0, atol=1e-12)
    np.testing.assert_allclose(np.abs(np.sum(from_matrix(to_matrix(q)) * q, axis=1)), 1.0, atol=1e-12)
    assert np.all(from_matrix(to_matrix(q))[:, 0] >= 0)
    np.testing.assert_allclose(from_rotation_vector(np.zeros(3)), [1, 0, 0, 0])


def test_euler_angles_compose_in_the_order_given():
    angles = np.array([0.3, -0.8, 1.2])
    c, s = np.cos(angles), np.sin(angles)
    rz = np.array([[c[0], -s[0], 0], [s[0], c[0], 0], [0, 0, 1]])
    ry = np.array([[c[1], 0, s[1]], [0, 1, 0], [-s[1], 0, c[1]]])
    rx = np.array([[1, 0, 0], [0, c[2], -s[2]], [0, s[2], c[2]]])
    np.testing.assert_allclose(to_matrix(from_euler(angles, "ZYX")), rz @ ry @ rx, atol=1e-12)
    np.testing.assert_allclose(to_matrix(from_euler(angles[::-1], "xyz")), rx @ ry @ rz, atol=1e-12)


def test_between_turns_one_direction_onto_another_the_short_way():
    rng = np.random.default_rng(1)
    a, b = rng.normal(size=(50, 3)), rng.normal(size=(50, 3)) * 3.0
    q = between(a, b)
    np.testing.assert_allclose(rotate(q, a / np.linalg.norm(a, axis=1, keepdims=True)),
                               b / np.linalg.norm(b, axis=1, keepdims=True), atol=1e-12)
    angle = np.linalg.norm(rotation_vector(q), axis=1)
    cosine = np.sum(a * b, axis=1) / np.linalg.norm(a, axis=1) / np.linalg.norm(b, axis=1)
    np.testing.assert_allclose(angle, np.arccos(cosine), atol=1e-9)  # no twist beyond the angle between them
    opposite = between(np.array([0.0, 0.0, 1.0]), np.array([0.0, 0.0, -2.0]))
    np.testing.assert_allclose(rotate(opposite, np.array([0.0, 0.0, 1.0])), [0, 0, -1], atol=1e-12)

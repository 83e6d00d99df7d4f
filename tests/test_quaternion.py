from __future__ import annotations

import numpy as np
import pytest

from limmt.quaternion import normalize_continuous, wxyz_to_xyzw, xyzw_to_wxyz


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
